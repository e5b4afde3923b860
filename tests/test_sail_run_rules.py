"""``usvplan run``'s safety rules broken by sim-boats, bad input, a wrong mission, Ctrl-C."""

from __future__ import annotations

import io
import json
import os
import signal
import threading
import time

import pytest
from conftest import assert_one_line_error
from mcap.reader import make_reader
from sail_runs import NAMES, connect_args, sim_boats, started_run_process, tiny_triangle_run

from usvplan.errors import SafetyError
from usvplan.sail.link import MODE_AUTO, MODE_LOITER
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

SCALE = 40.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("rules"))


def voyage(run_dir, configs, **options):
    plan = load_voyage_plan(run_dir, list(NAMES))
    opts = RunOptions(**({"upload": True, "resume": ResumePolicy("end"), "link_timeout_s": 3.0,
                          "message_rate_hz": 20.0, "control_hz": 20.0} | options))
    return plan, opts


def when_started(boat, then, delay_s=0.3):
    def watch():
        deadline = time.monotonic() + 20
        while boat.view().mode != MODE_AUTO and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(delay_s)
        then()
    threading.Thread(target=watch, daemon=True).start()


def test_silent_boat_holds_the_fleet(run_dir):
    plan, opts = voyage(run_dir, None)
    with sim_boats([{}, {}, {}], time_scale=SCALE) as (connections, boats, stops):
        when_started(boats[2], stops[2].set)
        outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)), opts,
                             out=io.StringIO())
        modes = [b.view().mode for b in boats[:2]]
    assert outcome.status == "held"
    assert (outcome.holds[0].rule, outcome.holds[0].vessel) == ("link", "follower2")
    assert modes == [MODE_LOITER, MODE_LOITER]


def test_boats_steered_together_hold_on_separation(run_dir):
    # follower1 sails west of the leader; a strong current sets it east onto the leader
    plan, opts = voyage(run_dir, None, off_track_m=1000.0)
    # (time scale 20: a boat in a current drifts while the fleet is armed and started, and
    # at 40 a loaded machine let it drift past the leader and out of its fence before the start;
    # at 20 it held on separation with both cores busy beside it)
    configs = [{}, {"current_mps": 1.5, "current_deg": 90.0}, {}]
    with sim_boats(configs, time_scale=20.0) as (connections, boats, _):
        outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)), opts,
                             out=io.StringIO())
        modes = [b.view().mode for b in boats]
    assert outcome.status == "held"
    assert outcome.holds[0].rule == "separation"
    # the boat set east is one of the pair (which neighbour it reaches first depends on how far
    # it drifted while the fleet armed, and that on the machine's load)
    assert "follower1" in outcome.holds[0].vessel.split("+")
    assert modes == [MODE_LOITER] * 3


def test_boat_pushed_off_its_track_holds(run_dir):
    plan, opts = voyage(run_dir, None)
    configs = [{}, {}, {"current_mps": 0.9, "current_deg": 315.0}]
    with sim_boats(configs, time_scale=SCALE) as (connections, boats, _):
        outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)), opts,
                             out=io.StringIO())
        modes = [b.view().mode for b in boats]
    assert outcome.status == "held"
    assert (outcome.holds[0].rule, outcome.holds[0].vessel) == ("track", "follower2"), outcome
    assert f"limit {plan.off_track_m:.1f} m" in outcome.holds[0].detail
    assert modes == [MODE_LOITER] * 3
    _, holds = read_holds(outcome.log_path)
    assert [h["action"] for h in holds] == ["hold", "end"] and holds[0]["rule"] == "track"


def read_holds(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        status = {m.name: m.metadata for m in reader.iter_metadata()}["usvplan.status"]
        holds = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/voyage/holds"])]
    return status, holds


def test_fleet_whose_missions_differ_is_not_started(run_dir):
    plan, opts = voyage(run_dir, None, upload=False)
    with sim_boats([{}, {}, {}], time_scale=SCALE) as (connections, boats, _):
        with pytest.raises(SafetyError, match="does not hold the mission"):
            run_voyage(plan, dict(zip(NAMES, connections, strict=True)), opts,
                       out=io.StringIO())
        views = [b.view() for b in boats]
    assert not any(v.armed for v in views)
    assert all(v.mode != MODE_AUTO for v in views)


def test_bad_input_exits_2_and_sends_nothing(run_dir, run_cli, tmp_path):
    from export_runs import text_run
    from mavlink_vehicle import free_udp_port

    with sim_boats([{}, {}], time_scale=SCALE) as (connections, boats, _):
        good = connections + [f"udpout:127.0.0.1:{free_udp_port()}"]
        base = ["run", str(run_dir), "--upload", "--heartbeat-timeout", "0.5"]
        result = run_cli(*base, *connect_args(good))
        assert_one_line_error(result, "'follower2'", "no heartbeat", "nothing was sent")
        result = run_cli(*base, *connect_args(good, ["leader", "follower1", "ghost"]))
        assert_one_line_error(result, "'ghost'", "is not in the run")
        result = run_cli(*base, *connect_args(connections, ["leader", "follower1"]))
        assert_one_line_error(result, "'follower2'", "has no --connect")
        result = run_cli(*base, "--connect", "leader=localhost:1")
        assert_one_line_error(result, "'localhost:1'", "not a MAVLink connection")
        result = run_cli(*base, "--resume", "sometimes", *connect_args(good))
        assert_one_line_error(result, "--resume 'sometimes'")
        views = [b.view() for b in boats]
    assert all(v.mission_items <= 1 and not v.armed for v in views)  # nothing uploaded
    result = run_cli("run", str(text_run(tmp_path)), "--connect", "leader=udpout:127.0.0.1:9",
                     "--connect", "f1=udpout:127.0.0.1:9")
    assert_one_line_error(result, "has no missions")
    result = run_cli("run", str(tmp_path / "nope"), "--connect", "leader=udpout:127.0.0.1:9")
    assert_one_line_error(result, "run folder not found")
    assert not list(run_dir.glob("voyage-*.mcap.*"))  # no half-written log


def test_ctrl_c_holds_every_vessel_and_finishes_the_log(run_dir):
    with sim_boats([{}, {}, {}], time_scale=5.0) as (connections, boats, _):
        before = set(run_dir.glob("voyage-*.mcap"))
        proc = started_run_process(run_dir, connections)
        try:
            time.sleep(0.5)
            assert [b.view().mode for b in boats] == [MODE_AUTO] * 3
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=30)
        finally:
            proc.kill()
        modes = [b.view().mode for b in boats]
    assert proc.returncode == 130, err
    assert modes == [MODE_LOITER] * 3
    (log,) = set(run_dir.glob("voyage-*.mcap")) - before
    status, _ = read_holds(log)
    assert status["status"] == "interrupted"


def test_operator_resume_then_ctrl_c(run_dir):
    import _thread

    plan, opts = voyage(run_dir, None, resume=ResumePolicy("operator"))
    configs = [{}, {}, {"current_mps": 0.9, "current_deg": 315.0}]
    read_fd, write_fd = os.pipe()
    typed = []

    def operator(modes_set):
        def wait_for(done):
            deadline = time.monotonic() + 30
            while not done() and time.monotonic() < deadline:
                time.sleep(0.02)
        wait_for(lambda: MODE_LOITER in modes_set)  # started, then held
        os.write(write_fd, b"resume\n")
        typed.append("resume")
        # resumed, and held again at once as it is still off its track: too brief an AUTO for
        # the view to show, so follow the modes the boat was told
        wait_for(lambda: modes_set[-2:] == [MODE_AUTO, MODE_LOITER] and modes_set.count(
            MODE_LOITER) >= 2)
        time.sleep(0.3)
        _thread.interrupt_main()

    stdin = open(read_fd, encoding="utf-8")  # noqa: SIM115 - closed after its reader ends
    with sim_boats(configs, time_scale=SCALE) as (connections, boats, _):
        modes_set = []
        tell_mode = boats[0]._set_mode

        def recording(base_mode, custom_mode):
            modes_set.append(custom_mode)
            return tell_mode(base_mode, custom_mode)

        boats[0]._set_mode = recording
        threading.Thread(target=operator, args=(modes_set,), daemon=True).start()
        # interrupt_main does nothing where SIGINT is ignored (pytest as a shell's background job)
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            with pytest.raises(KeyboardInterrupt):
                run_voyage(plan, dict(zip(NAMES, connections, strict=True)), opts,
                           out=io.StringIO(), stdin=stdin)
        finally:
            signal.signal(signal.SIGINT, previous)
        modes = [b.view().mode for b in boats]
    os.close(write_fd)  # EOF ends the reader thread, then the file can close
    time.sleep(0.2)
    stdin.close()
    assert typed == ["resume"] and modes == [MODE_LOITER] * 3
    (log,) = sorted(run_dir.glob("voyage-*.mcap"), key=os.path.getmtime)[-1:]
    status, holds = read_holds(log)
    assert status["status"] == "interrupted"
    assert [h["action"] for h in holds][:3] == ["hold", "resume", "hold"]
    assert {h["rule"] for h in holds} == {"track"}
