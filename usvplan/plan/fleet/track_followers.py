"""Followers as offsets of the leader's smoothed track (``FleetParams.followers = "track"``).

The leader's route is smoothed as a lone vessel's (:mod:`usvplan.plan.track.leader_route`),
for a fleet pulled taut around the banks grown by the formation's half-width
where the water is wide enough (:mod:`usvplan.plan.track.fleet_route`: a route taut at
the plain clearance hugs the inside of every bend, just where the inner slot is
over the bank), else kept as it is. Along it, at stations
``s`` (arclength, metres) no farther apart than :data:`STATION_CELLS` of a cell
(and a quarter spacing), at every vertex of the track and at each vertex plus
each follower's wake distance:

- the formation heading θ(s) (eq. 18) is the bearing of the chord from
  ``P(s - w/2)`` to ``P(s + w/2)``, ``w`` = :data:`HEADING_SPACINGS` spacings
  (at least two cells), so slots turn smoothly through an arc and do not jump
  at an arc's tangent points. With ``frame="chart"`` θ is the fixed chart heading;
- follower f's slot is ``Q_f(s) = P(s) - l_d (cos(φ_d + θ), sin(φ_d + θ))``
  times the spacing (eq. 19), an offset of the continuous track;
- its wake point is ``W_f(s) = P(s - b_f(s))`` on the leader's own track: the
  followers in order of their slots' depth behind the leader, each at least
  its slot's depth and :data:`WAKE_GAP` planned separations behind the one
  ahead, farther round a corner until the chord to every vessel ahead is that
  gap (single file); before the leader is ``b_f`` along, the wake runs from the
  follower's start (its slot, or the paper's start cell where the slot is over
  the bank) to the leader's start;
- it sails ``F_f(s) = a² Q_f + 2a(1 - a) B_f + (1 - a)² W_f`` (:func:`blend_points`),
  ``B_f`` the leader's track at the slot's depth: leaving its slot a follower
  first closes sideways towards the leader's track, then drops back along it
  into the file, on a curve without corners. The room ``a`` allows is the
  largest 1/:data:`ROOM_STEPS` whose point keeps the track clearance (plus a
  margin) from the obstacles; ``a`` is a smooth function of the leader's
  travel under it (:func:`share_profile`: held over a stretch of dips, ramped
  at most 1 per :data:`RAMP_BLENDS` blends, the ramp's ends rounded), so a
  follower closes up before a narrows, as far as it must, and back out past
  it over a distance, its sideways offset changing gradually: it turns as the
  leader's track does, not at every step of the room. At ``a`` <=
  :data:`SINGLE_FILE_LIMIT` (a quarter of its sideways offset or less) it is
  reported single file.

Where a follower's leg then comes too near an obstacle, backs up, or two
vessels would come within the planned separation at any time between two
stations (every vessel moves linearly between stations on the common schedule,
so the closest approach of a pair is exact), the room there is lowered by
a tenth and the blend redone until nothing is in conflict. When even single
file on the wake does not hold on the common clock (a passage narrower than
the file, a hairpin where the file would back into the leader), the
followers keep their paths but sail them a time gap behind, waiting or
slowing on the track and re-forming after (:mod:`usvplan.plan.fleet.time_gap`;
the conflicts where a follower is single file are then left to its clock).
Only when that cannot hold either, :class:`~usvplan.errors.PlanningError`
says so and :mod:`usvplan.plan.fleet.orchestrate` compares the other candidates.
The plan's resolved figures then add ``follower_strategy`` (``"time gap"``),
``rigid_slots_failed``, ``time_gap_s`` (each follower's stretches behind its
place) and ``leader_waits_s``.

The plan's resolved figures add ``formation_error_max_off_single_file_m``: the
largest distance of a follower from its slot outside its single-file
stretches, their fall-in and fall-out (:func:`_fall_in_m` of leader travel on
either side) and its forming up at the start when the slot there is over the
bank (:func:`off_single_file`).

The stations are then timed by :mod:`usvplan.plan.fleet.schedule` (top speed).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import PlanningError
from usvplan.frames import cells_to_xy_m, xy_m_to_cells, xy_m_to_grid_f
from usvplan.plan.current import fleet_water_speed_mps
from usvplan.plan.fleet.grid_fleet import end_cells
from usvplan.plan.fleet.ground_speed import Flow
from usvplan.plan.fleet.schedule import schedule_stations, stretches_over, timed_tracks
from usvplan.plan.fleet.stage import FleetContext, FleetMotion
from usvplan.plan.fleet.time_gap import (
    LAG_TOL_S,
    SLACK_SHARE,
    Voyage,
    common_ticks,
    lag_stretches,
    time_gap_motion,
)
from usvplan.plan.formation import slot_offsets, slot_offsets_rc
from usvplan.plan.moves import count_turns, path_length_cells
from usvplan.plan.safety.checks import point_clearances_cells, segment_clearances_cells
from usvplan.plan.track.fleet_route import formation_route, room_report
from usvplan.plan.track.leader_route import LeaderRoute, leader_route

LOG = logging.getLogger(__name__)
_F = NDArray[np.float64]

STATION_CELLS = 0.5
"""Largest gap between stations along the leader's track, cells (and a quarter spacing)."""
HEADING_SPACINGS = 3.0
"""Length of the chord the formation heading is taken over, in spacings (>= 2 cells)."""
BLEND_SPACINGS = 2.0
"""Leader travel over which a follower moves between its slot and the wake, spacings."""
WAKE_GAP = 1.05
"""Single-file gap between consecutive vessels, in planned separations."""
SMOOTH_BLENDS = 0.2
"""Half-window of each of the two averages that smooth a follower's share, in blends."""
RAMP_BLENDS = 2.0
"""A follower's share of its slot changes by at most 1 per this many blends of leader travel."""
ROOM_STEPS = 40
"""The room a follower has beside the bank is found to ``1 / ROOM_STEPS`` of its slot."""
CLEARANCE_MARGIN_CELLS = 0.05
"""Slot points keep this much more than the track clearance (the legs between them vary)."""
LEG_CLEARANCE_SHARE = 0.5
"""A follower's legs keep this share of the track clearance: single file on the
wake is sampled at other stations than the leader's vertices, so its chords cut
the leader's arcs by a sagitta of a few thousandths of a cell."""
SINGLE_FILE_SHARE = 0.25
"""A follower within this share of its slot's sideways offset from the leader's track
(or behind, dropping back along it) is reported single file."""
SINGLE_FILE_LIMIT = math.sqrt(SINGLE_FILE_SHARE)
"""The share of the slot at or below which a follower is single file (on a straight,
:func:`blend_points` leaves it ``a²`` of its sideways offset)."""
SINGLE_FILE_SNAP = 0.62
"""A follower with less room than this share goes single file: half-way in (the
triangle's slot a² = 0.38 of its sideways offset out) it is already near half a
spacing from its slot, so it is either within about that of it or on the wake."""
_SNAP_TOL = 1e-4
_MAX_ROUNDS = 80
_SHARE_STEP = 0.1  # a conflict lowers a follower's share of its slot by this much a round
_WAKE_STEPS = 40


@dataclass(frozen=True, slots=True)
class _Stations:
    """The leader's track sampled along its arclength."""

    s_m: NDArray[np.float64]
    leader_xy_m: NDArray[np.float64]
    route: LeaderRoute

    def at(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """The leader's track at arclengths ``s`` (extended along the end tangents)."""
        xy, s_v = self.route.xy_m, _arclength(self.route.xy_m)
        x = np.interp(s, s_v, xy[:, 0])
        y = np.interp(s, s_v, xy[:, 1])
        out = np.stack([x, y], axis=1)
        if s_v[-1] <= 0:
            return out
        t0 = _unit(xy[min(1, xy.shape[0] - 1)] - xy[0])
        t1 = _unit(xy[-1] - xy[max(xy.shape[0] - 2, 0)])
        before, after = s < 0, s > s_v[-1]
        out[before] = xy[0] + s[before, None] * t0
        out[after] = xy[-1] + (s[after, None] - s_v[-1]) * t1
        return out


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = float(np.hypot(*v))
    return v / n if n > 0 else np.array([1.0, 0.0])


def _arclength(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def _stations(route: LeaderRoute, step_m: float, behind_m: NDArray[np.float64]) -> _Stations:
    """Stations along the route: its vertices, the points ``behind_m`` past them, and between.

    A follower single file on the wake then passes exactly through the
    leader's vertices and never cuts its corners; no gap exceeds ``step_m``.
    """
    xy = route.xy_m
    keep = np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 1e-9])
    xy = xy[keep]
    clean = LeaderRoute(xy, route.turns, route.level)
    s_v = _arclength(xy)
    total = float(s_v[-1])
    marks = np.concatenate([s_v, *(s_v + b for b in behind_m)])
    marks = np.unique(marks[marks <= total])
    marks = marks[np.concatenate([[True], np.diff(marks) > 1e-6])]
    marks[-1] = total
    parts = [marks[:1]]
    for lo, hi in zip(marks[:-1], marks[1:], strict=True):
        k = max(1, math.ceil((hi - lo) / step_m))
        parts.append(np.linspace(lo, hi, k + 1)[1:])
    s = np.concatenate(parts)
    st = _Stations(s, np.zeros((s.shape[0], 2)), clean)
    pts = st.at(s)
    pts[np.searchsorted(s, s_v).clip(0, s.shape[0] - 1)] = xy  # the vertices exactly
    return _Stations(s, pts, clean)


def _headings(ctx: FleetContext, st: _Stations) -> NDArray[np.float64]:
    """θ(s) at every station (eq. 18), from a chord of the smoothed track."""
    if ctx.fleet.frame == "chart":
        return np.full(st.s_m.shape[0], ctx.setup.chart_heading_rad)
    w = max(HEADING_SPACINGS * ctx.setup.spacing_m, 2.0 * ctx.setup.cell_m)
    d = st.at(st.s_m + 0.5 * w) - st.at(st.s_m - 0.5 * w)
    return np.arctan2(d[:, 1], d[:, 0])


def _lateral_m(ctx: FleetContext) -> float:
    """How far the widest slot sits to the side of the leader's track, metres (plus margin)."""
    side = max(abs(s.distance * math.sin(s.angle_rad)) for s in ctx.formation.followers)
    return side * ctx.setup.spacing_m + 0.5 * ctx.setup.cell_m


def _wake_distances(ctx: FleetContext) -> NDArray[np.float64]:
    """How far behind the leader, along its track, each follower sails single file (metres)."""
    spacing = ctx.setup.spacing_m
    gap = WAKE_GAP * ctx.setup.plan_sep_cells * ctx.setup.cell_m
    depth = np.array([spacing * s.distance * math.cos(s.angle_rad)
                      for s in ctx.formation.followers])  # fmt: skip
    out = np.zeros(depth.shape[0])
    behind = 0.0
    for f in np.argsort(depth, kind="stable"):  # the shallowest slot nearest the leader
        behind = max(float(depth[f]), behind + gap)
        out[f] = behind
    return out


def _fall_in_m(ctx: FleetContext, s_m: _F) -> float:
    """Leader travel over which a follower's share rises from its least to its slot, metres.

    :func:`share_profile` ramps at most 1 per :data:`RAMP_BLENDS` blends from single
    file up and rounds the ramp's ends over two more half-windows.
    """
    gap = _station_gap_m(s_m)
    ramp = (1.0 - SINGLE_FILE_LIMIT) * RAMP_BLENDS + 4.0 * SMOOTH_BLENDS
    return max(1.0, ramp) * _blend_m(ctx) + gap


def _station_gap_m(s_m: _F) -> float:
    """The longest gap between consecutive stations, metres (0 for one station)."""
    return float(np.diff(s_m).max()) if s_m.shape[0] > 1 else 0.0


def _blend_m(ctx: FleetContext) -> float:
    """Leader travel over which a follower blends between its slot and the wake, metres."""
    return max(BLEND_SPACINGS * ctx.setup.spacing_m, 2.0 * ctx.setup.cell_m)


def window_min(s_m: _F, values: _F, half_m: float) -> _F:
    """The least of ``values`` over the stations within ``half_m`` of each station's ``s_m``.

    A range-minimum over a sparse table (``s_m`` increasing): O(n log n).

    Examples
    --------
    >>> window_min(np.arange(5.0), np.array([1.0, 0.9, 1.0, 1.0, 1.0]), 1.0).tolist()
    [0.9, 0.9, 0.9, 1.0, 1.0]
    """
    v = np.asarray(values, dtype=np.float64)
    lo = np.searchsorted(s_m, s_m - half_m, side="left")
    hi = np.searchsorted(s_m, s_m + half_m, side="right")  # exclusive
    table = [v]
    while 2 ** len(table) <= v.shape[0]:
        prev, step = table[-1], 2 ** (len(table) - 1)
        table.append(np.minimum(prev[:-step], prev[step:]))
    level = np.floor(np.log2(np.maximum(hi - lo, 1))).astype(np.int64)
    out = np.empty_like(v)
    for k in np.unique(level):
        at = np.flatnonzero(level == k)
        span = table[k]
        out[at] = np.minimum(span[lo[at]], span[hi[at] - 2**k])
    return out


def window_mean(s_m: _F, values: _F, half_m: float) -> _F:
    """The mean over arclength of ``values`` (piecewise linear) within ``half_m`` of each station.

    Beyond the ends the values are held; the mean of a function at most ``c``
    over the window is at most ``c``, and its slope is at most the values'
    range over ``2 half_m``.

    Examples
    --------
    >>> window_mean(np.arange(5.0), np.array([0.0, 0.0, 1.0, 0.0, 0.0]), 1.0).tolist()
    [0.0, 0.25, 0.5, 0.25, 0.0]
    """
    v = np.asarray(values, dtype=np.float64)
    ext_s = np.concatenate([[s_m[0] - half_m], s_m, [s_m[-1] + half_m]])
    ext_v = np.concatenate([v[:1], v, v[-1:]])
    area = np.concatenate([[0.0], np.cumsum(0.5 * (ext_v[1:] + ext_v[:-1]) * np.diff(ext_s))])
    hi = np.interp(s_m + half_m, ext_s, area)
    lo = np.interp(s_m - half_m, ext_s, area)
    return np.asarray((hi - lo) / (2.0 * half_m), dtype=np.float64)


def share_profile(s_m: _F, room: _F, blend_m: float) -> _F:
    """A share of the slot at most ``room`` everywhere, smooth in the leader's travel.

    Below :data:`SINGLE_FILE_SNAP` the room is single file. It is taken as its
    least within two half-windows (:data:`SMOOTH_BLENDS` blends each, and one
    station gap) either side, so a follower holds one squeeze through a stretch
    of dips rather than swinging in and out; then the largest share under it
    that changes by at most 1 per :data:`RAMP_BLENDS` blends (two passes of a
    distance transform: a deep fall-in is long, a shallow squeeze short); then
    averaged twice over a half-window either side, so the slope changes
    gradually (a piecewise quadratic ramp, no corner). A follower's sideways
    offset is then a smooth function of the leader's travel and turns the
    follower only gently. An average of values at most the room over its
    window is at most the room at its centre.

    Examples
    --------
    >>> s = np.arange(0.0, 200.0, 5.0)
    >>> share = share_profile(s, np.where(np.abs(s - 100.0) < 5.0, 0.8, 1.0), 20.0)
    >>> bool(np.all(share <= 1.0)), round(float(share.min()), 3), float(share[0])
    (True, 0.8, 1.0)
    """
    half = SMOOTH_BLENDS * blend_m
    gap = _station_gap_m(s_m)
    r = np.minimum(np.asarray(room, dtype=np.float64), 1.0)
    r = np.where(r < SINGLE_FILE_SNAP, np.minimum(r, SINGLE_FILE_LIMIT), r)
    r = window_min(s_m, r, 2.0 * half + gap)
    u = s_m / (RAMP_BLENDS * blend_m)
    ahead = u + np.minimum.accumulate(r - u)
    r = np.minimum(ahead, -u + np.minimum.accumulate((r + u)[::-1])[::-1])
    out = np.minimum(window_mean(s_m, window_mean(s_m, r, half), half), 1.0)
    # the sums leave a single-file bottom a hair above the limit: put it on it (< 1 mm)
    out = np.where(out <= SINGLE_FILE_LIMIT + _SNAP_TOL, np.minimum(out, SINGLE_FILE_LIMIT), out)
    return np.asarray(out, dtype=np.float64)


def _close_pairs(a: _F, b: _F, sep_m: float) -> NDArray[np.bool_]:
    """Station intervals in which two vessels moving linearly come closer than ``sep_m``."""
    d0 = a[:-1] - b[:-1]
    w = (a[1:] - b[1:]) - d0
    ww = np.einsum("ij,ij->i", w, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.clip(np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0), 0.0, 1.0)
    closest = d0 + tau[:, None] * w
    return np.asarray(np.hypot(closest[:, 0], closest[:, 1]) < sep_m, dtype=bool)


def _clear_points(ctx: FleetContext, xy_m: _F, need_cells: float) -> NDArray[np.bool_]:
    """Points (any leading shape, plane metres) at least ``need_cells`` from every obstacle."""
    flat = xy_m.reshape(-1, 2)
    g = xy_m_to_grid_f(flat, ctx.grid.rows, ctx.setup.cell_m)
    occ = np.asarray(ctx.grid.occupancy, dtype=bool)
    dist = point_clearances_cells(occ, g, reach_cells=need_cells + 0.5)
    return np.asarray(dist >= need_cells, dtype=bool).reshape(xy_m.shape[:-1])


def _grazing(ctx: FleetContext, xy_m: _F, need_cells: float) -> NDArray[np.bool_]:
    """Legs of the station polyline closer than ``need_cells`` to an obstacle cell."""
    g = xy_m_to_grid_f(xy_m, ctx.grid.rows, ctx.setup.cell_m)
    occ = np.asarray(ctx.grid.occupancy, dtype=bool)
    dist = segment_clearances_cells(occ, g[:-1], g[1:], reach_cells=need_cells + 0.5)
    return np.asarray(dist < need_cells, dtype=bool)


def blend_points(share: _F, slots: _F, beside: _F, wakes: _F) -> _F:
    """Where a follower sails at a given share of its slot: ``F(a)`` (any leading shape).

    A quadratic Bézier curve from the wake point ``W`` (``a = 0``) to the slot
    ``Q`` (``a = 1``) whose control point is ``B``, the leader's track at the
    slot's depth: ``F = a² Q + 2 a (1 - a) B + (1 - a)² W``. Leaving its slot
    the follower first closes sideways towards the leader's track (only as far
    as the bank demands, the formation error no larger), then drops back along
    it into the single file; the curve has no corner, so neither has the track.

    Parameters
    ----------
    share : (..., F, n) float
        The share ``a`` in [0, 1] of every follower at every station.
    slots, beside, wakes : (F, n, 2) float
        ``Q``, ``B`` and ``W``, plane metres.

    Returns
    -------
    (..., F, n, 2) float
        The points, plane metres.
    """
    a = np.asarray(share, dtype=np.float64)[..., None]
    return np.asarray(a * a * slots + 2.0 * a * (1.0 - a) * beside + (1.0 - a) ** 2 * wakes,
                      dtype=np.float64)  # fmt: skip


def _beside(ctx: FleetContext, st: _Stations, wakes: _F) -> _F:
    """(F, n, 2) the leader's track at each follower's slot depth (the wake before it starts)."""
    out = np.array(wakes, dtype=np.float64)
    for f, slot in enumerate(ctx.formation.followers):
        depth = ctx.setup.spacing_m * slot.distance * max(math.cos(slot.angle_rad), 0.0)
        there = st.s_m >= depth
        out[f, there] = st.at(st.s_m[there] - depth)
    return out


def _room(ctx: FleetContext, slots: _F, beside: _F, wakes: _F) -> _F:
    """(F, n) the largest share of the slot (in tenths) whose point keeps off the obstacles.

    The point :func:`blend_points` is tested for ``a`` = 1, 0.9, ..., 0: where
    the slot is over the bank a follower moves only as far towards the
    leader's track as it must (the wake itself, on that track, always keeps off).
    """
    need = ctx.fleet.track_clearance_cells + CLEARANCE_MARGIN_CELLS
    shares = np.linspace(0.0, 1.0, ROOM_STEPS + 1)
    q = slots.transpose(1, 0, 2)  # (F, n, 2)
    grid_a = np.broadcast_to(shares[:, None, None], (shares.size, *q.shape[:2]))
    pts = blend_points(grid_a, q, beside, wakes)
    ok = _clear_points(ctx, pts, need)  # (11, F, n)
    # the largest share a with every share from 0 to a clear (no jump over a bank)
    upto = np.cumprod(ok, axis=0).astype(bool)
    best = np.where(upto.any(axis=0), shares[np.argmax(~upto, axis=0) - 1], 0.0)
    return np.asarray(np.where(upto.all(axis=0), 1.0, best), dtype=np.float64)


def _lower(room: _F, share: _F, f: int, legs: NDArray[np.bool_]) -> int:
    """Lower follower ``f``'s room at both ends of the ``legs`` in conflict; return how many."""
    idx = np.flatnonzero(legs)
    idx = np.unique(np.concatenate([idx, idx + 1]))
    new = np.maximum(np.minimum(room[f, idx], share[f, idx] - _SHARE_STEP), 0.0)
    changed = int(np.count_nonzero(new < room[f, idx] - 1e-12))
    room[f, idx] = new
    return changed


def _mark_conflicts(ctx: FleetContext, pos: _F, share: _F, room: _F,
                    timed_apart: bool = False) -> tuple[int, int]:  # fmt: skip
    """Lower the room where legs graze land, back up, or bring two vessels too close.

    With ``timed_apart`` (the followers then sail a time gap behind,
    :mod:`usvplan.plan.fleet.time_gap`) a leg on which a follower is single file
    already is no conflict for backing up, nor for separation from any vessel:
    there its clock keeps the separation (it waits or slows on its track, or
    the follower behind it waits on its own path), so the other follower of
    the pair keeps its slot instead of giving way into the file too.

    Returns
    -------
    conflicts, lowered : int
        Legs in conflict, and stations whose room was lowered.
    """
    need = LEG_CLEARANCE_SHARE * ctx.fleet.track_clearance_cells
    sep_m = ctx.setup.plan_sep_cells * ctx.setup.cell_m
    conflicts = lowered = 0
    nf = pos.shape[0] - 1
    lead_step = np.diff(pos[0], axis=0)
    single = share <= SINGLE_FILE_LIMIT + 1e-9
    on_file = single[:, :-1] & single[:, 1:]  # (F, n - 1) single file over the whole leg
    for f in range(nf):
        bad = _grazing(ctx, pos[f + 1], need)
        backs = np.einsum("ij,ij->i", np.diff(pos[f + 1], axis=0), lead_step) < -1e-9
        bad |= backs & ~on_file[f] if timed_apart else backs
        conflicts += int(bad.sum())
        lowered += _lower(room, share, f, bad) if bad.any() else 0
    for a in range(nf + 1):
        for b in range(a + 1, nf + 1):
            bad = _close_pairs(pos[a], pos[b], sep_m)
            if timed_apart:  # a follower single file there keeps its distance by its clock
                bad &= ~(on_file[b - 1] | (on_file[a - 1] if a else False))
            if not bad.any():
                continue
            conflicts += int(bad.sum())
            # the later follower gives way, unless it is single file there already
            f = b - 1 if a == 0 or (share[b - 1, :-1][bad] > 0).any() else a - 1
            lowered += _lower(room, share, f, bad)
    return conflicts, lowered


def _anchors(ctx: FleetContext, slots: _F, heading_rad: float) -> _F:
    """(F, 2) start positions: the slot, or where it is over the bank the paper's start cell.

    The paper's start cells (:func:`usvplan.plan.fleet.grid_fleet.end_cells`) are the
    free cells nearest the slots, clear of each other and of the leader's way out.
    """
    out: _F = np.array(slots[0], dtype=np.float64)
    need = ctx.fleet.track_clearance_cells + CLEARANCE_MARGIN_CELLS
    blocked = ~_clear_points(ctx, out, need)
    if not blocked.any():
        return out
    setup = ctx.setup
    offsets = slot_offsets_rc(ctx.formation, np.array([heading_rad]), setup.spacing_cells)[0]
    k = int(math.ceil(setup.plan_sep_cells)) + 3
    cells = end_cells(np.asarray(ctx.grid.occupancy, dtype=bool), ctx.labels, ctx.leader_rc[0],
                      offsets, setup.plan_sep_cells, ctx.leader_rc[1 : k + 1])  # fmt: skip
    if cells is None:
        raise PlanningError(
            f"formation {ctx.formation.name!r} cannot be placed at the start: no free cells "
            "for the followers in the leader's water region; use a smaller spacing"
        )
    out[blocked] = cells_to_xy_m(cells, ctx.grid.rows, setup.cell_m)[blocked]
    return out


def _wake_behind(ctx: FleetContext, st: _Stations) -> _F:
    """(F, n) how far behind the leader, along its track, each follower's wake point is.

    Nominally :func:`_wake_distances`; round a corner the chord to the vessel
    ahead in the file is shorter than the arc, so there the distance grows
    (in steps of 5 % of the gap) until the chord to every vessel ahead is at
    least the gap. The follower then slows round the corner; it never backs.
    """
    gap = WAKE_GAP * ctx.setup.plan_sep_cells * ctx.setup.cell_m
    nominal = _wake_distances(ctx)
    n = st.s_m.shape[0]
    out = np.zeros((nominal.shape[0], n))
    ahead: list[_F] = [np.zeros(n)]
    steps = np.arange(_WAKE_STEPS + 1) * (0.05 * gap)
    for f in np.argsort(nominal, kind="stable"):
        low = np.maximum(nominal[f], ahead[-1] + gap)
        cand = low[:, None] + steps[None, :]  # (n, K)
        here = st.at((st.s_m[:, None] - cand).ravel()).reshape(n, -1, 2)
        chord = np.full(cand.shape, np.inf)
        for b in ahead:
            there = st.at(st.s_m - b)
            chord = np.minimum(chord, np.hypot(*(here - there[:, None, :]).transpose(2, 0, 1)))
        ok = chord >= gap
        first = np.where(ok.any(axis=1), np.argmax(ok, axis=1), _WAKE_STEPS)
        rows = np.arange(n)
        # between the last candidate short of the gap and the first past it, by the chord
        prev = np.maximum(first - 1, 0)
        c0, c1 = chord[rows, prev], chord[rows, first]
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where((first > 0) & (c1 > c0), (gap - c0) / (c1 - c0), 1.0)
        b_f = cand[rows, prev] + np.clip(frac, 0.0, 1.0) * (cand[rows, first] - cand[rows, prev])
        # the wake point never moves back along the track
        out[f] = st.s_m - np.maximum.accumulate(st.s_m - b_f)
        ahead.append(out[f])
    return out


def _wakes(st: _Stations, behind: _F, anchors: _F) -> _F:
    """(F, n, 2) every follower's wake point at every station.

    Before the leader is ``b_f`` along its track, a follower's wake point runs
    straight from its start position to the leader's start.
    """
    out = np.zeros((behind.shape[0], st.s_m.shape[0], 2))
    for f in range(behind.shape[0]):
        wake = st.at(st.s_m - behind[f])
        early = st.s_m < behind[f]
        frac = (st.s_m[early] / behind[f][early])[:, None]
        wake[early] = anchors[f] + frac * (st.leader_xy_m[0] - anchors[f])
        out[f] = wake
    return out


def follower_stations(
    ctx: FleetContext, st: _Stations, headings: NDArray[np.float64], timed_apart: bool = False,
    single_file: bool = False,
) -> tuple[_F, _F, _F, NDArray[np.bool_]]:
    """Every vessel's position at the stations (V, n, 2), the slots (n, F, 2) and shares (F, n).

    Also (F, n) where each follower is still forming up: it started off its
    slot (over the bank) and the leader has not yet sailed its wake distance.
    With ``timed_apart`` the positions are each follower's path only, to be
    sailed a time gap behind (:func:`_mark_conflicts`); with ``single_file``
    every follower is on the leader's track the whole way.

    Raises
    ------
    PlanningError
        When single file does not keep the clearance and separation either.
    """
    spacing = ctx.setup.spacing_m
    slots = st.leader_xy_m[:, None, :] + slot_offsets(ctx.formation, headings) * spacing
    behind = _wake_behind(ctx, st)
    anchors = _anchors(ctx, slots, float(headings[0]))
    wakes = _wakes(st, behind, anchors)
    moved = np.hypot(*(anchors - slots[0]).T) > 1e-6  # started off the slot (over the bank)
    forming = moved[:, None] & (st.s_m[None, :] < behind)
    beside = _beside(ctx, st, wakes)
    q = slots.transpose(1, 0, 2)
    room = _room(ctx, slots, beside, wakes)
    if single_file:
        room = np.zeros_like(room)
    blend_m = _blend_m(ctx)
    for _ in range(_MAX_ROUNDS):
        share = np.stack([share_profile(st.s_m, r, blend_m) for r in room])
        pos = np.concatenate([st.leader_xy_m[None], blend_points(share, q, beside, wakes)])
        conflicts, lowered = _mark_conflicts(ctx, pos, share, room, timed_apart)
        if conflicts == 0:
            return pos, slots, share, forming
        if lowered == 0:
            break
    raise PlanningError(
        f"formation {ctx.formation.name!r}: even single file on the leader's track comes "
        "too near land or another vessel; try a smaller spacing or min separation"
    )


def off_single_file(s_m: _F, single: NDArray[np.bool_], reach_m: float) -> NDArray[np.bool_]:
    """Stations farther than ``reach_m`` of leader travel from every ``single`` station.

    Parameters
    ----------
    s_m : (n,) float
        Stations, arclength along the leader's track, metres (increasing).
    single : (n,) bool
        Where the follower sails single file.
    reach_m : float
        How far a single-file stretch reaches on either side: the fall-in and
        fall-out (:func:`_fall_in_m`).

    Returns
    -------
    (n,) bool
        True outside every planned single-file stretch and its blends.

    Examples
    --------
    >>> s = np.arange(6.0)
    >>> off_single_file(s, np.array([0, 0, 1, 0, 0, 0], bool), 1.0).tolist()
    [True, False, False, False, True, True]
    """
    at = s_m[np.asarray(single, dtype=bool)]
    if at.size == 0:
        return np.ones(s_m.shape[0], dtype=bool)
    i = np.searchsorted(at, s_m).clip(1, at.size) - 1
    j = np.searchsorted(at, s_m).clip(0, at.size - 1)
    near = np.minimum(np.abs(s_m - at[i]), np.abs(s_m - at[j]))
    return np.asarray(near > reach_m, dtype=bool)


def _error_off_single_file_m(st: _Stations, share: _F, err: _F, blend_m: float,
                             forming: NDArray[np.bool_]) -> float:  # fmt: skip
    """The largest formation error (metres) outside single file (with its blends) and forming up."""
    worst = 0.0
    for f in range(share.shape[0]):
        off = off_single_file(st.s_m, share[f] <= SINGLE_FILE_LIMIT + 1e-9, blend_m) & ~forming[f]
        if off.any():
            worst = max(worst, float(err[off, f].max()))
    return worst


def _at_index(idx: _F, values: _F) -> _F:
    """``values`` (n, ...) interpolated at fractional station indices ``idx``."""
    n = values.shape[0]
    flat = values.reshape(n, -1)
    k = np.arange(n, dtype=np.float64)
    out = np.stack([np.interp(idx, k, flat[:, j]) for j in range(flat.shape[1])], axis=1)
    return np.asarray(out.reshape(idx.shape[0], *values.shape[1:]), dtype=np.float64)


def _station_index(voyage: Voyage, t_s: _F) -> _F:
    """A vessel's fractional station index at times ``t_s`` (it rests through its waits)."""
    n = voyage.xy_m.shape[0]
    times = np.stack([voyage.arrive_s, voyage.depart_s], axis=1).ravel()
    idx = np.repeat(np.arange(n, dtype=np.float64), 2)
    return np.asarray(np.interp(t_s, times, idx), dtype=np.float64)


def _time_gap_motion(ctx: FleetContext, st: _Stations, headings: _F, pos: _F, slots: _F,
                     share: _F, forming: NDArray[np.bool_], t_nom: _F, failed: str,
                     planned: list[float], flow: Flow | None) -> FleetMotion:  # fmt: skip
    """The followers on their paths ``pos``, a time gap behind (:mod:`.time_gap`)."""
    setup = ctx.setup
    order = [int(f) for f in np.argsort(_wake_distances(ctx), kind="stable")]
    voyages = time_gap_motion(pos, t_nom, planned, ctx.fleet.max_turn_rate_rad_s,
                              setup.plan_sep_cells * setup.cell_m, order,
                              setup.spacing_m + setup.plan_sep_cells * setup.cell_m,
                              SLACK_SHARE * ctx.fleet.separation_margin_cells * setup.cell_m,
                              flow)  # fmt: skip
    tick_pos, ticks = common_ticks(voyages)
    timed = timed_tracks(ctx.names, tick_pos, ticks, ctx.speeds_mps, tol_m=0.01 * setup.cell_m,
                         flow=flow, water_speeds_mps=planned)  # fmt: skip
    lead = voyages[0]
    lead_idx = _station_index(lead, ticks)
    tick_slots = _at_index(lead_idx, slots)  # (k, F, 2)
    turned = _at_index(lead_idx, np.unwrap(headings)[:, None])[:, 0]
    tick_headings = np.angle(np.exp(1j * turned))  # back in (-pi, pi]
    gap = tick_pos[1:].transpose(1, 0, 2) - tick_slots
    err = np.hypot(gap[..., 0], gap[..., 1])
    reach = _fall_in_m(ctx, st.s_m)
    single_file, time_gap, worst = {}, {}, 0.0
    for f in range(pos.shape[0] - 1):
        own = _station_index(voyages[f + 1], ticks)
        near = np.rint(own).astype(np.int64)
        single = share[f] <= SINGLE_FILE_LIMIT + 1e-9
        lag = lag_stretches(voyages[f + 1], lead)
        late = _at_index(own, lag.astype(np.float64)[:, None])[:, 0] > 0
        name = ctx.names[f + 1]
        single_file[name] = stretches_over(ticks, _at_index(own, share[f][:, None])[:, 0]
                                           <= SINGLE_FILE_LIMIT + 1e-9)  # fmt: skip
        time_gap[name] = stretches_over(ticks, late)
        off = off_single_file(st.s_m, single, reach)[near] & ~forming[f][near] & ~late
        if off.any():
            worst = max(worst, float(err[off, f].max()))
    waits = lead.depart_s - lead.arrive_s > LAG_TOL_S
    nv = pos.shape[0]
    cells = np.stack([xy_m_to_cells(tick_pos[v], ctx.grid.rows, setup.cell_m)
                      for v in range(nv)], axis=1)  # fmt: skip
    cells = np.clip(cells, 0, [ctx.grid.rows - 1, ctx.grid.cols - 1])
    resolved: dict[str, object] = {
        "single_file_s": single_file,
        "formation_error_max_off_single_file_m": worst,
        "follower_strategy": "single file" if failed.startswith("single file") else "time gap",
        "rigid_slots_failed": failed,
        "time_gap_s": time_gap,
        "leader_waits_s": [[float(lead.arrive_s[i]), float(lead.depart_s[i])]
                           for i in np.flatnonzero(waits)],  # fmt: skip
    }
    return FleetMotion(timed, cells, ticks, np.asarray(tick_headings), err, (), (), (),
                       resolved)  # fmt: skip


def plan_file_followers(ctx: FleetContext) -> FleetMotion:
    """The whole fleet single file on the leader's track, each follower a time gap behind.

    A candidate where the formation cannot hold even with time gaps
    (:mod:`usvplan.plan.fleet.orchestrate` chooses among the candidates).
    """
    return plan_track_followers(ctx, single_file=True)


def plan_track_followers(ctx: FleetContext, *, single_file: bool = False,
                         time_gap: bool = True) -> FleetMotion:  # fmt: skip
    """The fleet as offsets of the leader's smoothed track, on a schedule at top speed.

    Where rigid slots on the common clock cannot hold, the followers sail their
    paths a time gap behind (:mod:`usvplan.plan.fleet.time_gap`; without
    ``time_gap`` the stage raises instead); ``single_file`` puts them on the
    leader's track all the way so.

    Raises
    ------
    PlanningError
        The followers cannot keep the rules even a time gap behind.
    """
    setup = ctx.setup
    with ctx.clock.stage("smoothing"):
        water_mps = fleet_water_speed_mps(ctx.formation, ctx.fleet)  # time-optimal in a current
        route = leader_route(ctx.grid, ctx.leader_rc, ctx.fleet, water_speed_mps=water_mps)
        room: dict[str, object] | None = None
        if ctx.formation.followers:
            plain = route
            route = formation_route(ctx.grid, ctx.leader_rc, _lateral_m(ctx), ctx.fleet, route,
                                    room_ratio=ctx.fleet.room_ratio(),
                                    water_speed_mps=water_mps) or route  # fmt: skip
            room = room_report(ctx.grid, plain, route, _lateral_m(ctx))  # issue 20: where
        step = STATION_CELLS * setup.cell_m
        if ctx.formation.followers:
            step = min(step, 0.25 * setup.spacing_m)
        st = _stations(route, step, _wake_distances(ctx))
    failed = None
    with ctx.clock.stage("followers"):
        headings = _headings(ctx, st)
        if ctx.formation.followers:
            try:
                if single_file:
                    raise PlanningError("single file the whole way, a time gap behind")
                pos, slots, share, forming = follower_stations(ctx, st, headings)
            except PlanningError as exc:
                if not (time_gap or single_file):
                    raise
                if not single_file:
                    LOG.info("rigid slots cannot hold (%s); the followers sail a time gap "
                             "behind where they go single file", exc)  # fmt: skip
                failed = str(exc)
                pos, slots, share, forming = follower_stations(ctx, st, headings, True,
                                                               single_file)  # fmt: skip
        else:
            pos, slots = st.leader_xy_m[None], np.zeros((st.s_m.shape[0], 0, 2))
            share = np.zeros((0, st.s_m.shape[0]))
            forming = np.zeros(share.shape, dtype=bool)
    with ctx.clock.stage("schedule"):
        planned = [ctx.fleet.speed_margin * u for u in ctx.speeds_mps]  # FleetParams.speed_margin
        flow = Flow.of_grid(ctx.grid)  # None in still water
        t_s = schedule_stations(pos, planned, ctx.fleet.max_turn_rate_rad_s, flow=flow)
        if failed is not None:
            try:
                gapped = _time_gap_motion(ctx, st, headings, pos, slots, share, forming, t_s,
                                          failed, planned, flow)  # fmt: skip
            except PlanningError as exc:
                raise PlanningError(f"formation {ctx.formation.name!r}: followers a time gap "
                                    f"behind do not hold either: {exc}") from exc
        else:
            timed = timed_tracks(ctx.names, pos, t_s, ctx.speeds_mps, tol_m=0.01 * setup.cell_m,
                                 flow=flow, water_speeds_mps=planned)  # fmt: skip
    nv = pos.shape[0]
    raw_len = path_length_cells(ctx.leader_rc) * setup.cell_m
    lengths = (raw_len, *(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p in pos[1:]))
    common: dict[str, object] = {
        "followers": "track",
        "leader_route": route.level,
        **({} if room is None else {"leader_route_room": room}),
        "planned_speed_mps": dict(zip(ctx.names, planned, strict=True)),  # issue 19
    }
    if setup.allowance is not None:  # issue 19: room for the boats' tracking error
        common["separation_allowance"] = setup.allowance.as_dict()
        common["planned_separation_m"] = setup.plan_sep_cells * setup.cell_m
    if failed is not None:
        return replace(gapped, turns=tuple(route.turns for _ in range(nv)),
                       turns_raw=tuple(count_turns(ctx.leader_rc) for _ in range(nv)),
                       length_raw_m=lengths, resolved={**common, **gapped.resolved})  # fmt: skip
    gap = pos[1:].transpose(1, 0, 2) - slots  # (n, F, 2)
    err = np.hypot(gap[..., 0], gap[..., 1])
    cells = np.stack([xy_m_to_cells(pos[v], ctx.grid.rows, setup.cell_m) for v in range(nv)],
                     axis=1)  # fmt: skip
    cells = np.clip(cells, 0, [ctx.grid.rows - 1, ctx.grid.cols - 1])
    resolved: dict[str, object] = {
        "followers": "track",
        "leader_route": route.level,
        **({} if room is None else {"leader_route_room": room}),
        "planned_speed_mps": common["planned_speed_mps"],
        "single_file_s": {
            ctx.names[f + 1]: stretches_over(t_s, share[f] <= SINGLE_FILE_LIMIT + 1e-9)
            for f in range(nv - 1)
        },
        "formation_error_max_off_single_file_m": _error_off_single_file_m(
            st, share, err, _fall_in_m(ctx, st.s_m), forming),
    }
    if setup.allowance is not None:  # issue 19: room for the boats' tracking error
        resolved["separation_allowance"] = common["separation_allowance"]
        resolved["planned_separation_m"] = common["planned_separation_m"]
    return FleetMotion(
        timed=timed,
        cells_rc=cells,
        tick_times_s=t_s,
        headings_rad=headings,
        formation_error_m=err,
        turns=tuple(route.turns for _ in range(nv)),
        turns_raw=tuple(count_turns(ctx.leader_rc) for _ in range(nv)),
        length_raw_m=lengths,
        resolved=resolved,
    )
