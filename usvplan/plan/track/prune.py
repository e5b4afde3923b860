"""TPOA turning-point pruning (paper 5.1, eq. 20, Algorithm 2).

From each kept point the pruning jumps to the farthest later point of the path
that it sees (eq. 20: ``G(Ta, Tb) = 1`` when the straight segment between the
two cell centres touches no obstacle cell, corners included, and stays on the
grid; :func:`usvplan.plan.moves.segment_clear_f`). Algorithm 2 scans ``b`` from
the end of the path down to ``a + 1`` and keeps the first ``b`` in sight; the
points between ``a`` and ``b`` are dropped.

Dropping points replaces a sub-path by the straight segment between its ends,
so by the triangle inequality the pruned path is never longer than the input.

For a vessel on the fleet's common clock (DESIGN.md, Smoothing) some points
must survive: where it waits (a repeated cell) the kept path has to hold it
there for the waiting ticks, and where its speed changes a leg may not blend two
speeds. ``must_keep`` names such points; :func:`timing_keep_mask` builds it from
the tick-indexed cells. The pruning never jumps over a ``must_keep`` point.

Algorithm 2 is greedy: the farthest point in sight is not always the best next
point, since from it the rest of the path may need more or longer legs.
:func:`shortest_prune` (ours) keeps instead the subset of path points whose
polyline is shortest among all subsets whose legs are in sight (eq. 20), by
dynamic programming over the path order. Its graph contains every leg the
greedy pruning uses, so it is never longer than :func:`tpoa_prune`.

In a current (issue 19) both take a :class:`usvplan.plan.current.Water`: a leg's length
becomes its travel time, sampled along it in the current, so the greedy pruning takes a
shortcut only when it is not slower than the cells it replaces and the dynamic programme
keeps the fastest subsequence: a time-optimal path is not pruned back to the shortest.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.current import Water, chord_cost
from usvplan.plan.jit import kernel
from usvplan.plan.moves import band_clear_memo, segment_clear_f

_NO_CURRENT = np.zeros((1, 1, 2), dtype=np.float64)  # still water: same kernel types
# The kernels below compile chord_cost in (bilinear current since issue 19's time descent);
# numba's disk cache is keyed on this file, so a change to chord_cost must touch this file.
_TIME_TOL = 1e-9


@kernel
def _prefix_cost(
    current: NDArray[np.float64], speed: float, points_cr: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Time index along the path up to each point (still-water cells; waits cost 0)."""
    n = points_cr.shape[0]
    out = np.zeros(n)
    for i in range(1, n):
        out[i] = out[i - 1] + chord_cost(current, speed, points_cr[i - 1, 0],
                                         points_cr[i - 1, 1], points_cr[i, 0],
                                         points_cr[i, 1])  # fmt: skip
    return out


def _water_args(
    water: Water | None, points_cr: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float, bool, NDArray[np.float64]]:
    """The kernels' current, speed, flag and the path's prefix time index."""
    if water is None or not water.flowing:
        return _NO_CURRENT, 1.0, False, np.zeros(points_cr.shape[0])
    cur = np.ascontiguousarray(water.current_mps, dtype=np.float64)
    speed = float(water.water_speed_mps)
    return cur, speed, True, _prefix_cost(cur, speed, points_cr)


@kernel
def _tpoa_kernel(
    occupancy: NDArray[np.bool_],
    points_cr: NDArray[np.float64],
    limit: NDArray[np.int64],
    half: float,
    work: NDArray[np.int64],
    current: NDArray[np.float64],
    speed: float,
    use_water: bool,
    prefix: NDArray[np.float64],
) -> NDArray[np.int64]:
    """Kept indices: from ``a`` the farthest ``b <= limit[a]`` in sight (Algorithm 2).

    ``work[0]`` counts the sight tests made. With ``use_water`` a leg in sight is taken
    only when it is not slower in the current than the path it replaces (``prefix``).
    """
    n = points_cr.shape[0]
    kept = np.empty(n, dtype=np.int64)
    kept[0] = 0
    count = 1
    a = 0
    memo = np.zeros(3, dtype=np.int64)  # an obstacle cell met (band_clear_memo)
    while a < n - 1:
        b = limit[a]
        while b > a + 1:
            work[0] += 1
            if band_clear_memo(
                occupancy, points_cr[a, 0], points_cr[a, 1], points_cr[b, 0], points_cr[b, 1],
                half, memo,
            ):  # fmt: skip
                if not use_water:
                    break
                along = prefix[b] - prefix[a]
                chord = chord_cost(current, speed, points_cr[a, 0], points_cr[a, 1],
                                   points_cr[b, 0], points_cr[b, 1])  # fmt: skip
                if chord <= along + _TIME_TOL * (1.0 + along):
                    break
            b -= 1
        kept[count] = b
        count += 1
        a = b
    return kept[:count].copy()


@kernel
def _through(
    dist_a: float, current: NDArray[np.float64], speed: float, use_water: bool, ca: float,
    ra: float, cb: float, rb: float,
) -> float:  # fmt: skip
    """The way to ``b`` through ``a``: its length, or in a current its time index."""
    if not use_water:
        return dist_a + math.hypot(cb - ca, rb - ra)
    # ties (to rounding) go to the longer leg: no collinear vertex
    through = dist_a + chord_cost(current, speed, ca, ra, cb, rb)
    return through + _TIME_TOL * (1.0 + through)


@kernel
def _in_sight(
    occupancy: NDArray[np.bool_], points_cr: NDArray[np.float64], a: int, b: int, half: float,
    memo: NDArray[np.int64], tested: NDArray[np.int64], work: NDArray[np.int64],
) -> bool:  # fmt: skip
    """Leg ``a -> b`` in sight (eq. 20 with the band), counted; ``tested[b] = a``."""
    work[0] += 1
    tested[b] = a
    return band_clear_memo(occupancy, points_cr[a, 0], points_cr[a, 1], points_cr[b, 0],
                           points_cr[b, 1], half, memo)  # fmt: skip


@kernel
def _scan_reaches(
    occupancy: NDArray[np.bool_], points_cr: NDArray[np.float64], a: int, h: int, b: int,
    max_misses: int, half: float, memo: NDArray[np.int64], tested: NDArray[np.int64],
    work: NDArray[np.int64],
) -> int:  # fmt: skip
    """Whether the scan from ``a`` gets to ``b``: a point ``>= h`` in sight it reaches, or -1.

    ``h`` is a point the scan from ``a`` reaches in sight, and every later point tested
    for ``a`` (``tested[q] == a``) is out of sight. The scan ends before ``b`` only if
    ``max_misses`` points in a row within ``h + 1 .. b - 1`` are out of sight, and the
    first such run not holding ``h`` is ``h + 1 .. h + max_misses``: it is tested from
    its far end until a point is in sight (the new ``h``); -1 when none is.
    """
    while b - 1 - h >= max_misses:
        found = -1
        for q in range(h + max_misses, h, -1):
            if tested[q] != a and _in_sight(occupancy, points_cr, a, q, half, memo, tested,
                                            work):  # fmt: skip
                found = q
                break
        if found < 0:
            return -1
        h = found
    return h


@kernel
def _shortest_kernel(
    occupancy: NDArray[np.bool_],
    points_cr: NDArray[np.float64],
    limit: NDArray[np.int64],
    greedy: NDArray[np.int64],
    max_misses: int,
    window: int,
    half: float,
    work: NDArray[np.int64],
    current: NDArray[np.float64],
    speed: float,
    use_water: bool,
) -> NDArray[np.int64]:
    """Kept indices of the shortest in-sight subsequence (DP in path order).

    From every point ``a`` the legs tried are ``a -> b`` for ``b = a + 1, a + 2,
    ... <= limit[a]``, the scan ending after ``max_misses`` consecutive points
    out of sight or ``window`` points (``<= 0``: no such bound); the legs of the
    greedy pruning ``greedy`` are always in the graph. ``work[0]`` counts the
    sight tests made. With ``use_water`` a leg's length is its time index in the
    current (:func:`usvplan.plan.current.chord_cost`): the fastest subsequence.

    The same graph's shortest path, with the same ties, from fewer sight tests: a leg
    is tested only when it would shorten the way to ``b`` (``dist[a] + |ab| < dist[b]``;
    a leg to a point not reached yet always would), and the scan's end (``max_misses``
    in a row out of sight) is looked for only where such a leg lies past it
    (:func:`_scan_reaches`). Along a reach in sight of ``a`` that earlier points already
    reached straight, that is one test in ``max_misses`` points, not one a point.
    """
    n = points_cr.shape[0]
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    dist[0] = 0.0
    tested = np.full(n, -1, dtype=np.int64)  # tested[b] == a: a -> b was tested
    memo = np.zeros(3, dtype=np.int64)  # an obstacle cell met (band_clear_memo)
    g = 0  # position in greedy of the next greedy leg start
    for a in range(n - 1):
        if not np.isfinite(dist[a]):
            continue
        ca = points_cr[a, 0]
        ra = points_cr[a, 1]
        stop = limit[a]
        if window > 0 and a + window < stop:
            stop = a + window
        h = a + 1  # the last point known to be reached in sight
        for b in range(a + 1, stop + 1):
            cb = points_cr[b, 0]
            rb = points_cr[b, 1]
            through = np.inf  # timed only when it matters (a current samples the leg)
            if np.isfinite(dist[b]):
                through = _through(dist[a], current, speed, use_water, ca, ra, cb, rb)
                if not through < dist[b]:
                    continue  # in sight or not, this leg changes nothing
            if b > a + 1:
                if max_misses > 0:
                    h = _scan_reaches(occupancy, points_cr, a, h, b, max_misses, half, memo,
                                      tested, work)  # fmt: skip
                    if h < 0:
                        break
                if not _in_sight(occupancy, points_cr, a, b, half, memo, tested, work):
                    continue
                h = b
            if not np.isfinite(through):
                through = _through(dist[a], current, speed, use_water, ca, ra, cb, rb)
            if through < dist[b]:
                dist[b] = through
                pred[b] = a
        while g < greedy.shape[0] - 1 and greedy[g] < a:
            g += 1
        if g < greedy.shape[0] - 1 and greedy[g] == a:
            b = greedy[g + 1]
            if use_water:
                leg = chord_cost(current, speed, ca, ra, points_cr[b, 0], points_cr[b, 1])
            else:
                leg = math.hypot(points_cr[b, 0] - ca, points_cr[b, 1] - ra)
            if dist[a] + leg < dist[b]:
                dist[b] = dist[a] + leg
                pred[b] = a
    count = 1
    j = n - 1
    while j > 0:
        j = pred[j]
        count += 1
    kept = np.empty(count, dtype=np.int64)
    j = n - 1
    for k in range(count - 1, -1, -1):
        kept[k] = j
        j = pred[j] if j > 0 else 0
    return kept


def _check_cells(occupancy: NDArray[np.bool_], cells_rc: ArrayLike) -> NDArray[np.int64]:
    occ = np.asarray(occupancy)
    if occ.ndim != 2:
        raise ValueError(f"occupancy must be a 2-D array, got shape {occ.shape}")
    cells = np.asarray(cells_rc)
    if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] == 0:
        raise ValueError(f"cells_rc must have shape (n>0, 2), got {cells.shape}")
    if not np.issubdtype(cells.dtype, np.integer):
        raise ValueError(f"cells_rc must be integer (row, col) cells, got dtype {cells.dtype}")
    rows, cols = occ.shape
    off = (cells[:, 0] < 0) | (cells[:, 0] >= rows) | (cells[:, 1] < 0) | (cells[:, 1] >= cols)
    if off.any():
        i = int(np.argmax(off))
        raise ValueError(f"path cell {i} {tuple(cells[i])} lies off the {rows}x{cols} grid")
    on_obstacle = occ[cells[:, 0], cells[:, 1]].astype(bool)
    if on_obstacle.any():
        i = int(np.argmax(on_obstacle))
        raise ValueError(f"path cell {i} {tuple(cells[i])} is an obstacle cell")
    return cells.astype(np.int64)


def tpoa_prune(
    occupancy: NDArray[np.bool_],
    cells_rc: ArrayLike,
    *,
    must_keep: NDArray[np.bool_] | None = None,
    clearance_cells: float = 0.0,
    work: NDArray[np.int64] | None = None,
    water: Water | None = None,
) -> NDArray[np.int64]:
    """Indices of the points of a cell path kept by TPOA (paper eq. 20, Algorithm 2).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    cells_rc : (n, 2) int
        The path as grid cells (row, col); consecutive cells may repeat (a wait).
        Every consecutive pair must be in sight of each other (legal 8-moves are).
    must_keep : (n,) bool, optional
        Points the pruning may not drop (waits, speed changes; see
        :func:`timing_keep_mask`). The endpoints are always kept.
    clearance_cells : float
        Least distance of a pruned leg from any obstacle cell, cells (0, the
        paper's eq. 20, by default; see :mod:`usvplan.plan.track.clearance`).
    work : (1,) int64 array, optional
        When given, the number of sight tests (eq. 20) made is added to
        ``work[0]``: the pruning's cost, counted for tests and benchmarks.
    water : Water, optional
        A current and the planned speed through the water (issue 19): a shortcut in
        sight is taken only when it is not slower in the current than the cells it
        replaces (its time sampled along it, :func:`usvplan.plan.current.chord_cost`),
        so a time-optimal path is not pruned back to the shortest. None or still
        water: the paper's rule.

    Returns
    -------
    (k,) int64
        Strictly increasing indices into ``cells_rc``, first 0 and last ``n - 1``;
        every segment between consecutive kept cell centres is clear of
        obstacles (closed squares) and on the grid.

    Raises
    ------
    ValueError
        When a cell is off the grid or an obstacle, or two consecutive cells
        are not in sight of each other (the input is not a path).

    References
    ----------
    Yang, Fu et al., "LF-ACO: an effective formation path planning for
    multi-mobile robot", section 5.1, eq. 20 and Algorithm 2.

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> tpoa_prune(occ, [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]).tolist()
    [0, 2, 4]
    """
    occ, points_cr, limit = _prepare(occupancy, cells_rc, must_keep)
    if points_cr.shape[0] == 1:
        return np.zeros(1, dtype=np.int64)
    cur, speed, use_water, prefix = _water_args(water, points_cr)
    return _tpoa_kernel(occ, points_cr, limit, float(clearance_cells), _counter(work), cur,
                        speed, use_water, prefix)  # fmt: skip


def _counter(work: NDArray[np.int64] | None) -> NDArray[np.int64]:
    """The caller's work counter, checked, or a throwaway one."""
    if work is None:
        return np.zeros(1, dtype=np.int64)
    if not (isinstance(work, np.ndarray) and work.dtype == np.int64 and work.shape == (1,)):
        raise ValueError("work must be a (1,) int64 array")
    return work


def _prepare(
    occupancy: NDArray[np.bool_], cells_rc: ArrayLike, must_keep: NDArray[np.bool_] | None
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.int64]]:
    """Checked grid, cell centres ``(col_f, row_f)`` and, per point, the next must-keep index."""
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    cells = _check_cells(occ, cells_rc)
    n = cells.shape[0]
    points_cr = np.ascontiguousarray(cells[:, ::-1].astype(np.float64) + 0.5)
    for i in range(n - 1):
        if not segment_clear_f(occ, *points_cr[i], *points_cr[i + 1]):
            raise ValueError(
                f"path cells {i} {tuple(cells[i])} and {i + 1} {tuple(cells[i + 1])} are not in "
                "sight of each other; the path cuts an obstacle corner or is not connected"
            )
    keep = np.zeros(n, dtype=bool)
    if must_keep is not None:
        mk = np.asarray(must_keep, dtype=bool)
        if mk.shape != (n,):
            raise ValueError(f"must_keep must have shape ({n},), got {mk.shape}")
        keep |= mk
    keep[0] = keep[-1] = True
    # limit[a]: the next must-keep index after a (the pruning may not jump past it)
    kept_idx = np.flatnonzero(keep)
    after = np.searchsorted(kept_idx, np.arange(n), side="right").clip(max=len(kept_idx) - 1)
    limit = np.ascontiguousarray(kept_idx[after], dtype=np.int64)
    return occ, points_cr, limit


#: Default of :func:`shortest_prune`: a scan from a point ends after this many
#: consecutive path points out of its sight.
SHORTEST_MAX_MISSES = 64


def shortest_prune(
    occupancy: NDArray[np.bool_],
    cells_rc: ArrayLike,
    *,
    must_keep: NDArray[np.bool_] | None = None,
    max_misses: int | None = SHORTEST_MAX_MISSES,
    window: int | None = None,
    clearance_cells: float = 0.0,
    work: NDArray[np.int64] | None = None,
    water: Water | None = None,
) -> NDArray[np.int64]:
    """Indices of the path points whose in-sight polyline is shortest (ours, after eq. 20).

    The candidates are the same as Algorithm 2's: the path's cell centres, each
    leg between two of them in sight (eq. 20: clear of obstacle cells, corners
    included). Among all subsequences from the first to the last point whose
    legs are in sight and that skip no ``must_keep`` point, a dynamic programme
    over the path order returns the shortest. The legs tried from each point
    are bounded (``max_misses``, ``window``); the greedy pruning's legs
    (:func:`tpoa_prune`) are always tried, so the result is never longer than the
    greedy one. Only legs that would shorten the way to their end are tested for
    sight (:func:`_shortest_kernel`): where later points are in sight of earlier ones
    and reached straight (a long reach of river) the tests grow with the path's
    length, not with the number of legs in sight.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    cells_rc : (n, 2) int
        The path as grid cells (row, col), as for :func:`tpoa_prune`.
    must_keep : (n,) bool, optional
        Points that may not be dropped; the endpoints are always kept.
    max_misses : int, optional
        From a point ``a``, later points are tried in path order until this
        many in a row are out of sight of ``a``. None: no such bound (every
        later point is tried).
    window : int, optional
        Try at most this many points after each point. None: no bound.
    clearance_cells : float
        As for :func:`tpoa_prune`: a leg is in sight only with this clearance.
    work : (1,) int64 array, optional
        When given, the number of sight tests (eq. 20) made (the greedy pass's included) is added to
        ``work[0]``: the pruning's cost, counted for tests and benchmarks.
    water : Water, optional
        A current (issue 19): the fastest subsequence instead, each leg timed in the
        current sampled along it (:func:`usvplan.plan.current.chord_cost`); never
        slower than the greedy pruning with the same ``water``, nor than the input.

    Returns
    -------
    (k,) int64
        Strictly increasing indices into ``cells_rc``, first 0 and last
        ``n - 1``; every leg between consecutive kept cell centres is clear.
        Its polyline is never longer than that of :func:`tpoa_prune` (nor than
        the input path).

    Raises
    ------
    ValueError
        As :func:`tpoa_prune`, and for ``max_misses`` or ``window`` below 1.

    Examples
    --------
    Algorithm 2 jumps from (0, 0) to the farthest point it sees, (2, 1), and
    from there needs a slant leg; turning at (1, 0) is shorter (4 against 4.47):

    >>> occ = np.zeros((4, 6), dtype=bool)
    >>> occ[[0, 0, 1, 2, 3, 3], [1, 2, 5, 5, 1, 4]] = True
    >>> path = [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [3, 3], [2, 3], [1, 3]]
    >>> tpoa_prune(occ, path).tolist(), shortest_prune(occ, path).tolist()
    ([0, 3, 7], [0, 1, 7])
    """
    for name, value in (("max_misses", max_misses), ("window", window)):
        if value is not None and value < 1:
            raise ValueError(f"{name} must be >= 1 or None, got {value}")
    occ, points_cr, limit = _prepare(occupancy, cells_rc, must_keep)
    if points_cr.shape[0] == 1:
        return np.zeros(1, dtype=np.int64)
    half = float(clearance_cells)
    tests = _counter(work)
    cur, speed, use_water, prefix = _water_args(water, points_cr)
    greedy = _tpoa_kernel(occ, points_cr, limit, half, tests, cur, speed, use_water, prefix)
    return _shortest_kernel(
        occ, points_cr, limit, greedy, max_misses or 0, window or 0, half, tests, cur, speed,
        use_water,
    )  # fmt: skip


def timing_keep_mask(
    cells_rc: ArrayLike, *, speed_ratio_tol: float | None = None
) -> NDArray[np.bool_]:
    """Points of a tick-indexed cell path that timed pruning must keep.

    Parameters
    ----------
    cells_rc : (n, 2) int
        The cell at every tick (tick k is row k); a repeated cell is a wait.
    speed_ratio_tol : float, optional
        Also keep every point where the step length per tick (cell units, the
        vessel's speed at a fixed tick period) changes by more than this ratio,
        ``max(s_prev, s) / min(s_prev, s) > speed_ratio_tol``. None (default)
        keeps only the waits. ``1.5`` ignores orthogonal/diagonal changes (ratio
        sqrt 2) but keeps a catch-up step of two cells after a step of one.

    Returns
    -------
    (n,) bool
        True at both ends of the path, and at the first and the last tick of
        every run of waiting ticks (and at speed changes when asked), so a
        pruned path keeps the vessel still exactly while it waits.

    Examples
    --------
    >>> timing_keep_mask([[0, 0], [0, 1], [0, 1], [0, 1], [0, 2], [0, 3]]).tolist()
    [True, True, False, True, False, True]
    """
    cells = np.asarray(cells_rc, dtype=np.float64).reshape(-1, 2)
    n = cells.shape[0]
    keep = np.zeros(n, dtype=bool)
    if n == 0:
        return keep
    keep[0] = keep[-1] = True
    if n < 2:
        return keep
    step = np.hypot(*np.diff(cells, axis=0).T)  # step[k]: from tick k to k + 1
    still = step == 0.0
    # a wait run is a maximal run of zero steps; keep the tick where it starts and ends
    keep[:-1] |= still & ~np.concatenate([[False], still[:-1]])
    keep[1:] |= still & ~np.concatenate([still[1:], [False]])
    if speed_ratio_tol is not None:
        if not speed_ratio_tol >= 1.0:
            raise ValueError(f"speed_ratio_tol must be >= 1, got {speed_ratio_tol}")
        prev, nxt = step[:-1], step[1:]
        lo, hi = np.minimum(prev, nxt), np.maximum(prev, nxt)
        with np.errstate(divide="ignore", invalid="ignore"):
            changed = (lo == 0.0) & (hi > 0.0) | (hi > speed_ratio_tol * lo)
        keep[1:-1] |= changed
    return keep
