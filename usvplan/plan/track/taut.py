"""Pulling a pruned polyline taut around the obstacles (ours, between paper 5.1 and 5.2).

TPOA (paper eq. 20) keeps its turning points at cell centres, so a pruned path
turns up to half a cell short of the obstacle corner it wraps. Here each inner
vertex slides toward a point where the path through it is shorter, as far as
the two legs at the vertex stay clear of obstacle cells (closed squares,
:func:`usvplan.plan.moves.segment_clear_f`), and is dropped when its
neighbours see each other. Every move shortens the path, since
``f(v) = |a - v| + |v - b|`` is convex and smallest on the segment ``ab``: moving
``v`` straight toward any point of ``ab`` (the foot of ``v`` on it, or ``a``, or
``b``) never lengthens it.

Vertices move off the cell centres, so a tightened track no longer passes the
planner's tick cells: use it for a single vessel (or a leader whose followers
are re-timed), not where the formation must hold at the tick positions.

In a current (issue 19) a slide or a drop is kept only when the two legs at the vertex
are not slower in the current than before (their times sampled along them,
:func:`usvplan.plan.current.chord_cost`), so a time-optimal path is never pulled back
to the shortest one; every kept move still shortens the path.

Frames: plane metres ``(x_m, y_m)``; the checks run in fractional grid
coordinates ``(col_f, row_f)`` (:mod:`usvplan.frames`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.frames import xy_m_to_grid_f
from usvplan.plan.current import Water, chord_cost
from usvplan.plan.jit import kernel
from usvplan.plan.moves import band_clear, first_blocked_segment

_SLIDE_MARGIN = 0.25
"""With a clearance, vertices slide with a band this much wider, then every vertex
whose neighbours see each other at the plain clearance is dropped. A taut path
kept off a corner wraps a curve (the band is tested on the legs' two side lines),
and sliding alone leaves clusters of vertices a hair apart along it, each a turn
and a waypoint; the wider band leaves room to drop them for a path at most a few
hundredths of a cell longer."""


@dataclass(frozen=True, slots=True)
class _Sight:
    """Leg checks on plane points, converted exactly as :func:`xy_m_to_grid_f` does.

    Checking the very numbers that are returned keeps a vertex that ends a hair
    from an obstacle on the clear side for every later check of the same track.
    """

    occ: NDArray[np.bool_]
    rows: int
    cell_size_m: float
    clearance_cells: float

    def seg(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        s, r = self.cell_size_m, self.rows
        return bool(band_clear(self.occ, a[0] / s, r - a[1] / s, b[0] / s, r - b[1] / s,
                               self.clearance_cells))  # fmt: skip


@kernel
def _legs_clear(occ: NDArray[np.bool_], rows: int, s: float, half: float, ax: float, ay: float,
                vx: float, vy: float, bx: float, by: float) -> bool:  # fmt: skip
    """Whether legs ``a-v`` and ``v-b`` (plane metres) are clear, as :class:`_Sight` checks."""
    return band_clear(occ, ax / s, rows - ay / s, vx / s, rows - vy / s, half) and band_clear(
        occ, vx / s, rows - vy / s, bx / s, rows - by / s, half
    )


@kernel
def _slide_all(
    occ: NDArray[np.bool_], rows: int, s: float, half: float, a: NDArray[np.float64],
    v: NDArray[np.float64], b: NDArray[np.float64], targets: NDArray[np.float64], steps: int,
) -> NDArray[np.float64]:  # fmt: skip
    """``v`` slid toward each row of ``targets`` in turn, as far as bisection finds the legs clear.

    Each slide: straight to the target when the legs through it are clear, else
    ``steps`` bisection steps on ``v + mid (target - v)``. The operations of the
    array version, element by element (bit-identical; ``tests/test_plan_taut_slide.py``).
    """
    x, y = v[0], v[1]
    for k in range(targets.shape[0]):
        tx, ty = targets[k, 0], targets[k, 1]
        if _legs_clear(occ, rows, s, half, a[0], a[1], tx, ty, b[0], b[1]):
            x, y = tx, ty
            continue
        lo, hi = 0.0, 1.0
        best_x, best_y = x, y
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            trial_x = x + mid * (tx - x)
            trial_y = y + mid * (ty - y)
            if _legs_clear(occ, rows, s, half, a[0], a[1], trial_x, trial_y, b[0], b[1]):
                lo, best_x, best_y = mid, trial_x, trial_y
            else:
                hi = mid
        x, y = best_x, best_y
    out = np.empty(2)
    out[0] = x
    out[1] = y
    return out


def tighten_polyline(
    occupancy: NDArray[np.bool_],
    rows: int,
    cell_size_m: float,
    points_xy_m: ArrayLike,
    *,
    fixed: ArrayLike | None = None,
    max_passes: int = 30,
    bisection_steps: int = 24,
    tol_m: float | None = None,
    clearance_cells: float = 0.0,
    water: Water | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Shorten a clear polyline by sliding its inner vertices toward the taut path.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    rows : int
        Number of grid rows.
    cell_size_m : float
        Cell edge, metres.
    points_xy_m : (n, 2) float
        A clear polyline in plane metres (e.g. the TPOA-pruned cell centres).
    fixed : (n,) bool, optional
        Vertices never moved or dropped (e.g. where a vessel waits or changes
        speed). Repeated points (waits) are never moved anyway.
    max_passes : int
        At most this many sweeps over the vertices.
    bisection_steps : int
        Bisection steps per slide (the gap left to an obstacle is about
        ``2**-steps`` of the slide).
    tol_m : float, optional
        Stop when a sweep shortens the path by less than this; default 1e-6 cell.
    clearance_cells : float
        Every leg, and its copies this many cells to either side, must stay
        clear (:func:`usvplan.plan.moves.band_clear`): the taut path keeps about
        this distance from the corners it wraps. 0: it may touch them.
    water : Water, optional
        A current and the planned speed through the water: a slide or drop that
        would make the legs at a vertex slower in the current is not made. None or
        still water: the plain taut string.

    Returns
    -------
    points_xy_m : (k, 2) float
        The tightened polyline, plane metres, same endpoints, clear of obstacles,
        never longer than the input.
    source : (k,) int
        For each output vertex the index of the input vertex it was moved from
        (strictly increasing; dropped vertices are missing).

    Raises
    ------
    ValueError
        When the input polyline is not clear (with the clearance).

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool); occ[2, 2] = True
    >>> pts = [[0.5, 2.5], [2.5, 3.5], [4.5, 2.5]]  # over the block through a cell centre
    >>> xy, src = tighten_polyline(occ, 5, 1.0, pts)
    >>> round(float(np.hypot(*np.diff(xy, axis=0).T).sum()), 3), src.tolist()
    (4.216, [0, 1, 2])
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    if occ.ndim != 2 or occ.shape[0] != rows:
        raise ValueError(f"occupancy shape {occ.shape} does not have rows = {rows}")
    xy = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    grid_f = xy_m_to_grid_f(xy, rows, cell_size_m)
    if first_blocked_segment(occ, grid_f, clearance_cells=clearance_cells) is not None:
        raise ValueError(
            "tighten_polyline needs a clear polyline; the input comes within "
            f"{clearance_cells} cells of an obstacle"
        )
    # slide with a wider band, then drop at the plain one (see _SLIDE_MARGIN)
    sight = _Sight(occ, rows, cell_size_m, float(clearance_cells) * (1.0 + _SLIDE_MARGIN))
    plain = _Sight(occ, rows, cell_size_m, float(clearance_cells))
    pts = [p.copy() for p in xy]
    src = list(range(len(pts)))
    pinned = np.zeros(len(pts), dtype=bool)
    if fixed is not None:
        pinned = np.asarray(fixed, dtype=bool)
        if pinned.shape != (len(pts),):
            raise ValueError(f"fixed must have shape ({len(pts)},), got {pinned.shape}")
    tol = 1e-6 * cell_size_m if tol_m is None else tol_m
    timed = water is not None and water.flowing
    cur = np.zeros((1, 1, 2))
    speed = 1.0
    if water is not None and timed:
        cur = np.ascontiguousarray(water.current_mps, dtype=np.float64)
        speed = float(water.water_speed_mps)

    def leg_time(p: NDArray[np.float64], q: NDArray[np.float64]) -> float:
        s = cell_size_m
        return float(chord_cost(cur, speed, p[0] / s, rows - p[1] / s, q[0] / s,
                                rows - q[1] / s))  # fmt: skip

    Vec = NDArray[np.float64]

    def not_slower(a: Vec, old: Vec, new: Vec | None, b: Vec) -> bool:
        if not timed:
            return True
        before = leg_time(a, old) + leg_time(old, b)
        after = leg_time(a, b) if new is None else leg_time(a, new) + leg_time(new, b)
        return after <= before + 1e-9 * (1.0 + before)
    # a wait is a point repeated in the input; points that slide onto each other are not
    same = np.all(xy[1:] == xy[:-1], axis=1)
    waits = np.zeros(len(pts), dtype=bool)
    waits[1:] |= same
    waits[:-1] |= same

    def length() -> float:
        arr = np.array(pts)
        if timed:  # the time index, in cells, scaled to metres like the tolerance
            return cell_size_m * sum(leg_time(p, q) for p, q in zip(arr[:-1], arr[1:],
                                                                    strict=True))  # fmt: skip
        return float(np.hypot(*np.diff(arr, axis=0).T).sum()) if len(arr) > 1 else 0.0

    def movable(i: int) -> bool:
        return not (pinned[src[i]] or waits[src[i]])

    def drop_in_sight(check: _Sight, i: int) -> bool:
        if movable(i) and check.seg(pts[i - 1], pts[i + 1]) and not_slower(
            pts[i - 1], pts[i], None, pts[i + 1]
        ):
            del pts[i]
            del src[i]
            return True
        return False

    before = length()
    for _ in range(max_passes):
        i = 1
        while i < len(pts) - 1:
            if not movable(i):
                i += 1  # pinned, or a wait: leave it
                continue
            if drop_in_sight(sight, i):
                continue
            a, v, b = pts[i - 1], pts[i], pts[i + 1]
            ab = b - a
            t = float(np.clip((v - a) @ ab / (ab @ ab), 0.0, 1.0)) if ab @ ab > 0 else 0.0
            targets = np.array([a + t * ab, a, b])
            slid = _slide_all(occ, rows, cell_size_m, sight.clearance_cells, a, v, b, targets,
                              bisection_steps)  # fmt: skip
            if not_slower(a, v, slid, b):
                pts[i] = slid
            i += 1
        after = length()
        if before - after < tol:
            break
        before = after
    i = 1
    while i < len(pts) - 1:
        if not drop_in_sight(plain, i):
            i += 1
    return np.array(pts).reshape(-1, 2), np.array(src, dtype=np.int64)


DESCENT_SPACING_CELLS = 2.0
"""Before the time descent, legs are cut into pieces at most this long, so a leg along a
bank can bend toward its slack water."""
DESCENT_STEPS_CELLS = (1.0, 0.5, 0.25, 0.125, 0.0625)
"""Step sizes of the time descent, cells, largest first."""
_DIRS = np.array([(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
                 + [(s * 0.5**0.5, t * 0.5**0.5) for s in (1, -1) for t in (1, -1)])


def _densified(xy: NDArray[np.float64], step_m: float) -> NDArray[np.float64]:
    out = [xy[0]]
    for a, b in zip(xy[:-1], xy[1:], strict=True):
        n = max(1, int(np.ceil(float(np.hypot(*(b - a))) / step_m - 1e-9)))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(out)


def descend_for_time(
    occupancy: NDArray[np.bool_], rows: int, cell_size_m: float, points_xy_m: ArrayLike,
    water: Water, *, clearance_cells: float = 0.0, max_sweeps: int = 6,
) -> NDArray[np.float64]:  # fmt: skip
    """A clear polyline's inner vertices moved, one at a time, wherever the time falls.

    In a current the least-time track is not taut: upstream it keeps to the slack water
    by a bank (the current tapers across the last half cell,
    :func:`usvplan.plan.current.current_bilinear`), where the taut string, which only
    shortens, leaves a leg on the cell centres. Here the legs are cut into pieces of
    :data:`DESCENT_SPACING_CELLS`, then each inner vertex steps by each of
    :data:`DESCENT_STEPS_CELLS` in eight directions while that makes its two legs
    faster (:func:`usvplan.plan.current.chord_cost`) and keeps them clear by
    ``clearance_cells`` (:func:`usvplan.plan.moves.band_clear`): a coordinate descent
    on the travel time. Last, every vertex whose neighbours see each other and whose
    drop is not slower is dropped. Ends and repeated points (waits) stay.

    Returns
    -------
    (k, 2) float
        The polyline, plane metres, never slower than the input by its time index.
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    s = float(cell_size_m)
    cur = np.ascontiguousarray(water.current_mps, dtype=np.float64)
    speed = float(water.water_speed_mps)
    half = float(clearance_cells)
    xy = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) < 2 or np.any(np.all(xy[1:] == xy[:-1], axis=1)):
        return xy.copy()  # waits: leave the timing alone
    pts = _densified(xy, DESCENT_SPACING_CELLS * s)

    def leg(p: NDArray[np.float64], q: NDArray[np.float64]) -> float:
        return float(chord_cost(cur, speed, p[0] / s, rows - p[1] / s, q[0] / s,
                                rows - q[1] / s))  # fmt: skip

    def clear(a: NDArray[np.float64], v: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        return bool(_legs_clear(occ, rows, s, half, a[0], a[1], v[0], v[1], b[0], b[1]))

    for step in DESCENT_STEPS_CELLS:
        moves = _DIRS * (step * s)
        for _ in range(max_sweeps):
            moved = False
            for i in range(1, len(pts) - 1):
                a, b = pts[i - 1], pts[i + 1]
                best_t = leg(a, pts[i]) + leg(pts[i], b)
                best = None
                for d in moves:
                    v = pts[i] + d
                    t = leg(a, v) + leg(v, b)
                    if t < best_t - 1e-9 * (1.0 + best_t) and clear(a, v, b):
                        best_t, best = t, v
                if best is not None:
                    pts[i] = best
                    moved = True
            if not moved:
                break
    out = [p for p in pts]
    i = 1
    while i < len(out) - 1:
        a, v, b = out[i - 1], out[i], out[i + 1]
        if (band_clear(occ, a[0] / s, rows - a[1] / s, b[0] / s, rows - b[1] / s, half)
                and leg(a, b) <= (leg(a, v) + leg(v, b)) * (1.0 + 1e-9)):  # fmt: skip
            del out[i]
        else:
            i += 1
    return np.array(out)
