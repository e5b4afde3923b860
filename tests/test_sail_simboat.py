"""The sim-boat over real localhost UDP: missions, arming, AUTO, speed, HOLD, current, ACKs.

Every test talks MAVLink to a SimBoat through real sockets (pymavlink on both
sides), with bounded waits; the simulated clock runs fast (time_scale) so a
few hundred metres of mission take a few wall seconds.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_one_line_error
from export_fixtures import make_grid, make_plan, make_track
from export_runs import geo_run, write_run
from pymavlink.dialects.v20 import ardupilotmega as m2

from usvplan.export.missions.upload import open_link, upload_missions
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.export.summary import read_summary
from usvplan.simboat.boat_model import TangentPlane
from usvplan.simboat.launch import start_fleet_sims

MAV_CMD_ARM = m2.MAV_CMD_COMPONENT_ARM_DISARM
MAV_CMD_DO_SET_MODE = m2.MAV_CMD_DO_SET_MODE
MAV_CMD_MISSION_START = m2.MAV_CMD_MISSION_START
MAV_CMD_DO_CHANGE_SPEED = m2.MAV_CMD_DO_CHANGE_SPEED
MAV_CMD_REQUEST_MESSAGE = m2.MAV_CMD_REQUEST_MESSAGE
MAV_CMD_SET_MESSAGE_INTERVAL = m2.MAV_CMD_SET_MESSAGE_INTERVAL
ACCEPTED, DENIED = m2.MAV_RESULT_ACCEPTED, m2.MAV_RESULT_DENIED
UNSUPPORTED, FAILED = m2.MAV_RESULT_UNSUPPORTED, m2.MAV_RESULT_FAILED
HOLD, LOITER, AUTO = m2.ROVER_MODE_HOLD, m2.ROVER_MODE_LOITER, m2.ROVER_MODE_AUTO
ARMED_FLAG = m2.MAV_MODE_FLAG_SAFETY_ARMED

# A zig-zag with three right-angle turns in the water of the export fixtures' reach
# (plane metres), flown at 1 m/s: 405 m.
ZIGZAG_XY_M = [(25.0, 145.0), (100.0, 145.0), (100.0, 55.0), (250.0, 55.0), (250.0, 145.0)]


class Gcs:
    """A minimal ground station on one link: heartbeats, commands, a log of what came in."""

    def __init__(self, connection: str, sysid: int = 255) -> None:
        self.link = open_link(connection, source_system=sysid)
        self.texts: list[str] = []
        self.reached: list[int] = []
        self.next_beat = 0.0
        beat = self.recv("HEARTBEAT", 5.0)
        assert beat is not None, f"no heartbeat from {connection}"
        self.target = beat.get_srcSystem()

    def close(self) -> None:
        self.link.close()

    def beat(self) -> None:
        if time.monotonic() >= self.next_beat:
            self.link.mav.heartbeat_send(6, 8, 0, 0, 0)
            self.next_beat = time.monotonic() + 0.5

    def recv(self, types, timeout_s=5.0, cond=lambda m: True):
        deadline = time.monotonic() + timeout_s
        types = [types] if isinstance(types, str) else list(types)
        while time.monotonic() < deadline:
            self.beat()
            msg = self.link.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
            if msg.get_type() == "MISSION_ITEM_REACHED":
                self.reached.append(int(msg.seq))
            if msg.get_type() in types and cond(msg):
                return msg
        return None

    def command(self, command: int, *params: float, as_int: bool = False) -> int | None:
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        for _ in range(3):
            if as_int:
                self.link.mav.command_int_send(self.target, 1, 0, command, 0, 0, *p[:4],
                                               int(p[4]), int(p[5]), p[6])
            else:
                self.link.mav.command_long_send(self.target, 1, command, 0, *p)
            ack = self.recv("COMMAND_ACK", 1.5, lambda m: m.command == command)
            if ack is not None:
                return int(ack.result)
        return None

    def mode(self, mode: int) -> int | None:
        return self.command(MAV_CMD_DO_SET_MODE, 1, mode)

    def position(self, timeout_s: float = 3.0):
        return self.recv("GLOBAL_POSITION_INT", timeout_s)


@pytest.fixture
def gcs_for():
    opened: list[Gcs] = []

    def make(connection: str) -> Gcs:
        g = Gcs(connection)
        opened.append(g)
        return g

    yield make
    for g in opened:
        g.close()


def zigzag_run(tmp_path: Path) -> Path:
    grid = make_grid()
    leader = make_track(grid, "leader", "leader", ZIGZAG_XY_M, 1.0)
    return write_run(tmp_path / "zigzag", grid, make_plan((leader,)))


def mission_xy(run: Path, vessel: str, plane: TangentPlane) -> np.ndarray:
    items = read_waypoints(run / f"{vessel}.waypoints")
    return np.array([plane.to_xy_m(i.lat_deg, i.lon_deg) for i in items[1:]
                     if i.command == 16])


def distance_to_polyline(p: np.ndarray, line: np.ndarray) -> float:
    best = math.inf
    for a, b in zip(line[:-1], line[1:], strict=True):
        ab = b - a
        t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
        best = min(best, float(np.hypot(*(p - (a + t * ab)))))
    return best


def start_auto(gcs: Gcs) -> int:
    """Arm and start the mission; the boat's time_boot_ms just after the start."""
    assert gcs.recv("GPS_RAW_INT", 5.0, lambda m: m.fix_type >= 3) is not None
    assert gcs.command(MAV_CMD_ARM, 1) == ACCEPTED
    assert gcs.command(MAV_CMD_MISSION_START, 0, 0) == ACCEPTED
    started_ms = int(gcs.position().time_boot_ms)
    assert gcs.recv("HEARTBEAT", 3.0, lambda m: m.custom_mode == AUTO) is not None
    return started_ms


def speed_over(gcs: Gcs, plane: TangentPlane, span_ms: int = 8000) -> tuple[float, float]:
    """Ground speed (m/s) over ``span_ms`` of the boat's own clock; and its east share."""
    first = gcs.position()
    last = gcs.recv("GLOBAL_POSITION_INT", 5.0,
                    lambda m: m.time_boot_ms - first.time_boot_ms >= span_ms)
    a = np.array(plane.to_xy_m(first.lat / 1e7, first.lon / 1e7))
    b = np.array(plane.to_xy_m(last.lat / 1e7, last.lon / 1e7))
    dt_s = (last.time_boot_ms - first.time_boot_ms) / 1000.0
    return float(np.hypot(*(b - a))) / dt_s, float(b[0] - a[0]) / dt_s


def test_upload_with_the_cli_and_read_back(tmp_path, run_cli, gcs_for):
    run = geo_run(tmp_path)
    with start_fleet_sims(2, time_scale=5) as fleet:
        result = run_cli("upload", run, "--connect", f"leader={fleet[0]}", "--connect",
                         f"f1={fleet[1]}", "--timeout", "0.5")
        assert result.code == 0, result.err
        assert "read back identical" in result.out and "(system 2)" in result.out
        # read the mission back ourselves: every item as in the file, item 0 the boat's home
        gcs = gcs_for(fleet[0])
        gcs.link.mav.mission_request_list_send(gcs.target, 1, 0)
        count = gcs.recv("MISSION_COUNT", 3.0)
        items = read_waypoints(run / "leader.waypoints")
        assert count.count == len(items)
        for item in items[1:]:
            gcs.link.mav.mission_request_int_send(1, 1, item.seq, 0)
            back = gcs.recv("MISSION_ITEM_INT", 3.0, lambda m, s=item.seq: m.seq == s)
            assert (back.command, back.x, back.y) == (
                item.command, round(item.lat_deg * 1e7), round(item.lon_deg * 1e7))
        view = fleet.boats[0].view()
        assert view.home == pytest.approx((items[0].lat_deg, items[0].lon_deg), abs=1e-7)
        assert (view.lat_deg, view.lon_deg) == pytest.approx(view.home, abs=1e-9)
        # the fence and rally points were stored too
        gcs.link.mav.mission_request_list_send(1, 1, 1)
        assert gcs.recv("MISSION_COUNT", 3.0, lambda m: m.mission_type == 1).count > 0


def test_arming_needs_a_fix_and_a_mission(tmp_path, gcs_for):
    run = zigzag_run(tmp_path)
    start = read_waypoints(run / "leader.waypoints")[0]
    per_boat = [{"fix_delay_s": 1e6}, {"fix_delay_s": 0.0}]
    with start_fleet_sims(2, per_boat=per_boat, start=(start.lat_deg, start.lon_deg)) as fleet:
        no_fix, no_mission = gcs_for(fleet[0]), gcs_for(fleet[1])
        assert no_fix.recv("GPS_RAW_INT", 3.0).fix_type < 3
        assert no_fix.command(MAV_CMD_ARM, 1) == FAILED
        assert no_fix.recv("STATUSTEXT", 2.0, lambda m: "fix" in m.text) is not None
        assert no_mission.recv("GPS_RAW_INT", 3.0, lambda m: m.fix_type == 3) is not None
        assert no_mission.command(MAV_CMD_ARM, 1) == FAILED
        assert no_mission.recv("STATUSTEXT", 2.0, lambda m: "mission" in m.text) is not None
        assert no_mission.mode(AUTO) == FAILED  # "No Mission. Can't set AUTO."
        beat = no_mission.recv("HEARTBEAT", 2.0)
        assert not beat.base_mode & ARMED_FLAG and beat.custom_mode == HOLD
        # with a mission it arms
        [report] = upload_missions(run, {"leader": fleet[1]}, timeout_s=0.5)
        assert report.ok, report.detail
        assert no_mission.command(MAV_CMD_ARM, 1) == ACCEPTED
        assert no_mission.recv("HEARTBEAT", 2.0, lambda m: m.base_mode & ARMED_FLAG)
        assert no_fix.command(MAV_CMD_ARM, 1) == FAILED  # still no fix


def test_auto_flies_the_mission_along_the_planned_track(tmp_path, gcs_for):
    run = zigzag_run(tmp_path)
    with start_fleet_sims(1, time_scale=100) as fleet:
        assert upload_missions(run, {"leader": fleet[0]}, timeout_s=0.5)[0].ok
        gcs = gcs_for(fleet[0])
        home = read_waypoints(run / "leader.waypoints")[0]
        plane = TangentPlane(home.lat_deg, home.lon_deg)
        line = mission_xy(run, "leader", plane)
        last_seq = len(read_waypoints(run / "leader.waypoints")) - 1
        t_ms = [start_auto(gcs)]
        off_track: list[float] = []
        deadline = time.monotonic() + 9.0
        while time.monotonic() < deadline and last_seq not in gcs.reached:
            msg = gcs.recv("GLOBAL_POSITION_INT", 1.0)
            if msg is not None:
                p = np.array(plane.to_xy_m(msg.lat / 1e7, msg.lon / 1e7))
                off_track.append(distance_to_polyline(p, line))
                t_ms.append(int(msg.time_boot_ms))
        reached = gcs.reached
        assert reached == sorted(reached) and last_seq in reached, reached
        assert {1, 3, 4, 5, 6} <= set(reached)
        assert max(off_track) < 2.5, max(off_track)  # a unicycle rounding right angles
        assert np.median(off_track) < 0.3
        # time_boot_ms is the boat's own (fast) clock: ~405 s of mission at 1 m/s
        assert 380_000 < t_ms[-1] - t_ms[0] < 480_000
        assert any("Mission Complete" in t for t in gcs.texts) or gcs.recv(
            "STATUSTEXT", 2.0, lambda m: "Mission Complete" in m.text)
        end = fleet.boats[0].view()
        p_end = np.array(plane.to_xy_m(end.lat_deg, end.lon_deg))
        assert float(np.hypot(*(p_end - line[-1]))) < 2.5


def test_change_speed_obeyed_up_to_top_speed(tmp_path, gcs_for):
    run = geo_run(tmp_path)  # straight legs east at 1 m/s (f1: 1.0 then 1.25)
    with start_fleet_sims(1, time_scale=40) as fleet:
        assert upload_missions(run, {"f1": fleet[0]}, timeout_s=0.5)[0].ok
        gcs = gcs_for(fleet[0])
        home = read_waypoints(run / "f1.waypoints")[0]
        plane = TangentPlane(home.lat_deg, home.lon_deg)
        start_auto(gcs)
        assert gcs.command(MAV_CMD_DO_CHANGE_SPEED, 1, 0.6, -1) == ACCEPTED
        gcs.recv("GLOBAL_POSITION_INT", 2.0)
        speed, _ = speed_over(gcs, plane, 6000)
        assert speed == pytest.approx(0.6, abs=0.03)
        assert gcs.command(MAV_CMD_DO_CHANGE_SPEED, 1, 5.0, -1) == ACCEPTED
        gcs.recv("GLOBAL_POSITION_INT", 2.0)
        speed, _ = speed_over(gcs, plane, 6000)
        assert speed == pytest.approx(1.2, abs=0.03)  # its top speed, not 5 m/s
        assert gcs.command(MAV_CMD_DO_CHANGE_SPEED, 2, 1.0, -1) == DENIED  # climb speed


def test_hold_stops_or_drifts_with_the_current_and_auto_resumes(tmp_path, gcs_for):
    run = geo_run(tmp_path)
    per_boat = [{}, {"current_mps": 0.3, "current_deg": 0.0}]  # the second: current north
    with start_fleet_sims(2, time_scale=40, per_boat=per_boat) as fleet:
        reports = upload_missions(run, {"leader": fleet[0], "f1": fleet[1]}, timeout_s=0.5)
        assert all(r.ok for r in reports)
        still, drifting = gcs_for(fleet[0]), gcs_for(fleet[1])
        for gcs in (still, drifting):
            start_auto(gcs)
            gcs.recv("GLOBAL_POSITION_INT", 2.0, lambda m: m.vy > 50)  # under way east
        for gcs in (still, drifting):
            assert gcs.mode(HOLD) == ACCEPTED
        for gcs, north_cms in ((still, 0), (drifting, 30)):
            msg = gcs.recv("GLOBAL_POSITION_INT", 4.0,
                           lambda m, n=north_cms: abs(m.vy) <= 1 and abs(m.vx - n) <= 1)
            assert msg is not None, "HOLD did not stop the motors"
        home = read_waypoints(run / "f1.waypoints")[0]
        plane = TangentPlane(home.lat_deg, home.lon_deg)
        speed, east = speed_over(drifting, plane, 4000)
        assert speed == pytest.approx(0.3, abs=0.01) and abs(east) < 0.01  # with the water
        speed, _ = speed_over(still, plane, 4000)
        assert speed < 0.01
        seq = still.recv("MISSION_CURRENT", 2.0).seq
        assert still.mode(AUTO) == ACCEPTED  # resumes the same item, under way again
        assert still.recv("GLOBAL_POSITION_INT", 3.0, lambda m: m.vy > 50) is not None
        assert still.recv("MISSION_CURRENT", 2.0).seq >= seq


def test_loiter_keeps_station_against_the_current(tmp_path, gcs_for):
    run = geo_run(tmp_path)
    with start_fleet_sims(1, time_scale=40, current_mps=0.3, current_deg=180.0) as fleet:
        assert upload_missions(run, {"leader": fleet[0]}, timeout_s=0.5)[0].ok
        gcs = gcs_for(fleet[0])
        start_auto(gcs)
        gcs.recv("GLOBAL_POSITION_INT", 2.0, lambda m: m.vy > 50)
        assert gcs.mode(LOITER) == ACCEPTED
        entered = gcs.position()
        plane = TangentPlane(entered.lat / 1e7, entered.lon / 1e7)
        far = 0.0
        while True:  # 60 s of the boat's clock
            msg = gcs.position()
            far = max(far, math.hypot(*plane.to_xy_m(msg.lat / 1e7, msg.lon / 1e7)))
            if msg.time_boot_ms - entered.time_boot_ms > 60_000:
                break
        # it coasts past the point (1 m/s, 1 m/s²), then holds within LOIT_RADIUS (2 m)
        assert far < 3.0
        end = fleet.boats[0].view()
        assert math.hypot(*plane.to_xy_m(end.lat_deg, end.lon_deg)) <= 2.1


def test_tcp_link_and_mission_set_current(tmp_path, gcs_for):
    run = zigzag_run(tmp_path)
    with start_fleet_sims(1, per_boat=[{"connect": "tcpin:127.0.0.1:0"}]) as fleet:
        assert fleet[0].startswith("tcp:127.0.0.1:")
        assert upload_missions(run, {"leader": fleet[0]}, timeout_s=0.5)[0].ok
        gcs = gcs_for(fleet[0])
        gcs.link.mav.mission_set_current_send(1, 1, 5)
        assert gcs.recv("MISSION_CURRENT", 2.0, lambda m: m.seq == 5) is not None


def test_current_and_speed_bias_push_the_boat_as_configured(tmp_path, gcs_for):
    run = zigzag_run(tmp_path)  # its first leg: 75 m east at 1 m/s
    per_boat = [{"speed_bias": 0.8}, {"current_mps": 0.3, "current_deg": 90.0},
                {"current_mps": 0.3, "current_deg": 0.0}]
    with start_fleet_sims(3, time_scale=20, per_boat=per_boat) as fleet:
        for conn in fleet:
            assert upload_missions(run, {"leader": conn}, timeout_s=0.5)[0].ok
        slow, pushed, crossed = (gcs_for(c) for c in fleet)
        started = [start_auto(gcs) for gcs in (slow, pushed, crossed)]
        home = read_waypoints(run / "leader.waypoints")[0]
        plane = TangentPlane(home.lat_deg, home.lon_deg)
        for gcs, t0 in zip((slow, pushed, crossed), started, strict=True):
            gcs.recv("GLOBAL_POSITION_INT", 3.0, lambda m, t=t0: m.time_boot_ms > t + 10_000)
        assert speed_over(slow, plane, 10_000)[0] == pytest.approx(0.8, abs=0.02)
        # a following current: it holds its 1 m/s over the ground (as ArduPilot Rover does)
        assert speed_over(pushed, plane, 10_000)[0] == pytest.approx(1.0, abs=0.02)
        # a cross current: LOS settles where atan(e / Δ) = asin(c / u) (north of the leg;
        # the boat drifted north while it waited, disarmed, for the start), u its speed
        # through the water: 1 m/s over the ground along its heading ψ, sin ψ = -c / u, so
        # u = 1 - c sin ψ = 1 + c² / u
        msg = crossed.recv("GLOBAL_POSITION_INT", 3.0,
                           lambda m: m.time_boot_ms > started[2] + 40_000)
        _, y = plane.to_xy_m(msg.lat / 1e7, msg.lon / 1e7)
        lookahead = 2.0 * 1.2 / 1.5
        u = (1.0 + math.sqrt(1.0 + 4 * 0.3**2)) / 2.0
        assert y == pytest.approx(lookahead * math.tan(math.asin(0.3 / u)), abs=0.05)


def test_every_command_gets_an_ack(tmp_path, gcs_for):
    with start_fleet_sims(1, start=(30.5, 114.3)) as fleet:
        gcs = gcs_for(fleet[0])
        assert gcs.command(MAV_CMD_MISSION_START, 1, 5) == DENIED  # Rover: first/last unsupported
        assert gcs.command(MAV_CMD_DO_CHANGE_SPEED, 1, 1.0, -1) == FAILED  # nothing to do in HOLD
        assert gcs.command(183, 1, 1500) == UNSUPPORTED  # DO_SET_SERVO: not on this boat
        assert gcs.command(31000) == UNSUPPORTED
        assert gcs.mode(LOITER) == ACCEPTED
        assert gcs.command(MAV_CMD_DO_SET_MODE, 1, 99) == FAILED
        assert gcs.command(MAV_CMD_ARM, 0, as_int=True) == ACCEPTED  # COMMAND_INT too
        assert gcs.command(MAV_CMD_SET_MESSAGE_INTERVAL, 33, 100_000) == ACCEPTED
        gcs.link.mav.command_long_send(1, 1, MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
        version = gcs.recv("AUTOPILOT_VERSION", 2.0)
        assert bytes(version.flight_custom_version).startswith(b"usvplan")
        ack = gcs.recv("COMMAND_ACK", 2.0, lambda m: m.command == MAV_CMD_REQUEST_MESSAGE)
        assert ack.result == ACCEPTED
        gcs.link.mav.set_mode_send(1, 1, HOLD)
        ack = gcs.recv("COMMAND_ACK", 2.0, lambda m: m.command == 11)  # SET_MODE's id
        assert ack is not None and ack.result == ACCEPTED
        assert gcs.recv("HEARTBEAT", 2.0, lambda m: m.custom_mode == HOLD) is not None


def test_says_it_is_a_simulator_boat(gcs_for):
    with start_fleet_sims(1, name="alpha", start=(30.5, 114.3)) as fleet:
        gcs = gcs_for(fleet[0])
        text = gcs.recv("STATUSTEXT", 3.0, lambda m: "SIMULATOR" in m.text)
        assert text is not None and text.text.startswith("usvplan sim-boat: SIMULATOR alpha1")
        beat = gcs.recv("HEARTBEAT", 2.0)
        assert (beat.type, beat.autopilot, beat.custom_mode) == (11, 3, HOLD)
        assert beat.base_mode & 1  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def test_sim_boat_processes_upload_and_stop_cleanly(tmp_path, gcs_for):
    run = geo_run(tmp_path)
    with start_fleet_sims(2, processes=True, time_scale=5,
                          per_boat=[{}, {"name": "beta"}]) as fleet:
        reports = upload_missions(run, {"leader": fleet[0], "f1": fleet[1]}, timeout_s=0.5)
        assert [r.ok for r in reports] == [True, True], [r.detail for r in reports]
        assert "(system 2)" in reports[1].line()
        gcs = gcs_for(fleet[1])  # the process took its options: name, time scale
        text = gcs.recv("STATUSTEXT", 3.0, lambda m: "SIMULATOR" in m.text)
        assert text.text == "usvplan sim-boat: SIMULATOR beta time x5"
        procs = fleet.processes
    assert [p.returncode for p in procs] == [0, 0]


@pytest.mark.parametrize("args, needle", [
    (["--connect", "bogus"], "bogus"),
    (["--connect", "udpin:127.0.0.1:0", "--speed-bias", "-1"], "--speed-bias"),
    (["--connect", "udpin:127.0.0.1:0", "--start", "95,10"], "95,10"),
    (["--connect", "udpin:127.0.0.1:0", "--sysid", "300"], "300"),
    (["--connect", "udpin:127.0.0.1:0", "--time-scale", "0"], "--time-scale"),
])
def test_bad_options_are_one_line_exit_2(run_cli, args, needle):
    assert_one_line_error(run_cli("sim-boat", *args), needle)


@pytest.fixture(scope="module")
def planned_triangle(tmp_path_factory):
    """A real ``usvplan plan --fleet triangle`` run folder (the run tests' tiny chart)."""
    from sail_runs import tiny_triangle_run

    return tiny_triangle_run(tmp_path_factory.mktemp("planned"))


@pytest.mark.slow
def test_a_planned_triangle_uploads_and_sails_on_its_clock(planned_triangle, run_cli, gcs_for):
    run = planned_triangle
    names = ("leader", "follower1", "follower2")
    planned_s = {v["name"]: v["waypoints"][-1]["t_s"] for v in read_summary(run)["vessels"]}
    with start_fleet_sims(3, time_scale=100) as fleet:
        result = run_cli("upload", run, *[a for n, c in zip(names, fleet, strict=True)
                                          for a in ("--connect", f"{n}={c}")])
        assert result.code == 0 and result.out.count("read back identical") == 3, result.out
        stations = [gcs_for(c) for c in fleet]
        for gcs in stations:  # 50 Hz of wall clock: 2 s of the boats' clock at x100
            assert gcs.command(MAV_CMD_SET_MESSAGE_INTERVAL, 33, 20_000) == ACCEPTED
        started = [start_auto(gcs) for gcs in stations]
        last_seq = {n: len(read_waypoints(run / f"{n}.waypoints")) - 1 for n in names}
        arrived: dict[str, int] = {}
        off: dict[str, float] = dict.fromkeys(names, 0.0)
        home = read_waypoints(run / "leader.waypoints")[0]
        plane = TangentPlane(home.lat_deg, home.lon_deg)
        lines = {n: mission_xy(run, n, plane) for n in names}
        deadline = time.monotonic() + 15.0
        while len(arrived) < 3 and time.monotonic() < deadline:
            for name, gcs in zip(names, stations, strict=True):
                msg = gcs.recv("GLOBAL_POSITION_INT", 0.2)
                if msg is None or name in arrived:
                    continue
                p = np.array(plane.to_xy_m(msg.lat / 1e7, msg.lon / 1e7))
                off[name] = max(off[name], distance_to_polyline(p, lines[name]))
                if last_seq[name] in gcs.reached:
                    arrived[name] = msg.time_boot_ms
        assert set(arrived) == set(names), arrived
        for k, name in enumerate(names):
            sailed_s = (arrived[name] - started[k]) / 1000.0
            # open loop, no disturbance: on the plan's clock within 3 % (plus the 2 s sampling)
            assert sailed_s == pytest.approx(planned_s[name], rel=0.03, abs=2.0), name
            assert off[name] < 3.0, (name, off[name])
