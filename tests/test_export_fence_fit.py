"""A fence within ArduPilot's limits never sinks a safe plan (issue 11 item 4).

The meandering channels here are hand-made (export_fixtures.meander_grid): their
water outline needs thousands of vertices, where ArduPilot stores 255 fence items
(every vertex of every polygon; a polygon's count is a uint8). The checks of the
polygons are independent of usvplan: matplotlib's point-in-polygon and a
brute-force distance to the edges, in equirectangular metres.
"""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest
from export_fixtures import DEG_LAT_PER_M, DEG_LON_PER_M, make_plan, meander_grid, meander_track
from export_runs import write_run
from matplotlib.path import Path as MplPath
from mavlink_vehicle import FakeVehicle, free_udp_port

from usvplan.errors import SafetyError
from usvplan.export.missions.check import check_run
from usvplan.export.missions.fence import MAX_FENCE_ITEMS, check_fence
from usvplan.export.missions.fence_build import fit_fence, water_fence
from usvplan.export.missions.upload import upload_missions


def _local_m(latlon: np.ndarray) -> np.ndarray:
    return np.stack([(latlon[:, 1] - 114.3) / DEG_LON_PER_M,
                     (latlon[:, 0] - 30.5) / DEG_LAT_PER_M], axis=1)


def _edge_distance_m(poly: np.ndarray, p: np.ndarray) -> float:
    edges = np.roll(poly, -1, axis=0) - poly
    t = np.clip(np.einsum("ij,ij->i", p - poly, edges) / np.einsum("ij,ij->i", edges, edges),
                0, 1)
    return float(np.min(np.hypot(*(poly + t[:, None] * edges - p).T)))


def _polygons_m(fence) -> list[tuple[bool, np.ndarray]]:
    return [(p.inclusion, _local_m(np.array([[v.lat_deg, v.lon_deg] for v in p.vertices])))
            for p in fence.polygons]


def _leg_inside(poly: np.ndarray, a: np.ndarray, b: np.ndarray, margin_m: float) -> bool:
    """Both ends ``margin_m`` inside, and 200 points along the leg inside."""
    path = MplPath(poly)
    samples = a + np.linspace(0, 1, 200)[:, None] * (b - a)
    return (bool(np.all(path.contains_points(samples)))
            and _edge_distance_m(poly, a) >= margin_m * 0.99
            and _edge_distance_m(poly, b) >= margin_m * 0.99)


def _assert_every_leg_in_one_inclusion(fence, track, margin_m: float) -> None:
    inclusions = [poly for inc, poly in _polygons_m(fence) if inc]
    pts = _local_m(np.array([[w.latlon.lat_deg, w.latlon.lon_deg] for w in track.waypoints]))
    for k in range(len(pts) - 1):
        assert any(_leg_inside(poly, pts[k], pts[k + 1], margin_m) for poly in inclusions), k


def _upload_to_loopback(run, *, old_fence=None):
    """Upload the run's leader to a loopback vehicle; the report and what the vehicle stored."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    vehicle.start()
    vehicle.ready.wait(5)
    if old_fence is not None:
        vehicle.stored[1] = old_fence  # left from an earlier mission
    try:
        (result,) = upload_missions(run, {"leader": f"udpout:127.0.0.1:{port}"},
                                    timeout_s=0.5, retries=2, heartbeat_timeout_s=5)
    finally:
        vehicle.stop()
    return result, vehicle.stored


def _assert_within_limits(fence, max_items: int) -> None:
    sizes = [len(p.vertices) for p in fence.polygons]
    assert all(3 <= n <= 255 for n in sizes), sizes
    assert sum(sizes) <= max_items, sizes


@pytest.fixture(scope="module")
def winding():
    """A channel whose water outline has ~3000 vertices: one polygon must be simplified."""
    grid, centreline = meander_grid(100, 600, 40.0, 4.0, 3.0)
    return grid, meander_track(grid, centreline)


@pytest.fixture(scope="module")
def long_winding():
    """A longer channel: no one polygon within 255 vertices holds it."""
    grid, centreline = meander_grid(100, 800, 40.0, 4.0, 3.0)
    return grid, meander_track(grid, centreline)


def test_fence_that_needs_too_many_vertices_is_simplified_to_fit(winding):
    grid, track = winding
    fence = water_fence(grid, [track])  # was: "it has 3015 vertices (allowed 3-255)"
    _assert_within_limits(fence, MAX_FENCE_ITEMS)
    assert len(fence.inclusions) == 1 and not fence.needs_inclusion_union
    _assert_every_leg_in_one_inclusion(fence, track, 1.0)
    assert check_fence(fence, grid, [track]) is None


def test_long_winding_route_gets_several_polygons_each_within_limits(long_winding):
    grid, track = long_winding
    with pytest.raises(SafetyError, match="vertices"):
        water_fence(grid, [track])  # 255 items in all cannot hold it
    fence = water_fence(grid, [track], max_items=2000)  # boats with more fence storage
    assert len(fence.inclusions) >= 2 and fence.needs_inclusion_union
    _assert_within_limits(fence, 2000)
    _assert_every_leg_in_one_inclusion(fence, track, 1.0)
    assert check_fence(fence, grid, [track], max_items=2000) is None
    # no single polygon holds the whole route: the union is needed
    assert not any(
        all(_leg_inside(poly, a, b, 1.0) for a, b in zip(pts[:-1], pts[1:], strict=True))
        for poly in [p for inc, p in _polygons_m(fence) if inc]
        for pts in [_local_m(np.array([[w.latlon.lat_deg, w.latlon.lon_deg]
                                       for w in track.waypoints]))]
    )


def test_no_fence_fits_gives_the_reason_in_one_warning(long_winding, caplog):
    grid, track = long_winding
    with caplog.at_level(logging.WARNING, logger="usvplan"):
        outcome = fit_fence(grid, [track])
    assert outcome.fence is None
    assert "vertices" in (outcome.reason or "")
    warnings = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "without a geofence" in warnings[0].getMessage()
    record = outcome.record()
    assert record["written"] is False and record["reason"] == outcome.reason
    assert record["outline_vertices"] > 255


def test_check_and_upload_take_a_fence_of_several_polygons(long_winding, tmp_path):
    grid, track = long_winding
    run = write_run(tmp_path / "run", grid, make_plan((track,)), max_items=2000)
    doc = json.loads((run / "leader.plan").read_text())
    polygons = doc["geoFence"]["polygons"]
    assert sum(p["inclusion"] for p in polygons) >= 2
    report = check_run(run)
    assert "union" in (report.fence or "")
    result, stored = _upload_to_loopback(run)
    assert result.ok, result.detail
    assert "FENCE_OPTIONS" in result.detail
    fence = stored[1]
    assert len(fence) == sum(len(p["polygon"]) for p in polygons)
    # each polygon's vertices consecutive, param1 its own count (5001 inclusion)
    k = 0
    for polygon in polygons:
        n = len(polygon["polygon"])
        assert {int(i.param1) for i in fence[k:k + n]} == {n}
        assert {i.command for i in fence[k:k + n]} == {5001 if polygon["inclusion"] else 5002}
        k += n


def test_a_run_without_fence_checks_and_uploads_an_empty_fence(long_winding, tmp_path):
    grid, track = long_winding
    run = write_run(tmp_path / "run", grid, make_plan((track,)))
    summary = json.loads((run / "summary.json").read_text())
    assert summary["fence"]["written"] is False
    doc = json.loads((run / "leader.plan").read_text())
    assert doc["geoFence"]["polygons"] == []
    assert (run / "leader.waypoints").is_file()
    assert "no geofence" in (check_run(run).fence or "")
    result, stored = _upload_to_loopback(run, old_fence=["an old fence item"])
    assert result.ok, result.detail
    assert stored[1] == []  # the old fence is cleared


def test_check_refuses_a_fenceless_plan_in_a_fenced_run(winding, tmp_path):
    grid, track = winding
    run = write_run(tmp_path / "run", grid, make_plan((track,)))
    path = run / "leader.plan"
    doc = json.loads(path.read_text())
    assert doc["geoFence"]["polygons"]
    doc["geoFence"]["polygons"] = []
    path.write_text(json.dumps(doc))
    with pytest.raises(SafetyError, match="no inclusion polygon"):
        check_run(run)


def test_plan_writes_missions_without_a_fence_when_none_fits(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run_cli("plan", "--fleet", "single", "--ants", "8", "--iterations", "4",
                     "--quiet", "--no-simulate", "--no-figures", "--no-log", "--out", "run",
                     "--fence-max-items", "3")
    assert result.code == 0, result.err
    lines = [ln for ln in result.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "without a geofence" in lines[0], result.err
    assert (tmp_path / "run" / "leader.waypoints").is_file()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["fence"]["written"] is False
    assert summary["fence"]["reason"] in lines[0]
    checked = run_cli("check", "run")
    assert checked.code == 0 and "no geofence" in checked.out, checked.out + checked.err
