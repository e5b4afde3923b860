"""Safety checks on tracks: obstacles, clearance to land, separation between vessels.

All geometry is exact for polylines (no sampling):

- :func:`check_track_clear` tests every leg against the occupancy cells as
  closed squares (:func:`usvplan.plan.moves.first_blocked_segment`);
- :func:`min_clearance_m` is the distance from a polyline to the nearest raw
  land cell (``land_fraction >= expansion_rate``, paper 2.1) taken as a square;
- :func:`separation_along` is the minimum distance between two vessels moving
  piecewise linearly on one clock: on every interval between the merged
  breakpoints the squared distance is a quadratic in time, minimised exactly.

Frames: plane metres ``(x_m, y_m)`` for tracks (x east, y north, origin the
grid's bottom-left corner); cell ``(r, c)`` is the square
``[c, c + 1] x [r, r + 1]`` in fractional grid coordinates ``(col_f, row_f)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from usvplan.errors import SafetyError
from usvplan.frames import grid_f_to_xy_m, xy_m_to_grid_f
from usvplan.plan.moves import first_blocked_segment
from usvplan.plan.safety.square_distance import (
    clearances_near,
    pieces_bound,
    segment_square_distances,
)
from usvplan.types import Grid

_TOUCH = 1e-9  # cell units: a distance at most this counts as touching


class TimedPath(Protocol):
    """A vessel moving piecewise linearly: at ``xy_m[i]`` (metres) at time ``t_s[i]``.

    ``t_s`` is non-decreasing; before ``t_s[0]`` the vessel is at ``xy_m[0]``,
    after ``t_s[-1]`` at ``xy_m[-1]``.
    """

    @property
    def name(self) -> str:
        """Vessel name."""
        ...

    @property
    def t_s(self) -> NDArray[np.float64]:
        """Breakpoint times, seconds."""
        ...

    @property
    def xy_m(self) -> NDArray[np.float64]:
        """Breakpoint positions, plane metres."""
        ...


@dataclass(frozen=True, slots=True)
class FleetSafety:
    """What :func:`check_fleet` measured on a fleet that passed.

    Attributes
    ----------
    min_separation_m : float or None
        Smallest distance between any two vessels at any time (None for one vessel).
    pair : tuple of str or None
        The two vessels at that distance.
    t_s : float or None
        When it happens, seconds on the common clock.
    min_clearance_m : float
        Smallest distance of any track to raw land, metres (inf without land).
    """

    min_separation_m: float | None
    pair: tuple[str, str] | None
    t_s: float | None
    min_clearance_m: float


def point_clearances_cells(
    occupancy: NDArray[np.bool_], points: NDArray[np.float64], *, reach_cells: float = 1.0
) -> NDArray[np.float64]:
    """:func:`segment_clearances_cells` of points (``p0 = p1``), the same numbers, faster."""
    return _clearances(occupancy, points, points, reach_cells, points=True)


def segment_clearances_cells(
    occupancy: NDArray[np.bool_], p0: NDArray[np.float64], p1: NDArray[np.float64],
    *, reach_cells: float = 1.0,
) -> NDArray[np.float64]:  # fmt: skip
    """Exact distance (cells) of every short segment to the obstacle cells, up to a reach.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        Obstacle cells (closed unit squares); outside the grid counts as obstacle.
    p0, p1 : (k, 2) float
        Segment ends in grid units ``(col, row)`` (as :func:`usvplan.frames.xy_m_to_grid_f`).
    reach_cells : float
        Distances beyond this are reported as ``reach_cells`` (only the
        obstacle cells that near are searched).

    Returns
    -------
    (k,) float
        ``min(distance to the nearest obstacle square, reach_cells)``; 0 where
        a segment touches one.
    """
    return _clearances(occupancy, p0, p1, reach_cells, points=False)


def _clearances(occupancy: NDArray[np.bool_], p0: NDArray[np.float64],
                p1: NDArray[np.float64], reach_cells: float, *,
                points: bool) -> NDArray[np.float64]:  # fmt: skip
    """The obstacle squares within reach of each segment, and the least distance to them."""
    occ = np.asarray(occupancy, dtype=bool)
    a = np.asarray(p0, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(p1, dtype=np.float64).reshape(-1, 2)
    out = np.full(a.shape[0], float(reach_cells))
    if a.shape[0] == 0:
        return out
    half = 0.5 * np.hypot(*(b - a).T)
    k = int(math.ceil(float(half.max()) + reach_cells)) + 1
    mid = 0.5 * (a + b)
    col = np.floor(mid[:, 0]).astype(np.int64)
    row = np.floor(mid[:, 1]).astype(np.int64)
    inside = (col >= 0) & (col < occ.shape[1]) & (row >= 0) & (row < occ.shape[0])
    out[~inside] = 0.0  # a midpoint off the grid is on the grid's edge or beyond it
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return out
    near = out[idx]
    # only the block within k cells of the midpoints (issue 23), off-grid cells obstacles
    r0, c0 = int(row[idx].min()) - k, int(col[idx].min()) - k
    r1, c1 = int(row[idx].max()) + k + 1, int(col[idx].max()) + k + 1
    block = np.ones((r1 - r0, c1 - c0), dtype=bool)
    gr, gc = slice(max(r0, 0), min(r1, occ.shape[0])), slice(max(c0, 0), min(c1, occ.shape[1]))
    block[gr.start - r0:gr.stop - r0, gc.start - c0:gc.stop - c0] = occ[gr, gc]
    clearances_near(block, k, a[idx], b[idx], row[idx], col[idx], near, points, r0, c0)
    out[idx] = near
    return out


def _land_mask(grid: Grid) -> NDArray[np.bool_]:
    """Raw land cells: land fraction at least the expansion rate (paper 2.1)."""
    return np.asarray(grid.land_fraction >= np.float32(grid.expansion_rate), dtype=bool)


def _as_track(track_xy_m: ArrayLike, what: str) -> NDArray[np.float64]:
    xy = np.asarray(track_xy_m, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] == 0:
        raise ValueError(f"{what} must have shape (m>0, 2), got {xy.shape}")
    if not np.isfinite(xy).all():
        raise ValueError(f"{what} holds non-finite coordinates")
    return xy


# --- public checks ----------------------------------------------------------------------------


def min_clearance_m(grid: Grid, track_xy_m: ArrayLike) -> float:
    """Exact distance (metres) from a polyline to the nearest raw land cell.

    Parameters
    ----------
    grid : Grid
        The chart grid; raw land is ``land_fraction >= expansion_rate`` (before
        clearance), each land cell a closed square.
    track_xy_m : (m, 2) float
        The polyline in plane metres.

    Returns
    -------
    float
        The distance in metres; 0 when the track touches land, ``inf`` when
        the grid has no land cell.

    Notes
    -----
    A Euclidean distance transform gives, at every vertex, the nearest land
    cell and so an upper bound ``U`` on the answer; each leg then only needs
    the land cells within ``U`` of its bounding box, whose exact
    segment-to-square distances are taken. Cost grows with the land near the
    track, not with the grid.

    Examples
    --------
    >>> from usvplan.types import Grid
    >>> land = np.zeros((3, 3), np.float32); land[1, 1] = 1.0
    >>> g = Grid(land > 0.5, land, np.zeros((3, 3), bool), 1.0, None, 0.5, 0.0, None, "t", "")
    >>> min_clearance_m(g, [[0.5, 2.5], [2.5, 2.5]])
    0.5
    """
    xy = _as_track(track_xy_m, "track_xy_m")
    return _LandIndex.of(grid, [xy]).clearance_m(grid, xy)


_INDEX_REACH_CELLS = 16  # the nearest-land map covers the tracks' cells and this much round


@dataclass(frozen=True, slots=True)
class _LandIndex:
    """Raw land cells and, for the cells round some tracks, the nearest land cell.

    The nearest-land map (a Euclidean feature transform) only gives each vertex an
    upper bound on the clearance, which the exact search then lowers, looking at the
    land squares within it; any land square's distance is such a bound. So the map is
    made on the block of cells round the tracks' vertices (issue 23: its cost grows
    with the route, not the chart) and the answer is the same; only when that block
    holds no land is it made over the whole chart.
    """

    land: NDArray[np.bool_]
    near_r: NDArray[np.int64]
    near_c: NDArray[np.int64]
    r0: int = 0
    c0: int = 0

    @staticmethod
    def of(grid: Grid, tracks: Sequence[NDArray[np.float64]] = ()) -> _LandIndex:
        land = _land_mask(grid)
        if tracks:
            cells = np.vstack([_vertex_cells(grid, xy) for xy in tracks])
            lo = np.maximum(cells.min(axis=0) - _INDEX_REACH_CELLS, 0)
            hi = np.minimum(cells.max(axis=0) + _INDEX_REACH_CELLS + 1, land.shape)
            block = land[lo[0]:hi[0], lo[1]:hi[1]]
            if block.any():
                _, (near_r, near_c) = ndimage.distance_transform_edt(~block, return_indices=True)
                return _LandIndex(land, near_r + lo[0], near_c + lo[1], int(lo[0]), int(lo[1]))
        if not land.any():
            empty = np.zeros((0, 0), dtype=np.int64)
            return _LandIndex(land, empty, empty)
        _, (near_r, near_c) = ndimage.distance_transform_edt(~land, return_indices=True)
        return _LandIndex(land, near_r, near_c)

    def clearance_m(self, grid: Grid, xy: NDArray[np.float64]) -> float:
        """Exact distance (metres) from polyline ``xy`` (plane metres) to the land squares."""
        land = self.land
        if self.near_r.size == 0:
            return math.inf
        pts = xy_m_to_grid_f(xy, grid.rows, grid.cell_size_m)  # (col_f, row_f)
        # upper bound: each vertex's distance to the land cell nearest to its cell's centre
        # (in the map's block, which holds every vertex cell of the tracks it was made for)
        vr, vc = _vertex_cells(grid, xy).T
        vr, vc = vr - self.r0, vc - self.c0
        near = np.stack([self.near_c[vr, vc], self.near_r[vr, vc]], axis=1).astype(np.float64)
        gap = np.maximum(np.maximum(near - pts, pts - (near + 1.0)), 0.0)
        bound = float(np.hypot(gap[:, 0], gap[:, 1]).min())
        p0, p1 = _pieces(pts, _PIECE_CELLS)
        bound, _ = pieces_bound(land, p0, p1, bound)
        return max(bound, 0.0) * grid.cell_size_m


def _vertex_cells(grid: Grid, xy: NDArray[np.float64]) -> NDArray[np.int64]:
    """The (row, col) of the cell of every vertex, clipped to the grid."""
    pts = xy_m_to_grid_f(xy, grid.rows, grid.cell_size_m)
    vr = np.clip(np.floor(pts[:, 1]).astype(np.int64), 0, grid.rows - 1)
    vc = np.clip(np.floor(pts[:, 0]).astype(np.int64), 0, grid.cols - 1)
    return np.stack([vr, vc], axis=1)


_PIECE_CELLS = 8.0  # long legs are searched in pieces this long (grid units)


def _pieces(pts: NDArray[np.float64],
            longest: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """The polyline's segments, each cut into pieces no longer than ``longest``: starts, ends."""
    if pts.shape[0] == 1:
        return pts[:1].copy(), pts[:1].copy()
    starts: list[NDArray[np.float64]] = []
    stops: list[NDArray[np.float64]] = []
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        k = max(1, math.ceil(float(np.hypot(*(b - a))) / longest))
        ends = a + np.linspace(0.0, 1.0, k + 1)[:, None] * (b - a)
        starts.append(ends[:-1])
        stops.append(ends[1:])
    return np.concatenate(starts), np.concatenate(stops)


def _blocking_cell(
    occupancy: NDArray[np.bool_], p0: NDArray[np.float64], p1: NDArray[np.float64]
) -> tuple[int, int] | None:
    """An obstacle cell (row, col) that segment ``p0 p1`` (grid units) touches, if any."""
    rows, cols = occupancy.shape
    c_lo = max(int(math.floor(min(p0[0], p1[0]))) - 1, 0)
    c_hi = min(int(math.ceil(max(p0[0], p1[0]))) + 1, cols)
    r_lo = max(int(math.floor(min(p0[1], p1[1]))) - 1, 0)
    r_hi = min(int(math.ceil(max(p0[1], p1[1]))) + 1, rows)
    if c_lo >= c_hi or r_lo >= r_hi:
        return None
    rr, cc = np.nonzero(occupancy[r_lo:r_hi, c_lo:c_hi])
    if rr.size == 0:
        return None
    corners = np.stack([cc + c_lo, rr + r_lo], axis=1).astype(np.float64)
    dist = segment_square_distances(p0, p1, corners)
    j = int(np.argmin(dist))
    if dist[j] > _TOUCH:
        return None
    # the touched cell nearest to the leg's start, the place a reader looks first
    touched = np.flatnonzero(dist <= _TOUCH)
    centre = corners[touched] + 0.5
    j = int(touched[np.argmin(np.hypot(*(centre - p0).T))])
    return int(corners[j, 1]), int(corners[j, 0])


def check_track_clear(grid: Grid, track_xy_m: ArrayLike, vessel: str) -> None:
    """Raise :class:`SafetyError` when any leg of a track touches an obstacle cell.

    Parameters
    ----------
    grid : Grid
        Its ``occupancy`` (obstacles after expansion and clearance) is tested,
        cells as closed squares; leaving the grid counts as blocked.
    track_xy_m : (m, 2) float
        The track in plane metres.
    vessel : str
        Vessel name, for the message.

    Raises
    ------
    SafetyError
        Naming the vessel, the leg (index and end points in metres) and the
        obstacle cell (row, col) it touches, or that it leaves the grid.
    """
    xy = _as_track(track_xy_m, f"vessel {vessel!r} track_xy_m")
    pts = xy_m_to_grid_f(xy, grid.rows, grid.cell_size_m)
    leg = first_blocked_segment(grid.occupancy, pts)
    if leg is None:
        return
    if xy.shape[0] == 1:
        a = b = xy[0]
        p0 = p1 = pts[0]
    else:
        a, b = xy[leg], xy[leg + 1]
        p0, p1 = pts[leg], pts[leg + 1]
    where = f"leg {leg} from ({a[0]:.2f}, {a[1]:.2f}) m to ({b[0]:.2f}, {b[1]:.2f}) m"
    cell = _blocking_cell(np.asarray(grid.occupancy, dtype=bool), p0, p1)
    if cell is None:
        raise SafetyError(f"vessel {vessel!r}: {where} leaves the {grid.rows}x{grid.cols} grid")
    cx, cy = grid_f_to_xy_m([[cell[1] + 0.5, cell[0] + 0.5]], grid.rows, grid.cell_size_m)[0]
    raise SafetyError(
        f"vessel {vessel!r}: {where} touches obstacle cell (row {cell[0]}, col {cell[1]}) "
        f"centred at ({cx:.2f}, {cy:.2f}) m"
    )


def position_at(path: TimedPath, t: ArrayLike) -> NDArray[np.float64]:
    """Positions of a vessel moving piecewise linearly, at times ``t``.

    Parameters
    ----------
    path : TimedPath
        Breakpoints ``xy_m`` (plane metres) at times ``t_s`` (seconds).
    t : (k,) float
        Times, seconds on the common clock.

    Returns
    -------
    (k, 2) float
        Plane metres; held at the first/last breakpoint before/after the track.
        At a repeated breakpoint time the later breakpoint counts.
    """
    ts = np.asarray(path.t_s, dtype=np.float64)
    xy = np.asarray(path.xy_m, dtype=np.float64)
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if ts.shape[0] == 1:
        return np.repeat(xy[:1], t.shape[0], axis=0)
    # the last breakpoint at or before t; at a repeated time take the later one
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.shape[0] - 2)
    span = ts[i + 1] - ts[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(span > 0, (t - ts[i]) / span, 1.0)
    f = np.clip(f, 0.0, 1.0)
    return xy[i] + f[:, None] * (xy[i + 1] - xy[i])


def _check_timed(path: TimedPath) -> None:
    ts = np.asarray(path.t_s, dtype=np.float64)
    xy = np.asarray(path.xy_m, dtype=np.float64)
    if ts.ndim != 1 or ts.shape[0] == 0 or xy.shape != (ts.shape[0], 2):
        raise ValueError(
            f"vessel {path.name!r}: t_s {ts.shape} and xy_m {xy.shape} must be (m,) and (m, 2)"
        )
    if not (np.isfinite(ts).all() and np.isfinite(xy).all()):
        raise ValueError(f"vessel {path.name!r}: timed track holds non-finite values")
    if np.any(np.diff(ts) < 0):
        raise ValueError(f"vessel {path.name!r}: waypoint times go backwards")


def separation_along(timed_a: TimedPath, timed_b: TimedPath) -> tuple[float, float]:
    """Exact minimum distance between two vessels on one clock, and when it happens.

    Parameters
    ----------
    timed_a, timed_b : TimedPath
        Each vessel's breakpoints ``xy_m`` (plane metres) at times ``t_s``
        (seconds); between breakpoints it moves in a straight line at constant
        speed, before the first and after the last it stays put.

    Returns
    -------
    min_distance_m : float
        The smallest distance between the two over all time, metres.
    t_s : float
        The earliest time at which it is reached, seconds.

    Notes
    -----
    Between consecutive breakpoints of either vessel both move linearly, so
    the relative position is ``d(t) = d0 + w (t - t0)`` and ``|d|^2`` a
    quadratic whose minimum on the interval is at
    ``t0 + clip(-d0·w / |w|^2, 0, Δt)``.

    Examples
    --------
    >>> from types import SimpleNamespace as P
    >>> a = P(name="a", t_s=np.array([0.0, 10.0]), xy_m=np.array([[0.0, 0.0], [10.0, 0.0]]))
    >>> b = P(name="b", t_s=np.array([0.0, 10.0]), xy_m=np.array([[10.0, 1.0], [0.0, 1.0]]))
    >>> separation_along(a, b)
    (1.0, 5.0)
    """
    _check_timed(timed_a)
    _check_timed(timed_b)
    times = np.unique(np.concatenate([timed_a.t_s, timed_b.t_s, [0.0]]))
    times = times[times >= 0.0]
    pa = position_at(timed_a, times)
    pb = position_at(timed_b, times)
    d = pa - pb
    dist = np.hypot(d[:, 0], d[:, 1])
    k = int(np.argmin(dist))
    best, best_t = float(dist[k]), float(times[k])
    if times.shape[0] > 1:
        # just after each breakpoint (the right limit; a path may jump at a repeated time)
        t0 = times[:-1]
        span = np.diff(times)
        d0 = d[:-1]
        # the positions at the right end of each interval, taken from the left (no jump)
        right_a = _left_limit(timed_a, times[1:])
        right_b = _left_limit(timed_b, times[1:])
        w = (right_a - right_b) - d0
        ww = np.einsum("ij,ij->i", w, w)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0)
        tau = np.clip(tau, 0.0, 1.0)
        closest = d0 + tau[:, None] * w
        cd = np.hypot(closest[:, 0], closest[:, 1])
        j = int(np.argmin(cd))
        if cd[j] < best - 1e-12 or (cd[j] <= best + 1e-12 and t0[j] + tau[j] * span[j] < best_t):
            best, best_t = float(cd[j]), float(t0[j] + tau[j] * span[j])
    return best, best_t


def _left_limit(path: TimedPath, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Positions approached as time rises to ``t`` (the earlier of repeated breakpoints)."""
    ts = np.asarray(path.t_s, dtype=np.float64)
    xy = np.asarray(path.xy_m, dtype=np.float64)
    if ts.shape[0] == 1:
        return np.repeat(xy[:1], t.shape[0], axis=0)
    i = np.clip(np.searchsorted(ts, t, side="left") - 1, 0, ts.shape[0] - 2)
    span = ts[i + 1] - ts[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(span > 0, (t - ts[i]) / span, 1.0)
    f = np.clip(f, 0.0, 1.0)
    out = xy[i] + f[:, None] * (xy[i + 1] - xy[i])
    before = t <= ts[0]
    out[before] = xy[0]
    return out


def check_fleet(grid: Grid, tracks: Sequence[TimedPath], min_separation_m: float) -> FleetSafety:
    """Check every track against obstacles and every pair against the separation rule.

    Parameters
    ----------
    grid : Grid
        The chart grid (occupancy and raw land).
    tracks : sequence of TimedPath
        One timed track per vessel on the common clock (plane metres, seconds).
    min_separation_m : float
        Vessels may never come closer than this, at any time, metres.

    Returns
    -------
    FleetSafety
        The smallest separation (with the pair and time) and clearance found.

    Raises
    ------
    SafetyError
        When a track touches an obstacle cell (naming vessel, leg and place), or
        two vessels come closer than ``min_separation_m`` (naming both, the
        time, their positions and the distance).
    """
    if not (math.isfinite(min_separation_m) and min_separation_m >= 0):
        raise ValueError(f"min_separation_m must be finite and >= 0, got {min_separation_m}")
    for tr in tracks:
        _check_timed(tr)
        check_track_clear(grid, tr.xy_m, tr.name)
    index = _LandIndex.of(grid, [np.asarray(tr.xy_m, dtype=np.float64) for tr in tracks])
    clearance = min(
        (index.clearance_m(grid, np.asarray(tr.xy_m, dtype=np.float64)) for tr in tracks),
        default=math.inf,
    )
    best: tuple[float, tuple[str, str], float] | None = None
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            a, b = tracks[i], tracks[j]
            dist, t = separation_along(a, b)
            if dist < min_separation_m:
                tt = np.array([t])
                pa, pb = position_at(a, tt)[0], position_at(b, tt)[0]
                raise SafetyError(
                    f"vessels {a.name!r} and {b.name!r} come {dist:.2f} m apart at "
                    f"t = {t:.2f} s ({a.name} at ({pa[0]:.2f}, {pa[1]:.2f}) m, {b.name} at "
                    f"({pb[0]:.2f}, {pb[1]:.2f}) m), closer than the minimum separation "
                    f"{min_separation_m:g} m"
                )
            if best is None or dist < best[0]:
                best = (dist, (a.name, b.name), t)
    if best is None:
        return FleetSafety(None, None, None, clearance)
    return FleetSafety(best[0], best[1], best[2], clearance)
