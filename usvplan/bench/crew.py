"""What a crew sees of a fleet plan (issue 11's table), for the bundled and a winding chart.

Every case plans a triangle and, on the same grid, start, goal and seed, a
lone vessel (``--fleet single``), then measures

- arrival ÷ route: the fleet's arrival time over the shortest water route
  (Theta*, :func:`usvplan.bench.baselines.theta_star`) at the slowest top speed,
  and at the slowest planned speed (the speed the boats can hold, issue 19's
  margin: issue 20's budget of 1.15 is over this one);
- leader ÷ lone: the leader's track length over the lone vessel's;
- turning ratio: the leader's total heading change over the lone vessel's
  (``-`` where the lone vessel's route is straight), and both in degrees: on a
  nearly straight lone route the ratio has a tiny denominator; and the most a
  follower turns over the leader's turning;
- formation error mean and max over the spacing, the max outside the planned
  single-file stretches (their blends and the forming up at the start
  included, ``formation_error_max_off_single_file_m``; track followers only),
  the share of the voyage out of formation, the share out of formation where
  the water had room for the formation's width (issue 20,
  ``out_of_formation_share_with_room``: 0 is what a crew expects), the
  formation error's mean and max over the time the water had room
  (``formation_error_mean_with_room_m``, ``..._max_...``) and the single-file
  stretches (where: the leader's x range);
- the simulated violations (:func:`usvplan.plan.safety.simulate.simulate_fleet`),
  which must stay 0, and the planner's post-colony seconds.

The cases: the Wuhan chart of Table 6 at 10, 5 and 3 px a cell and its upper
arm, the Quick start's default chart (its default cell size, start and goal)
and the winding channel (:mod:`usvplan.bench.winding`). They are picklable
``(function, args)`` tasks run through one ``mapper`` (builtin :func:`map` by
default, so a Dask executor's ``map`` can be plugged in).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from usvplan.bench.baselines import theta_star
from usvplan.bench.narrows import NARROWS_CHARTS
from usvplan.bench.winding import winding_channel_grid
from usvplan.chart.bundled import DEFAULT_CHART, bundled_dir, default_grid
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import UsvplanError
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.plan.track.smooth import heading_change_rad
from usvplan.simboat.tracking import with_rover_tracking_error
from usvplan.types import Cell, FleetPlan, Grid

BUNDLED_CHART = "yangtze_wuhan.png"
"""The chart of Table 6, by name (another chart may become the default)."""
UPPER_ARM = (Cell(36, 1), Cell(152, 150))
"""The bundled 161x161 chart's route through the upper arm (it bends)."""


@dataclass(frozen=True, slots=True)
class CrewCase:
    """One problem: a chart by name, the ends (None: the chart's defaults), the settings."""

    chart: str
    """``"bundled:PX"`` (the Wuhan chart at PX pixels a cell, rate 5 %), ``"default"`` (the
    Quick start's chart, its default cell size) or ``"winding"``."""
    followers: str
    seed: int
    ends: tuple[Cell, Cell] | None = None
    spacing_m: float | None = None
    room_ratio: float | None = None
    """``FleetParams.formation_room_ratio`` (issue 20): None, the default (up to 1.05x the
    plain route); 1, the plain route (within 1.5 %)."""

    @property
    def label(self) -> str:
        """A short name for the table."""
        if self.room_ratio is not None:
            more = "plain route" if self.room_ratio == 1.0 else f"route up to {self.room_ratio:g}x"
            return f"{replace(self, room_ratio=None).label}, {more}"
        where = "" if self.ends is None else " upper arm"
        if self.chart in NARROWS_CHARTS:
            return NARROWS_CHARTS[self.chart][0]
        if self.chart == "winding":
            return f"winding channel{where}"
        if self.chart == "default":
            return f"default chart ({DEFAULT_CHART}){where}"
        return f"Wuhan {self.chart.split(':', 1)[1]} px{where}"


@dataclass(frozen=True, slots=True)
class CrewFigures:
    """The crew's figures of one case (None where the plan failed)."""

    case: CrewCase
    error: str | None = None
    arrival_ratio: float | None = None
    arrival_planned_ratio: float | None = None
    leader_ratio: float | None = None
    turning_ratio: float | None = None
    error_mean: float | None = None
    error_max: float | None = None
    error_max_off_single: float | None = None
    leader_turn_deg: float | None = None
    follower_turning: float | None = None
    lone_turn_deg: float | None = None
    out_share: float | None = None
    out_share_room: float | None = None
    error_mean_room: float | None = None
    error_max_room: float | None = None
    single_file: str = ""
    sim_violations: int = 0
    separation_ratio: float | None = None
    sim_separation_m: float | None = None
    post_colony_s: float | None = None


def chart_grid(chart: str) -> Grid:
    """The grid a case names."""
    if chart in NARROWS_CHARTS:
        return NARROWS_CHARTS[chart][1]()
    if chart == "winding":
        return winding_channel_grid()
    if chart == "default":
        return default_grid()
    px = int(chart.split(":", 1)[1])
    return ingest_chart(bundled_dir() / BUNDLED_CHART, cell_px=px, expansion_rate=0.05).grid


def _resolved(plan: FleetPlan) -> dict[str, Any]:
    """The plan's resolved settings and figures (``parameters["resolved"]``)."""
    got = plan.parameters.get("resolved", {})
    return got if isinstance(got, dict) else {}


def _planned_mps(plan: FleetPlan) -> float:
    """The slowest vessel's planned speed through the water (issue 19's margin), m/s."""
    got = _resolved(plan).get("planned_speed_mps")
    if isinstance(got, dict) and got:
        return float(min(got.values()))
    margin = float(_resolved(plan).get("speed_margin", 1.0))
    return margin * min(t.max_speed_mps for t in plan.tracks)


def _over(value: object, spacing_m: float) -> float | None:
    """``value`` (metres) over the spacing, or None."""
    return None if value is None else float(value) / spacing_m  # type: ignore[arg-type]


def _stretches(plan: FleetPlan) -> str:
    """Single-file stretches, as the leader's x range (metres) at their times.

    A stretch of one station (the room dipped there only) is a place: ``at x N m``.
    """
    got = _resolved(plan).get("single_file_s", {})
    lead = plan.tracks[0]
    t = np.array([w.t_s for w in lead.waypoints])
    x = np.array([w.xy.x_m for w in lead.waypoints])
    parts = []
    for name, spans in got.items() if isinstance(got, dict) else ():
        for t0, t1 in spans:
            x0, x1 = (f"{v:.0f}" for v in np.interp([t0, t1], t, x))
            parts.append(f"{name} at x {x0} m" if x0 == x1 else f"{name} x {x0}-{x1} m")
    return "; ".join(parts)


def crew_task(case: CrewCase) -> CrewFigures:
    """Plan, measure and simulate one case (a top-level function, so it pickles)."""
    grid = chart_grid(case.chart)
    start, goal = case.ends or (grid.default_start, grid.default_goal)
    assert start is not None and goal is not None
    aco = AcoParams()
    fleet = FleetParams(followers=case.followers, spacing_m=case.spacing_m,  # type: ignore[arg-type]
                        formation_room_ratio=case.room_ratio)  # fmt: skip
    tri = formation_by_name("triangle")
    if case.followers == "track":  # as usvplan plan: the sim-boat's tracking error (issue 19)
        fleet = with_rover_tracking_error(fleet, tri, grid.cell_size_m)
    try:
        plan = plan_fleet(grid, tri, start, goal, aco=aco, fleet=fleet, rng=case.seed)
        lone = plan_fleet(grid, formation_by_name("single"), start, goal, aco=aco, fleet=fleet,
                          rng=case.seed)  # fmt: skip
    except UsvplanError as exc:
        return CrewFigures(case, error=str(exc))
    route = theta_star(grid.occupancy, start, goal)
    slowest = min(t.max_speed_mps for t in plan.tracks)
    arrival = max(t.waypoints[-1].t_s for t in plan.tracks)
    route_s = None if route is None else route.length_cells * grid.cell_size_m / slowest
    planned = _planned_mps(plan)
    lone_turn = heading_change_rad(lone.tracks[0].track_xy_m)
    resolved = _resolved(plan)
    spacing = float(resolved["spacing_m"])
    m = plan.metrics
    off = resolved.get("formation_error_max_off_single_file_m")
    lead_turn = heading_change_rad(plan.tracks[0].track_xy_m)
    sim = simulate_fleet(grid, plan)
    post = sum(v for k, v in plan.stage_times_s.items() if k != "colony")
    return CrewFigures(
        case,
        arrival_ratio=None if not route_s else arrival / route_s,
        arrival_planned_ratio=None if not route_s else arrival * planned / (route_s * slowest),
        leader_ratio=plan.tracks[0].length_m / lone.tracks[0].length_m,
        turning_ratio=lead_turn / lone_turn if lone_turn > 1e-6 else None,
        leader_turn_deg=math.degrees(lead_turn),
        follower_turning=(
            max(heading_change_rad(t.track_xy_m) for t in plan.tracks[1:]) / lead_turn
            if lead_turn > 1e-6 and len(plan.tracks) > 1
            else None
        ),  # fmt: skip
        lone_turn_deg=math.degrees(lone_turn),
        error_mean=m.formation_error_mean_m / spacing,
        error_max=m.formation_error_max_m / spacing,
        error_max_off_single=None if off is None else float(off) / spacing,
        out_share=m.out_of_formation_share,
        out_share_room=resolved.get("out_of_formation_share_with_room"),
        error_mean_room=_over(resolved.get("formation_error_mean_with_room_m"), spacing),
        error_max_room=_over(resolved.get("formation_error_max_with_room_m"), spacing),
        single_file="; ".join(filter(None, [str(resolved.get("follower_strategy", "")),
                                            _stretches(plan)])),  # issue 20: which strategy
        sim_violations=len(sim.violations),
        separation_ratio=(
            None if m.min_separation_m is None or not resolved.get("min_separation_m")
            else m.min_separation_m / float(resolved["min_separation_m"])
        ),  # fmt: skip
        sim_separation_m=sim.min_separation_m,
        post_colony_s=post,
    )


Task = tuple[Callable[..., CrewFigures], tuple[Any, ...]]
"""A picklable ``(top-level function, args)`` pair."""


def crew_cases(seeds: Sequence[int]) -> list[Task]:
    """The cases of the crew table, both follower strategies, as ``(function, args)`` tasks."""
    cases = []
    for followers in ("track", "paper"):
        for seed in seeds:
            for px in (10, 5, 3):
                cases.append(CrewCase(f"bundled:{px}", followers, seed))
            cases.append(CrewCase("bundled:3", followers, seed, ends=UPPER_ARM))
            cases.append(CrewCase("default", followers, seed))
            cases.append(CrewCase("winding", followers, seed, spacing_m=20.0))
    return [(crew_task, (c,)) for c in cases]


def narrows_cases(seeds: Sequence[int]) -> list[Task]:
    """Issue 20's cases: sound, S-bend, delta and estuary (:mod:`usvplan.bench.narrows`).

    Both strategies, each chart at the triangle spacing it is drawn for; the track
    followers also on the plain route (``formation_room_ratio`` 1: what the
    default's room for the formation costs and buys), and so the winding channel
    of :func:`crew_cases`.
    """
    cases = [CrewCase(chart, followers, seed, spacing_m=NARROWS_CHARTS[chart][2], room_ratio=room)
             for followers, room in (("track", None), ("track", 1.0), ("paper", None))
             for chart in NARROWS_CHARTS for seed in seeds]  # fmt: skip
    cases += [CrewCase("winding", "track", seed, spacing_m=20.0, room_ratio=1.0)
              for seed in seeds]  # fmt: skip
    return [(crew_task, (c,)) for c in cases]


def _call(task: Task) -> CrewFigures:
    fn, args = task
    return fn(*args)


def run_crew(tasks: Iterable[Task], *,
             mapper: Callable[..., Iterable[CrewFigures]] = map) -> list[CrewFigures]:  # fmt: skip
    """Evaluate the tasks through ``mapper`` (builtin ``map``, or an executor's)."""
    return list(mapper(_call, list(tasks)))


def _med(values: Iterable[float | None]) -> str:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return f"{float(np.median(vals)):.3f}" if vals else "-"


def _min(values: Iterable[float | None]) -> str:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return f"{min(vals):.3f}" if vals else "-"


def _med_deg(figures: Sequence[CrewFigures]) -> str:
    """Median heading change of the leader and of the lone vessel, degrees."""
    lead = _med(f.leader_turn_deg for f in figures)
    lone = _med(f.lone_turn_deg for f in figures)
    return "-" if lead == "-" else f"{float(lead):.0f} / {float(lone):.0f}"


def crew_table(figures: Sequence[CrewFigures]) -> list[str]:
    """The crew table (medians over seeds), one row per problem and follower strategy."""
    lines = [
        "| problem | followers | planned | arrival ÷ route at top speed | "
        "arrival ÷ route at planned speed | leader ÷ lone | "
        "turning ratio | heading change leader / lone, deg | follower ÷ leader turning | "
        "formation error mean ÷ spacing | "
        "max ÷ spacing | max ÷ spacing off single file | share out of formation | "
        "out of formation where the water had room | "
        "error mean / max ÷ spacing where the water had room | "
        "sim violations | separation ÷ min | sim separation m | post-colony s | "
        "single file (first seed) |",
        "|" + "---|" * 20,
    ]
    keys: list[tuple[str, str]] = []
    for f in figures:
        if (f.case.label, f.case.followers) not in keys:
            keys.append((f.case.label, f.case.followers))
    for label, followers in keys:
        rows = [f for f in figures if (f.case.label, f.case.followers) == (label, followers)]
        ok = [f for f in rows if f.error is None]
        lines.append(
            f"| {label} | {followers} | {len(ok)}/{len(rows)} | "
            f"{_med(f.arrival_ratio for f in ok)} | {_med(f.arrival_planned_ratio for f in ok)} | "
            f"{_med(f.leader_ratio for f in ok)} | "
            f"{_med(f.turning_ratio for f in ok)} | {_med_deg(ok)} | "
            f"{_med(f.follower_turning for f in ok)} | "
            f"{_med(f.error_mean for f in ok)} | {_med(f.error_max for f in ok)} | "
            f"{_med(f.error_max_off_single for f in ok)} | {_med(f.out_share for f in ok)} | "
            f"{_med(f.out_share_room for f in ok)} | "
            f"{_med(f.error_mean_room for f in ok)} / {_med(f.error_max_room for f in ok)} | "
            f"{sum(f.sim_violations for f in ok)} | {_min(f.separation_ratio for f in ok)} | "
            f"{_min(f.sim_separation_m for f in ok)} | {_med(f.post_colony_s for f in ok)} | "
            f"{(ok[0].single_file or 'none') if ok else '-'} |"
        )
    fails = [f for f in figures if f.error is not None]
    lines += ["", *(f"- failed: {f.case.label} {f.case.followers} seed {f.case.seed}: {f.error}"
                    for f in fails)]  # fmt: skip
    return lines
