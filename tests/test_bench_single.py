"""``usvplan bench`` on a tiny selection: the report is complete and honest."""

from __future__ import annotations

import numpy as np
import pytest

from usvplan.bench.baselines import AcaParams
from usvplan.bench.single import (
    Problem,
    bench_problem,
    paper_problems,
    resampled_problem,
    run_benchmark,
)
from usvplan.bench.single_report import render_markdown, summarise
from usvplan.chart.grid import coordination_cells
from usvplan.plan.params import AcoParams
from usvplan.types import Cell


def test_paper_problems_have_the_papers_start_and_goal() -> None:
    p20, p40 = paper_problems()
    assert p20.shape == (20, 20) and (p20.start, p20.goal) == (Cell(0, 0), Cell(19, 19))
    assert p40.shape == (40, 40) and (p40.start, p40.goal) == (Cell(5, 5), Cell(34, 29))


@pytest.mark.slow  # every planner of the benchmark
def test_bench_problem_runs_every_planner() -> None:
    occ = np.zeros((8, 8), dtype=bool)
    occ[2:6, 4] = True
    prob = Problem("tiny", occ, coordination_cells(occ), Cell(4, 0), Cell(4, 7))
    params = AcoParams(ants=6, iterations=4)
    rep = bench_problem(prob, seeds=[0, 1], params=params,
                        aca_params=AcaParams(ants=6, iterations=4), with_pmp=False)  # fmt: skip
    names = [s.planner for s in summarise(rep)]
    assert names == ["LF-ACO", "LF-ACO index d(j,E)", "LF-ACO paper d(j,E)", "ACA"]
    assert all(r.found for r in rep.runs)
    assert rep.theta_star_length is not None
    assert rep.theta_star_length <= rep.astar_length
    for r in rep.runs:
        assert r.length_raw >= rep.astar_length - 1e-9
        # the single-vessel smoothing is never longer than the paper's section 5 nor the path
        assert r.length_smoothed <= r.length_paper_smoothed + 1e-9
        assert r.length_paper_smoothed <= r.length_raw + 1e-9
        assert r.length_smoothed <= r.length_pruned + 1e-9
        assert r.smoothing_s is not None and r.smoothing_s > 0.0


@pytest.mark.parametrize("problem", paper_problems(), ids=lambda p: p.name)
def test_a_lone_vessels_smoothed_route_is_no_longer_than_theta_star(problem: Problem) -> None:
    # issue 3's length target, with the default parameters (heuristic "auto")
    rep = bench_problem(problem, seeds=[0, 1, 2], params=AcoParams(),
                        aca_params=AcaParams(ants=2, iterations=1), with_pmp=False,
                        with_paper_heuristic=False)  # fmt: skip
    ours = [r for r in rep.runs if r.planner == "LF-ACO"]
    assert len(ours) == 3 and rep.theta_star_length is not None
    for r in ours:
        assert r.length_smoothed <= rep.theta_star_length + 1e-9, r.seed


def test_resampled_problem_keeps_start_and_goal_in_water() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 5] = True
    occ[9, 5] = False
    base = Problem("b", occ, coordination_cells(occ), Cell(0, 0), Cell(0, 9))
    big = resampled_problem(base, 25, 30)
    assert big.shape == (25, 30)
    assert not big.occupancy[big.start.row, big.start.col]
    assert not big.occupancy[big.goal.row, big.goal.col]


def test_run_benchmark_and_markdown(tmp_path) -> None:
    report = run_benchmark(maps=["paper_20x20"], seeds=1, quick=True, large=False,
                           with_pmp=False, params=AcoParams(ants=10, iterations=5))  # fmt: skip
    text = render_markdown(report, command="usvplan bench --test")
    assert "| paper_20x20 | LF-ACO |" in text
    assert "| paper 5 | smoothed |" in text and "smooth ms" in text
    assert "27.5622" in text and "32.6240" in text  # the paper's Table 3 beside ours
    assert "Theta* 29.20" in text
    # the targets are stated from the same figures
    (line,) = [ln for ln in text.splitlines() if "smoothed length <= Theta*" in ln]
    assert "of 1 maps" in line and "paper_20x20" in line
    assert "Table 3 maps, <= 0.1 s a plan: paper_20x20" in text


@pytest.mark.slow  # a whole benchmark report
def test_cli_bench_writes_report(run_cli, tmp_path) -> None:
    out = tmp_path / "bench.md"
    res = run_cli("bench", "--maps", "paper_20x20", "--seeds", "1", "--no-pmp", "--no-large",
                  "--ants", "8", "--iterations", "4", "--out", out)  # fmt: skip
    assert res.code == 0, res.err
    assert out.is_file() and "paper_20x20" in out.read_text()
    assert "LF-ACO" in res.out and f"wrote {out}" in res.out


def test_cli_bench_rejects_bad_parameter(run_cli, tmp_path) -> None:
    from conftest import assert_one_line_error

    res = run_cli("bench", "--maps", "paper_20x20", "--evaporation", "2", "--out",
                  tmp_path / "x.md")  # fmt: skip
    assert_one_line_error(res, "evaporation")
    assert not (tmp_path / "x.md").exists()
