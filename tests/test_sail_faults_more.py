"""More faults ``usvplan run`` survives, on localhost against sim-boats (issue 21 item 4).

- autopilots that refuse MAV_CMD_SET_MESSAGE_INTERVAL: ``run`` falls back to
  REQUEST_DATA_STREAM, reports the rates each vessel really sends, and refuses
  to start (exit 1, nothing armed) when a position stream is slower than 2 Hz;
- a boat that reboots mid-voyage: the fleet is held, the plan clock keeps its
  place, the boat's mission is checked again, it is armed at its mission item,
  and the fleet resumes and completes;
- sim-boats for a run planned in a current sail in that current.

The UDP relay and the voyage helpers are those of ``test_sail_voyage_faults``.
"""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from sail_runs import NAMES, connect_args, sim_boats, tiny_triangle_run
from test_sail_voyage_faults import in_thread, opts, read_log, relayed, wait_for

from usvplan.chart.store import load_grid, save_grid
from usvplan.cli.main import main
from usvplan.sail.command_socket import send_command
from usvplan.sail.link import MODE_AUTO, MODE_LOITER
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy
from usvplan.simboat import vehicle
from usvplan.simboat.launch import run_current_grid, start_fleet_sims


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("more"))


def logs_of(path):
    return [d["message"] for topic, _, d in read_log(path) if topic == "/log"]


# --- autopilots that refuse SET_MESSAGE_INTERVAL -----------------------------------------------

def test_refused_message_interval_falls_back_to_data_streams_and_reports_rates(run_dir):
    plan = load_voyage_plan(run_dir, list(NAMES))
    # the boats stream at 1 Hz of their own and take only REQUEST_DATA_STREAM
    with sim_boats([{}, {}, {}], time_scale=10.0, stream_hz=1.0, refuse_message_interval=True,
                   run_dir=run_dir) as (connections, boats, _):
        links = dict(zip(NAMES, connections, strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("end")))
        wait_for(lambda: [b.view().mode for b in boats] == [MODE_AUTO] * 3)
        wait_for(lambda: send_command(run_dir, "end").startswith("ok"), 20.0)  # once sailing
        thread.join(timeout=30)
        modes = [b.view().mode for b in boats]
    assert "error" not in result, result
    assert modes == [MODE_LOITER] * 3
    lines = [m for m in logs_of(result["outcome"].log_path) if ": sends " in m]
    assert [m.split(":")[0] for m in lines] == list(NAMES), lines  # one line a vessel
    for line in lines:
        assert "SET_MESSAGE_INTERVAL UNSUPPORTED, then REQUEST_DATA_STREAM" in line, line
        hz = float(line.split("GLOBAL_POSITION_INT ")[1].split(" Hz")[0])
        assert hz > 4.0, line  # asked 10 Hz: far above the boats' own 1 Hz


def thin_positions(keep_every):
    """A mangle that lets through one GLOBAL_POSITION_INT in ``keep_every`` (to the ground)."""
    parser = mavlink2.MAVLink(None)
    seen = {"n": 0}

    def mangle(data, up):
        if up:
            return [data]
        msgs = parser.parse_buffer(data) or []
        if len(msgs) == 1 and msgs[0].get_type() == "GLOBAL_POSITION_INT":
            seen["n"] += 1
            if seen["n"] % keep_every:
                return []
        return [data]

    return mangle


def test_position_below_2_hz_refuses_the_start_nothing_armed(run_dir, capsys):
    with sim_boats([{}, {}, {}], time_scale=10.0, refuse_message_interval=True) as \
            (connections, boats, _), relayed(connections) as relays:
        relays[2].mangle = thin_positions(10)  # follower2's positions: ~1 Hz of the 10 asked
        code = main(["run", str(run_dir), *connect_args([r.connection for r in relays]),
                     "--upload", "--resume", "end", "--rate", "10", "--heartbeat-timeout", "5"])
        views = [b.view() for b in boats]
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and "position too slow: follower2" in err[0], err
    assert "nothing armed" in err[0]
    assert not any(v.armed for v in views)
    assert all(v.mode != MODE_AUTO for v in views)


# --- a boat that reboots mid-voyage --------------------------------------------------------------

def test_reboot_mid_voyage_holds_rechecks_and_resumes_on_the_same_clock(run_dir, monkeypatch):
    plan = load_voyage_plan(run_dir, list(NAMES))
    per_boat = [{}, {"reboot_after_s": 60.0}, {}]  # follower1 reboots 60 s into the voyage
    # the 455 s voyage at x20 (~25 s); the reboot's silence kept at 10 s of simulated time
    # (1 s wall at x10): silent longer, the rebooted boat falls behind onto its neighbour
    scale = 20.0
    monkeypatch.setattr(vehicle, "REBOOT_SILENT_S", 10.0 / scale)
    with sim_boats(per_boat, time_scale=scale, run_dir=run_dir) as (connections, boats, _):
        links = dict(zip(NAMES, connections, strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("auto-after", 1.0)))
        thread.join(timeout=150)
        rebooted = boats[1].reboots
        modes = [b.view().mode for b in boats]
    assert not thread.is_alive()
    assert "error" not in result, repr(result.get("error"))
    outcome = result["outcome"]
    assert rebooted == 1
    assert [(h.rule, h.vessel) for h in outcome.holds] == [("reboot", "follower1")], outcome.holds
    assert outcome.status == "complete", outcome  # resumed where it was, and finished
    assert modes == [MODE_LOITER] * 3
    msgs = read_log(outcome.log_path)
    logs = [d["message"] for topic, _, d in msgs if topic == "/log"]
    assert any("follower1: mission read back again, identical" in m for m in logs), logs
    assert any("follower1: ready again after its reboot at mission item" in m for m in logs)
    holds = [(t, d) for topic, t, d in msgs if topic == "/voyage/holds"]
    assert [d["action"] for _, d in holds] == ["hold", "resume"]
    held_ns, resumed_ns = holds[0][0], holds[1][0]
    # the plan clock keeps its place for the rebooted boat (its time_boot_ms began again)
    sched = [(t, d["plan_time_s"]) for topic, t, d in msgs
             if topic == "/voyage/follower1/schedule"]
    times = [p for _, p in sched]
    steps = [b - a for a, b in zip(times, times[1:], strict=False)]
    # never back to the new boot clock's 0 (a sample's worth of jitter at a hold), and
    # over the reboot about the time it was silent (twice its silence at most); in plan
    # seconds, a sample (10 Hz) is scale / 10 s of plan: the bounds of x10 (-1.5 s, 3 s)
    sample_s = scale / opts(None).message_rate_hz
    assert min(steps) > -1.5 * sample_s and max(steps) < 2 * vehicle.REBOOT_SILENT_S * scale, (
        min(steps), max(steps))
    before = max(p for t, p in sched if t <= held_ns)
    after = min(p for t, p in sched if t > resumed_ns)
    assert before > 50.0 and abs(after - before) < 3.0 * sample_s, (before, after)


# --- sim-boats in the run's current ------------------------------------------------------------

def test_sim_boats_for_a_run_sail_in_its_current(run_dir, tmp_path):
    assert run_current_grid(run_dir) is None  # planned in still water: nothing changes
    wet = tmp_path / "wet"
    shutil.copytree(run_dir, wet)
    grid = load_grid(wet / "grid.npz")
    flow = np.zeros((*grid.occupancy.shape, 2), np.float32)
    flow[..., 0] = 0.3  # east at 0.3 m/s everywhere
    save_grid(dataclasses.replace(grid, current_mps=flow), wet / "grid.npz")
    assert run_current_grid(wet) == str(wet / "grid.npz")
    start = load_voyage_plan(wet, list(NAMES)).files["leader"].mission[1]
    with start_fleet_sims(1, time_scale=20.0, run_dir=wet,
                          start=(start.lat_deg, start.lon_deg)) as fleet:
        boat = fleet.boats[0]
        assert boat.config.current_grid == str(wet / "grid.npz")
        wait_for(lambda: boat.t_s > 20.0, 20.0)
        view = boat.view()
    east_m = (view.lon_deg - start.lon_deg) * 111320.0 * math.cos(math.radians(start.lat_deg))
    assert east_m == pytest.approx(0.3 * view.t_s, rel=0.1)  # drifting in HOLD with the plan's


# --- the sim-boat command line --------------------------------------------------------------------

def test_sim_boat_process_refuses_intervals_and_reboots_on_sigusr1():
    import signal

    from pymavlink import mavutil

    with start_fleet_sims(1, processes=True, time_scale=10.0, start=(30.5, 114.3),
                          refuse_message_interval=True) as fleet:
        gcs = mavutil.mavlink_connection(fleet[0], source_system=255)
        try:
            gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
            gcs.mav.command_long_send(1, 1, 511, 0, 33, 1e5, 0, 0, 0, 0, 0)
            ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
            assert ack is not None and ack.result == mavlink2.MAV_RESULT_UNSUPPORTED
            first = gcs.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
            wait_for(lambda: (m := gcs.recv_match(type="GLOBAL_POSITION_INT", blocking=True,
                                                 timeout=1)) is not None
                     and m.time_boot_ms > first.time_boot_ms + 10_000, 10.0)
            fleet.processes[0].send_signal(signal.SIGUSR1)
            wait_for(lambda: (m := gcs.recv_match(type="GLOBAL_POSITION_INT", blocking=True,
                                                 timeout=1)) is not None
                     and m.time_boot_ms < 5_000, 10.0)  # its clock started again
        finally:
            gcs.close()


def test_sim_boat_bad_reboot_time_is_exit_2_naming_it(run_cli):
    result = run_cli("sim-boat", "--connect", "udpin:127.0.0.1:0", "--reboot-after-s", "-1")
    assert result.code == 2
    assert "--reboot-after-s" in result.err.strip().splitlines()[-1], result.err
