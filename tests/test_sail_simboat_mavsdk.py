"""The sim-boat against a ground station nobody here wrote: MAVSDK (PyPI ``mavsdk``, its C++ core).

MAVSDK connects (``udpout://`` toward the boat's ``udpin``), discovers the
autopilot from its heartbeat, downloads the mission ``usvplan upload`` put
there, uploads one of its own, arms, starts it, and reads the position from
telemetry. Skipped when the native ``mavsdk`` (4.x) is not installed.
"""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest
from export_runs import geo_run

from usvplan.export.missions.upload import upload_missions
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.simboat.launch import start_fleet_sims

mavsdk = pytest.importorskip("mavsdk", minversion="4")
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402

MISSION_RAW_SUCCESS = 1


@pytest.fixture
def ground_station() -> Iterator[Any]:
    made: list[Any] = []

    def connect(connection: str) -> Any:
        station = mavsdk.Mavsdk(
            mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION))
        made.append(station)
        port = connection.rsplit(":", 1)[1]  # the boat's udpin port
        assert station.add_any_connection(f"udpout://127.0.0.1:{port}") == 0  # SUCCESS
        system = station.first_autopilot(5.0)
        assert system is not None, "MAVSDK did not discover the sim-boat"
        return system

    yield connect
    for station in made:
        station.destroy()


def _position(telemetry: Any, timeout_s: float = 5.0) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        p = telemetry.position()
        if not math.isnan(p.latitude_deg):
            return p
        time.sleep(0.05)
    raise AssertionError("no position from MAVSDK telemetry")


def test_mavsdk_reads_the_uploaded_mission_and_the_position(tmp_path, ground_station):
    run = geo_run(tmp_path)
    items = read_waypoints(run / "leader.waypoints")
    with start_fleet_sims(1, time_scale=5) as fleet:
        assert upload_missions(run, {"leader": fleet[0]}, timeout_s=0.5)[0].ok
        system = ground_station(fleet[0])
        assert system.get_system_id() == 1
        got = MissionRaw(system).download_mission()
        assert [(g.seq, g.command) for g in got] == [(i.seq, i.command) for i in items]
        assert [(g.x, g.y) for g in got[1:]] == [
            (round(i.lat_deg * 1e7), round(i.lon_deg * 1e7)) for i in items[1:]]
        p = _position(Telemetry(system))
        view = fleet.boats[0].view()
        assert (p.latitude_deg, p.longitude_deg) == pytest.approx(
            (view.lat_deg, view.lon_deg), abs=2e-7)


def test_mavsdk_uploads_arms_and_starts_a_mission(tmp_path, ground_station):
    run = geo_run(tmp_path)
    items = read_waypoints(run / "f1.waypoints")
    with start_fleet_sims(1, time_scale=20) as fleet:
        system = ground_station(fleet[0])
        mission = MissionRaw(system)
        raw = [MissionItem(i.seq, i.frame, i.command, int(i.seq == 0), 1, *i.params,
                           round(i.lat_deg * 1e7), round(i.lon_deg * 1e7), i.alt_m, 0)
               for i in items]
        assert mission.upload_mission(raw) == MISSION_RAW_SUCCESS
        boat = fleet.boats[0]
        assert boat.view().mission_items == len(items)
        assert (boat.view().lat_deg, boat.view().lon_deg) == pytest.approx(
            (items[0].lat_deg, items[0].lon_deg), abs=1e-7)  # placed at the mission's home
        telemetry = Telemetry(system)
        start = _position(telemetry)
        deadline = time.monotonic() + 5.0
        while not boat.view().has_fix and time.monotonic() < deadline:
            time.sleep(0.05)
        Action(system).arm()
        assert mission.start_mission() == MISSION_RAW_SUCCESS
        deadline = time.monotonic() + 5.0
        while boat.view().mode != 10 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert boat.view().armed and boat.view().mode == 10  # AUTO
        deadline = time.monotonic() + 5.0
        moved = 0.0
        while moved < 20.0 and time.monotonic() < deadline:
            p = _position(telemetry)
            moved = (p.longitude_deg - start.longitude_deg) * 111_320 * math.cos(
                math.radians(p.latitude_deg))
            time.sleep(0.1)
        assert moved >= 20.0, f"the boat went {moved:.1f} m east along its first leg"


def test_a_boat_that_dials_out_to_a_listening_mavsdk():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    station = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION))
    try:
        assert station.add_any_connection(f"udpin://127.0.0.1:{port}") == 0
        boat = {"connect": f"udpout:127.0.0.1:{port}"}
        with start_fleet_sims(1, per_boat=[boat], start=(30.5, 114.3)) as fleet:
            assert fleet[0] == f"udpin:127.0.0.1:{port}"  # where a ground station listens
            system = station.first_autopilot(5.0)
            assert system is not None and system.get_system_id() == 1
            p = _position(Telemetry(system))
            assert (p.latitude_deg, p.longitude_deg) == pytest.approx((30.5, 114.3), abs=1e-7)
    finally:
        station.destroy()
