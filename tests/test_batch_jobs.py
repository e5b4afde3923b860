"""JOBS.csv: its columns are the plan command's options; unusable files and bad rows."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from conftest import assert_one_line_error

from usvplan.batch.executor import ExecutorSpec, run_tasks
from usvplan.batch.jobs import ColumnKind, columns_of, read_jobs, row_argv
from usvplan.cli.batch import plan_parser
from usvplan.errors import InputFileError, ParameterError

CHARTS = Path(__file__).resolve().parents[1] / "charts"


def _columns():
    return columns_of(plan_parser(), exclude={"seeds", "keep", "scheduler", "workers"})


def test_columns_are_the_plan_options():
    cols = _columns()
    assert cols["grid"].kind is ColumnKind.POSITIONAL
    assert cols["start_cell"].option == "--start-cell"
    assert cols["spacing_m"].kind is ColumnKind.VALUE  # a FleetParams field
    assert cols["ants"].kind is ColumnKind.VALUE  # an AcoParams field
    assert cols["no_simulate"].kind is ColumnKind.FLAG
    assert "seeds" not in cols and "help" not in cols
    assert any(c.kind is ColumnKind.ON_OFF for c in cols.values())


def test_row_words_keep_negative_coordinates_and_flags():
    cols = _columns()
    on_off = next(n for n, c in cols.items() if c.kind is ColumnKind.ON_OFF)
    words = row_argv({"grid": "g.grid.npz", "start": "-41.28,174.01", "no_log": "yes",
                      "force": "0", on_off: "false"}, cols)
    assert words == ("--start=-41.28,174.01", "--no-log",
                     "--no-" + cols[on_off].option[2:], "g.grid.npz")
    args = plan_parser().parse_args(words)
    assert args.start.lat_deg == pytest.approx(-41.28) and args.no_log and not args.force


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(("text", "needle"), [
    ("", "empty"),
    ("\n\n# only a comment\n", "empty"),
    ("grid,fleet\n", "no missions"),
    ("grid,colour\nx.txt,red\n", "unknown column 'colour'"),
    ("grid,seed,seed\nx.txt,1,2\n", "appears twice"),
    ("grid,,seed\nx.txt,,1\n", "has no name"),
])
def test_unusable_csv_is_one_line_exit_2(tmp_path, run_cli, monkeypatch, text, needle):
    monkeypatch.chdir(tmp_path)
    jobs = _write(tmp_path / "jobs.csv", text)
    result = run_cli("batch", jobs, "--workers", "0")
    assert_one_line_error(result, "jobs.csv", needle)
    assert not (tmp_path / "missions").exists()


def test_missing_or_binary_csv_is_one_line_exit_2(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(run_cli("batch", "nope.csv"), "nope.csv", "no such jobs file")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00grid\n")
    assert_one_line_error(run_cli("batch", "bin.csv"), "bin.csv", "not UTF-8")


def test_rows_that_do_not_parse_fail_alone_with_the_plan_message(tmp_path, run_cli,
                                                                  monkeypatch):
    monkeypatch.chdir(tmp_path)
    grid = CHARTS / "paper_10x10.txt"
    jobs = _write(tmp_path / "jobs.csv",
                  "grid,ants,start_cell,no_log\n"
                  f"{grid},x,,\n"
                  f"{grid},8,1.5,\n"
                  f"{grid},8,,maybe\n"
                  f"{grid},8\n")  # fmt: skip
    result = run_cli("batch", jobs, "--workers", "0", "--quiet")
    assert result.code == 1, result.err
    plan_bad_ants = run_cli("plan", grid, "--ants=x")
    plan_bad_cell = run_cli("plan", grid, "--start-cell=1.5")
    with (tmp_path / "missions" / "batch-jobs" / "summary.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["status"] for r in rows] == ["failed"] * 4
    assert rows[0]["reason"] == plan_bad_ants.err.strip()
    assert rows[1]["reason"] == plan_bad_cell.err.strip()
    assert "no_log: needs true or false, got 'maybe'" in rows[2]["reason"]
    assert "2 fields where the header has 4" in rows[3]["reason"]
    err_lines = result.err.strip().splitlines()
    assert f"usvplan batch: row 1: {plan_bad_ants.err.strip()}" in err_lines
    assert not list((tmp_path / "missions" / "batch-jobs").glob("0*"))


def test_two_rows_may_not_share_a_run_folder(tmp_path):
    jobs = _write(tmp_path / "jobs.csv", "grid,out\na.txt,run\nb.txt,run\n")
    parsed = read_jobs(jobs, _columns())
    assert [j.values["out"] for j in parsed] == ["run", "run"]
    with pytest.raises(InputFileError, match="unknown column"):
        read_jobs(_write(tmp_path / "bad.csv", "seeds\n3\n"), _columns())


def test_run_tasks_in_process_keeps_order_and_checks_its_spec():
    assert run_tasks(abs, [-3, 1, -2], workers=0, progress=False) == [3, 1, 2]
    with pytest.raises(ParameterError, match="tcp://HOST:8786"):
        ExecutorSpec(scheduler="localhost:8786")


def test_seeds_refuse_a_taken_folder_before_planning(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "run-seed1").mkdir()
    result = run_cli("plan", CHARTS / "paper_10x10.txt", "--seeds", "2", "--out", "run",
                     "--workers", "0", "--quiet")  # fmt: skip
    assert_one_line_error(result, "run-seed1", "already exists")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run-seed1"]


def test_an_unreachable_scheduler_is_one_line_exit_2(tmp_path, run_cli, monkeypatch):
    from batch_cluster import free_port

    monkeypatch.chdir(tmp_path)
    jobs = _write(tmp_path / "jobs.csv", f"grid,ants\n{CHARTS / 'paper_10x10.txt'},6\n")
    address = f"tcp://127.0.0.1:{free_port()}"  # nothing listens there
    result = run_cli("batch", jobs, "--scheduler", address, "--quiet")
    assert_one_line_error(
        result, address, "cannot reach the Dask scheduler", "nothing listens there"
    )
    assert not (tmp_path / "missions").exists()
