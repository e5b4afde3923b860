from __future__ import annotations

import json

from conftest import assert_one_line_error
from export_runs import geo_run, text_run


def test_check_passes(tmp_path, run_cli):
    run = geo_run(tmp_path)
    result = run_cli("check", run)
    assert result.code == 0, result.err
    assert "check passed" in result.out
    assert "leader: 5 legs" in result.out and "f1: 2 legs" in result.out
    assert "closest approach 90.00 m between leader and f1" in result.out


def test_check_with_explicit_grid(tmp_path, run_cli):
    run = geo_run(tmp_path)
    assert run_cli("check", run, "--grid", run / "grid.npz").code == 0


def test_text_grid_run(tmp_path, run_cli):
    result = run_cli("check", text_run(tmp_path))
    assert result.code == 0, result.err
    assert "summary.json" in result.out


def test_violation_exits_1_naming_vessel_and_leg(tmp_path, run_cli):
    run = geo_run(tmp_path, min_separation_m=95.0)
    result = run_cli("check", run)
    assert result.code == 1
    lines = result.err.strip().splitlines()
    assert len(lines) == 1 and "safety check failed" in lines[0]
    assert "'leader'" in lines[0] and "'f1'" in lines[0] and "leg" in lines[0]


def test_missing_run_folder_exits_2(tmp_path, run_cli):
    assert_one_line_error(run_cli("check", tmp_path / "nope"), "run folder not found")


def test_corrupt_run_folder_exits_2(tmp_path, run_cli):
    run = geo_run(tmp_path)
    (run / "summary.json").write_text("[1, 2")
    assert_one_line_error(run_cli("check", run), "summary.json", "not valid JSON")
    run2 = geo_run(tmp_path / "b")
    (run2 / "leader.waypoints").write_text("QGC WPL 110\n\n0 1 0 16\n")
    assert_one_line_error(run_cli("check", run2), "leader.waypoints")
    run3 = geo_run(tmp_path / "c")
    (run3 / "grid.npz").unlink()
    assert_one_line_error(run_cli("check", run3), "grid.npz")
    run4 = geo_run(tmp_path / "d")
    doc = json.loads((run4 / "summary.json").read_text())
    del doc["vessels"]
    (run4 / "summary.json").write_text(json.dumps(doc))
    assert_one_line_error(run_cli("check", run4), "summary.json", "vessels")


def test_missing_grid_option_file_exits_2(tmp_path, run_cli):
    run = geo_run(tmp_path)
    assert_one_line_error(run_cli("check", run, "--grid", tmp_path / "x.grid.npz"), "x.grid.npz")
