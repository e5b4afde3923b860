"""The sim-boat's pure parts: the hull model, the autopilot's AUTO logic, the configuration."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest
from export_fixtures import make_grid, make_plan, make_track
from export_runs import write_run
from hypothesis import given
from hypothesis import strategies as st

from usvplan.cli.main import build_parser
from usvplan.cli.sim_boat import _config
from usvplan.errors import ParameterError
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.simboat.boat_model import (
    BoatLimits,
    BoatState,
    Demand,
    TangentPlane,
    Water,
    compass_deg_to_plane_rad,
    plane_rad_to_compass_deg,
    step,
)
from usvplan.simboat.launch import SimBoatConfig, config_to_args
from usvplan.simboat.pilot import MODE_AUTO, MODE_HOLD, Autopilot, PilotSettings


@given(st.floats(-60, 60), st.floats(-179, 179), st.floats(-3000, 3000), st.floats(-3000, 3000))
def test_tangent_plane_round_trips(lat, lon, x, y):
    plane = TangentPlane(lat, lon)
    back = plane.to_xy_m(*plane.to_latlon_deg(x, y))
    assert back == pytest.approx((x, y), abs=1e-6)


def test_tangent_plane_scale_matches_wgs84():
    plane = TangentPlane(30.5, 114.3)
    # one arc-minute of latitude at 30.5 N is 1847.6 m on WGS84 (meridional radius)
    assert plane.to_xy_m(30.5 + 1 / 60, 114.3)[1] == pytest.approx(1847.6, abs=0.5)


def test_headings_compass_and_plane():
    assert plane_rad_to_compass_deg(0.0) == pytest.approx(90.0)  # east
    assert plane_rad_to_compass_deg(math.pi / 2) == pytest.approx(0.0)  # north
    assert compass_deg_to_plane_rad(180.0) == pytest.approx(-math.pi / 2)  # south


def test_current_flows_toward_its_direction():
    w = Water.from_current(0.3, 90.0)
    assert (w.current_east_mps, w.current_north_mps) == pytest.approx((0.3, 0.0), abs=1e-12)


def test_step_is_deterministic_and_respects_the_limits():
    limits, water = BoatLimits(1.2, 1.5, 1.0), Water(0.1, -0.2, 0.9)
    a = b = BoatState(0.0, 0.0, 0.0)
    for _ in range(200):
        a = step(a, Demand(math.pi, 5.0), limits, water, 0.05)
        b = step(b, Demand(math.pi, 5.0), limits, water, 0.05)
    assert a == b
    assert a.speed_mps == pytest.approx(0.9 * 1.2)  # top speed, then the bias
    first = step(BoatState(0.0, 0.0, 0.0), Demand(math.pi / 2, 1.0), limits, Water(), 0.1)
    assert first.heading_rad == pytest.approx(0.15)  # turn rate limit
    assert first.speed_mps == pytest.approx(0.1)  # acceleration limit


def test_motors_off_coasts_to_a_stop_and_drifts():
    limits, water = BoatLimits(), Water.from_current(0.3, 0.0)
    s = BoatState(0.0, 0.0, 0.0, 1.2)
    for _ in range(100):
        s = step(s, Demand.motors_off(), limits, water, 0.05)
    assert s.speed_mps == 0.0
    assert s.ground_velocity_mps(water) == pytest.approx((0.0, 0.3))


def _pilot_on(run: Path) -> tuple[Autopilot, BoatState]:
    items = read_waypoints(run / "leader.waypoints")
    plane = TangentPlane(items[0].lat_deg, items[0].lon_deg)
    pilot = Autopilot(BoatLimits(), PilotSettings(), plane)
    pilot.load_mission(items, None)
    pilot.home_xy = (0.0, 0.0)
    assert pilot.arm(True, has_fix=True, here_xy=(0.0, 0.0))[0] == "ACCEPTED"
    state = BoatState(0.0, 0.0, 0.0)
    assert pilot.set_mode(MODE_AUTO, state)[0] == "ACCEPTED"
    return pilot, state


def test_auto_holds_at_a_waypoint_for_its_hold_time(tmp_path):
    grid = make_grid()
    pts = [(25.0, 145.0), (75.0, 145.0), (125.0, 145.0)]
    track = make_track(grid, "leader", "leader", pts, [1.0, 1.0])
    # a wait of 30 s at the middle point: the exporter writes it as param1 of that waypoint
    wps = list(track.waypoints)
    wps.insert(2, replace(wps[1], t_s=wps[1].t_s + 30.0))
    wps[3] = replace(wps[3], t_s=wps[3].t_s + 30.0)
    track = replace(track, waypoints=tuple(wps))
    run = write_run(tmp_path / "hold", grid, make_plan((track,)))
    holds = [i.params[0] for i in read_waypoints(run / "leader.waypoints") if i.command == 16]
    assert 30.0 in holds
    pilot, s = _pilot_on(run)
    t, reached_at, limits, water = 0.0, {}, BoatLimits(), Water()
    while t < 200.0:
        s = step(s, pilot.demand(s, t), limits, water, 0.05)
        t += 0.05
        for e in pilot.take_events():
            if e.kind == "reached":
                reached_at.setdefault(e.seq, t)
    seqs = sorted(reached_at)
    middle, last = seqs[-2], seqs[-1]
    # 50 m at 1 m/s (less the 2 m radius), 30 s of hold, then 50 m more
    assert reached_at[middle] == pytest.approx(48.0 + 30.0, abs=3.0)
    assert reached_at[last] - reached_at[middle] == pytest.approx(50.0, abs=3.0)
    assert pilot.mission_state() == 5  # complete


def test_hold_mode_turns_the_motors_off(tmp_path):
    grid = make_grid()
    run = write_run(tmp_path / "r", grid, make_plan(
        (make_track(grid, "leader", "leader", [(25.0, 145.0), (125.0, 145.0)], 1.0),)))
    pilot, s = _pilot_on(run)
    assert pilot.demand(s, 0.0).thrust
    assert pilot.set_mode(MODE_HOLD, s)[0] == "ACCEPTED"
    assert pilot.demand(s, 0.0) == Demand.motors_off()
    assert pilot.change_speed(1, 1.0)[0] == "FAILED"  # Rover: no speed to set in HOLD


def test_config_round_trips_through_the_cli_options():
    config = SimBoatConfig(connect="udpin:127.0.0.1:14551", name="b2", sysid=7,
                           start=(30.123456789, 114.987654321), current_mps=0.3,
                           current_deg=90.0, speed_bias=0.9, time_scale=12.5,
                           mission_done_loiter=True, cruise_speed_mps=1.0)
    args = build_parser().parse_args(["sim-boat", *config_to_args(config)])
    assert _config(args) == config


def test_config_rejects_bad_values_by_option_name():
    with pytest.raises(ParameterError, match="speed-bias"):
        SimBoatConfig(speed_bias=0.0)
    with pytest.raises(ParameterError, match="connection"):
        SimBoatConfig(connect="udpin:localhost")


def test_a_zero_lat_lon_waypoint_is_where_the_boat_is():
    from usvplan.export.missions.items import MissionItem

    plane = TangentPlane(30.5, 114.3)
    lat, lon = plane.to_latlon_deg(40.0, 0.0)
    items = [MissionItem(0, 1, 0, 16, (0, 0, 0, 0), 30.5, 114.3, 0.0),
             MissionItem(1, 0, 3, 16, (0, 0, 0, 0), 30.5, 114.3, 0.0),
             MissionItem(2, 0, 3, 16, (0, 0, 0, 0), 0.0, 0.0, 0.0),
             MissionItem(3, 0, 3, 16, (0, 0, 0, 0), lat, lon, 0.0)]
    pilot = Autopilot(BoatLimits(), PilotSettings(), plane)
    pilot.load_mission(items, None)
    s = BoatState(0.0, 0.0, 0.0)
    pilot.arm(True, has_fix=True, here_xy=(0.0, 0.0))
    pilot.set_mode(MODE_AUTO, s)
    reached, t = [], 0.0
    while 3 not in reached and t < 100.0:
        s = step(s, pilot.demand(s, t), BoatLimits(), Water(), 0.05)
        t += 0.05
        reached += [e.seq for e in pilot.take_events() if e.kind == "reached"]
    assert reached[:3] == [1, 2, 3] and abs(s.y_m) < 0.5 and 36.0 < s.x_m < 41.0
