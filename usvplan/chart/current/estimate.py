"""An ESTIMATED steady river flow when there is no model: ``--flow-mps V --flow-toward``.

Not a hydrodynamic model: a plausible flow from the chart's shape alone, for planning when
no measured or modelled current exists. Depth is unknown, so every cross-section is taken as a
parabola of the same depth across the local width (deepest mid-channel, shallow at the banks;
:func:`_depth_proxy`). Then, as a steady
gradually-varied flow under Manning's law, the depth-averaged velocity is
``u = h^(2/3) grad(eta)`` and the discharge per unit width ``q = h u = h^(5/3) grad(eta)`` is
divergence-free (mass is conserved):

    div(K grad(eta)) = 0 on the water cells,   K = h^(5/3),

with no flow through the banks, ``eta = 1`` on the inflow edge (the stretch of water on the
chart's border farthest, along the water, from where the flow goes) and ``eta = 0`` on the
outflow edge (the border stretch nearest ``--flow-toward``). Solved with finite volumes on the
4-connected water cells (harmonic-mean face conductances, ``scipy.sparse``). The field is then
scaled so the median speed along the channel's centre line (its skeleton) is V: narrow parts run
faster (at most :data:`MAX_RATIO` V), wide parts and the water near the banks slower; side arms
carry their share of the discharge. Water not connected to the outflow stays still.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.grid import water_regions
from usvplan.errors import ParameterError
from usvplan.types import Cell, Grid

#: No cell runs faster than this many times V: a chart's narrows (a bridge, a lock, a drawing
#: artefact) is deeper or wider than the chart shows, and continuity alone would race there.
MAX_RATIO = 2.0
#: Manning's law: u = h^(2/3) S^(1/2) / n, so the discharge per width goes as h^(5/3).
MANNING_EXPONENT = 2.0 / 3.0


def estimate_field(grid: Grid, speed_mps: float, toward: Cell) -> NDArray[np.float64]:
    """The estimated ``(rows, cols, 2)`` flow (m/s, east and north), 0 on land.

    Parameters
    ----------
    grid : Grid
        The chart's cells.
    speed_mps : float
        V: the median speed along the channel's centre line.
    toward : Cell
        Where the water goes (cells off the grid are taken at the nearest edge).

    Raises
    ------
    ParameterError
        When there is no water to flow through.
    """
    sink = _water_near(grid, toward)
    regions = water_regions(grid.occupancy)
    region = regions.labels == regions.labels[sink.row, sink.col]
    uv = np.zeros((grid.rows, grid.cols, 2), dtype=np.float64)
    if speed_mps == 0.0 or region.sum() < 2:
        return uv
    depth = _depth_proxy(grid, region)
    conductance = depth ** (1.0 + MANNING_EXPONENT)
    index = -np.ones(grid.occupancy.shape, dtype=np.int64)
    index[region] = np.arange(int(region.sum()))
    pairs, weights = _faces(region, index, conductance)
    inflow, outflow = _edges(grid, region, index, pairs, sink)
    eta = _solve(int(region.sum()), pairs, weights, inflow, outflow)
    qx, qy = _cell_discharge(region, index, eta, conductance)
    uv[..., 0] = np.where(region, qx / depth, 0.0)
    uv[..., 1] = np.where(region, qy / depth, 0.0)
    speed = np.hypot(uv[..., 0], uv[..., 1])
    mid = _centre_line_speed(region, speed)
    if mid <= 0:
        return uv
    cap = np.minimum(1.0, MAX_RATIO * mid / np.maximum(speed, 1e-300))
    return uv * (speed_mps / mid) * cap[..., None]


def _water_near(grid: Grid, cell: Cell) -> Cell:
    """The free cell nearest ``cell`` (clamped onto the grid)."""
    row = min(max(cell.row, 0), grid.rows - 1)
    col = min(max(cell.col, 0), grid.cols - 1)
    free = ~grid.occupancy
    if not free.any():
        raise ParameterError(f"{grid.source_name}: no water for the flow estimate")
    if free[row, col]:
        return Cell(row, col)
    water = np.argwhere(free)
    nearest = water[int(np.argmin(np.hypot(water[:, 0] - row, water[:, 1] - col)))]
    return Cell(int(nearest[0]), int(nearest[1]))


def _depth_proxy(grid: Grid, region: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Relative depth: a parabolic cross-section, deepest on the centre line, as deep everywhere.

    ``s = d / R`` with ``d`` the distance from a cell centre to the nearest obstacle cell's
    centre (the chart edge is open water) and ``R`` that distance at the nearest centre-line
    (skeleton) cell, the local half-width; the depth is ``s (2 - s)`` (1 mid-channel, about
    ``2 / R`` at the bank), so a narrows is as deep as the reach and runs faster by continuity,
    and a wide part runs slower.
    """
    from scipy import ndimage
    from skimage.morphology import skeletonize

    if not grid.occupancy.any():
        return np.ones(grid.occupancy.shape)
    distance = np.asarray(ndimage.distance_transform_edt(~grid.occupancy), dtype=np.float64)
    line = skeletonize(region) & region  # type: ignore[no-untyped-call]
    if line.any():
        _, (rr, cc) = ndimage.distance_transform_edt(~line, return_indices=True)
        half_width = distance[rr, cc]
    else:
        half_width = np.full(distance.shape, float(distance[region].max(initial=1.0)))
    s = np.clip(distance / np.maximum(half_width, 1.0), 0.0, 1.0)
    depth: NDArray[np.float64] = np.maximum(s * (2.0 - s), 0.02)
    return depth


def _faces(
    region: NDArray[np.bool_], index: NDArray[np.int64], conductance: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Water-water faces ``(n, 2)`` (unknown indices) and their harmonic-mean conductances."""
    pairs, weights = [], []
    for a, b in (((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
                 ((slice(None, -1), slice(None)), (slice(1, None), slice(None)))):
        both = region[a] & region[b]
        ka, kb = conductance[a][both], conductance[b][both]
        pairs.append(np.stack([index[a][both], index[b][both]], axis=1))
        weights.append(2.0 * ka * kb / (ka + kb))
    return np.concatenate(pairs), np.concatenate(weights)


def _edges(
    grid: Grid,
    region: NDArray[np.bool_],
    index: NDArray[np.int64],
    pairs: NDArray[np.int64],
    sink: Cell,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Unknown indices of the inflow and outflow cells."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import shortest_path

    count = int(region.sum())
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    steps = shortest_path(graph.tocsr(), directed=False, unweighted=True,
                          indices=int(index[sink.row, sink.col]))
    runs = [r for r in _border_runs(region) if r]
    if not runs:  # no water on the chart's border: from the farthest cell to the sink
        return np.array([int(np.argmax(steps))]), np.array([int(index[sink.row, sink.col])])
    ids = [np.array([index[r, c] for r, c in run]) for run in runs]
    reach = [float(steps[i].min()) for i in ids]
    out = int(np.argmin(reach))
    if len(runs) == 1:
        far = int(np.argmax(np.where(np.isfinite(steps), steps, -1)))
        return np.array([far]), ids[out]
    inn = int(np.argmax([d if k != out else -1.0 for k, d in enumerate(reach)]))
    return ids[inn], ids[out]


def _border_runs(region: NDArray[np.bool_]) -> list[list[tuple[int, int]]]:
    """Stretches of consecutive region cells along the chart's border, clockwise."""
    rows, cols = region.shape
    ring = [(0, c) for c in range(cols)] + [(r, cols - 1) for r in range(1, rows)]
    if rows > 1:
        ring += [(rows - 1, c) for c in range(cols - 2, -1, -1)]
    if cols > 1:
        ring += [(r, 0) for r in range(rows - 2, 0, -1)]
    ring = list(dict.fromkeys(ring))  # a one-row or one-column chart lists cells twice
    wet = [bool(region[p]) for p in ring]
    if all(wet):
        return [ring]
    start = wet.index(False)  # begin on a dry border cell, so no run wraps around
    runs: list[list[tuple[int, int]]] = []
    current: list[tuple[int, int]] = []
    for k in range(len(ring)):
        p = ring[(start + k) % len(ring)]
        if region[p]:
            current.append(p)
        elif current:
            runs.append(current)
            current = []
    if current:
        runs.append(current)
    return runs


def _solve(
    count: int,
    pairs: NDArray[np.int64],
    weights: NDArray[np.float64],
    inflow: NDArray[np.int64],
    outflow: NDArray[np.int64],
) -> NDArray[np.float64]:
    """``eta`` on every region cell: 1 on the inflow, 0 on the outflow, div(K grad eta) = 0."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import spsolve

    fixed = np.full(count, np.nan)
    fixed[inflow] = 1.0
    fixed[outflow] = 0.0
    i, j = pairs[:, 0], pairs[:, 1]
    rows_ = np.concatenate([i, j, i, j])
    cols_ = np.concatenate([j, i, i, j])
    vals = np.concatenate([-weights, -weights, weights, weights])
    laplacian = coo_matrix((vals, (rows_, cols_)), shape=(count, count)).tocsr()
    known = np.isfinite(fixed)
    unknown = np.flatnonzero(~known)
    eta = np.where(known, fixed, 0.0)
    if unknown.size:
        a = laplacian[unknown][:, unknown].tocsc()
        b = -laplacian[unknown][:, np.flatnonzero(known)] @ fixed[known]
        solved = spsolve(a, b)
        eta[unknown] = np.nan_to_num(np.asarray(solved, dtype=np.float64), nan=0.0)
    return eta


def _cell_discharge(
    region: NDArray[np.bool_],
    index: NDArray[np.int64],
    eta: NDArray[np.float64],
    conductance: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Discharge per unit width at cell centres, east and north (in eta units).

    The mean of a cell's two face fluxes along each axis; a face to land carries none, and a
    cell on the chart's edge takes its one inner face (the water flows on past the edge).
    """
    level = np.zeros(region.shape)
    level[region] = eta[index[region]]
    k = conductance
    # flux east through the face between (r, c) and (r, c + 1); south between (r, c), (r + 1, c)
    east = np.zeros((region.shape[0], region.shape[1] + 1))
    open_x = region[:, :-1] & region[:, 1:]
    kx = 2 * k[:, :-1] * k[:, 1:] / (k[:, :-1] + k[:, 1:])
    east[:, 1:-1] = np.where(open_x, kx * (level[:, :-1] - level[:, 1:]), 0.0)
    south = np.zeros((region.shape[0] + 1, region.shape[1]))
    open_y = region[:-1, :] & region[1:, :]
    ky = 2 * k[:-1, :] * k[1:, :] / (k[:-1, :] + k[1:, :])
    south[1:-1, :] = np.where(open_y, ky * (level[:-1, :] - level[1:, :]), 0.0)
    qx = 0.5 * (east[:, :-1] + east[:, 1:])
    qy = -0.5 * (south[:-1, :] + south[1:, :])
    if region.shape[1] > 1:  # edge cells: the inner face only
        qx[:, 0], qx[:, -1] = east[:, 1], east[:, -2]
    if region.shape[0] > 1:
        qy[0, :], qy[-1, :] = -south[1, :], -south[-2, :]
    return qx, qy


def _centre_line_speed(region: NDArray[np.bool_], speed: NDArray[np.float64]) -> float:
    """Median speed along the channel's centre line (skeleton cells that carry the flow)."""
    from skimage.morphology import skeletonize

    line = skeletonize(region) & region  # type: ignore[no-untyped-call]
    values = speed[line] if line.any() else speed[region]
    if values.size == 0:
        return 0.0
    flowing = values[values >= 0.25 * float(np.percentile(values, 95))]
    return float(np.median(flowing)) if flowing.size else 0.0
