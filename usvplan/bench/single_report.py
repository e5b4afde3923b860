"""The single-vessel benchmark's report: per-planner medians and the Markdown table.

:func:`summarise` takes the medians of :func:`usvplan.bench.single.run_benchmark`'s runs over
seeds, :func:`render_markdown` writes ``docs/benchmarks.md``'s single-vessel part.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from usvplan.bench import PAPER_MAPS
from usvplan.bench.single import (
    PAPER_TABLE3,
    PMP_MAX_CELLS,
    PMP_MAX_SEEDS,
    BenchReport,
    ProblemReport,
    heuristic_label,
)


def _median(values: Sequence[float | None]) -> float | None:
    xs = [v for v in values if v is not None and not math.isnan(v)]
    return statistics.median(xs) if xs else None


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None:
        return "–"
    return f"{value:.{digits}f}"


@dataclass(frozen=True, slots=True)
class PlannerSummary:
    """Medians of one planner's runs on one problem."""

    planner: str
    found: int
    runs: int
    length_raw: float | None
    length_smoothed: float | None
    turns_raw: float | None
    turns_smoothed: float | None
    best_iteration: float | None
    arrival_rate: float | None
    runtime_s: float | None
    length_paper_smoothed: float | None = None
    smoothing_s: float | None = None


def summarise(report: ProblemReport) -> list[PlannerSummary]:
    """Per-planner medians over seeds (of the runs that found a path, for lengths)."""
    out = []
    for planner in dict.fromkeys(r.planner for r in report.runs):
        runs = [r for r in report.runs if r.planner == planner]
        out.append(
            PlannerSummary(
                planner=planner,
                found=sum(r.found for r in runs),
                runs=len(runs),
                length_raw=_median([r.length_raw for r in runs]),
                length_smoothed=_median([r.length_smoothed for r in runs]),
                turns_raw=_median([r.turns_raw for r in runs]),
                turns_smoothed=_median([r.turns_smoothed for r in runs]),
                best_iteration=_median([r.best_iteration for r in runs]),
                arrival_rate=_median([r.arrival_rate for r in runs]),
                runtime_s=_median([r.runtime_s for r in runs]),
                length_paper_smoothed=_median([r.length_paper_smoothed for r in runs]),
                smoothing_s=_median([r.smoothing_s for r in runs]),
            )
        )
    return out


def render_markdown(report: BenchReport, *, command: str = "usvplan bench") -> str:
    """The benchmark as Markdown (``docs/benchmarks.md``)."""
    p = report.params
    lines = [
        "# Benchmarks: single-vessel planning",
        "",
        f"Written by `{command}`. Medians over {report.seeds} seeds (0..{report.seeds - 1}) "
        "after a JIT warm-up; lengths in cell units (cell size 1); wall time of one plan on "
        "this machine. LF-ACO: "
        f"{p.ants} ants x {p.iterations} iterations, heuristic `{p.heuristic}`"
        + (f" (= `{p.heuristic_for(1)}` for one vessel)" if p.heuristic == "auto" else "")
        + f", dead-end closure {'on' if p.close_dead_ends else 'off'}, T^h rule "
        f"{'on' if p.use_coordination else 'off'}, other parameters Table 2. "
        "`LF-ACO index d(j,E)`, `LF-ACO geodesic d(j,E)` and `LF-ACO paper d(j,E)` are the "
        "same colony with the least remaining a L + b T through water per heading (the "
        "fleets' default), the 8-grid distance through water and the paper's Euclidean "
        "d(j, E). "
        f"ACA: Table 2 row 1 (β {report.aca_params.beta}, Q {report.aca_params.deposit}), "
        "same ants x iterations. `pmp ACO`: python-motion-planning 1.1.1's ant colony, "
        f"same ants x iterations, its own defaults otherwise, on maps up to {PMP_MAX_CELLS} "
        f"cells and the first {PMP_MAX_SEEDS} seeds (it is pure Python).",
        "",
    ]
    if not report.smoothing_available:
        lines += ["Smoothing (usvplan.plan.track.smooth) is not available: raw lengths only.", ""]
    lines += list(report.notes) + ([""] if report.notes else [])
    lines += [
        "Columns: raw = the cell path; paper 5 = the paper's section 5 as written "
        "(Algorithm 2 pruning + tangent arcs, eq. 20-25); smoothed = what a single vessel "
        "gets: the shortest of paper 5, the shortest in-sight pruning (ours) with the same "
        "arcs, and that pruning or the whole cell path pulled taut round the obstacle corners "
        "it wraps (ours) then rounded; every leg checked clear, never longer than paper 5 or "
        "raw, "
        "`smooth_cells(..., pruning=\"shortest\", tighten=True)`; smooth ms = its time for "
        "one path (not in time s); ratio = smoothed / Theta*; it = iteration of the best "
        "(from 1); arrive = share of ants reaching the goal in the last iteration; found = "
        "seeds with a path; time s = one plan, smoothing excluded. Smoothing keeps the "
        "colony's route and only shortens it within its corridor (the same sides of every "
        "obstacle): a ratio above 1 means the route passes obstacles on a longer side than "
        "Theta*'s.",
        "",
        "| problem | planner | found | raw | turns | paper 5 | smoothed | turns | ratio "
        "| smooth ms | it | arrive | time s | time vs LF-ACO |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for pr in report.problems:
        sums = summarise(pr)
        ours = next((s for s in sums if s.planner == "LF-ACO"), None)
        for s in sums:
            ratio = (
                s.length_smoothed / pr.theta_star_length
                if s.length_smoothed is not None and pr.theta_star_length else None
            )  # fmt: skip
            speed = (
                s.runtime_s / ours.runtime_s
                if ours is not None and ours.runtime_s and s.runtime_s is not None else None
            )  # fmt: skip
            arrive = "–" if s.arrival_rate is None else f"{100 * s.arrival_rate:.0f} %"
            lines.append(
                f"| {pr.problem} | {s.planner} | {s.found}/{s.runs} | {_fmt(s.length_raw)} | "
                f"{_fmt(s.turns_raw, 0)} | {_fmt(s.length_paper_smoothed)} | "
                f"{_fmt(s.length_smoothed)} | {_fmt(s.turns_smoothed, 0)} | {_fmt(ratio, 3)} | "
                f"{_fmt(None if s.smoothing_s is None else 1e3 * s.smoothing_s, 1)} | "
                f"{_fmt(s.best_iteration, 0)} | {arrive} | {_fmt(s.runtime_s, 3)} | "
                f"{_fmt(speed, 1)}x |"
            )
        refs = f"Theta* {_fmt(pr.theta_star_length)}, A* {_fmt(pr.astar_length)}"
        if pr.optimum_8grid is not None:
            refs += f", .scen optimum {_fmt(pr.optimum_8grid)}"
        refs += f"; {pr.closed_cells} cells closed (dead ends, unreachable)"
        lines.append(f"| {pr.problem} | *reference* | | {refs} | | | | | | | | | | |")
        for note in pr.notes:
            lines.append(f"| {pr.problem} | *note* | | {note} | | | | | | | | | | |")
    lines += ["", "## Beside the paper's Table 3", ""]
    lines += [
        "The paper's maps are not published as files; `charts/paper_20x20.txt` and "
        "`paper_40x40.txt` are our redrawings with the paper's start and goal, so lengths "
        "compare only roughly. The paper's times are on an i5 at 2.3 GHz.",
        "",
        "| map | algorithm | paper length | paper it | paper s | paper turns | our raw "
        "| our smoothed | our it | our s | our turns (smoothed) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    by_name = {pr.problem: pr for pr in report.problems}
    pairs = [
        (map_name, algo, ours)
        for (map_name, algo) in PAPER_TABLE3
        for ours in ((algo, heuristic_label("paper")) if algo == "LF-ACO" else (algo,))
    ]
    for map_name, algo, ours_name in pairs:
        length, it, secs, turns = PAPER_TABLE3[(map_name, algo)]
        found = by_name.get(map_name)
        mine = None
        if found is not None:
            mine = next((x for x in summarise(found) if x.planner == ours_name), None)
        cells_text = (
            f"{_fmt(mine.length_raw)} | {_fmt(mine.length_smoothed)} | "
            f"{_fmt(mine.best_iteration, 0)} | {_fmt(mine.runtime_s, 3)} | "
            f"{_fmt(mine.turns_raw, 0)} ({_fmt(mine.turns_smoothed, 0)})"
            if mine is not None else "– | – | – | – | –"
        )  # fmt: skip
        label = algo if ours_name == algo else f"{algo} (ours: {ours_name})"
        lines.append(
            f"| {map_name} | {label} | {length:.4f} | {it} | {secs} | {turns} | {cells_text} |"
        )
    if report.large:
        lines += [
            "",
            "## Large chart grids",
            "",
            "The bundled chart ingested at 1 px a cell, and resampled (nearest cell) to "
            "1000 x 1000. Peak memory is the benchmark process's peak resident set during "
            "the plans (interpreter and grids included).",
            "",
            "| grid | seeds | found | arrive (last it) | time s | peak RSS MB | raw length "
            "| Theta* |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for lg in report.large:
            lines.append(
                f"| {lg.name} | {lg.seeds} | {lg.found}/{lg.seeds} | "
                f"{100 * lg.arrival_rate_last:.0f} % | {lg.runtime_s:.2f} | "
                f"{_fmt(lg.peak_rss_mb, 0)} | {_fmt(lg.length_raw)} | "
                f"{_fmt(lg.theta_star_length)} |"
            )
    lines += ["", *_target_lines(report), ""]
    return "\n".join(lines)


def _target_lines(report: BenchReport) -> list[str]:
    """The single-vessel targets (issue 3) as measured above."""
    ratios: list[tuple[float, str]] = []
    paper_s: list[str] = []
    pmp_x: list[float] = []
    for pr in report.problems:
        sums = {s.planner: s for s in summarise(pr)}
        ours = sums.get("LF-ACO")
        if ours is None:
            continue
        if ours.length_smoothed is not None and pr.theta_star_length:
            ratios.append((ours.length_smoothed / pr.theta_star_length, pr.problem))
        if pr.problem in PAPER_MAPS and ours.runtime_s is not None:
            paper_s.append(f"{pr.problem} {ours.runtime_s:.3f} s")
        pmp = sums.get("pmp ACO")
        if pmp is not None and pmp.runtime_s and ours.runtime_s:
            pmp_x.append(pmp.runtime_s / ours.runtime_s)
    out = ["## Targets", ""]
    if ratios:
        met = sum(r <= 1.0 + 1e-9 for r, _ in ratios)
        worst, where = max(ratios)
        out.append(f"- LF-ACO smoothed length <= Theta*: {met} of {len(ratios)} maps "
                   f"(largest ratio {worst:.4f}, {where}).")  # fmt: skip
    if paper_s:
        out.append(f"- Table 3 maps, <= 0.1 s a plan: {', '.join(paper_s)}.")
    if pmp_x:
        out.append(f"- >= 20x faster than python-motion-planning's ant colony: "
                   f"{min(pmp_x):.0f}x to {max(pmp_x):.0f}x.")  # fmt: skip
    for lg in report.large:
        out.append(
            f"- {lg.name}: {100 * lg.arrival_rate_last:.0f} % of ants arrive in the last "
            f"iteration, {lg.runtime_s:.2f} s a plan, peak {_fmt(lg.peak_rss_mb, 0)} MB."
        )
    return out
