"""A plan run under interruption and repetition (issue 7 items 4 and 6).

Ctrl-C at any stage after the colony leaves no partial file: the run folder that
appears holds only a finished, readable ``run.mcap``. The same inputs and seed give
byte-identical mission files.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from mcap.reader import make_reader

import usvplan.export.run as run_module

FAST = ("--fleet", "triangle", "--ants", "8", "--iterations", "4", "--quiet", "--no-simulate")
STAGES = ("write_summary", "write_missions", "check_run", "save_grid")  # figures: see
# tests/test_export_figure_process.py (they are drawn in a child process)


def _leftovers(root: Path) -> list[str]:
    return [str(p) for p in root.rglob("*") if ".partial-" in p.name or p.name.endswith(".tmp")]


def _assert_finished_mcap(path: Path) -> None:
    with path.open("rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count > 0
        assert sum(1 for _ in reader.iter_messages()) == summary.statistics.message_count


@pytest.mark.parametrize("stage", STAGES)
def test_ctrl_c_at_each_export_stage(stage, tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, stage, interrupted)
    result = run_cli("plan", *FAST, "--out", "run")
    assert result.code == 130, result.err
    assert "Traceback" not in result.err
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["run.mcap"]
    _assert_finished_mcap(tmp_path / "run" / "run.mcap")
    assert not _leftovers(tmp_path)


def test_ctrl_c_with_no_log_leaves_nothing(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(
        run_module, "write_missions", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt)
    )
    result = run_cli("plan", *FAST, "--out", "run", "--no-log")
    assert result.code == 130
    assert not (tmp_path / "run").exists()
    assert not _leftovers(tmp_path)


@pytest.mark.slow  # two full runs
def test_interrupted_rerun_with_force_keeps_the_old_run(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli("plan", *FAST, "--out", "run").code == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    monkeypatch.setattr(
        run_module, "check_run", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt)
    )
    assert run_cli("plan", *FAST, "--out", "run", "--force", "--seed", "3").code == 130
    after = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    assert after == before, "a failed --force run must not mix into the old run"
    assert not _leftovers(tmp_path)


def test_same_seed_gives_byte_identical_missions(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for out in ("a", "b"):
        assert run_cli("plan", *FAST, "--seed", "7", "--out", out, "--no-figures").code == 0
    names = sorted(
        p.name for p in (tmp_path / "a").iterdir() if p.suffix in (".waypoints", ".plan")
    )
    assert len(names) == 6
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_two_default_runs_never_share_a_folder(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli("plan", *FAST, "--no-figures", "--no-log").code == 0
    assert run_cli("plan", *FAST, "--no-figures", "--no-log").code == 0
    runs = sorted(p.name for p in (tmp_path / "missions").iterdir())
    assert runs == ["yangtze_fig15-triangle-seed0", "yangtze_fig15-triangle-seed0-2"]


def test_full_disk_during_export_is_one_line_and_leaves_nothing(tmp_path, run_cli, monkeypatch):
    import errno
    import os

    from tests.conftest import assert_one_line_error

    monkeypatch.chdir(tmp_path)
    real_fsync = os.fsync
    calls = {"n": 0}

    def filling_disk(fd):
        calls["n"] += 1
        if calls["n"] > 3:  # the first few files fit, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", filling_disk)
    result = run_cli("plan", *FAST, "--out", "run")
    assert_one_line_error(result, "No space left on device")
    assert not (tmp_path / "run").exists()
    assert not _leftovers(tmp_path)


def test_a_killed_runs_staging_folder_is_cleaned_up_by_the_next_run(tmp_path, run_cli,
                                                                     monkeypatch):  # fmt: skip
    # SIGKILL (or a power cut) leaves the hidden staging folder: the next run on the same
    # folder removes it, but never one of a live process or of another host
    monkeypatch.chdir(tmp_path)
    owner = run_module._OWNER
    dead = tmp_path / f".run.partial-{owner}-{2**22 + 7}"  # above Linux's pid_max: no process
    stale_old = tmp_path / f".run.old-{owner}-{2**22 + 9}"
    live = tmp_path / f".run.partial-{owner}-{os.getppid()}"
    other_host = tmp_path / f".run.partial-{owner}x-{2**22 + 7}"
    for folder in (dead, stale_old, live, other_host):
        folder.mkdir()
        (folder / "summary.json.tmp").write_text("{")
    assert run_cli("plan", *FAST, "--out", "run").code == 0
    assert not dead.exists() and not stale_old.exists()
    assert live.exists() and other_host.exists()
    assert (tmp_path / "run" / "summary.json").is_file()
