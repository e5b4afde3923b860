"""``usvplan batch`` and ``plan --seeds`` on a real Dask scheduler with two workers.

Every mission the cluster plans must be, byte for byte, the run folder ``usvplan plan``
writes alone with the same words (see ``assert_same_run`` for the two exceptions).
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from batch_cluster import assert_same_run, local_dask_cluster

CHARTS = Path(__file__).resolve().parents[1] / "charts"
G10 = CHARTS / "paper_10x10.txt"
G20 = CHARTS / "paper_20x20.txt"
FAST = ("--ants", "6", "--iterations", "3")


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    with local_dask_cluster(tmp_path_factory.mktemp("dask"), workers=2) as address:
        yield address


def _summary(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_batch_on_a_cluster_writes_what_plan_writes_alone(tmp_path, run_cli, monkeypatch,
                                                          scheduler):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "jobs.csv").write_text(
        "grid,fleet,seed,ants,iterations,no_simulate,no_figures,out\n"
        f"{G20},triangle,1,6,3,,,b/tri\n"
        f"{G10},single,2,6,3,true,,b/one\n"
        ",single,0,6,3,true,true,b/chart\n"  # the bundled geo-referenced chart: missions too
    )  # fmt: skip
    result = run_cli("batch", "jobs.csv", "--scheduler", scheduler, "--quiet")
    assert result.code == 0, result.err
    rows = _summary(tmp_path / "missions" / "batch-jobs" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    assert [r["run_dir"] for r in rows] == ["b/tri", "b/one", "b/chart"]
    serial = [
        (G20, "--fleet", "triangle", "--seed", "1", *FAST, "--out", "s/tri"),
        (G10, "--seed", "2", *FAST, "--no-simulate", "--out", "s/one"),
        ("--seed", "0", *FAST, "--no-simulate", "--no-figures", "--out", "s/chart"),
    ]
    for words in serial:
        assert run_cli("plan", *words, "--quiet").code == 0
    for name in ("tri", "one", "chart"):
        assert_same_run(tmp_path / "b" / name, tmp_path / "s" / name)
    assert sorted(p.suffix for p in (tmp_path / "b" / "chart").iterdir()).count(".waypoints") == 1
    summary = json.loads((tmp_path / "b" / "tri" / "summary.json").read_text())
    lengths = sum(v["length_m"] for v in summary["vessels"])
    assert float(rows[0]["fleet_length_m"]) == pytest.approx(lengths, rel=1e-5)


def test_bad_rows_fail_alone_with_the_plan_line(tmp_path, run_cli, monkeypatch, scheduler):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "jobs.csv").write_text(
        "grid,start_cell,ants,iterations,no_simulate\n"
        f"{CHARTS / 'missing.txt'},,6,3,true\n"
        f"{G10},3,6,3,true\n"
        f"{G10},3;3,6,3,true\n"
        f"{G10},\"3,3\",6,3,true\n"  # land
        f"{G10},,6,3,true\n"
    )  # fmt: skip
    result = run_cli("batch", "jobs.csv", "--scheduler", scheduler, "--quiet")
    assert result.code == 1
    rows = _summary(tmp_path / "missions" / "batch-jobs" / "summary.csv")
    assert [r["status"] for r in rows] == ["failed"] * 4 + ["ok"]
    alone = [
        run_cli("plan", CHARTS / "missing.txt"),
        run_cli("plan", G10, "--start-cell=3"),
        run_cli("plan", G10, "--start-cell=3;3"),
        run_cli("plan", G10, "--start-cell=3,3", *FAST, "--no-simulate", "--out", "land"),
    ]
    for row, plan in zip(rows, alone, strict=False):
        assert plan.code == 2
        assert row["reason"] == plan.err.strip()
    assert "land" in rows[3]["reason"] or "obstacle" in rows[3]["reason"]
    assert (tmp_path / rows[4]["run_dir"] / "summary.json").exists()
    assert not [p for p in (tmp_path / "missions").rglob("*") if ".partial-" in p.name]


def _key(run: Path) -> tuple[float, float]:
    doc = json.loads((run / "summary.json").read_text())
    arrival = max(v["waypoints"][-1]["t_s"] for v in doc["vessels"])
    return arrival, sum(v["length_m"] for v in doc["vessels"])


def test_best_of_seeds_is_the_best_single_run(tmp_path, run_cli, monkeypatch, scheduler):
    monkeypatch.chdir(tmp_path)
    words = (G20, "--fleet", "triangle", *FAST, "--no-figures", "--quiet")
    result = run_cli("plan", *words, "--seed", "4", "--seeds", "3", "--out", "best",
                     "--scheduler", scheduler)  # fmt: skip
    assert result.code == 0, result.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best"]
    for seed in (4, 5, 6):
        assert run_cli("plan", *words, "--seed", str(seed), "--out", f"alone{seed}").code == 0
    best = min((4, 5, 6), key=lambda s: (_key(tmp_path / f"alone{s}"), s))
    assert_same_run(tmp_path / "best", tmp_path / f"alone{best}")
    assert f"best: seed {best} " in result.out


def test_keep_all_keeps_every_seed_folder(tmp_path, run_cli, monkeypatch, scheduler):
    monkeypatch.chdir(tmp_path)
    result = run_cli("plan", G10, *FAST, "--no-simulate", "--no-figures", "--no-log", "--quiet",
                     "--seeds", "2", "--keep", "all", "--scheduler", scheduler)  # fmt: skip
    assert result.code == 0, result.err
    runs = sorted(p.name for p in (tmp_path / "missions").iterdir())
    assert runs == ["paper_10x10-single-seed0", "paper_10x10-single-seed1"]


def _published(folder: Path) -> list[Path]:
    """Finished run folders (not the hidden ones a run is built in)."""
    return [p.parent for p in folder.glob("*/summary.json") if not p.parent.name.startswith(".")]


@pytest.mark.slow
def test_ctrl_c_leaves_only_complete_missions(tmp_path):
    rows = "\n".join(f"{G20},triangle,{seed},8,6" for seed in range(10))
    (tmp_path / "jobs.csv").write_text(f"grid,fleet,seed,ants,iterations\n{rows}\n")
    usvplan = Path(sys.executable).with_name("usvplan")
    proc = subprocess.Popen([usvplan, "batch", "jobs.csv", "--workers", "2", "--quiet"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)  # fmt: skip
    out_dir = tmp_path / "missions" / "batch-jobs"
    try:
        deadline = time.monotonic() + 600
        while not _published(out_dir) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)  # to the batch process only, as `kill -INT` would
        _, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    table = _summary(out_dir / "summary.csv")
    assert len(table) == 10
    statuses = {r["status"] for r in table}
    assert "ok" in statuses and "interrupted" in statuses, table
    expected = {"grid.npz", "grid.png", "summary.json", "route.png", "convergence.png",
                "formation.png", "run.mcap"}  # fmt: skip
    for folder in out_dir.iterdir():
        if folder.is_dir():
            assert {p.name for p in folder.iterdir()} == expected, folder
    for row in table:
        if row["status"] == "ok":
            assert (tmp_path / row["run_dir"] / "summary.json").exists()
    assert not [p for p in tmp_path.rglob("*") if ".partial-" in p.name or p.suffix == ".tmp"]


def test_bench_seeds_on_the_cluster_give_the_serial_runs(scheduler):
    from dataclasses import replace

    import numpy as np

    from usvplan.batch.executor import ExecutorSpec, task_mapper
    from usvplan.bench.baselines import AcaParams
    from usvplan.bench.single import Problem, bench_problem
    from usvplan.chart.grid import coordination_cells
    from usvplan.plan.params import AcoParams
    from usvplan.types import Cell

    occ = np.zeros((8, 8), dtype=bool)
    occ[2:6, 4] = True
    prob = Problem("tiny", occ, coordination_cells(occ), Cell(4, 0), Cell(4, 7))
    kwargs = dict(seeds=[0, 1, 2], params=AcoParams(ants=6, iterations=4),
                  aca_params=AcaParams(ants=6, iterations=4), with_pmp=False)  # fmt: skip
    serial = bench_problem(prob, **kwargs)
    with task_mapper(ExecutorSpec(scheduler=scheduler)) as mapper:
        spread = bench_problem(prob, **kwargs, mapper=mapper)

    def untimed(report):
        return [replace(r, runtime_s=0.0, smoothing_s=None) for r in report.runs]

    assert untimed(spread) == untimed(serial)
    assert [r.seed for r in spread.runs] == [r.seed for r in serial.runs]
    assert spread.closed_cells == serial.closed_cells


def test_the_fleet_benchs_crew_cases_on_the_cluster_give_the_serial_figures(scheduler):
    from dataclasses import replace

    from usvplan.batch.executor import ExecutorSpec, task_mapper
    from usvplan.bench.crew import CrewCase, crew_task, run_crew

    cases = [CrewCase("bundled:10", followers, 0) for followers in ("track", "paper")]
    tasks = [(crew_task, (case,)) for case in cases]
    serial = run_crew(tasks)
    with task_mapper(ExecutorSpec(scheduler=scheduler)) as mapper:  # as usvplan bench does
        spread = run_crew(tasks, mapper=mapper)

    def untimed(figures):
        return [replace(f, post_colony_s=None) for f in figures]

    assert all(f.error is None for f in serial), serial
    assert untimed(spread) == untimed(serial)
