"""Dynamic tangent-point arcs at the corners of a pruned track (paper 5.2, eq. 21-25).

The corners of the pruned polyline are rounded one after the other in the
direction of travel (paper Steps 1-5):

1. At corner ``A_i`` take the shorter of the two sides available to it; its
   far end is the first tangent point ``P`` at distance ``d`` from ``A_i``. The
   circle centre ``O`` is where the perpendicular to that side at ``P`` meets the
   bisector of the corner angle (eq. 21-22), the radius ``R = |OP|`` (eq. 23),
   the circle eq. 24.
2. The circle touches the other side at ``S``, also ``d`` from the corner.
3. The arc ``P -> S`` is discretised into chords no longer than
   ``arc_spacing_m`` and every chord is tested against the obstacle cells
   (closed squares, :func:`usvplan.plan.moves.first_blocked_segment`). A clear
   arc replaces the corner.
4. Otherwise the tangent point moves toward the corner by eq. 25,
   ``d <- (1 - λ) d`` (``P2 = P + λ (A_i - P)``), and Step 1 repeats.
5. When no arc of a useful size fits, the corner stays a corner.

Our readings where the paper is loose (DESIGN.md, Smoothing):

- Eq. 21-23 are written with slopes, which fail on vertical sides; we compute
  the same points in vector form: ``R = d tan(θ/2)`` for the interior angle θ,
  ``O = P + R n`` with ``n`` the unit normal of the incoming side toward the
  turn.
- Two neighbouring corners share the side between them: a corner may use the
  part of its incoming side left over by the previous arc, and half of its
  outgoing side (all of it when the side ends at the goal). Without this the
  first arc may swallow a whole side and leave the next corner none.
- Optional refinement (``refine_steps``, ours): after eq. 25 found a clear arc
  below a blocked one, bisect between the two for a larger clear arc. Every
  arc tried is checked, so this never weakens the obstacle rule. ``0`` is the
  paper's method.

A tangent arc is never longer than the corner it cuts (``R φ ≤ 2 d`` for a turn
φ, as ``x cot x ≤ 1``) and its chords are shorter still, so the smoothed track
is never longer than the pruned polyline.

Frames: plane metres ``(x_m, y_m)``, x east, y north, origin the grid's
bottom-left corner (:mod:`usvplan.frames`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.errors import SafetyError
from usvplan.frames import cells_to_xy_m, xy_m_to_grid_f
from usvplan.plan.current import Water, track_time_s
from usvplan.plan.moves import count_turns, first_blocked_segment
from usvplan.plan.track.prune import shortest_prune, tpoa_prune
from usvplan.plan.track.taut import tighten_polyline

_STRAIGHT_RAD = 1e-9  # turns below this are no corner
_REVERSAL_RAD = math.pi - 1e-6  # turns above this (going back) get no arc


def _readonly(a: NDArray[np.generic]) -> NDArray[np.generic]:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class SmoothedTrack:
    """A pruned polyline with its corners rounded by tangent arcs.

    Attributes
    ----------
    track_xy_m : (m, 2) float
        The smoothed track, plane metres, arcs as chords.
    input_xy_m : (n, 2) float
        The polyline that was smoothed (the pruned waypoints), plane metres.
    input_param : (m,) float
        Where each output vertex sits on the input polyline: ``i + f`` is the
        point a share ``f`` of the way along input segment ``i -> i + 1``; input
        vertex ``i`` is ``i``. Exact for straight-leg vertices and arc ends; for
        vertices inside an arc it is interpolated in arc length between the
        arc's ends. Non-decreasing.
    source_index : (m,) int
        The input vertex each output vertex stands for: the kept corner or
        endpoint itself, or the corner whose arc it lies on.
    arc_interior : (m,) bool
        True for output vertices strictly inside an arc (not its tangent points).
    leg_radius_m : (m,) float
        Radius of the leg ending at each vertex (``inf`` for straight legs and
        at vertex 0), metres.
    corner_radius_m : (n,) float
        Arc radius chosen at each input vertex, metres; ``nan`` at the ends,
        where the corner was kept, and where there is no turn.
    s_m : (m,) float
        Arc-length parameter of each output vertex along the track, metres.
    arc_spacing_m : float
        The longest chord used to discretise arcs, metres.
    """

    track_xy_m: NDArray[np.float64]
    input_xy_m: NDArray[np.float64]
    input_param: NDArray[np.float64]
    source_index: NDArray[np.int64]
    arc_interior: NDArray[np.bool_]
    leg_radius_m: NDArray[np.float64]
    corner_radius_m: NDArray[np.float64]
    s_m: NDArray[np.float64]
    arc_spacing_m: float

    def __post_init__(self) -> None:
        m = self.track_xy_m.shape[0]
        for name in ("input_param", "source_index", "arc_interior", "leg_radius_m", "s_m"):
            if getattr(self, name).shape != (m,):
                raise ValueError(f"SmoothedTrack.{name} must have shape ({m},)")
        if self.corner_radius_m.shape != (self.input_xy_m.shape[0],):
            raise ValueError("SmoothedTrack.corner_radius_m must have one entry per input vertex")
        for name in (
            "track_xy_m", "input_xy_m", "input_param", "source_index", "arc_interior",
            "leg_radius_m", "corner_radius_m", "s_m",
        ):
            object.__setattr__(self, name, _readonly(getattr(self, name)))

    @property
    def length_m(self) -> float:
        """Length of the smoothed track, metres."""
        return float(self.s_m[-1])

    @property
    def input_length_m(self) -> float:
        """Length of the input (pruned) polyline, metres."""
        return float(np.hypot(*np.diff(self.input_xy_m, axis=0).T).sum())

    @property
    def turns(self) -> int:
        """Turning points of the input polyline, each now an arc or a kept corner."""
        return count_turns(self.input_xy_m)

    @property
    def arcs(self) -> int:
        """Number of corners replaced by an arc."""
        return int(np.count_nonzero(np.isfinite(self.corner_radius_m)))


@dataclass(frozen=True, slots=True)
class _Arc:
    """One candidate tangent arc at a corner (plane metres)."""

    points: NDArray[np.float64]  # (N + 1, 2) from P to S
    radius_m: float
    u_p: float = 0.0  # input parameter of P and of S (see SmoothedTrack.input_param)
    u_s: float = 0.0
    d: float = 0.0  # tangent distance, metres


@dataclass(frozen=True, slots=True)
class _Corner:
    """Corner ``i`` of the input with what the arcs before it left of its sides."""

    i: int
    corner: NDArray[np.float64]
    e_in: NDArray[np.float64]
    e_out: NDArray[np.float64]
    turn_rad: float
    l_in: float
    l_out: float
    used_at_start: float  # of the incoming side, by the previous arc, metres
    prev_pt: NDArray[np.float64]  # the last vertex emitted before this corner
    prev_u: float
    next_pt: NDArray[np.float64]  # input vertex i + 1

    def arc(self, d: float, spacing_m: float) -> _Arc:
        """The tangent arc at distance ``d``, its ends snapped onto side ends it reaches."""
        base = _tangent_arc(self.corner, self.e_in, self.e_out, self.turn_rad, d, spacing_m)
        points = base.points
        u_p = (self.i - 1) + (self.l_in - d) / self.l_in
        u_s = self.i + d / self.l_out
        # a tangent point at the far end of a side is that end, exactly (not a rounding away)
        if self.used_at_start + d >= self.l_in * (1.0 - 1e-12):
            points[0], u_p = self.prev_pt, self.prev_u
        if d >= self.l_out * (1.0 - 1e-12):
            points[-1], u_s = self.next_pt, float(self.i + 1)
        return _Arc(points, base.radius_m, u_p, u_s, d)

    def legs(self, arc: _Arc) -> NDArray[np.float64]:
        """Every leg this arc puts on the track: in from the last vertex, out to the next."""
        return np.vstack([self.prev_pt, arc.points, self.next_pt])


def heading_change_rad(xy_m: ArrayLike) -> float:
    """Total absolute heading change along a polyline (plane metres), radians.

    Zero-length steps are skipped; each turn is taken the short way round.

    Examples
    --------
    >>> heading_change_rad([[0, 0], [1, 0], [1, 1], [2, 1]])  # left, then right
    3.141592653589793
    """
    step = np.diff(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2), axis=0)
    step = step[np.hypot(step[:, 0], step[:, 1]) > 1e-9]
    if step.shape[0] < 2:
        return 0.0
    heading = np.arctan2(step[:, 1], step[:, 0])
    return float(np.abs(np.angle(np.exp(1j * np.diff(heading)))).sum())


def _tangent_arc(
    corner: NDArray[np.float64],
    e_in: NDArray[np.float64],
    e_out: NDArray[np.float64],
    turn_rad: float,
    d: float,
    spacing_m: float,
) -> _Arc:
    """The arc tangent to both sides at distance ``d`` from ``corner`` (eq. 21-24).

    ``e_in``/``e_out`` are the unit directions of travel into and out of the
    corner and ``turn_rad`` the signed turn (counter-clockwise positive).
    """
    interior = math.pi - abs(turn_rad)  # the angle A_{i-1} A_i A_{i+1}
    radius = d * math.tan(0.5 * interior)  # eq. 23 as |OP|, right triangle A_i P O
    p = corner - d * e_in  # Step 1: tangent point on the incoming side
    left = np.array([-e_in[1], e_in[0]])
    centre = p + math.copysign(radius, turn_rad) * left  # on the bisector (eq. 21-22)
    n = max(2, math.ceil(radius * abs(turn_rad) / spacing_m))
    a0 = math.atan2(p[1] - centre[1], p[0] - centre[0])
    ang = a0 + turn_rad * np.arange(n + 1) / n
    pts = centre + radius * np.column_stack([np.cos(ang), np.sin(ang)])
    pts[0] = p
    pts[-1] = corner + d * e_out  # S: the tangent point on the outgoing side (Step 2)
    return _Arc(pts, radius)


def _blocked(
    occ: NDArray[np.bool_], rows: int, cell_size_m: float, xy: NDArray[np.float64],
    clearance_cells: float,
) -> int | None:  # fmt: skip
    grid_f = xy_m_to_grid_f(xy, rows, cell_size_m)
    return first_blocked_segment(occ, grid_f, clearance_cells=clearance_cells)


def smooth_track(
    occupancy: NDArray[np.bool_],
    rows: int,
    cell_size_m: float,
    points_xy_m: ArrayLike,
    *,
    lam: float = 0.95,
    arc_spacing_m: float | None = None,
    refine_steps: int = 4,
    min_tangent_m: float | None = None,
    clearance_cells: float = 0.0,
) -> SmoothedTrack:
    """Round the corners of a polyline with obstacle-checked tangent arcs (paper eq. 21-25).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells (after expansion and clearance).
    rows : int
        Number of grid rows (the plane frame's y origin is the bottom edge).
    cell_size_m : float
        Cell edge, metres.
    points_xy_m : (n, 2) float
        The pruned polyline, plane metres; every segment must be clear of
        obstacles. Repeated points (waits) are kept as they are.
    lam : float
        λ of eq. 25 in (0, 1): a blocked tangent point moves this share of the
        way to the corner. Paper Table 2: 0.95.
    arc_spacing_m : float, optional
        Longest chord of a discretised arc, metres; default half a cell.
        Every arc has at least two chords.
    refine_steps : int
        Bisection steps between the last blocked and the first clear tangent
        distance (ours; 0 is the paper's method).
    min_tangent_m : float, optional
        Smaller tangent distances are not tried: the corner is kept. Default
        0.001 cell.
    clearance_cells : float
        Legs and arc chords must stay clear with their copies this many cells
        to either side (:func:`usvplan.plan.moves.band_clear`), the input too;
        0 (default) is the paper's test.

    Returns
    -------
    SmoothedTrack
        The track in plane metres with, per vertex, where it came from.

    Raises
    ------
    ValueError
        For bad parameters or an input polyline that touches an obstacle.
    SafetyError
        If the smoothed track touched an obstacle (an internal fault: every
        part is checked as it is built).

    References
    ----------
    Yang, Fu et al., "LF-ACO", section 5.2, eq. 21-25 (dynamic tangent point
    method after their ref. [32]).

    Examples
    --------
    >>> occ = np.zeros((10, 10), dtype=bool)
    >>> st = smooth_track(occ, 10, 1.0, [[0.5, 0.5], [5.5, 0.5], [5.5, 5.5]])
    >>> round(float(st.corner_radius_m[1]), 6), st.length_m < 10.0
    (5.0, True)
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    if occ.ndim != 2 or occ.shape[0] != rows:
        raise ValueError(f"occupancy shape {occ.shape} does not have rows = {rows}")
    if not (math.isfinite(cell_size_m) and cell_size_m > 0):
        raise ValueError(f"cell_size_m must be > 0, got {cell_size_m}")
    if not 0.0 < lam < 1.0:
        raise ValueError(f"lam (eq. 25) must be in (0, 1), got {lam}")
    spacing = 0.5 * cell_size_m if arc_spacing_m is None else float(arc_spacing_m)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"arc_spacing_m must be > 0, got {arc_spacing_m}")
    if refine_steps < 0:
        raise ValueError(f"refine_steps must be >= 0, got {refine_steps}")
    d_min = 1e-3 * cell_size_m if min_tangent_m is None else float(min_tangent_m)
    pts = np.asarray(points_xy_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] == 0 or not np.isfinite(pts).all():
        raise ValueError(f"points_xy_m must be finite with shape (n>0, 2), got {pts.shape}")
    half = float(clearance_cells)
    blocked = _blocked(occ, rows, cell_size_m, pts, half)  # also checks the clearance
    if blocked is not None:
        raise ValueError(
            f"input segment {blocked} from {pts[blocked].tolist()} m touches an obstacle, "
            f"comes within {half} cells of one or leaves the grid; smooth only a clear "
            "(pruned) track"
        )
    n = pts.shape[0]
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1]) if n > 1 else np.zeros(0)

    xy: list[NDArray[np.float64]] = [pts[0]]
    param: list[float] = [0.0]
    source: list[int] = [0]
    interior_flag: list[bool] = [False]
    leg_radius: list[float] = [math.inf]
    corner_radius = np.full(n, np.nan)
    used_at_start = 0.0  # length of the current incoming segment used by the previous arc

    def emit(p: NDArray[np.float64], u: float, src: int, inner: bool, r: float) -> None:
        if abs(u - param[-1]) < 1e-9 and np.array_equal(p, xy[-1]):
            return  # the same point at the same place on the input: one vertex
        xy.append(p)
        param.append(u)
        source.append(src)
        interior_flag.append(inner)
        leg_radius.append(r)

    for i in range(1, n - 1):
        l_in, l_out = float(seg_len[i - 1]), float(seg_len[i])
        arc: _Arc | None = None
        if l_in > 0.0 and l_out > 0.0:
            e_in, e_out = seg[i - 1] / l_in, seg[i] / l_out
            turn = math.atan2(
                e_in[0] * e_out[1] - e_in[1] * e_out[0], float(e_in @ e_out)
            )
            if _STRAIGHT_RAD < abs(turn) < _REVERSAL_RAD:
                avail_out = l_out if i + 1 == n - 1 else 0.5 * l_out
                d = min(l_in - used_at_start, avail_out)  # Step 1: the shorter side
                here = _Corner(
                    i, pts[i], e_in, e_out, turn, l_in, l_out, used_at_start, xy[-1],
                    param[-1], pts[i + 1],
                )  # fmt: skip
                arc = _fit_arc(occ, rows, cell_size_m, here, d, spacing, lam, refine_steps, d_min,
                               half)  # fmt: skip
        if arc is None:
            emit(pts[i], float(i), i, False, math.inf)
            used_at_start = 0.0
            continue
        corner_radius[i] = arc.radius_m
        k = arc.points.shape[0] - 1
        emit(arc.points[0], arc.u_p, i, False, math.inf)
        for j in range(1, k):
            emit(arc.points[j], arc.u_p + (arc.u_s - arc.u_p) * j / k, i, True, arc.radius_m)
        emit(arc.points[k], arc.u_s, i, False, arc.radius_m)
        used_at_start = arc.d
    if n > 1:
        emit(pts[-1], float(n - 1), n - 1, False, math.inf)

    track = np.array(xy, dtype=np.float64).reshape(-1, 2)
    leg = _blocked(occ, rows, cell_size_m, track, half)
    if leg is not None:
        raise SafetyError(
            f"smoothed track leg {leg} at {track[leg].tolist()} m touches an obstacle"
        )
    steps = np.hypot(*np.diff(track, axis=0).T) if track.shape[0] > 1 else np.zeros(0)
    return SmoothedTrack(
        track_xy_m=track,
        input_xy_m=pts,
        input_param=np.array(param),
        source_index=np.array(source, dtype=np.int64),
        arc_interior=np.array(interior_flag, dtype=bool),
        leg_radius_m=np.array(leg_radius),
        corner_radius_m=corner_radius,
        s_m=np.concatenate([[0.0], np.cumsum(steps)]),
        arc_spacing_m=spacing,
    )


def _fit_arc(
    occ: NDArray[np.bool_],
    rows: int,
    cell_size_m: float,
    here: _Corner,
    d: float,
    spacing: float,
    lam: float,
    refine_steps: int,
    d_min: float,
    half: float,
) -> _Arc | None:
    """Steps 1-4: the largest clear arc found from tangent distance ``d`` down by eq. 25.

    An arc counts as clear when the legs into it, along it and out of it to the
    next input vertex all are: what is checked is exactly what is emitted.
    """
    blocked_d: float | None = None
    while d >= d_min:
        arc = here.arc(d, spacing)
        if _blocked(occ, rows, cell_size_m, here.legs(arc), half) is None:  # Step 3
            break
        blocked_d = d
        d = (1.0 - lam) * d  # Step 4, eq. 25: P2 = P + λ (A_i - P)
    else:
        return None  # Step 5 with the corner kept
    if blocked_d is not None:
        lo, hi = d, blocked_d
        for _ in range(refine_steps):
            mid = 0.5 * (lo + hi)
            trial = here.arc(mid, spacing)
            if _blocked(occ, rows, cell_size_m, here.legs(trial), half) is None:
                lo, arc = mid, trial
            else:
                hi = mid
    return arc


#: Pruning methods of :func:`smooth_cells`.
PRUNINGS: tuple[str, ...] = ("greedy", "shortest")


def smooth_cells(
    occupancy: NDArray[np.bool_],
    cell_size_m: float,
    cells_rc: ArrayLike,
    *,
    must_keep: NDArray[np.bool_] | None = None,
    lam: float = 0.95,
    arc_spacing_m: float | None = None,
    refine_steps: int = 4,
    tighten: bool = False,
    pruning: str = "greedy",
    clearance_cells: float = 0.0,
    water: Water | None = None,
) -> tuple[NDArray[np.int64], SmoothedTrack]:
    """Prune a cell path by TPOA and round its corners: the whole of paper section 5.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    cell_size_m : float
        Cell edge, metres.
    cells_rc : (n, 2) int
        The path, one cell per tick (row, col).
    must_keep : (n,) bool, optional
        Points pruning may not drop (:func:`usvplan.plan.track.prune.timing_keep_mask`).
    lam, arc_spacing_m, refine_steps
        As in :func:`smooth_track`.
    tighten : bool
        Also pull the path taut (:func:`usvplan.plan.track.taut.tighten_polyline`,
        ours) and return whichever track is shortest once rounded: the pruned
        one (by ``pruning`` and, when that is not ``"greedy"``, by Algorithm 2
        too), the pruned one pulled taut, or the whole cell path pulled taut
        (its vertices slide to the obstacle corners the path wraps, keeping the
        path's homotopy class). So it is never longer than without
        tightening, with either pruning. Taut vertices leave the cell centres,
        so the vessel is no longer at its tick cell at the kept ticks: for a
        single vessel (``must_keep`` points are never moved). Off by default.
    pruning : {"greedy", "shortest"}
        ``"greedy"``: the paper's Algorithm 2 (:func:`usvplan.plan.track.prune.tpoa_prune`,
        the default, for reproduction and for the fleet). ``"shortest"``: the
        shortest in-sight subsequence of the path (:func:`usvplan.plan.track.prune.shortest_prune`,
        ours), never longer than the greedy one before the arcs. The benchmark
        (:mod:`usvplan.bench.single`) smooths a single vessel's path with
        ``pruning="shortest", tighten=True``.
    clearance_cells : float
        Every pruned leg, taut leg and arc chord keeps this clearance (its copies
        this many cells to either side are clear too; :func:`usvplan.plan.moves.band_clear`).
        0 (default): the paper's test, legs may touch obstacle corners.
    water : Water, optional
        A current and the planned speed through the water (issue 19): pruning and the
        taut string take no shortcut that is slower in the current, and "shortest"
        above reads "fastest" (the track's time sampled along it,
        :func:`usvplan.plan.current.track_time_s`). None or still water: by length.

    Returns
    -------
    kept : (k,) int
        Strictly increasing indices (ticks) of the cells the input vertices of
        ``smoothed`` stand for: the pruned cells, or for a taut track the cell
        each taut vertex slid from. First 0 and last ``n - 1``; every
        ``must_keep`` tick is among them.
    smoothed : SmoothedTrack
        The kept waypoints (plane metres) with their corners rounded; never
        longer than the cell path.

    Raises
    ------
    ValueError
        For an unknown ``pruning``, and as :func:`usvplan.plan.track.prune.tpoa_prune`.
    """
    if pruning not in PRUNINGS:
        raise ValueError(f"pruning must be one of {', '.join(PRUNINGS)}, got {pruning!r}")
    occ = np.asarray(occupancy, dtype=bool)
    cells = np.asarray(cells_rc)
    rows = occ.shape[0]
    half = float(clearance_cells)
    prune = shortest_prune if pruning == "shortest" else tpoa_prune
    timed = water is not None and water.flowing
    flow = water if timed else None
    kept = prune(occ, cells, must_keep=must_keep, clearance_cells=half, water=flow)
    pts = cells_to_xy_m(cells[kept], rows, cell_size_m)

    def measure(track: SmoothedTrack) -> float:
        if flow is None:
            return track.length_m
        return track_time_s(flow, rows, track.track_xy_m)

    def rounded(points: NDArray[np.float64]) -> SmoothedTrack:
        return smooth_track(
            occ, rows, cell_size_m, points, lam=lam, arc_spacing_m=arc_spacing_m,
            refine_steps=refine_steps, clearance_cells=half,
        )  # fmt: skip

    best_kept, best = kept, rounded(pts)
    if not tighten:
        return best_kept, best
    if pruning != "greedy":  # the paper's pruning is a candidate too: its arcs may cut more
        greedy = tpoa_prune(occ, cells, must_keep=must_keep, clearance_cells=half, water=flow)
        track = rounded(cells_to_xy_m(cells[greedy], rows, cell_size_m))
        if measure(track) < measure(best):
            best_kept, best = greedy, track
    pinned = None if must_keep is None else np.asarray(must_keep, dtype=bool)
    candidates = (
        (kept, pts, None if pinned is None else pinned[kept]),
        (np.arange(cells.shape[0], dtype=np.int64), cells_to_xy_m(cells, rows, cell_size_m),
         pinned),
    )  # fmt: skip
    for index, points, fixed in candidates:
        taut_xy, source = tighten_polyline(occ, rows, cell_size_m, points, fixed=fixed,
                                           clearance_cells=half, water=flow)  # fmt: skip
        track = rounded(taut_xy)
        if measure(track) < measure(best):
            best_kept, best = index[source], track
    return best_kept, best
