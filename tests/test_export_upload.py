from __future__ import annotations

import pytest
from export_runs import geo_run, text_run
from mavlink_vehicle import FakeVehicle, free_udp_port

from usvplan.errors import InputFileError, ParameterError
from usvplan.export.missions.qgc_plan import read_plan
from usvplan.export.missions.upload import (
    fence_items,
    to_degE7,
    upload_missions,
    validate_connection,
)
from usvplan.export.missions.waypoints import read_waypoints

FAST = {"timeout_s": 0.3, "retries": 2, "heartbeat_timeout_s": 2.0}


@pytest.fixture
def vehicles():
    started: list[FakeVehicle] = []

    def start(**kwargs) -> tuple[FakeVehicle, str]:
        port = free_udp_port()
        v = FakeVehicle(port, **kwargs)
        v.start()
        v.ready.wait(5)
        started.append(v)
        return v, f"udpout:127.0.0.1:{port}"

    yield start
    for v in started:
        v.stop()


def _assert_vehicle_holds(vehicle: FakeVehicle, run, name: str) -> None:
    sent = read_waypoints(run / f"{name}.waypoints")
    got = vehicle.stored[0]
    assert len(got) == len(sent)
    for a, b in zip(sent, got, strict=True):
        assert (b.seq, b.command, b.frame) == (a.seq, a.command, a.frame)
        assert (b.x, b.y) == (to_degE7(a.lat_deg), to_degE7(a.lon_deg))
        assert b.param2 == pytest.approx(a.params[1], rel=1e-6)
    fence = fence_items(read_plan(run / f"{name}.plan"))
    assert [(i.command, i.x, i.y) for i in vehicle.stored[1]] == [
        (f.command, to_degE7(f.lat_deg), to_degE7(f.lon_deg)) for f in fence]
    assert all(i.param1 in (4.0,) for i in vehicle.stored[1][:4])
    assert len(vehicle.stored[2]) == 2  # rally points at the start and end


def test_upload_to_two_vehicles(tmp_path, vehicles):
    run = geo_run(tmp_path)
    v1, c1 = vehicles(system=1)
    v2, c2 = vehicles(system=2, legacy=True)
    reports = upload_missions(run, {"leader": c1, "f1": c2}, **FAST)
    assert [r.ok for r in reports] == [True, True], [r.line() for r in reports]
    assert [r.target_system for r in reports] == [1, 2]
    assert "read back identical" in reports[0].detail
    assert reports[0].retries == 0
    _assert_vehicle_holds(v1, run, "leader")
    _assert_vehicle_holds(v2, run, "f1")
    assert "leader: OK" in reports[0].line()


def test_lost_item_is_resent(tmp_path, vehicles):
    run = geo_run(tmp_path)
    v, c = vehicles(mode="drop_once")
    (report,) = upload_missions(run, {"leader": c}, **FAST)
    assert report.ok, report.line()
    assert report.retries >= 1
    _assert_vehicle_holds(v, run, "leader")


def test_nack_is_a_clear_failure(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="nack", nack_code=5)
    (report,) = upload_missions(run, {"leader": c}, **FAST)
    assert not report.ok
    assert "vehicle rejected the mission" in report.detail
    assert "MAV_MISSION_INVALID (5)" in report.detail
    assert "FAILED" in report.line()


def test_silent_vehicle_times_out(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="silent")
    (report,) = upload_missions(run, {"leader": c}, **FAST)
    assert not report.ok
    assert "no answer to mission the item count after 3 tries" in report.detail
    assert report.retries == 2


def test_no_heartbeat(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="dead")
    (report,) = upload_missions(run, {"leader": c}, timeout_s=0.2, retries=1,
                                heartbeat_timeout_s=0.6)
    assert not report.ok and "no vehicle heartbeat" in report.detail
    assert report.target_system is None


def test_read_back_mismatch_fails(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="mangle")
    (report,) = upload_missions(run, {"leader": c}, **FAST)
    assert not report.ok and "read-back differs" in report.detail


def test_fence_read_back_mismatch_fails(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="mangle_fence")
    (report,) = upload_missions(run, {"leader": c}, **FAST)
    assert not report.ok and "read-back differs" in report.detail and "fence" in report.detail


def test_without_verification(tmp_path, vehicles):
    run = geo_run(tmp_path)
    _, c = vehicles(mode="mangle")
    (report,) = upload_missions(run, {"leader": c}, verify=False, **FAST)
    assert report.ok and report.detail == "accepted"


def test_bad_requests(tmp_path):
    run = geo_run(tmp_path)
    with pytest.raises(ParameterError, match="not in the run"):
        upload_missions(run, {"ghost": "udpout:127.0.0.1:14550"})
    with pytest.raises(ParameterError, match="not a MAVLink connection"):
        upload_missions(run, {"leader": "http://boat"})
    with pytest.raises(InputFileError, match="run folder not found"):
        upload_missions(tmp_path / "none", {"leader": "udpout:127.0.0.1:14550"})
    with pytest.raises(InputFileError, match="text-grid run"):
        upload_missions(text_run(tmp_path), {"leader": "udpout:127.0.0.1:14550"})


def test_connection_strings():
    for good in ("udpout:127.0.0.1:14550", "tcp:10.0.0.2:5760", "/dev/ttyUSB0,57600",
                 "udpin:0.0.0.0:14550"):
        assert validate_connection(good) == good
    for bad in ("", "boat", "udpout:host", "udpout:host:99999", "udp:host:port"):
        with pytest.raises(ParameterError):
            validate_connection(bad)
    assert to_degE7(114.3000000049) == 1143000000
    assert to_degE7(-30.12345678) == -301234568
