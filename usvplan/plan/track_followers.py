"""Followers as offsets of the leader's smoothed track (``FleetParams.followers = "track"``).

The leader's route is smoothed as a lone vessel's (:mod:`usvplan.plan.leader_route`).
Along it, at stations ``s`` (arclength, metres) no farther apart than
:data:`STATION_CELLS` of a cell and at every vertex of the track:

- the formation heading θ(s) (eq. 18) is the bearing of the chord from
  ``P(s - w/2)`` to ``P(s + w/2)``, ``w`` = :data:`HEADING_SPACINGS` spacings
  (at least two cells), so slots turn smoothly through an arc and do not jump
  at an arc's tangent points; beyond the ends the track is extended along its
  end tangents. With ``frame="chart"`` θ is the fixed chart heading;
- follower f's slot is ``Q_f(s) = P(s) - l_d (cos(φ_d + θ), sin(φ_d + θ))``
  times the spacing (eq. 19), an offset of the continuous track;
- its wake point is ``W_f(s) = P(s - b_f)``, on the leader's own track
  ``b_f`` behind: the followers in order of their slots' depth behind the
  leader, each at least its slot's depth and a gap of 1.2x the planned
  separation behind the previous one (single file);
- it sails ``F_f(s) = a Q_f + (1 - a) W_f``, where ``a`` rises linearly from
  0 to 1 over :data:`BLEND_SPACINGS` spacings of leader travel away from the
  nearest station at which the slot cannot be held, so a follower falls in on
  the wake before a narrows and moves back out past it over a distance, not in
  a jump.

A slot cannot be held where its point is closer than the track clearance (plus
a margin) to an obstacle cell, where it would move backwards (a tight inner
bend), where the blended track's leg comes too near an obstacle, or where two
vessels would come within the planned separation at any time between two
stations (every vessel's motion is linear between stations on the common
schedule, so the closest approach of a pair is exact: :mod:`usvplan.plan.safety`).
Those stations are marked and the blend redone until nothing new is marked.
When even single file does not hold (the wake itself too close to land or a
vessel), :class:`~usvplan.errors.PlanningError` says so and the planner
falls back to the paper's grid followers.

The stations are then timed by :mod:`usvplan.plan.schedule` (top speed).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import PlanningError
from usvplan.frames import cells_to_xy_m, xy_m_to_cells, xy_m_to_grid_f
from usvplan.plan.fleet_stage import FleetContext, FleetMotion
from usvplan.plan.formation import slot_offsets, slot_offsets_rc
from usvplan.plan.grid_fleet import end_cells
from usvplan.plan.leader_route import LeaderRoute, leader_route
from usvplan.plan.moves import count_turns, path_length_cells
from usvplan.plan.safety import segment_clearances_cells
from usvplan.plan.schedule import schedule_stations, stretches_over, timed_tracks

LOG = logging.getLogger(__name__)
_F = NDArray[np.float64]

STATION_CELLS = 0.5
"""Largest gap between stations along the leader's track, cells (and a quarter spacing)."""
HEADING_SPACINGS = 2.0
"""Length of the chord the formation heading is taken over, in spacings (>= 2 cells)."""
BLEND_SPACINGS = 2.0
"""Leader travel over which a follower moves between its slot and the wake, spacings."""
WAKE_GAP = 1.05
"""Single-file gap between consecutive vessels, in planned separations."""
CLEARANCE_MARGIN_CELLS = 0.05
"""Slot points keep this much more than the track clearance (the legs between them vary)."""
LEG_CLEARANCE_SHARE = 0.5
"""A follower's legs keep this share of the track clearance: single file on the
wake is sampled at other stations than the leader's vertices, so its chords cut
the leader's arcs by a sagitta of a few thousandths of a cell."""
_MAX_ROUNDS = 60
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


def _blend(s_m: _F, blocked: NDArray[np.bool_], blend_m: float) -> _F:
    """Share of the slot (1) against the wake (0) at every station."""
    where = s_m[blocked]
    if where.size == 0:
        return np.ones(s_m.shape[0])
    i = np.clip(np.searchsorted(where, s_m), 1, where.size) - 1
    j = np.clip(i + 1, 0, where.size - 1)
    near = np.minimum(np.abs(s_m - where[i]), np.abs(s_m - where[j]))
    return np.clip(near / blend_m, 0.0, 1.0)


def _close_pairs(a: _F, b: _F, sep_m: float) -> NDArray[np.bool_]:
    """Station intervals in which two vessels moving linearly come closer than ``sep_m``."""
    d0 = a[:-1] - b[:-1]
    w = (a[1:] - b[1:]) - d0
    ww = np.einsum("ij,ij->i", w, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.clip(np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0), 0.0, 1.0)
    closest = d0 + tau[:, None] * w
    return np.asarray(np.hypot(closest[:, 0], closest[:, 1]) < sep_m, dtype=bool)


def _grazing(ctx: FleetContext, xy_m: _F, need_cells: float) -> NDArray[np.bool_]:
    """Legs of the station polyline closer than ``need_cells`` to an obstacle cell."""
    g = xy_m_to_grid_f(xy_m, ctx.grid.rows, ctx.setup.cell_m)
    occ = np.asarray(ctx.grid.occupancy, dtype=bool)
    dist = segment_clearances_cells(occ, g[:-1], g[1:], reach_cells=need_cells + 0.5)
    return np.asarray(dist < need_cells, dtype=bool)


def _slot_blocked(ctx: FleetContext, st: _Stations, slots: _F) -> NDArray[np.bool_]:
    """(F, n) stations where a slot point is too near land or would move backwards."""
    need = ctx.fleet.track_clearance_cells + CLEARANCE_MARGIN_CELLS
    occ = np.asarray(ctx.grid.occupancy, dtype=bool)
    step = np.diff(st.leader_xy_m, axis=0)
    out = np.zeros((slots.shape[1], slots.shape[0]), dtype=bool)
    for f in range(slots.shape[1]):
        g = xy_m_to_grid_f(slots[:, f, :], ctx.grid.rows, ctx.setup.cell_m)
        out[f] = segment_clearances_cells(occ, g, g, reach_cells=need + 0.5) < need
        back = np.einsum("ij,ij->i", np.diff(slots[:, f, :], axis=0), step) <= 0.0
        out[f, :-1] |= back
        out[f, 1:] |= back
    return out


def _mark_conflicts(ctx: FleetContext, pos: NDArray[np.float64], share: NDArray[np.float64],
                    blocked: NDArray[np.bool_]) -> tuple[int, int]:  # fmt: skip
    """Mark stations whose legs graze land or bring two vessels too close.

    Returns
    -------
    conflicts, marked : int
        Legs in conflict, and stations newly marked.
    """
    need = LEG_CLEARANCE_SHARE * ctx.fleet.track_clearance_cells
    sep_m = ctx.setup.plan_sep_cells * ctx.setup.cell_m
    before = int(blocked.sum())
    conflicts = 0
    nf = pos.shape[0] - 1
    for f in range(nf):
        bad = _grazing(ctx, pos[f + 1], need)
        conflicts += int(bad.sum())
        blocked[f, :-1] |= bad
        blocked[f, 1:] |= bad
    for a in range(nf + 1):
        for b in range(a + 1, nf + 1):
            bad = _close_pairs(pos[a], pos[b], sep_m)
            if not bad.any():
                continue
            conflicts += int(bad.sum())
            # the later follower gives way, unless it is single file there already
            f = b - 1 if a == 0 or (share[b - 1, :-1][bad] > 0).any() else a - 1
            blocked[f, :-1] |= bad
            blocked[f, 1:] |= bad
    return conflicts, int(blocked.sum()) - before


def _anchors(ctx: FleetContext, slots: _F, blocked: NDArray[np.bool_], heading_rad: float) -> _F:
    """(F, 2) start positions: the slot, or where its point is blocked the paper's start cell.

    The paper's start cells (:func:`usvplan.plan.grid_fleet.end_cells`) are the
    free cells nearest the slots, clear of each other and of the leader's way out.
    """
    out: _F = np.array(slots[0], dtype=np.float64)
    if not blocked[:, 0].any():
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
    centres = cells_to_xy_m(cells, ctx.grid.rows, setup.cell_m)
    out[blocked[:, 0]] = centres[blocked[:, 0]]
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
        ok = np.ones(cand.shape, dtype=bool)
        for b in ahead:
            there = st.at(st.s_m - b)
            ok &= np.hypot(*(here - there[:, None, :]).transpose(2, 0, 1)) >= gap
        first = np.where(ok.any(axis=1), np.argmax(ok, axis=1), _WAKE_STEPS)
        out[f] = cand[np.arange(n), first]
        ahead.append(out[f])
    return out


def _positions(ctx: FleetContext, st: _Stations, slots: _F, blocked: NDArray[np.bool_],
               anchors: _F, behind: _F) -> tuple[_F, _F]:  # fmt: skip
    """(V, n, 2) positions of every vessel at every station, and (F, n) slot shares.

    Before the leader is ``b_f`` along its track, a follower's wake point runs
    straight from its start position to the leader's start.
    """
    blend_m = max(BLEND_SPACINGS * ctx.setup.spacing_m, 2.0 * ctx.setup.cell_m)
    nf = slots.shape[1]
    pos = np.zeros((nf + 1, st.s_m.shape[0], 2))
    pos[0] = st.leader_xy_m
    share = np.zeros((nf, st.s_m.shape[0]))
    for f in range(nf):
        share[f] = _blend(st.s_m, blocked[f], blend_m)
        wake = st.at(st.s_m - behind[f])
        early = st.s_m < behind[f]
        frac = (st.s_m[early] / behind[f][early])[:, None]
        wake[early] = anchors[f] + frac * (st.leader_xy_m[0] - anchors[f])
        pos[f + 1] = share[f][:, None] * slots[:, f, :] + (1.0 - share[f])[:, None] * wake
    return pos, share


def follower_stations(ctx: FleetContext, st: _Stations,
                      headings: NDArray[np.float64]) -> tuple[_F, _F, _F]:  # fmt: skip
    """Every vessel's position at the stations, the slots and the slot shares.

    Raises
    ------
    PlanningError
        When single file does not keep the clearance and separation either.
    """
    spacing = ctx.setup.spacing_m
    slots = st.leader_xy_m[:, None, :] + slot_offsets(ctx.formation, headings) * spacing
    blocked = _slot_blocked(ctx, st, slots)
    anchors = _anchors(ctx, slots, blocked, float(headings[0]))
    behind = _wake_behind(ctx, st)
    for _ in range(_MAX_ROUNDS):
        pos, share = _positions(ctx, st, slots, blocked, anchors, behind)
        conflicts, marked = _mark_conflicts(ctx, pos, share, blocked)
        if conflicts == 0:
            return pos, slots, share
        if marked == 0:
            break
    raise PlanningError(
        f"formation {ctx.formation.name!r}: even single file on the leader's track comes "
        "too near land or another vessel; try a smaller spacing or min separation"
    )


def plan_track_followers(ctx: FleetContext) -> FleetMotion:
    """The fleet as offsets of the leader's smoothed track, on a schedule at top speed.

    Raises
    ------
    PlanningError
        Single file on the leader's track does not keep the rules either.
    """
    setup = ctx.setup
    with ctx.clock.stage("smoothing"):
        route = leader_route(ctx.grid, ctx.leader_rc, ctx.fleet)
        step = STATION_CELLS * setup.cell_m
        if ctx.formation.followers:
            step = min(step, 0.25 * setup.spacing_m)
        st = _stations(route, step, _wake_distances(ctx))
    with ctx.clock.stage("followers"):
        headings = _headings(ctx, st)
        if ctx.formation.followers:
            pos, slots, share = follower_stations(ctx, st, headings)
        else:
            pos, slots = st.leader_xy_m[None], np.zeros((st.s_m.shape[0], 0, 2))
            share = np.zeros((0, st.s_m.shape[0]))
    with ctx.clock.stage("schedule"):
        t_s = schedule_stations(pos, ctx.speeds_mps, ctx.fleet.max_turn_rate_rad_s)
        timed = timed_tracks(ctx.names, pos, t_s, ctx.speeds_mps, tol_m=0.01 * setup.cell_m)
    gap = pos[1:].transpose(1, 0, 2) - slots  # (n, F, 2)
    err = np.hypot(gap[..., 0], gap[..., 1])
    nv = pos.shape[0]
    cells = np.stack([xy_m_to_cells(pos[v], ctx.grid.rows, setup.cell_m) for v in range(nv)],
                     axis=1)  # fmt: skip
    cells = np.clip(cells, 0, [ctx.grid.rows - 1, ctx.grid.cols - 1])
    raw_len = path_length_cells(ctx.leader_rc) * setup.cell_m
    resolved: dict[str, object] = {
        "followers": "track",
        "leader_route": route.level,
        "single_file_s": {
            ctx.names[f + 1]: stretches_over(t_s, share[f] <= 0.0)
            for f in range(nv - 1)
        },
    }
    return FleetMotion(
        timed=timed,
        cells_rc=cells,
        tick_times_s=t_s,
        headings_rad=headings,
        formation_error_m=err,
        turns=tuple(route.turns for _ in range(nv)),
        turns_raw=tuple(count_turns(ctx.leader_rc) for _ in range(nv)),
        length_raw_m=(raw_len, *(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p in pos[1:])),
        resolved=resolved,
    )
