"""``usvplan -v plan`` (and ``plan -v``) ends with the time of every stage of the run."""

from __future__ import annotations

import dataclasses
import re

import pytest

import usvplan.export.run as run_module
from usvplan.chart.bundled import bundled_map_path, default_chart_path

FAST = ("--ants", "6", "--iterations", "3", "--quiet")
ROW = re.compile(r"^  (.+?)\s+(\d+\.\d{3}) s\s+(\d+\.\d) %$")


def stage_rows(text: str) -> dict[str, float]:
    """The stage table after ``stages:``: name -> seconds."""
    assert "stages:" in text, text
    rows = {}
    for line in text.split("stages:", 1)[1].splitlines():
        m = ROW.match(line)
        if m:
            rows[m.group(1)] = float(m.group(2))
    return rows


def test_global_verbose_prints_every_export_stage(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run_cli("-v", "plan", default_chart_path(), "--fleet", "triangle", *FAST,
                  "--out", tmp_path / "run")  # fmt: skip
    assert res.code == 0, res.err
    rows = stage_rows(res.out)
    # the planner's own stages stand in for "plan"; what they leave is "plan (other)"
    for name in ("colony", "smoothing", "followers", "schedule", "checks", "plan (other)",
                 "simulate", "mcap", "preview", "grid copy", "summary", "fence",
                 "missions", "figures", "check", "publish"):  # fmt: skip
        assert name in rows, (name, res.out)
    total = re.search(r"^  total\s+(\d+\.\d{3}) s$", res.out, re.M)
    assert total is not None
    assert float(total.group(1)) == pytest.approx(sum(rows.values()), abs=0.01)


def test_plan_verbose_after_the_command_and_no_table_without_it(tmp_path, run_cli):
    grid = bundled_map_path("paper_20x20")
    res = run_cli("plan", grid, "--fleet", "single", *FAST, "--no-figures", "--no-log",
                  "--out", tmp_path / "a", "-v")  # fmt: skip
    assert res.code == 0, res.err
    rows = stage_rows(res.out)
    assert {"colony", "plan (other)", "simulate", "summary", "check"} <= set(rows)
    assert "mcap" not in rows and "figures" not in rows and "fence" not in rows  # not run
    quiet = run_cli("plan", grid, "--fleet", "single", *FAST, "--out", tmp_path / "b")
    assert quiet.code == 0 and "stages:" not in quiet.out and "stages" not in quiet.err


def test_the_planners_own_stages_replace_plan(tmp_path, run_cli, monkeypatch):
    real = run_module.plan_fleet

    def timed(*args, **kwargs):
        plan = real(*args, **kwargs)
        return dataclasses.replace(plan, stage_times_s={"colony": 0.25, "followers": 0.125})

    monkeypatch.setattr(run_module, "plan_fleet", timed)
    res = run_cli("-v", "plan", bundled_map_path("paper_20x20"), "--fleet", "triangle", *FAST,
                  "--no-figures", "--out", tmp_path / "run")  # fmt: skip
    assert res.code == 0, res.err
    rows = stage_rows(res.out)
    assert rows["colony"] == 0.25 and rows["followers"] == 0.125
    assert "plan" not in rows and "plan (other)" in rows
    assert list(rows).index("colony") < list(rows).index("simulate")


def test_a_failed_run_shows_its_stages_before_the_error(tmp_path, run_cli, monkeypatch):
    def refuse(*args, **kwargs):
        from usvplan.errors import SafetyError

        raise SafetyError("no fence for this test")

    monkeypatch.setattr(run_module, "check_run", refuse)
    res = run_cli("-v", "plan", bundled_map_path("paper_20x20"), "--fleet", "single", *FAST,
                  "--out", tmp_path / "run")  # fmt: skip
    assert res.code == 1
    assert "stages (until it stopped):" in res.err and "simulate" in res.err
    assert res.err.rstrip().endswith("no fence for this test")
