"""``plan_fleet``: the LF-ACO fleet pipeline, stage by stage (paper Algorithm 1, sections 3-5).

Each stage is a module with one job; this one runs them in order and times
them in a :class:`~usvplan.stages.StageClock` (``FleetPlan.stage_times_s``):

1. ``colony``: the endpoints validated and the settings resolved
   (:mod:`usvplan.plan.fleet.setup`), then LF-ACO
   (:func:`usvplan.plan.colony.lfaco.plan_leader`) with our ``follower_index`` hook:
   the paper's grid followers of every iteration's best leader
   (:func:`usvplan.plan.fleet.grid_fleet.followers_for`) give F_k (eq. 14), which
   enters the pheromone (eq. 12) when ``follower_feedback`` is on.
2. ``smoothing``, ``followers``, ``schedule``: the follower strategy named by
   ``FleetParams.followers`` (one interface, :mod:`usvplan.plan.fleet.stage`):
   ``track`` (default; :mod:`usvplan.plan.fleet.track_followers`, a time gap behind
   where rigid slots cannot hold, :mod:`usvplan.plan.fleet.time_gap`) or ``paper``
   (:mod:`usvplan.plan.fleet.grid_fleet`). Where track followers cannot hold even
   so, the candidates (single file the whole way, the paper's) are compared by the
   crew's figures (:func:`_choose`), never the paper's taken silently.
3. ``checks``: the exact safety gate and the plan's tracks and metrics
   (:mod:`usvplan.plan.fleet.checks`).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, replace

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError, PlanningError, SafetyError
from usvplan.plan.colony.lfaco import AcoResult, plan_leader
from usvplan.plan.current import fleet_water_speed_mps, water_of
from usvplan.plan.fleet.checks import clearance_m, formation_figures, gate, plan_tracks
from usvplan.plan.fleet.followers import follower_index_of
from usvplan.plan.fleet.grid_fleet import FollowerWindow, followers_for, plan_grid_followers
from usvplan.plan.fleet.ground_speed import Flow
from usvplan.plan.fleet.margins import with_tracking_clearance
from usvplan.plan.fleet.room import room_figures
from usvplan.plan.fleet.setup import FleetSetup, resolve_setup, validate_endpoints
from usvplan.plan.fleet.stage import FleetContext, FleetMotion, FollowerStage
from usvplan.plan.fleet.track_followers import plan_file_followers, plan_track_followers
from usvplan.plan.formation import formation_to_dict
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.stages import StageClock
from usvplan.types import Cell, FleetMetrics, FleetPlan, Formation, Grid, IterationRecord

__all__ = ["FOLLOWER_STAGES", "plan_fleet", "validate_endpoints"]

LOG = logging.getLogger(__name__)

FOLLOWER_STAGES: dict[str, FollowerStage] = {
    "track": plan_track_followers,
    "paper": plan_grid_followers,
}
"""The follower strategies by ``FleetParams.followers``."""


def plan_fleet(
    grid: Grid,
    formation: Formation,
    start: Cell,
    goal: Cell,
    *,
    aco: AcoParams,
    fleet: FleetParams,
    rng: np.random.Generator | int | None,
    on_iteration: Callable[[IterationRecord], None] | None = None,
) -> FleetPlan:
    """Plan a fleet in formation from the leader's start to its goal (LF-ACO).

    Parameters
    ----------
    grid : Grid
        The chart grid (occupancy, T^h cells, cell size, geo-reference).
    formation : Formation
        The fleet shape (``single`` has no followers).
    start, goal : Cell
        The leader's start and goal cells.
    aco : AcoParams
        Colony parameters (paper Table 2 by default); ``heuristic="auto"`` becomes
        geodesic for one vessel, index for a fleet (:meth:`AcoParams.heuristic_for`).
    fleet : FleetParams
        Formation, separation, smoothing and speed settings.
    rng : numpy.random.Generator or int or None
        Source of all randomness; the same inputs and seed give the same plan.
    on_iteration : callable, optional
        Called with every colony iteration's record.

    Returns
    -------
    FleetPlan
        One timed track per vessel (leader first), metrics and convergence;
        ``interrupted`` when Ctrl-C stopped the colony (the plan then uses the
        best leader path found so far).

    Raises
    ------
    PlanningError
        Start or goal off the grid, on land, or in different water regions
        (before the colony runs); no path found; the formation cannot be
        placed or cannot follow the leader.
    ParameterError
        Inconsistent fleet settings.
    SafetyError
        The timed tracks break a safety rule: land, separation, or a leg faster
        than its vessel's top speed (an internal fault: never exported).
    """
    t0 = time.perf_counter()
    if not isinstance(fleet, FleetParams):
        raise ParameterError(f"fleet must be FleetParams, got {type(fleet).__name__}")
    clock = StageClock()
    with clock.stage("colony"):
        labels = validate_endpoints(grid, start, goal)
        asked = fleet
        if fleet.followers == "track":  # issue 19; the paper's tick clock is slow (Tables 4-6)
            fleet = with_tracking_clearance(fleet, formation, float(grid.cell_size_m))
        setup = resolve_setup(grid, formation, start, goal, fleet)
        rng = np.random.default_rng(rng)
        aco = aco.for_vessels(formation.size)
        result = _colony(grid, formation, start, goal, aco, fleet, setup, labels, rng,
                         on_iteration)  # fmt: skip
    assert result.cells is not None
    leader_rc = np.asarray(result.cells.cells_rc, dtype=np.int64)
    ctx = FleetContext(grid, formation, fleet, setup, labels, leader_rc, clock)
    motion = _motion_plain_if_need_be(ctx)
    with clock.stage("checks"):
        safety = gate(grid, motion, setup)
        tracks = plan_tracks(grid, motion, ctx.names, ctx.speeds_mps)
        err_mean, err_max, out_share = formation_figures(motion, setup.tolerance_m)
        metrics = FleetMetrics(
            runtime_s=time.perf_counter() - t0,
            iterations=len(result.history),
            best_iteration=int(result.best_iteration or 0),
            arrival_rate=float(result.arrival_rate),
            min_separation_m=safety.min_separation_m,
            min_clearance_m=clearance_m(grid, safety.min_clearance_m, motion.timed),
            formation_error_mean_m=err_mean,
            formation_error_max_m=err_max,
            out_of_formation_share=out_share,
        )
    parameters: dict[str, object] = {
        "fleet": formation.name,
        "vessels": ctx.names,
        "formation": formation_to_dict(formation),
        "start_cell": [start.row, start.col],
        "goal_cell": [goal.row, goal.col],
        "aco": aco.as_dict(),
        "fleet_params": asdict(asked),
        "resolved": {**_resolved(setup, motion), **room_figures(ctx, motion),
                     "track_clearance_cells": fleet.track_clearance_cells,
                     "speed_margin": fleet.speed_margin},
    }
    return FleetPlan(
        formation=formation,
        tracks=tracks,
        metrics=metrics,
        convergence=result.history,
        parameters=parameters,
        seed=_seed_of(rng),
        interrupted=result.interrupted,
        stage_times_s=dict(clock.times_s),
    )


def _colony(
    grid: Grid, formation: Formation, start: Cell, goal: Cell, aco: AcoParams,
    fleet: FleetParams, setup: FleetSetup, labels: NDArray[np.int32], rng: np.random.Generator,
    on_iteration: Callable[[IterationRecord], None] | None,
) -> AcoResult:  # fmt: skip
    """LF-ACO for the leader, with the followers' F_k hook (eq. 12, 14) when asked."""
    hook = None
    if formation.followers and fleet.follower_feedback:
        block = FollowerWindow.of(grid, start, goal)  # the leader's water, not the chart

        def hook(leader_rc: NDArray[np.int64]) -> float | None:
            got = followers_for(grid, formation, setup, fleet, labels, leader_rc, block)
            if got is None or not got[0].ok:
                return None
            return follower_index_of(got[0])

    result = plan_leader(
        grid.occupancy, grid.coordination, start, goal, aco, rng=rng,
        follower_index=hook, on_iteration=on_iteration,
        water=water_of(grid, fleet_water_speed_mps(formation, fleet)),  # time-optimal (#19)
    )  # fmt: skip
    if result.cells is None:
        hint = "iterations" + ("" if aco.heuristic == "geodesic" else ", or --heuristic geodesic")
        raise PlanningError(
            f"no ant reached goal cell ({goal.row}, {goal.col}) from start cell "
            f"({start.row}, {start.col}) in {len(result.history)} iterations; try more ants or "
            f"{hint}"
        )
    return result


def _motion_plain_if_need_be(ctx: FleetContext) -> FleetMotion:
    """:func:`_motion`; where the default roomy route does not hold, on the plain one.

    The route that buys the formation room (issue 20, ``FleetParams.room_ratio``)
    may leave a strategy less water elsewhere: round a U-turn single file backed
    into the leader on it, and on a small random chart rigid slots on it flew
    closer than the separation. Where no strategy holds, or the motion on a
    route with more room than the plain one breaks a rule flown by unicycles,
    the plain route is planned (and kept if it breaks no more). A ratio the
    user gave is kept, failure and all.
    """
    auto = ctx.fleet.formation_room_ratio is None and ctx.fleet.room_ratio() is not None
    plain_ctx = replace(ctx, fleet=replace(ctx.fleet, formation_room_ratio=1.0))
    try:
        motion = _motion(ctx)
    except PlanningError as exc:
        if not auto:
            raise
        LOG.info("no follower strategy holds on the roomy route (%s); the plain route", exc)
        return _motion(plain_ctx)
    room = motion.resolved.get("leader_route_room")
    if not (auto and isinstance(room, dict) and room["room_share"] > room["room_share_plain"]):
        return motion
    broken = _simulated_violations(ctx, motion)
    if broken == 0:
        return motion
    LOG.info("the roomy route breaks %d rule(s) flown by unicycles; the plain route", broken)
    try:
        plain = _motion(plain_ctx)
    except PlanningError:
        return motion
    return plain if _simulated_violations(plain_ctx, plain) < broken else motion


def _motion(ctx: FleetContext) -> FleetMotion:
    """The follower strategy's motion; where track followers cannot hold, the best candidate.

    Track followers in rigid slots on one clock first; where they cannot keep
    the separation allowance, with the plan's unicycle's allowance (when the
    sim-boat's was used) and then the plain margin (issue 19); then each
    follower a time gap behind (:mod:`usvplan.plan.fleet.time_gap`), which must
    pass the gate and fly clean. Only where that fails too are the candidates
    compared (:func:`_choose`): the whole fleet single file a time gap behind
    and the paper's grid followers (not in a current), and the plan says so.
    """
    kind = ctx.fleet.followers
    if kind != "track":
        return FOLLOWER_STAGES[kind](ctx)
    try:
        return plan_track_followers(ctx, time_gap=False)
    except PlanningError as exc:
        allowance = ctx.setup.allowance
        fallback = None if allowance is None else allowance.fallback_m
        for to_m in (fallback, None):  # the unicycle's allowance, then the plain margin
            eased = ctx.setup.relaxed(ctx.fleet.separation_margin_cells, str(exc), to_m)
            if eased is None:
                continue
            LOG.info("track followers cannot keep the separation allowance (%s)", exc)
            try:
                return plan_track_followers(replace(ctx, setup=eased), time_gap=False)
            except PlanningError:
                pass
    try:
        motion = FOLLOWER_STAGES[kind](ctx)  # a time gap behind where rigid slots fail
        gate(ctx.grid, motion, ctx.setup)
    except (PlanningError, SafetyError) as err:
        return _choose(ctx, err)
    flown = _simulated_violations(ctx, motion)
    if flown == 0:
        return motion
    failed = SafetyError(f"followers a time gap behind break {flown} rule(s) flown by unicycles")
    return _choose(ctx, failed, {"time gap": motion})


CANDIDATES: dict[str, FollowerStage] = {
    "single file": plan_file_followers,
    "paper": plan_grid_followers,
}
"""The strategies tried, in order, where track followers cannot hold."""


def _simulated_violations(ctx: FleetContext, motion: FleetMotion) -> int:
    """How many rules a candidate breaks flown by unicycles (:func:`simulate_fleet`).

    Waits and stops on tiny cells can be sharper than a unicycle tracks.
    """
    tracks = plan_tracks(ctx.grid, motion, ctx.names, ctx.speeds_mps)
    metrics = FleetMetrics(0.0, 0, 0, 0.0, None, 0.0, 0.0, 0.0, 0.0)
    resolved = {"spacing_m": ctx.setup.spacing_m,
                "min_separation_m": ctx.setup.sep_cells * ctx.setup.cell_m,
                "heading_rad": [float(h) for h in motion.headings_rad]}  # fmt: skip
    plan = FleetPlan(ctx.formation, tracks, metrics, (), {"resolved": resolved}, 0)
    return len(simulate_fleet(ctx.grid, plan).violations)


def _choose(ctx: FleetContext, failed: PlanningError | SafetyError,
            tried: dict[str, FleetMotion] | None = None) -> FleetMotion:  # fmt: skip
    """The candidate with the crew's best figures.

    First those that fly without a simulated violation, then the first to
    arrive, then the larger least separation, then clearance. ``tried`` are
    motions already planned (the time gap's), compared with the others.
    """
    figures: dict[str, dict[str, object]] = {}
    best: tuple[tuple[float, float, float, float], str, FleetMotion] | None = None
    stages: dict[str, FollowerStage] = {
        **{k: (lambda _, m=m: m) for k, m in (tried or {}).items()}, **CANDIDATES}
    if Flow.of_grid(ctx.grid) is not None:  # no paper fleet in a current
        stages.pop("paper")
    for name, stage in stages.items():
        try:
            motion = stage(ctx)
            safety = gate(ctx.grid, motion, ctx.setup)
        except (PlanningError, SafetyError) as exc:
            figures[name] = {"failed": str(exc)}
            continue
        arrival = max(float(t.t_s[-1]) for t in motion.timed)
        sep = safety.min_separation_m if safety.min_separation_m is not None else math.inf
        clear = clearance_m(ctx.grid, safety.min_clearance_m, motion.timed)
        flown = _simulated_violations(ctx, motion)
        figures[name] = {"arrival_s": arrival, "min_separation_m": sep, "min_clearance_m": clear,
                         "simulated_violations": flown}  # fmt: skip
        key = (float(flown > 0), arrival, -sep, -clear)
        if best is None or key < best[0]:
            best = (key, name, motion)
    if best is None:
        raise PlanningError(f"{failed}; and no other follower strategy holds: "
                            + "; ".join(f"{k}: {v['failed']}" for k, v in figures.items()))
    _, name, motion = best
    LOG.warning("track followers cannot hold (%s); using %s followers, the first to arrive of %s",
                failed, name, ", ".join(figures))  # fmt: skip
    resolved = {**motion.resolved, "follower_strategy": name,
                "track_followers_failed": str(failed), "strategy_candidates": figures}
    return replace(motion, resolved=resolved)


def _resolved(setup: FleetSetup, motion: FleetMotion) -> dict[str, object]:
    """The resolved settings and the strategy's own figures, for ``parameters["resolved"]``."""
    return {
        "spacing_m": setup.spacing_m,
        "spacing_cells": setup.spacing_cells,
        "min_separation_m": setup.sep_cells * setup.cell_m,
        "planned_separation_m": setup.plan_sep_cells * setup.cell_m,
        "cruise_speed_mps": setup.cruise_mps,
        "chart_heading_rad": setup.chart_heading_rad,
        "formation_tolerance_m": setup.tolerance_m,
        **motion.resolved,
        "heading_rad": [float(h) for h in motion.headings_rad],
    }


def _seed_of(rng: np.random.Generator) -> int:
    """The seed recorded in the plan: the generator's initial entropy when it has one."""
    seq = getattr(rng.bit_generator, "seed_seq", None)
    entropy = getattr(seq, "entropy", None)
    return int(entropy) if isinstance(entropy, int) and entropy < 2**63 else 0
