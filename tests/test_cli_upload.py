from __future__ import annotations

import pytest
from conftest import assert_one_line_error
from export_runs import geo_run
from mavlink_vehicle import FakeVehicle, free_udp_port


@pytest.fixture
def vehicle():
    started = []

    def start(**kwargs):
        port = free_udp_port()
        v = FakeVehicle(port, **kwargs)
        v.start()
        v.ready.wait(5)
        started.append(v)
        return v, f"udpout:127.0.0.1:{port}"

    yield start
    for v in started:
        v.stop()


def test_upload_ok(tmp_path, run_cli, vehicle):
    run = geo_run(tmp_path)
    v1, c1 = vehicle(system=3)
    v2, c2 = vehicle(system=4)
    result = run_cli("upload", run, "--connect", f"leader={c1}", "--connect", f"f1={c2}",
                     "--timeout", "0.3", "--retries", "2")
    assert result.code == 0, result.err
    lines = result.out.strip().splitlines()
    assert lines[0].startswith("leader: OK") and "(system 3)" in lines[0]
    assert lines[1].startswith("f1: OK")
    assert len(v1.stored[0]) == len(open(run / "leader.waypoints").read().splitlines()) - 1


def test_upload_failure_exits_1(tmp_path, run_cli, vehicle):
    run = geo_run(tmp_path)
    _, c = vehicle(mode="nack")
    result = run_cli("upload", run, "--connect", f"leader={c}", "--timeout", "0.3",
                     "--retries", "1")
    assert result.code == 1
    assert "leader: FAILED" in result.out and "rejected" in result.out
    assert "1 of 1 vessels failed: leader" in result.err


def test_bad_arguments_exit_2(tmp_path, run_cli):
    run = geo_run(tmp_path)
    assert_one_line_error(run_cli("upload", run, "--connect", "leader"), "VESSEL=CONNECTION")
    assert_one_line_error(run_cli("upload", run, "--connect", "ghost=udpout:127.0.0.1:9"),
                          "ghost", "not in the run")
    assert_one_line_error(run_cli("upload", run, "--connect", "leader=ftp://x"),
                          "not a MAVLink connection")
    assert_one_line_error(run_cli("upload", tmp_path / "none", "--connect",
                                  "leader=udpout:127.0.0.1:9"), "run folder not found")
    assert_one_line_error(run_cli("upload", run, "--connect", "leader=udpout:127.0.0.1:9",
                                  "--connect", "leader=udpout:127.0.0.1:10"), "twice")
