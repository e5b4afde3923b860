"""The paper's grid followers on the tick clock (``FleetParams.followers = "paper"``).

This is the fleet as the paper plans it on its grids, kept to reproduce Tables
4-6 (:mod:`usvplan.bench.fleet`):

1. The followers of the leader's cell path, tick by tick
   (:func:`usvplan.plan.fleet.followers.run_followers`: slot, wait, single file on the
   leader's trail, rejoin), their start and goal cells placed by :func:`followers_for`.
2. Every vessel's tick path pruned (TPOA, eq. 20) and smoothed (tangent arcs,
   eq. 21-25), keeping its waits, then timed on the common clock by
   :func:`usvplan.plan.fleet.timing.time_tracks`: tick ``k`` lasts
   ``budget_k * cell_size / cruise_speed`` (the leader's move length, one cell
   when it waits), so every tick move is within its vessel's top speed
   (followers move at most ``ratio`` times the leader's move); between kept
   waypoints a vessel runs at constant speed, and an arc is flown at constant
   speed between its tangent points.
3. Exact separation, clearance and speed checks of the timed tracks; where two
   vessels would come too close, a smoothed leg would graze an obstacle, or a
   smoothed run would need more than the top speed, the vessels involved fly
   the raw tick motion (which the follower stage checked exactly) over those
   ticks, widened a tick more each round, and the rest of each track is
   smoothed again, until every rule holds. This is done at each smoothing
   level (:data:`SMOOTH_LEVELS`) and the level giving the shortest fleet is
   kept among those that leave the fleet out of formation at most
   :data:`FORMATION_SLACK` more often than the raw tick motion. (Stepping the
   whole fleet back a level at the first conflict left the raw tick motion on
   28 of 34 Yangtze plans at 20 ants; the local fallback left it on none.)
4. Formation error: the distance of each follower from its ideal eq. 19 point
   (unrounded) next to the leader's timed position, at every tick.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usvplan.errors import ParameterError, PlanningError
from usvplan.frames import cells_to_xy_m
from usvplan.plan.colony.window import ColonyWindow, colony_window
from usvplan.plan.fleet.followers import FollowerRun, min_tick_separation, run_followers
from usvplan.plan.fleet.setup import FleetSetup
from usvplan.plan.fleet.stage import FleetContext, FleetMotion
from usvplan.plan.fleet.timing import TimedTrack, VesselMotion, time_tracks
from usvplan.plan.formation import formation_error_m, leader_headings, slot_offsets_rc
from usvplan.plan.moves import count_turns, path_length_cells
from usvplan.plan.params import FleetParams
from usvplan.plan.safety.checks import min_clearance_m, position_at
from usvplan.plan.track.clearance import MAX_CLEARANCE_CELLS, prune_with_clearance
from usvplan.plan.track.prune import timing_keep_mask
from usvplan.plan.track.smooth import SmoothedTrack, smooth_cells, smooth_track
from usvplan.types import Cell, Formation, Grid

LOG = logging.getLogger(__name__)

SMOOTH_LEVELS = 5
"""Smoothing levels tried for the fleet, most smoothing first (each with raw windows).

0. TPOA as the paper (eq. 20) + tangent arcs (eq. 21-25), waits kept;
1. clearance-keeping TPOA (:mod:`usvplan.plan.track.clearance`) + arcs, waits kept;
2. as 1, and every speed change kept as a waypoint;
3. as 2 without arcs;
4. the raw tick motion (what the follower stage checked exactly).
"""



def _place(
    occ: NDArray[np.bool_], labels: NDArray[np.int32], region: int, ideal: NDArray[np.int64],
    taken: list[tuple[int, int]], sep_cells: float, avoid: NDArray[np.int64],
) -> tuple[int, int] | None:  # fmt: skip
    """The free cell of ``region`` nearest to ``ideal`` and at least ``sep`` from ``taken``.

    Cells within ``max(sep, 1)`` of a cell of ``avoid`` (the leader's way out of
    its start, or into its goal) are not used. Ties go to the smaller row, then
    column. Searched in a window first, then in the whole region.
    """
    rows, cols = occ.shape
    r0, c0 = int(ideal[0]), int(ideal[1])
    taken_a = np.asarray(taken, dtype=np.float64).reshape(-1, 2)
    for radius in (8, max(rows, cols)):
        rl, rh = max(r0 - radius, 0), min(r0 + radius + 1, rows)
        cl, ch = max(c0 - radius, 0), min(c0 + radius + 1, cols)
        if rl >= rh or cl >= ch:
            continue
        rr, cc = np.nonzero(labels[rl:rh, cl:ch] == region)
        if rr.size == 0:
            continue
        cand = np.stack([rr + rl, cc + cl], axis=1)
        gap = cand[:, None, :].astype(np.float64) - taken_a[None, :, :]
        ok = (np.hypot(gap[..., 0], gap[..., 1]) >= max(sep_cells, 0.5) - 1e-9).all(axis=1)
        if avoid.shape[0]:
            gap = cand[:, None, :].astype(np.float64) - avoid[None, :, :].astype(np.float64)
            ok &= (np.hypot(gap[..., 0], gap[..., 1]) >= max(sep_cells, 1.0) - 1e-9).all(axis=1)
        cand = cand[ok]
        if cand.shape[0] == 0:
            continue
        d2 = (cand[:, 0] - r0) ** 2 + (cand[:, 1] - c0) ** 2
        order = np.lexsort((cand[:, 1], cand[:, 0], d2))
        best = cand[order[0]]
        if radius >= max(rows, cols) or d2[order[0]] <= radius**2:
            return int(best[0]), int(best[1])
    return None


def end_cells(occ: NDArray[np.bool_], labels: NDArray[np.int32], leader_cell: NDArray[np.int64],
          offsets: NDArray[np.int64], sep_cells: float,
          way: NDArray[np.int64]) -> NDArray[np.int64] | None:  # fmt: skip
    """Follower cells around ``leader_cell``: the slots, or the nearest free cells.

    The followers keep off ``way`` (the leader's next or last moves) when they
    can, so they do not stand in its way out of the start or into the goal.
    """
    region = int(labels[leader_cell[0], leader_cell[1]])
    for avoid in (way, np.zeros((0, 2), dtype=np.int64)):
        taken = [(int(leader_cell[0]), int(leader_cell[1]))]
        out = np.zeros((offsets.shape[0], 2), dtype=np.int64)
        for f in range(offsets.shape[0]):
            got = _place(occ, labels, region, leader_cell + offsets[f], taken, sep_cells, avoid)
            if got is None:
                break
            out[f] = got
            taken.append(got)
        else:
            return out
    return None


FOLLOWER_RIM_CELLS = 4
"""Cells round the leader's water's window (itself one cell beyond it): the follower box's
three cells of margin and one to spare."""


@dataclass(frozen=True)
class FollowerWindow:
    """The block of the chart the grid followers can use, and its obstacles.

    The leader's water (:func:`usvplan.plan.colony.window.colony_window`) grown by
    :data:`FOLLOWER_RIM_CELLS`: the followers stay in that water, look at most two
    cells round them for a move and three round them and their slot for the way to
    it, so on the block they move as on the whole chart; their trail field is the
    block's, not the chart's (issue 23).
    """

    window: ColonyWindow
    occupancy: NDArray[np.bool_]

    @staticmethod
    def of(grid: Grid, start: Cell, goal: Cell) -> FollowerWindow | None:
        """The block round the leader's water, or None when start and goal are apart."""
        occ = np.asarray(grid.occupancy, dtype=bool)
        win = colony_window(occ, (start.row, start.col), (goal.row, goal.col))
        if win is None:
            return None
        win = win.grown(FOLLOWER_RIM_CELLS, grid.rows, grid.cols)
        return FollowerWindow(win, win.crop(occ))


def followers_for(
    grid: Grid, formation: Formation, setup: FleetSetup, fleet: FleetParams,
    labels: NDArray[np.int32], leader_rc: NDArray[np.int64],
    block: FollowerWindow | None = None,
) -> tuple[FollowerRun, NDArray[np.float64]] | None:  # fmt: skip
    """The followers' tick run behind ``leader_rc`` and the headings, or None if impossible.

    With ``block`` the run is made on that block of the chart (the same run, moved).
    """
    occ = np.asarray(grid.occupancy, dtype=bool)
    headings = leader_headings(
        leader_rc, frame=fleet.frame, window=fleet.heading_window,
        chart_heading_rad=setup.chart_heading_rad,
    )  # fmt: skip
    slots = slot_offsets_rc(formation, headings, setup.spacing_cells)
    k = int(math.ceil(setup.plan_sep_cells)) + 3
    starts = end_cells(occ, labels, leader_rc[0], slots[0], setup.plan_sep_cells,
                       leader_rc[1 : k + 1])
    goals = end_cells(occ, labels, leader_rc[-1], slots[-1], setup.plan_sep_cells,
                  leader_rc[-k - 1 : -1])  # fmt: skip
    if starts is None or goals is None:
        return None
    if block is None:
        run = run_followers(
            occ, leader_rc, slots, starts, goals, speed_ratio=setup.ratios,
            min_separation_cells=setup.plan_sep_cells,
        )  # fmt: skip
        return run, headings
    corner = np.array([block.window.r0, block.window.c0], dtype=np.int64)
    run = run_followers(
        block.occupancy, leader_rc - corner, slots, starts - corner, goals - corner,
        speed_ratio=setup.ratios, min_separation_cells=setup.plan_sep_cells,
    )  # fmt: skip
    return replace(run, cells_rc=run.cells_rc + corner), headings


# --- timing and smoothing ----------------------------------------------------------------------


def _polyline_track(xy_m: NDArray[np.float64], arc_spacing_m: float) -> SmoothedTrack:
    """A polyline flown as it is (no arcs), in the form the clock takes."""
    n = xy_m.shape[0]
    steps = np.hypot(*np.diff(xy_m, axis=0).T) if n > 1 else np.zeros(0)
    return SmoothedTrack(
        track_xy_m=xy_m.copy(),
        input_xy_m=xy_m.copy(),
        input_param=np.arange(n, dtype=np.float64),
        source_index=np.arange(n, dtype=np.int64),
        arc_interior=np.zeros(n, dtype=bool),
        leg_radius_m=np.full(n, np.inf),
        corner_radius_m=np.full(n, np.nan),
        s_m=np.concatenate([[0.0], np.cumsum(steps)]),
        arc_spacing_m=arc_spacing_m,
    )


def _smooth_vessel(
    grid: Grid, name: str, cells: NDArray[np.int64], max_speed_mps: float, level: int,
    fleet: FleetParams, setup: FleetSetup,
) -> tuple[VesselMotion, int]:  # fmt: skip
    """The kept ticks and track of (a run of) a vessel's tick path at ``level``, and its turns."""
    occ = np.asarray(grid.occupancy, dtype=bool)
    spacing = fleet.arc_spacing_m if fleet.arc_spacing_m is not None else 0.5 * setup.cell_m
    if level >= SMOOTH_LEVELS - 1 or not fleet.smooth:
        xy = cells_to_xy_m(cells, grid.rows, setup.cell_m)
        kept = np.arange(cells.shape[0], dtype=np.int64)
        motion = VesselMotion(name, cells, kept, _polyline_track(xy, spacing), max_speed_mps)
        return motion, count_turns(cells)
    keep = timing_keep_mask(cells, speed_ratio_tol=None if level <= 1 else 1.01)
    band = min(1.05 * fleet.track_clearance_cells, MAX_CLEARANCE_CELLS)
    if level == 0:
        # Shortest in-sight pruning (never longer than Algorithm 2); a vessel on its own
        # may also be pulled taut, which moves its vertices off the tick cells, and
        # keeps the track clearance as it does (else the safety gate would fly it raw
        # round every corner it wraps).
        kept, smoothed = smooth_cells(
            occ, setup.cell_m, cells, must_keep=keep, lam=fleet.lam,
            arc_spacing_m=fleet.arc_spacing_m, pruning="shortest", tighten=setup.alone,
            clearance_cells=band if setup.alone else 0.0,
        )  # fmt: skip
    else:
        kept = prune_with_clearance(occ, cells, clearance_cells=band, must_keep=keep)
        pts = cells_to_xy_m(cells[kept], grid.rows, setup.cell_m)
        if level == 3:
            motion = VesselMotion(name, cells, kept, _polyline_track(pts, spacing), max_speed_mps)
            return motion, count_turns(pts)
        smoothed = smooth_track(
            occ, grid.rows, setup.cell_m, pts, lam=fleet.lam, arc_spacing_m=fleet.arc_spacing_m
        )
    return VesselMotion(name, cells, kept, smoothed, max_speed_mps), smoothed.turns


FORMATION_SLACK = 0.10
"""A smoothing level may leave the fleet out of formation at this share of the
ticks more than the raw tick motion does. Measured on the Yangtze chart (50
ants): levels 0 and 1 average catch-up steps over long legs and put up to 61% of
the ticks out of formation where the tick motion had 5%, for under 1% of
length; level 2 keeps speed changes and stays within a few points."""

_MAX_REPAIRS = 40  # rounds of local fallback before a level's whole tracks go raw


@dataclass(frozen=True, slots=True)
class _Built:
    """One vessel's track at a smoothing level with raw windows, as the repair sees it."""

    timed: TimedTrack
    turns: int
    pieces: tuple[tuple[int, int, int, int], ...]
    """Smoothed pieces: (first tick, last tick, first vertex, last vertex) in ``timed``."""
    too_fast: tuple[tuple[int, int], ...]
    """Pieces whose smoothing would exceed the top speed (flown raw here): tick ranges."""


def _raw_runs(raw: NDArray[np.bool_]) -> list[tuple[int, int, bool]]:
    """Maximal runs of tick steps, raw or smoothed: (first tick, last tick, raw)."""
    runs: list[tuple[int, int, bool]] = []
    if raw.shape[0] == 0:
        return [(0, 0, True)]
    edges = np.flatnonzero(np.diff(raw.astype(np.int8))) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [raw.shape[0]]])
    for k0, k1 in zip(starts, ends, strict=True):
        runs.append((int(k0), int(k1), bool(raw[k0])))
    return runs


def _build(
    grid: Grid, name: str, cells: NDArray[np.int64], speed: float, level: int,
    raw: NDArray[np.bool_], tick_t: NDArray[np.float64], fleet: FleetParams, setup: FleetSetup,
    cache: dict[tuple[int, int, int], tuple[VesselMotion, TimedTrack | None]],
) -> _Built:  # fmt: skip
    """The vessel's track: smoothing ``level`` on its tick steps outside ``raw``.

    ``raw[k]`` True flies tick step ``k -> k + 1`` as the tick motion (the
    straight move between cell centres, timed on the tick), which the follower
    stage checked exactly. Each run of smoothed steps is pruned, smoothed and
    timed on its own (:func:`usvplan.plan.fleet.timing.time_tracks` on the ticks'
    times), so the vessel is at its tick cell at the run's first and last tick.
    """
    centres = cells_to_xy_m(cells, grid.rows, setup.cell_m)
    xy_parts: list[NDArray[np.float64]] = [centres[:1]]
    t_parts: list[NDArray[np.float64]] = [tick_t[:1]]
    kept_parts: list[NDArray[np.float64]] = [centres[:1]]
    pieces: list[tuple[int, int, int, int]] = []
    too_fast: list[tuple[int, int]] = []
    count = 1
    for k0, k1, is_raw in _raw_runs(raw):
        timed = None
        if not is_raw:
            key = (level, k0, k1)
            if key not in cache:
                motion, _ = _smooth_vessel(grid, name, cells[k0 : k1 + 1], speed, level, fleet,
                                           setup)  # fmt: skip
                try:
                    sub = time_tracks([motion], tick_times_s=tick_t[k0 : k1 + 1] - tick_t[k0],
                                      constant_speed=setup.alone)  # fmt: skip
                    cache[key] = (motion, sub.tracks[0])
                except ParameterError as exc:
                    LOG.debug("smoothing level %d of %s, ticks %d-%d too fast: %s",
                              level, name, k0, k1, exc)  # fmt: skip
                    cache[key] = (motion, None)
            motion, timed = cache[key]
            if timed is None:
                too_fast.append((k0, k1))
        if timed is None:
            xy, t = centres[k0 + 1 : k1 + 1], tick_t[k0 + 1 : k1 + 1]
            kept = xy
        else:
            xy, t = timed.xy_m[1:], timed.t_s[1:] + tick_t[k0]
            kept = motion.smoothed.input_xy_m[1:]
            pieces.append((k0, k1, count - 1, count + xy.shape[0] - 1))
        xy_parts.append(xy)
        t_parts.append(t)
        kept_parts.append(kept)
        count += xy.shape[0]
    xy = np.concatenate(xy_parts)
    t = np.concatenate(t_parts)
    t[0] = 0.0
    length = np.hypot(*np.diff(xy, axis=0).T)
    duration = np.diff(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where((length > 1e-12) & (duration > 0), length / duration, 0.0)
    ticks = np.interp(t, tick_t, np.arange(tick_t.shape[0], dtype=np.float64))
    track = TimedTrack(name, xy, t, np.concatenate([[0.0], v]), ticks, tick_t, speed)
    return _Built(track, count_turns(np.concatenate(kept_parts)), tuple(pieces), tuple(too_fast))


def _grazing(obstacles: Grid, xy: NDArray[np.float64], need: float) -> list[tuple[int, int]]:
    """Vertex ranges ``(i, j)`` of polyline ``xy`` whose legs pass closer than ``need`` metres.

    Bisection with :func:`usvplan.plan.safety.checks.min_clearance_m`; each range
    found is a single leg.
    """
    out: list[tuple[int, int]] = []
    stack = [(0, xy.shape[0] - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i or min_clearance_m(obstacles, xy[i : j + 1]) >= need:
            continue
        if j - i == 1:
            out.append((i, j))
            continue
        mid = (i + j) // 2
        stack.extend([(i, mid), (mid, j)])
    return out


def _close_times(a: TimedTrack, b: TimedTrack, sep_m: float) -> NDArray[np.float64]:
    """(k, 2) time intervals (s) in which two vessels come closer than ``sep_m``.

    Between the union of both tracks' breakpoints both move linearly; the
    closest approach on each interval is taken in closed form (as
    :func:`usvplan.plan.safety.checks.separation_along`, which stays the exact gate).
    """
    times = np.unique(np.concatenate([a.t_s, b.t_s]))
    d = position_at(a, times) - position_at(b, times)
    if times.shape[0] == 1:
        return np.array([[times[0], times[0]]]) if np.hypot(*d[0]) < sep_m else np.zeros((0, 2))
    d0, w = d[:-1], np.diff(d, axis=0)
    ww = np.einsum("ij,ij->i", w, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.clip(np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0), 0.0, 1.0)
    closest = d0 + tau[:, None] * w
    bad = np.hypot(closest[:, 0], closest[:, 1]) < sep_m - 1e-9
    return np.stack([times[:-1][bad], times[1:][bad]], axis=1)


def _conflict_marks(
    built: list[_Built], obstacles: Grid, need_m: float, sep_m: float,
    steps_of: Callable[[float, float], tuple[int, int]], n: int,
) -> list[NDArray[np.bool_]]:  # fmt: skip
    """Per vessel, the tick steps to fly raw: too fast, grazing, or too near another vessel."""
    nv = len(built)
    marks = [np.zeros(n - 1, dtype=bool) for _ in range(nv)]
    for v, bv in enumerate(built):
        for k0, k1 in bv.too_fast:
            marks[v][k0:k1] = True
        for _k0, _k1, i0, i1 in bv.pieces:
            piece = bv.timed.xy_m[i0 : i1 + 1]
            for i, j in _grazing(obstacles, piece, need_m):
                s0, s1 = steps_of(bv.timed.t_s[i0 + i], bv.timed.t_s[i0 + j])
                marks[v][s0:s1] = True
    for va in range(nv):
        for vb in range(va + 1, nv):
            for t0, t1 in _close_times(built[va].timed, built[vb].timed, sep_m):
                s0, s1 = steps_of(float(t0), float(t1))
                marks[va][s0:s1] = True
                marks[vb][s0:s1] = True
    return marks


def _timed_tracks(
    grid: Grid, names: list[str], speeds: list[float], run: FollowerRun,
    tick_t: NDArray[np.float64], fleet: FleetParams, setup: FleetSetup,
    out_of_formation: Callable[[list[TimedTrack]], float],
) -> tuple[list[TimedTrack], list[int], list[int], list[float]]:  # fmt: skip
    """Smoothed, timed tracks that keep the separation, clearance and speed rules.

    For each smoothing level (:data:`SMOOTH_LEVELS`, one for the whole fleet,
    so the vessels stay in step) the tracks are smoothed and timed; wherever
    two vessels come too close, a smoothed leg grazes an obstacle or a
    smoothed run would be too fast, the vessels involved fly the raw tick
    motion over those ticks (widened by a tick more each round) and the rest
    is smoothed again, until every rule holds (at worst all raw, which the
    follower stage checked exactly). Of the levels whose share of ticks out
    of formation (``out_of_formation`` of the tracks) is at most
    :data:`FORMATION_SLACK` above the raw tick motion's, the one with the
    shortest fleet is kept.

    Returns
    -------
    tracks, levels, turns, raw_share
        Per vessel its timed track, smoothing level, turns and the share of
        its moving tick steps flown raw.
    """
    nv = len(names)
    n = run.cells_rc.shape[0]
    sep_m = setup.plan_sep_cells * setup.cell_m
    obstacles = replace(
        grid, land_fraction=np.asarray(grid.occupancy, dtype=np.float32), expansion_rate=1.0
    )
    need = fleet.track_clearance_cells * setup.cell_m
    tick_axis = np.arange(n, dtype=np.float64)
    moving = [
        np.any(np.diff(run.cells_rc[:, v, :], axis=0) != 0, axis=1) for v in range(nv)
    ]
    caches: list[dict[tuple[int, int, int], tuple[VesselMotion, TimedTrack | None]]] = [
        {} for _ in range(nv)
    ]

    def build(v: int, level: int, raw: NDArray[np.bool_]) -> _Built:
        return _build(grid, names[v], run.cells_rc[:, v, :], speeds[v], level, raw, tick_t,
                      fleet, setup, caches[v])  # fmt: skip

    def steps_of(t0: float, t1: float) -> tuple[int, int]:
        k0 = int(math.floor(float(np.interp(t0, tick_t, tick_axis)) + 1e-9))
        k1 = int(math.ceil(float(np.interp(t1, tick_t, tick_axis)) - 1e-9))
        return max(k0, 0), min(max(k1, k0 + 1), n - 1)

    def repaired(level: int) -> tuple[list[_Built], list[NDArray[np.bool_]]]:
        raw = [np.full(n - 1, level >= SMOOTH_LEVELS - 1) for _ in range(nv)]
        for rnd in range(_MAX_REPAIRS + 1):
            built = [build(v, level, raw[v]) for v in range(nv)]
            if rnd == _MAX_REPAIRS:
                break
            marks = _conflict_marks(built, obstacles, need, sep_m, steps_of, n)
            if not any(m.any() for m in marks):
                return built, raw
            grown = False
            for v in range(nv):
                if not marks[v].any():
                    continue
                wide = ndimage.binary_dilation(marks[v], iterations=rnd + 1)
                grown |= bool((wide & ~raw[v]).any())
                raw[v] |= wide
            if not grown:
                break  # nothing left to step back locally
        # the raw tick motion everywhere
        raw = [np.ones(n - 1, dtype=bool) for _ in range(nv)]
        return [build(v, level, raw[v]) for v in range(nv)], raw

    # the raw tick motion first: its out-of-formation share is the reference
    tried = []
    for level in ([SMOOTH_LEVELS - 1, *range(SMOOTH_LEVELS - 1)] if fleet.smooth
                  else [SMOOTH_LEVELS - 1]):  # fmt: skip
        built, raw = repaired(level)
        total = sum(float(np.hypot(*np.diff(b.timed.xy_m, axis=0).T).sum()) for b in built)
        out = out_of_formation([b.timed for b in built])
        LOG.debug("smoothing level %d: fleet length %.1f m, out of formation %.3f, raw steps %s",
                  level, total, out, [int(r.sum()) for r in raw])  # fmt: skip
        tried.append((total, level, out, built, raw))
    limit = tried[0][2] + FORMATION_SLACK
    total, level, _, built, raw = min(
        (c for c in tried if c[2] <= limit + 1e-12), key=lambda c: (c[0], -c[1])
    )
    share = [
        float((raw[v] & moving[v]).sum() / max(int(moving[v].sum()), 1)) for v in range(nv)
    ]
    return [b.timed for b in built], [level] * nv, [b.turns for b in built], share



def _position_at(t_s: NDArray[np.float64], xy: NDArray[np.float64],
                 t: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    x = np.interp(t, t_s, xy[:, 0])
    y = np.interp(t, t_s, xy[:, 1])
    return np.stack([x, y], axis=1)


def _tick_run(ctx: FleetContext) -> tuple[FollowerRun, NDArray[np.float64]]:
    """The followers' tick run behind the leader and the headings (none for one vessel)."""
    leader_rc, formation, setup = ctx.leader_rc, ctx.formation, ctx.setup
    if not formation.followers:
        run = run_followers(
            ctx.grid.occupancy, leader_rc, np.zeros((len(leader_rc), 0, 2), np.int64),
            np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64), speed_ratio=[],
            min_separation_cells=0.0,
        )  # fmt: skip
        return run, np.zeros(len(leader_rc))
    got = followers_for(ctx.grid, formation, setup, ctx.fleet, ctx.labels, leader_rc)
    if got is None:
        raise PlanningError(
            f"formation {formation.name!r} cannot be placed at the start or goal: no free "
            "cells for the followers in the leader's water region; use a smaller spacing"
        )
    run, headings = got
    if not run.ok:
        raise PlanningError(
            f"formation {formation.name!r} cannot follow the leader's path: {run.reason}; "
            "try a smaller spacing, a smaller min separation, or the column formation"
        )
    tick_sep = min_tick_separation(run)
    if tick_sep < setup.plan_sep_cells - 1e-9:
        raise PlanningError(
            f"internal: followers came {tick_sep * setup.cell_m:.3f} m apart, below the "
            f"minimum separation {setup.sep_cells * setup.cell_m:g} m"
        )
    return run, headings


def plan_grid_followers(ctx: FleetContext) -> FleetMotion:
    """The paper's fleet: grid followers tick by tick, smoothed, on the tick clock.

    Raises
    ------
    PlanningError
        The formation cannot be placed at the start or goal, or cannot follow.
    """
    setup, formation = ctx.setup, ctx.formation
    if ctx.grid.current_mps is not None and bool(np.any(ctx.grid.current_mps)):
        raise PlanningError("the paper's grid followers keep a still-water tick clock and do "
                            "not plan in a current; use the track followers (the default)")
    with ctx.clock.stage("followers"):
        run, headings = _tick_run(ctx)
    with ctx.clock.stage("schedule"):  # the tick clock: a tick lasts its move at the cruise speed
        tick_t = np.concatenate([[0.0],
                                 np.cumsum(run.budget_cells * setup.cell_m / setup.cruise_mps)])
    slot_headings = headings[run.leader_index]

    def errors(tracks: list[TimedTrack]) -> NDArray[np.float64]:
        """Each follower's distance from its ideal point at every tick (k, F), metres."""
        lead = _position_at(tracks[0].t_s, tracks[0].xy_m, tick_t)
        foll = np.stack([_position_at(tr.t_s, tr.xy_m, tick_t) for tr in tracks[1:]], axis=1)
        return formation_error_m(formation, lead, foll, slot_headings, setup.spacing_m)

    def out_of_formation(tracks: list[TimedTrack]) -> float:
        """Share of (tick, follower) pairs farther than the tolerance from the ideal point."""
        if len(tracks) < 2:
            return 0.0
        return float(np.mean(errors(tracks) > setup.tolerance_m))

    with ctx.clock.stage("smoothing"):
        timed, levels, turns, raw_share = _timed_tracks(
            ctx.grid, ctx.names, ctx.speeds_mps, run, tick_t, ctx.fleet, setup, out_of_formation
        )
    nv = len(ctx.names)
    err = errors(timed) if formation.followers else np.zeros((tick_t.shape[0], 0))
    cells = run.cells_rc
    return FleetMotion(
        timed=tuple(timed),
        cells_rc=cells,
        tick_times_s=tick_t,
        headings_rad=slot_headings,
        formation_error_m=err,
        turns=tuple(turns),
        turns_raw=tuple(count_turns(cells[:, v, :]) for v in range(nv)),
        length_raw_m=tuple(path_length_cells(cells[:, v, :]) * setup.cell_m for v in range(nv)),
        resolved={
            "followers": "paper",
            "smoothing_levels": dict(zip(ctx.names, levels, strict=True)),
            "raw_tick_share": dict(zip(ctx.names, raw_share, strict=True)),
        },
    )
