"""The figure process: same figures as drawn in-process; failures and Ctrl-C leave nothing behind.

A run draws its figures in a child interpreter (usvplan.export.figures.process). A
figure that fails there fails the run (exit 1) with no half-written folder; Ctrl-C
while it draws exits 130 with only the finished log; either way the child is gone.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest
from log_fakes import make_grid, make_history, make_plan, make_simulation

from usvplan.export.figures import process as figure_process
from usvplan.export.figures.process import (
    FigureError,
    FigureProcess,
    InlineFigures,
    serve,
)

FAST = ("--fleet", "triangle", "--ants", "8", "--iterations", "4", "--quiet", "--no-simulate")


def _leftovers(root: Path) -> list[str]:
    return [str(p) for p in root.rglob("*") if ".partial-" in p.name or p.name.endswith(".tmp")]


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _draw_all(drawer: figure_process.FigureDrawer, out: Path) -> None:
    grid = make_grid()
    plan = make_plan(grid)
    sim = make_simulation(plan)
    drawer.convergence(out / "convergence.png", make_history(), "line fleet")
    drawer.route(out / "route.png", grid, plan, sim)
    drawer.formation(out / "formation.png", sim)
    drawer.finish()
    drawer.close()


def test_the_child_draws_the_same_files_as_this_process(tmp_path: Path) -> None:
    (tmp_path / "child").mkdir()
    (tmp_path / "inline").mkdir()
    _draw_all(figure_process.figure_drawer(), tmp_path / "child")
    _draw_all(InlineFigures(), tmp_path / "inline")
    names = sorted(p.name for p in (tmp_path / "inline").iterdir())
    assert names == ["convergence.png", "formation.png", "route.png"]
    assert sorted(p.name for p in (tmp_path / "child").iterdir()) == names
    for name in names:
        assert (tmp_path / "child" / name).read_bytes() == (tmp_path / "inline" / name).read_bytes()


def test_a_figure_that_fails_in_the_child_raises_and_ends_it(tmp_path: Path) -> None:
    drawer = FigureProcess.start()
    pid = drawer._process.pid
    drawer.convergence(tmp_path / "bad.png", ["not an iteration record"], "x")  # type: ignore[list-item]
    with pytest.raises(FigureError, match=r"bad\.png: AttributeError"):
        drawer.finish()
    drawer.close()
    assert _gone(pid)
    assert list(tmp_path.iterdir()) == []


def test_the_child_ends_at_end_of_file_and_answers_every_job(tmp_path: Path) -> None:
    jobs = io.BytesIO()
    figure_process._send(jobs, ("convergence", tmp_path / "c.png", list(make_history()), "t"))
    figure_process._send(jobs, ("bogus", tmp_path / "x.png"))
    jobs.seek(0)  # then end-of-file: the parent is gone
    replies = io.BytesIO()
    serve(jobs, replies)
    replies.seek(0)
    first, second = figure_process._receive(replies), figure_process._receive(replies)
    assert first == ("ok", str(tmp_path / "c.png"))
    assert second[0] == "error" and "unknown figure kind" in second[1]
    assert (tmp_path / "c.png").exists() and not (tmp_path / "x.png").exists()


def _spy_on_children(monkeypatch: pytest.MonkeyPatch) -> list[FigureProcess]:
    started: list[FigureProcess] = []
    real_start = FigureProcess.start.__func__  # type: ignore[attr-defined]

    def start(cls: type[FigureProcess]) -> FigureProcess:
        started.append(real_start(cls))
        return started[-1]

    monkeypatch.setattr(FigureProcess, "start", classmethod(start))
    return started


def _assert_only_the_log_and_no_child(tmp_path: Path, started: list[FigureProcess]) -> None:
    """The run folder holds just its log, nothing half-written is left, every child is gone."""
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["run.mcap"]
    assert not _leftovers(tmp_path)
    assert started and all(_gone(p._process.pid) for p in started)


def test_ctrl_c_while_the_figures_draw_leaves_the_log_and_no_child(
    tmp_path, run_cli, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    started = _spy_on_children(monkeypatch)

    def interrupted(self: FigureProcess) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(FigureProcess, "finish", interrupted)
    result = run_cli("plan", *FAST, "--out", "run")
    assert result.code == 130, result.err
    _assert_only_the_log_and_no_child(tmp_path, started)


def test_a_failing_figure_fails_the_run_without_a_folder(tmp_path, run_cli, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    started = _spy_on_children(monkeypatch)

    def broken_route(self: FigureProcess, path: Path, grid, plan, sim) -> None:
        self._submit(("route", Path(path), None, plan, sim))  # no grid: the child fails

    monkeypatch.setattr(FigureProcess, "route", broken_route)
    result = run_cli("plan", *FAST, "--out", "run")
    assert result.code == 1, result.err
    assert "route.png" in result.err and "Traceback" not in result.err
    _assert_only_the_log_and_no_child(tmp_path, started)


def test_bad_input_ends_the_child_started_for_it(tmp_path, run_cli, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    started = _spy_on_children(monkeypatch)
    result = run_cli("plan", str(tmp_path / "nofile.png"), "--fleet", "triangle")
    assert result.code == 2
    assert started and all(_gone(p._process.pid) for p in started)


def test_the_preview_from_the_child_is_in_the_folder_and_the_log(tmp_path, run_cli, monkeypatch):
    from mcap.reader import make_reader

    monkeypatch.chdir(tmp_path)
    assert run_cli("plan", *FAST, "--out", "a").code == 0
    assert run_cli("plan", *FAST, "--out", "b", "--no-figures").code == 0  # drawn here
    preview = (tmp_path / "a" / "grid.png").read_bytes()
    assert preview == (tmp_path / "b" / "grid.png").read_bytes()
    with (tmp_path / "a" / "run.mcap").open("rb") as handle:
        attached = {a.name: a.data for a in make_reader(handle).iter_attachments()}
    assert attached["grid.png"] == preview
