"""The land near a simulated vessel: each cell's nearest land, on a window of the chart.

:func:`usvplan.plan.safety.simulate.simulate_fleet` measures every step's clearance to
a few land squares per cell (:func:`land_candidates`: the nearest land cell of the
vessel's cell and of its 8 neighbours) and skips a step whose cell cannot bring land
nearer than the vessel's least clearance so far (the candidates' floor). The nearest
land (a feature transform, :func:`nearest_land`) and the candidates are made on
:func:`land_window`, a block round the vessels' reach (issue 23); a cell's candidates
there are the whole chart's exactly when :func:`nearest_holds`, and marked otherwise.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usvplan.plan.jit import kernel
from usvplan.types import Grid


@kernel
def square_dist2(x: float, y: float, r: int, c: int, rows: int, cell: float) -> float:
    """Squared distance (m²) from plane point (x, y) to the square of cell (r, c).

    The loop keeps squared minima and takes one square root at the end: the
    square root is monotone and correctly rounded, so ``sqrt(min(a, b))`` is
    ``min(sqrt(a), sqrt(b))`` to the bit.
    """
    x0 = c * cell
    x1 = x0 + cell
    y1 = (rows - r) * cell
    y0 = y1 - cell
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return dx * dx + dy * dy


FLOOR_CUT_CELLS = 1e-6
"""Each axis gap of :func:`land_candidates`'s floor is cut by this much (cells): a
point's cell comes from a division that may round across an edge by far less."""


@kernel
def nearest_holds(r: int, c: int, lr: int, lc: int, r0: int, c0: int, h: int, w: int,
                   rows: int, cols: int) -> bool:  # fmt: skip
    """Whether land (lr, lc), nearest to (r, c) in a window, is nearer than all outside it.

    The window is ``[r0, r0 + h) x [c0, c0 + w)`` of a ``rows x cols`` chart. Every cell
    outside it lies past one of its sides that is not the chart's edge, so at least that
    side's axis gap away: the nearest land found at a distance below the least such gap
    is the chart's nearest, and scipy's feature transform picks the same one among ties
    (:func:`usvplan.plan.safety.simulate.simulate_fleet`). No side inside the chart: always.
    """
    e = rows + cols  # beyond any distance on the chart
    if r0 > 0:
        e = min(e, r - r0 + 1)
    if r0 + h < rows:
        e = min(e, r0 + h - r)
    if c0 > 0:
        e = min(e, c - c0 + 1)
    if c0 + w < cols:
        e = min(e, c0 + w - c)
    return (r - lr) * (r - lr) + (c - lc) * (c - lc) < e * e


@kernel
def land_candidates(
    near: NDArray[np.int64], cell: float, r0: int, c0: int, rows: int, cols: int,
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:  # fmt: skip
    """Per cell, the distinct nearest land cells of it and its 8 neighbours, their count, a floor.

    The clearance of a point is measured to these squares (the 3x3 cells around
    it and each one's nearest raw land cell); neighbours mostly share their
    nearest land, so the list holds two or three cells, not nine. The floor
    (m²) is below the squared distance from any point of the cell to any of
    them (whole-cell gaps per axis, each cut by :data:`FLOOR_CUT_CELLS`): a
    step whose floor is at least the vessel's least clearance so far cannot
    lower it, so its candidates need not be measured (the same minimum).

    ``near`` covers the window of the ``rows x cols`` chart whose top-left cell is
    ``(r0, c0)`` and holds chart cells; so do the lists. A cell whose list may differ
    from the whole chart's (a neighbour, clamped to the chart, outside the window, or
    one whose nearest land fails :func:`nearest_holds`) gets count -1. On the whole
    chart (``r0 = c0 = 0``, the chart's shape) no cell does.
    """
    h, w = near.shape[0], near.shape[1]
    lands = np.zeros((h, w, 9, 2), dtype=np.int32)
    count = np.zeros((h, w), dtype=np.int32)
    floor2 = np.zeros((h, w))
    for r in range(h):
        for c in range(w):
            gr, gc = r0 + r, c0 + c
            m = 0
            least = np.inf
            ok = True
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    rr = min(max(gr + dr, 0), rows - 1)
                    cc = min(max(gc + dc, 0), cols - 1)
                    if not (ok and r0 <= rr < r0 + h and c0 <= cc < c0 + w):
                        ok = False
                        continue
                    lr, lc = near[rr - r0, cc - c0, 0], near[rr - r0, cc - c0, 1]
                    if not nearest_holds(rr, cc, lr, lc, r0, c0, h, w, rows, cols):
                        ok = False
                        continue
                    seen = False
                    for k in range(m):
                        if lands[r, c, k, 0] == lr and lands[r, c, k, 1] == lc:
                            seen = True
                    if not seen:
                        lands[r, c, m, 0] = lr
                        lands[r, c, m, 1] = lc
                        m += 1
                        gap_r = max(abs(gr - lr) - 1 - FLOOR_CUT_CELLS, 0.0) * cell
                        gap_c = max(abs(gc - lc) - 1 - FLOOR_CUT_CELLS, 0.0) * cell
                        least = min(least, gap_r * gap_r + gap_c * gap_c)
            count[r, c] = m if ok else -1
            floor2[r, c] = least
    return lands, count, floor2



TRACK_CELLS = 4
"""Cells a simulated vessel is allowed off its waypoints' bounding box (beyond the lookahead)."""
LAND_PAD_CELLS = 32
"""Cells of chart round the vessels' reach in which their nearest land is looked for."""


def land_window(
    grid: Grid, wxy: NDArray[np.float64], look_m: float
) -> tuple[int, int, int, int]:  # fmt: skip
    """Rows ``r0:r1`` and columns ``c0:c1`` of the chart to map the nearest land on.

    The waypoints' cells' bounding box grown by :data:`TRACK_CELLS` plus the lookahead
    (where the vessels sail) and :data:`LAND_PAD_CELLS` (where their nearest land is looked
    for), within the chart.
    """
    cell = float(grid.cell_size_m)
    xy = wxy.reshape(-1, 2)
    cols = np.floor(xy[:, 0] / cell)
    rows = np.floor(grid.rows - xy[:, 1] / cell)
    grow = TRACK_CELLS + int(math.ceil(look_m / cell)) + LAND_PAD_CELLS
    r0 = int(np.clip(rows.min() - grow, 0, grid.rows))
    r1 = int(np.clip(rows.max() + grow + 1, 0, grid.rows))
    c0 = int(np.clip(cols.min() - grow, 0, grid.cols))
    c1 = int(np.clip(cols.max() + grow + 1, 0, grid.cols))
    return r0, r1, c0, c1


def nearest_land(land: NDArray[np.bool_], r0: int, c0: int) -> NDArray[np.int64]:
    """Each cell's nearest land cell (chart row, column) within ``land``, a window at (r0, c0)."""
    _, idx = ndimage.distance_transform_edt(~land, return_indices=True)
    return np.ascontiguousarray(np.stack([idx[0] + r0, idx[1] + c0], axis=-1).astype(np.int64))
