"""The fleet benchmark: the paper's Tables 4-6 reproduced, F_k on vs off, kinematic checks.

:func:`run_fleet_bench` plans a three-vessel triangle (the paper's 6.2 fleet) over
several seeds on

- Table 4: the four 20x20 formation maps (open; an obstacle on the line; obstacles on
  the followers' paths; a narrow passage), fixed chart-frame offsets as the paper's
  grid planning;
- Table 5: the 10x10 map with Table 2's parameters and with U = 15, b = 5;
- Table 6: the bundled Yangtze-style chart at 10, 5 and 3 px a cell (48x48, 97x97,
  161x161) and expansion rates 20 % and 5 %, plus 1 px a cell (483x483), which the
  paper could not solve; heading-relative formation;
- F_k on vs off (eq. 12, 14) on the same problems: formation error and the fleet's
  total length;

and simulates every plan (:func:`usvplan.plan.safety.simulate.simulate_fleet`), counting
groundings and separation breaches. It returns a Markdown report with the paper's
figures beside ours. Times are wall-clock seconds of :func:`plan_fleet` after a
JIT warm-up, on the machine that runs it.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from usvplan.bench.crew import (
    BUNDLED_CHART,
    UPPER_ARM,
    CrewFigures,
    crew_cases,
    crew_table,
    narrows_cases,
    run_crew,
)
from usvplan.chart.bundled import DEFAULT_CHART, bundled_dir, bundled_map_path
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import PlanningError
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.types import Cell, Formation, Grid

TABLE4_MAPS = (
    "formation_1_open",
    "formation_2_obstacle",
    "formation_3_follower_obstacles",
    "formation_4_narrow",
)
# paper Table 4: (leader raw, leader optimised, follower1 raw, opt, follower2 raw, opt,
#                 turns in formation, iteration, runtime s)
PAPER_TABLE4: dict[str, tuple[float, ...]] = {
    "formation_1_open": (25.4558, 25.4558, 25.4558, 25.4558, 25.4558, 25.4558, 0, 1, 11.6934),
    "formation_2_obstacle": (26.0416, 25.9341, 26.0416, 25.9341, 26.0416, 25.9341, 2, 4, 15.6042),
    "formation_3_follower_obstacles": (
        28.9690, 28.4417, 28.9706, 28.4443, 28.9706, 28.4443, 7, 6, 18.032
    ),
    "formation_4_narrow": (27.7960, 27.4256, 27.7990, 27.5393, 27.7990, 27.4286, 4, 10, 14.9257),
}
# paper Table 5: (leader raw, opt, f1 raw, opt, f2 raw, opt, turns, runtime s)
PAPER_TABLE5: dict[str, tuple[float, ...]] = {
    "defaults": (11.8980, 11.7663, 11.7214, 11.6450, 11.8995, 11.7678, 3, 7.0497),
    "U=15, b=5": (16.0000, 15.7961, 16.0000, 15.7961, 16.0000, 15.7961, 1, 24.5374),
}
# paper Table 6: (cell px, rate) -> (leader length, f1, f2, turns, runtime s, grid)
PAPER_TABLE6: dict[tuple[int, float], tuple[float, float, float, int, float, str] | None] = {
    (10, 0.20): (63.8894, 63.8595, 63.8268, 18, 6.1803, "48x48"),
    (10, 0.05): (66.9142, 66.8997, 66.3180, 12, 5.7537, "48x48"),
    (5, 0.05): (136.3940, 135.8450, 135.4780, 24, 14.7877, "97x97"),
    (3, 0.05): (225.1826, 226.9694, 226.6619, 19, 34.9412, "161x161"),
    (1, 0.05): None,
}


PAPER_FLEET = partial(FleetParams, followers="paper")
"""Tables 4-6 and F_k on/off are the paper's grid followers on the tick clock."""


@dataclass(frozen=True, slots=True)
class FleetRun:
    """One plan of the benchmark and its simulation.

    Lengths are in cell units (the paper's), times in seconds, errors in metres.
    """

    problem: str
    seed: int
    ok: bool
    error: str | None
    runtime_s: float
    best_iteration: int
    length_raw_cells: tuple[float, ...]
    length_cells: tuple[float, ...]
    turns_raw: tuple[int, ...]
    turns: tuple[int, ...]
    formation_error_mean_m: float
    formation_error_max_m: float
    out_of_formation_share: float
    min_separation_m: float | None
    min_clearance_m: float
    sim_violations: int
    sim_min_separation_m: float | None
    sim_min_clearance_m: float
    cell_size_m: float

    @property
    def fleet_length_cells(self) -> float:
        """Summed smoothed length of all vessels, cells."""
        return float(sum(self.length_cells))


def run_problem(
    problem: str, grid: Grid, formation: Formation, start: Cell, goal: Cell, *,
    aco: AcoParams, fleet: FleetParams, seeds: Sequence[int], simulate: bool = True,
) -> list[FleetRun]:  # fmt: skip
    """Plan (and simulate) one problem for every seed."""
    out = []
    cell = grid.cell_size_m
    for seed in seeds:
        try:
            t0 = time.perf_counter()
            plan = plan_fleet(grid, formation, start, goal, aco=aco, fleet=fleet,
                              rng=np.random.default_rng(seed))  # fmt: skip
            wall = time.perf_counter() - t0
        except PlanningError as exc:
            out.append(FleetRun(problem, seed, False, str(exc), 0.0, 0, (), (), (), (), 0.0, 0.0,
                                0.0, None, 0.0, 0, None, 0.0, cell))  # fmt: skip
            continue
        sim = simulate_fleet(grid, plan) if simulate else None
        m = plan.metrics
        out.append(
            FleetRun(
                problem=problem, seed=seed, ok=True, error=None, runtime_s=wall,
                best_iteration=m.best_iteration,
                length_raw_cells=tuple(t.length_raw_m / cell for t in plan.tracks),
                length_cells=tuple(t.length_m / cell for t in plan.tracks),
                turns_raw=tuple(t.turns_raw for t in plan.tracks),
                turns=tuple(t.turns for t in plan.tracks),
                formation_error_mean_m=m.formation_error_mean_m,
                formation_error_max_m=m.formation_error_max_m,
                out_of_formation_share=m.out_of_formation_share,
                min_separation_m=m.min_separation_m, min_clearance_m=m.min_clearance_m,
                sim_violations=0 if sim is None else len(sim.violations),
                sim_min_separation_m=None if sim is None else sim.min_separation_m,
                sim_min_clearance_m=float("nan") if sim is None else sim.min_clearance_m,
                cell_size_m=cell,
            )  # fmt: skip
        )
    return out


def _med(values: Sequence[float]) -> float:
    vals = [v for v in values if v is not None]
    return float(statistics.median(vals)) if vals else float("nan")


def _f(value: float | None, digits: int = 2) -> str:
    if value is None or value != value:  # None or nan
        return "-"
    return f"{value:.{digits}f}"


def _ok(runs: list[FleetRun]) -> list[FleetRun]:
    return [r for r in runs if r.ok]


def _vessel_cols(runs: list[FleetRun], v: int) -> tuple[str, str, str]:
    ok = _ok(runs)
    return (
        _f(_med([r.length_raw_cells[v] for r in ok]), 4),
        _f(_med([r.length_cells[v] for r in ok]), 4),
        _f(_med([r.turns_raw[v] for r in ok]), 0),
    )


def _safety_line(all_runs: list[FleetRun]) -> str:
    ok = _ok(all_runs)
    bad = sum(r.sim_violations for r in ok)
    failed = len(all_runs) - len(ok)
    seps = [r.sim_min_separation_m for r in ok if r.sim_min_separation_m is not None]
    return (
        f"{len(all_runs)} plans, {failed} failed to plan, {bad} simulated violations "
        f"(groundings or separation breaches); smallest simulated separation "
        f"{_f(min(seps) if seps else None)} m."
    )


def _ends_of(grid: Grid) -> tuple[Cell, Cell]:
    if grid.default_start is None or grid.default_goal is None:
        raise PlanningError(f"{grid.source_name} has no default start and goal")
    return grid.default_start, grid.default_goal


def _chart(px: int, rate: float) -> Grid:
    # Table 6's chart by name (the default chart may become another one)
    return ingest_chart(bundled_dir() / BUNDLED_CHART, cell_px=px, expansion_rate=rate).grid


def _crew_section(n_seeds: int, mapper: Callable[..., Iterable[CrewFigures]]) -> list[str]:
    """Issue 11's table: what a crew sees, track followers (default) against the paper's."""
    seeds = list(range(n_seeds))
    figures = run_crew(crew_cases(seeds) + narrows_cases(seeds), mapper=mapper)
    return [
        "### What a crew sees: arrival, smoothness, formation (issue 11)",
        "",
        "A triangle (default spacing; 20 m on the winding channel, a synthetic 100x180 grid "
        "of 10 m cells with three bends, two islands and a 5-cell narrows, "
        "`usvplan.bench.winding`) and, on the same grid, start, goal and seed, a lone "
        f"vessel. Wuhan: `{BUNDLED_CHART}` (Table 6's chart) by name at 5 % expansion; "
        f"default chart: `{DEFAULT_CHART}`, the Quick start's, at its default cell size, "
        "start and goal. Arrival ÷ route: the fleet's arrival over Theta*'s length at the "
        "slowest top speed, and at the slowest planned speed (issue 19's margin, 0.9 of top "
        "speed; issue 20's budget of 1.15 is over this one). Leader ÷ lone: track lengths. "
        "Turning ratio: total heading change of the leader over the lone vessel's (`-`: the "
        "lone route is straight), "
        "and both in degrees beside it (a nearly straight lone route makes the ratio's "
        "denominator tiny); follower ÷ leader turning: the most a follower turns over the "
        "leader's turning. Formation error at every tick over the spacing: mean, max, and "
        "max outside the planned single-file stretches (a follower within a quarter of "
        "its sideways offset of the leader's track, its fall-in and fall-out, "
        "and the forming up from a start cell where the slot is over the bank; track "
        "followers only). Share of the voyage's time farther than the tolerance from the "
        "slot; out of formation, and the error's mean / max, where the water had room for "
        "the formation (issue 20; see the narrows below). Single "
        "file: the stretches each follower sails on the leader's wake (first seed, the "
        "leader's x range). Separation ÷ min: the plan's least distance between two "
        "vessels over its minimum separation; sim separation: the simulated boats' least "
        "distance, metres (both the least over the seeds). Post-colony s: the planner's "
        "wall time after the colony. "
        f"Medians over {n_seeds} seed(s).",
        "",
        *crew_table(figures),
        "",
    ]


def run_fleet_bench(
    *,
    seeds: int = 10,
    quick: bool = False,
    aco: AcoParams | None = None,
    large: bool = True,
    progress: Callable[[str], None] | None = None,
    mapper: Callable[..., Iterable[CrewFigures]] = map,
    crew_seeds: int | None = None,
) -> str:
    """Run the fleet benchmark and return its Markdown report.

    Parameters
    ----------
    seeds : int
        Seeds per problem (medians are reported).
    quick : bool
        At most 3 seeds, and the 483x483 chart with one seed.
    aco : AcoParams, optional
        Colony parameters (default paper Table 2).
    large : bool
        Include the 483x483 chart (1 px a cell).
    progress : callable, optional
        Called with a line of text after each problem.
    mapper : callable
        Runs the crew table's tasks (:mod:`usvplan.bench.crew`): builtin ``map``
        by default, or an executor's ``map``.
    crew_seeds : int, optional
        Seeds of the crew table (at most ``seeds``; default: ``seeds``).
    """
    aco = AcoParams() if aco is None else aco
    n_seeds = min(seeds, 3) if quick else seeds
    seed_list = list(range(n_seeds))
    say = progress or (lambda _line: None)
    tri = formation_by_name("triangle")
    everything: list[FleetRun] = []

    # JIT warm-up (compiled kernels load from numba's cache once per process)
    warm = ingest_chart(bundled_map_path("formation_4_narrow")).grid
    run_problem("warm-up", warm, tri, *_ends_of(warm), aco=aco, fleet=PAPER_FLEET(),
                seeds=[0])  # fmt: skip

    lines = [
        "## Fleet formation planning (paper 6.2-6.5)",
        "",
        "Three vessels in the paper's triangle (followers behind on both sides, l_d = 1 cell), "
        f"paper Table 2 parameters unless stated, medians over {n_seeds} seed(s); lengths in "
        "cells (the paper's unit), times are wall-clock seconds of `plan_fleet` on this "
        "machine after the JIT warm-up (paper: Core i5 2.3 GHz, MATLAB). Every plan is also "
        "flown as unicycles (1.2 m/s, 1.5 rad/s, 0.01 s steps) and checked for groundings "
        "and separation breaches.",
        "",
    ]

    # --- Table 4
    lines += [
        "### Table 4: formation maps (20x20, chart-frame offsets as the paper's grid planning)",
        "",
        "| map | vessel | raw length | smoothed | turns raw | paper raw | paper optimised |",
        "|---|---|---|---|---|---|---|",
    ]
    t4_rows: list[str] = []
    fk_problems: list[tuple[str, Grid, Cell, Cell, FleetParams]] = []
    for name in TABLE4_MAPS:
        g = ingest_chart(bundled_map_path(name)).grid
        fleet = PAPER_FLEET(frame="chart")
        runs = run_problem(name, g, tri, *_ends_of(g), aco=aco, fleet=fleet, seeds=seed_list)
        everything += runs
        fk_problems.append((name, g, *_ends_of(g), fleet))
        paper = PAPER_TABLE4[name]
        for v, vessel in enumerate(("leader", "follower1", "follower2")):
            raw, smooth, turns = _vessel_cols(runs, v)
            lines.append(f"| {name} | {vessel} | {raw} | {smooth} | {turns} | "
                         f"{paper[2 * v]:.4f} | {paper[2 * v + 1]:.4f} |")  # fmt: skip
        ok = _ok(runs)
        t4_rows.append(
            f"| {name} | {len(ok)}/{len(runs)} | {_f(_med([r.best_iteration for r in ok]), 0)} "
            f"| {_f(_med([r.runtime_s for r in ok]), 3)} | {paper[7]} | {paper[8]} | "
            f"{_f(_med([r.formation_error_mean_m for r in ok]))} | "
            f"{_f(_med([r.out_of_formation_share for r in ok]))} | "
            f"{sum(r.sim_violations for r in ok)} |"
        )
        say(f"table 4 {name}: {len(ok)}/{len(runs)} planned")
    lines += [
        "",
        "| map | planned | best iteration | time s | paper iteration | paper time s | "
        "formation error mean m | share out of formation | sim violations |",
        "|---|---|---|---|---|---|---|---|---|",
        *t4_rows,
        "",
    ]

    # --- Table 5
    g10 = ingest_chart(bundled_map_path("paper_10x10")).grid
    lines += [
        "### Table 5: the 10x10 map, Table 2 defaults vs U = 15, b = 5",
        "",
        "| parameters | vessel | raw length | smoothed | turns raw | time s | paper raw | "
        "paper optimised | paper turns | paper time s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, params in (("defaults", aco),
                          ("U=15, b=5", replace(aco, straight_bonus=15.0, weight_turns=5.0))):
        runs = run_problem(f"10x10 {label}", g10, tri, *_ends_of(g10), aco=params,
                           fleet=PAPER_FLEET(frame="chart"), seeds=seed_list)
        everything += runs
        paper = PAPER_TABLE5[label]
        t5 = _f(_med([r.runtime_s for r in _ok(runs)]), 3)
        for v, vessel in enumerate(("leader", "follower1", "follower2")):
            raw, smooth, turns = _vessel_cols(runs, v)
            lines.append(
                f"| {label} | {vessel} | {raw} | {smooth} | {turns} | {t5 if v == 0 else ''} "
                f"| {paper[2 * v]:.4f} | {paper[2 * v + 1]:.4f} | "
                f"{paper[6] if v == 0 else ''} | {paper[7] if v == 0 else ''} |"
            )
        say(f"table 5 {label}: {len(_ok(runs))}/{len(runs)} planned")
    fk_problems.append(("paper_10x10", g10, *_ends_of(g10), PAPER_FLEET(frame="chart")))
    lines.append("")

    # --- Table 6
    lines += [
        "### Table 6: the default chart at several granularities (heading-relative formation)",
        "",
        "| px a cell | rate | grid | leader length | follower1 | follower2 | leader turns | "
        "time s (median / max) | arrival | formation error mean m | paper leader | paper f1 | "
        "paper f2 | paper turns | paper time s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    timing: dict[str, tuple[float, float]] = {}
    for (px, rate), paper6 in PAPER_TABLE6.items():
        if px == 1 and not large:
            continue
        g = _chart(px, rate)
        these = [0] if (px == 1 and quick) else seed_list
        fleet = PAPER_FLEET()
        runs = run_problem(f"chart {px}px {rate:.0%}", g, tri, *_ends_of(g), aco=aco,
                           fleet=fleet, seeds=these)  # fmt: skip
        everything += runs
        if px == 3 and rate == 0.05:
            fk_problems.append((f"chart 3px {rate:.0%}", g, *_ends_of(g), fleet))
            fk_problems.append((f"chart 3px {rate:.0%} upper arm, track followers", g,
                                *UPPER_ARM, FleetParams()))  # fmt: skip
        ok = _ok(runs)
        secs = [r.runtime_s for r in ok]
        timing[f"{g.rows}x{g.cols}"] = (_med(secs), max(secs) if secs else float("nan"))
        lengths = [_f(_med([r.length_raw_cells[v] for r in ok]), 2) for v in range(3)]
        turns = _f(_med([r.turns_raw[0] for r in ok]), 0)
        if paper6 is None:
            pcols = "no result (paper 6.4) | - | - | - | -"
        else:
            pcols = f"{paper6[0]} | {paper6[1]} | {paper6[2]} | {paper6[3]} | {paper6[4]}"
        lines.append(
            f"| {px} | {rate:.0%} | {g.rows}x{g.cols} | {lengths[0]} | {lengths[1]} | "
            f"{lengths[2]} | {turns} | {_f(_med(secs), 2)} / {_f(max(secs) if secs else None)} "
            f"| {len(ok)}/{len(runs)} | {_f(_med([r.formation_error_mean_m for r in ok]))} "
            f"| {pcols} |"
        )
        say(f"table 6 {px}px {rate:.0%} ({g.rows}x{g.cols}): {len(ok)}/{len(runs)} planned")
    lines.append("")
    if timing:
        lines += ["Targets: a 3-vessel triangle on 161x161 <= 2 s and on 483x483 <= 10 s "
                  "(paper: 34.9 s at 161x161, none at 483x483). Measured (median / max): "
                  + ", ".join(f"{k}: {v[0]:.2f} s / {v[1]:.2f} s" for k, v in timing.items())
                  + ".", ""]  # fmt: skip

    # --- F_k on vs off
    lines += [
        "### F_k feedback on vs off (eq. 12, 14)",
        "",
        "The followers of every iteration's best leader are generated and Q/F_k is added to "
        "the leader's pheromone (on), or not (off). Medians over the seeds.",
        "",
        "| problem | F_k | fleet total length (cells) | formation error mean m | "
        "formation error max m | share out of formation |",
        "|---|---|---|---|---|---|",
    ]
    for name, g, s, e, fleet in fk_problems:
        for on in (True, False):
            runs = run_problem(f"{name} F_k {'on' if on else 'off'}", g, tri, s, e, aco=aco,
                               fleet=replace(fleet, follower_feedback=on), seeds=seed_list)
            everything += runs
            ok = _ok(runs)
            lines.append(
                f"| {name} | {'on' if on else 'off'} | "
                f"{_f(_med([r.fleet_length_cells for r in ok]), 2)} | "
                f"{_f(_med([r.formation_error_mean_m for r in ok]))} | "
                f"{_f(_med([r.formation_error_max_m for r in ok]))} | "
                f"{_f(_med([r.out_of_formation_share for r in ok]))} |"
            )
        say(f"F_k {name}: done")
    lines += ["", "Safety over every run above: " + _safety_line(everything), ""]
    lines += _crew_section(n_seeds if crew_seeds is None else min(crew_seeds, n_seeds), mapper)
    say("crew table: done")
    failures = [r for r in everything if not r.ok]
    if failures:
        lines += ["Plans that failed:", ""]
        lines += [f"- {r.problem} seed {r.seed}: {r.error}" for r in failures]
        lines.append("")
    return "\n".join(lines)
