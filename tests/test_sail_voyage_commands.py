"""No wait nobody can answer: stdin closed ends a hold; ``--command`` from elsewhere.

Sim-boats on localhost; follower2 is set off its track by a current, so the
fleet is held soon after the start (time scale 40).
"""

from __future__ import annotations

import io
import json
import os
import stat
import subprocess
import sys
import threading
import time

import pytest
from conftest import assert_one_line_error
from mcap.reader import make_reader
from sail_runs import NAMES, connect_args, sim_boats, started_run_process, tiny_triangle_run

from usvplan.sail.command_socket import SOCKET_NAME, CommandBox, send_command
from usvplan.sail.link import MODE_AUTO, MODE_LOITER
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

SCALE = 40.0
OFF_TRACK = [{}, {}, {"current_mps": 0.9, "current_deg": 315.0}]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("commands"))


def options(resume):
    return RunOptions(upload=True, resume=resume, link_timeout_s=3.0, message_rate_hz=20.0,
                      control_hz=20.0)


def holds_of(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        status = {m.name: m.metadata for m in reader.iter_metadata()}["usvplan.status"]
        holds = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/voyage/holds"])]
    return status, holds


def wait_for(done, timeout_s=30.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = done()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out")


def status_of(run_dir):
    try:
        return send_command(run_dir, "status")
    except Exception:  # noqa: BLE001 - not up yet
        return ""


def test_hold_with_stdin_closed_ends_the_voyage_in_loiter(run_dir):
    plan = load_voyage_plan(run_dir, list(NAMES))
    out = io.StringIO()
    with sim_boats(OFF_TRACK, time_scale=SCALE) as (connections, boats, _):
        outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)),
                             options(ResumePolicy("operator")), out=out, stdin=io.StringIO(""))
        modes = [b.view().mode for b in boats]
    assert outcome.status == "held" and outcome.holds[0].rule == "track"
    assert "stdin is closed" in outcome.end_detail and "nobody can type" in outcome.end_detail
    assert "stdin is closed" in out.getvalue()  # said at the start, before any hold
    assert modes == [MODE_LOITER] * 3
    status, holds = holds_of(outcome.log_path)
    assert status["status"] == "held"
    assert [h["action"] for h in holds] == ["hold", "end"]
    assert not (run_dir / SOCKET_NAME).exists()  # the socket goes with the voyage


def test_command_resumes_and_ends_a_held_voyage(run_dir, run_cli):
    plan = load_voyage_plan(run_dir, list(NAMES))
    result = {}
    with sim_boats(OFF_TRACK, time_scale=SCALE) as (connections, boats, _):
        links = dict(zip(NAMES, connections, strict=True))
        modes_set = []  # the modes the leader was told (a resumed AUTO is too brief to see)
        tell_mode = boats[0]._set_mode

        def recording(base_mode, custom_mode):
            modes_set.append(custom_mode)
            return tell_mode(base_mode, custom_mode)

        boats[0]._set_mode = recording

        def sail():
            try:
                result["outcome"] = run_voyage(plan, links, options(ResumePolicy("command")),
                                               out=io.StringIO())
            except BaseException as exc:  # noqa: BLE001 - handed to the test
                result["error"] = exc

        thread = threading.Thread(target=sail, daemon=True)
        thread.start()
        sock = run_dir / SOCKET_NAME
        wait_for(lambda: status_of(run_dir).startswith("ok: held"))
        assert stat.S_IMODE(sock.stat().st_mode) == 0o600
        # a second voyage of the same run is refused before it sends anything
        assert_one_line_error(run_cli("run", run_dir, *connect_args(connections)),
                              "already running", "--command end")
        first = run_cli("run", run_dir, "--command", "resume")
        assert first.code == 0 and "ok: resuming the fleet from HOLD (track" in first.out
        # still off its track: held again at once; then ended from here
        wait_for(lambda: modes_set[-3:] == [MODE_LOITER, MODE_AUTO, MODE_LOITER])
        wait_for(lambda: status_of(run_dir).startswith("ok: held"))
        ended = run_cli("run", run_dir, "--command", "end")
        assert ended.code == 0 and "ok: ending the voyage" in ended.out
        thread.join(timeout=30)
        modes = [b.view().mode for b in boats]
    assert "error" not in result, result
    outcome = result["outcome"]
    assert outcome.status == "held" and "by the operator" in outcome.end_detail
    assert modes == [MODE_LOITER] * 3
    _, holds = holds_of(outcome.log_path)
    actions = [h["action"] for h in holds]
    assert actions[:2] == ["hold", "resume"] and actions[-2:] == ["hold", "end"]
    assert not sock.exists()
    assert_one_line_error(run_cli("run", run_dir, "--command", "resume"), "no voyage",
                          "nothing was sent")


def test_command_end_while_sailing_from_another_process(run_dir):
    with sim_boats([{}, {}, {}], time_scale=5.0) as (connections, boats, _):
        proc = subprocess.Popen(
            [sys.executable, "-m", "usvplan.cli.main", "run", str(run_dir), "--upload",
             *connect_args(connections)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL, text=True, env=os.environ | {"PYTHONUNBUFFERED": "1"})
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                line = proc.stdout.readline()
                if "fleet started" in line or not line:
                    break
            assert [b.view().mode for b in boats] == [MODE_AUTO] * 3
            wait_for(lambda: status_of(run_dir) == "ok: sailing")
            end = subprocess.run(
                [sys.executable, "-m", "usvplan.cli.main", "run", str(run_dir), "--command",
                 "end"], capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
            out, err = proc.communicate(timeout=30)
        finally:
            proc.kill()
        modes = [b.view().mode for b in boats]
    assert end.returncode == 0 and "ok: ending the voyage" in end.stdout, end.stderr
    assert proc.returncode == 1, err
    assert "voyage ended by the operator" in err
    assert modes == [MODE_LOITER] * 3


def test_command_box_answers_from_the_voyage_state():
    box = CommandBox()
    assert box.answer("end").startswith("refused: the voyage is starting")
    box.set_state("sailing")
    assert box.answer("resume") == "refused: the fleet is not held"
    assert box.answer("status") == "ok: sailing"
    assert box.answer("jump").startswith("refused: unknown command 'jump'")
    box.set_state("held", "HOLD (link, leader): no heartbeat")
    assert box.answer("status") == "ok: held at HOLD (link, leader): no heartbeat"
    assert box.answer("resume").startswith("ok: resuming")
    box.set_state("sailing")  # the hold ended another way: its resume is dropped
    assert box.take() is None
    assert box.answer("end").startswith("ok: ending")
    assert box.take() == "end" and box.take() is None


def test_command_without_a_voyage_is_bad_input(run_cli, tmp_path):
    assert_one_line_error(run_cli("run", tmp_path, "--command", "end"), "usvplan run: error",
                          "no voyage", str(tmp_path), "nothing was sent")
    assert_one_line_error(run_cli("run", tmp_path / "nope", "--command", "end"),
                          "run folder not found")
    assert_one_line_error(run_cli("run", tmp_path), "--connect", "required")


def test_sigterm_is_ctrl_c_every_vessel_in_loiter(run_dir):
    import signal

    with sim_boats([{}, {}, {}], time_scale=5.0) as (connections, boats, _):
        before = set(run_dir.glob("voyage-*.mcap"))
        proc = started_run_process(run_dir, connections, "--resume", "command")
        try:
            time.sleep(0.5)
            assert [b.view().mode for b in boats] == [MODE_AUTO] * 3
            proc.send_signal(signal.SIGTERM)  # a service stopped
            out, err = proc.communicate(timeout=30)
        finally:
            proc.kill()
        modes = [b.view().mode for b in boats]
    assert proc.returncode == 130, err
    assert modes == [MODE_LOITER] * 3
    (log,) = set(run_dir.glob("voyage-*.mcap")) - before
    status, _ = holds_of(log)
    assert status["status"] == "interrupted"
    assert not (run_dir / SOCKET_NAME).exists()
