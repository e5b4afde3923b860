from __future__ import annotations

import dataclasses
import json

import pytest
from export_fixtures import DEG_LAT_PER_M, make_grid, make_plan, make_track
from export_runs import geo_run, text_run, write_run

from usvplan.errors import InputFileError, SafetyError
from usvplan.export.missions.check import check_run
from usvplan.export.missions.items import MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_NAV_WAYPOINT
from usvplan.export.missions.waypoints import items_text, read_waypoints


def _edit(path, change):
    items = read_waypoints(path)
    items = change(items)
    path.write_text(items_text(items))


def test_a_good_run_passes(tmp_path):
    run = geo_run(tmp_path)
    report = check_run(run)
    assert [v.name for v in report.vessels] == ["leader", "f1"]
    assert report.vessels[0].source == "leader.waypoints"
    assert report.vessels[0].legs == 5  # 8 waypoints, the dense run thinned
    assert report.vessels[0].length_m == pytest.approx(250.0, abs=0.01)
    assert report.min_separation_m == pytest.approx(90.0, abs=0.01)
    assert report.required_separation_m == 20.0
    assert report.closest_pair == ("leader", "f1")
    assert any("closest approach" in line for line in report.lines())


def test_text_grid_run_checks_the_summary(tmp_path):
    report = check_run(text_run(tmp_path))
    assert report.vessels[0].source == "summary.json"
    assert report.min_separation_m == pytest.approx(9.0)


def test_leg_over_the_island_names_vessel_and_leg(tmp_path):
    run = geo_run(tmp_path)

    def through_island(items):
        # move the follower's middle waypoint (row 14) north onto the island (rows 8-11)
        navs = [i for i in items if i.command == MAV_CMD_NAV_WAYPOINT and i.seq > 0]
        mid = navs[1]
        moved = dataclasses.replace(mid, lat_deg=mid.lat_deg + 45 * DEG_LAT_PER_M)
        return [moved if i.seq == mid.seq else i for i in items]

    _edit(run / "f1.waypoints", through_island)
    with pytest.raises(SafetyError, match=r"vessel 'f1': leg 1 \(mission items 1-3\)"):
        check_run(run)


def test_a_leg_through_an_obstacle_corner_fails(tmp_path):
    # text grid, cell-unit plane frame: x = col_f, y = 20 - row_f. The island's north-west
    # corner is the grid point (col 12, row 8) = (12, 12); (10, 10) -> (14, 14) meets the
    # island only in that point.
    grid = make_grid(geo=False)
    a = make_track(grid, "leader", "leader", [(2.5, 10.0), (10.0, 10.0), (14.0, 14.0),
                                               (27.5, 14.0)], 1.0)
    run = write_run(tmp_path / "corner", grid, make_plan((a,)))
    with pytest.raises(SafetyError, match=r"vessel 'leader': leg 2 .*touches an obstacle cell"):
        check_run(run)
    b = make_track(grid, "leader", "leader", [(2.5, 10.0), (10.0, 10.0), (14.0, 14.05),
                                               (27.5, 14.05)], 1.0)
    assert check_run(write_run(tmp_path / "above", grid, make_plan((b,)))).vessels[0].legs == 3


def test_separation_rule_is_checked(tmp_path):
    run = geo_run(tmp_path, min_separation_m=95.0)
    with pytest.raises(SafetyError, match="'leader'.*'f1'.*closer than the minimum separation 95"):
        check_run(run)


def test_speed_change_off_the_clock_fails(tmp_path):
    run = geo_run(tmp_path)

    def faster(items):
        return [dataclasses.replace(i, params=(1.0, i.params[1] * 1.1, -1.0, 0.0))
                if i.command == MAV_CMD_DO_CHANGE_SPEED else i for i in items]

    _edit(run / "leader.waypoints", faster)
    with pytest.raises(SafetyError, match="off the common clock"):
        check_run(run)


def test_too_fast_for_the_vessel(tmp_path):
    run = geo_run(tmp_path)
    doc = json.loads((run / "summary.json").read_text())
    doc["vessels"][1]["max_speed_mps"] = 1.1  # its second leg is planned at 1.25 m/s
    (run / "summary.json").write_text(json.dumps(doc))
    with pytest.raises(SafetyError, match="vessel 'f1': leg 2.*top speed 1.1"):
        check_run(run)


def test_missing_and_corrupt_run_folders(tmp_path):
    with pytest.raises(InputFileError, match="run folder not found"):
        check_run(tmp_path / "nope")
    run = geo_run(tmp_path)
    (run / "f1.waypoints").unlink()
    with pytest.raises(InputFileError, match="f1.waypoints"):
        check_run(run)
    run2 = geo_run(tmp_path / "b")
    (run2 / "grid.npz").write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match="grid.npz"):
        check_run(run2)
    run3 = geo_run(tmp_path / "c")
    (run3 / "summary.json").write_text("{")
    with pytest.raises(InputFileError, match="summary.json"):
        check_run(run3)
    run4 = geo_run(tmp_path / "d")
    (run4 / "leader.waypoints").write_text("QGC WPL 110\n0\t1\t0\n")
    with pytest.raises(InputFileError, match="leader.waypoints"):
        check_run(run4)


def test_grid_of_another_chart_is_refused(tmp_path):
    run = geo_run(tmp_path)
    other = make_grid(geo=False)
    with pytest.raises(InputFileError, match="not the chart this run was planned on"):
        check_run(run, other)


def test_holds_are_driven_on_the_clock(tmp_path):
    import math

    from usvplan.types import LatLon, PlaneXY, Waypoint

    grid = make_grid()
    leader = make_track(grid, "leader", "leader", [(25.0, 145.0), (275.0, 145.0)], 1.0)
    base = make_track(grid, "f1", "follower", [(25.0, 55.0), (125.0, 55.0), (125.0, 55.0),
                                               (275.0, 55.0)], 1.0)
    times = [0.0, 100.0, 130.0, 250.0]
    wps = []
    for k, w in enumerate(base.waypoints):
        speed = 0.0 if k == 0 else math.hypot(w.xy.x_m - base.waypoints[k - 1].xy.x_m, 0) / (
            times[k] - times[k - 1])
        wps.append(Waypoint(PlaneXY(w.xy.x_m, w.xy.y_m), times[k], speed,
                            LatLon(w.latlon.lat_deg, w.latlon.lon_deg)))
    f1 = dataclasses.replace(base, waypoints=tuple(wps))
    run = write_run(tmp_path / "hold", grid, make_plan((leader, f1)))
    report = check_run(run)
    assert report.vessels[1].legs == 2
    assert report.vessels[1].duration_s == pytest.approx(250.0, abs=0.01)
    text = (run / "f1.waypoints").read_text()
    assert "\t30.00000000\t2.00000000\t" in text  # the 30 s wait is a hold at the middle waypoint

    def shorter_hold(items):
        return [dataclasses.replace(i, params=(5.0, *i.params[1:])) if i.params[0] == 30.0
                else i for i in items]

    _edit(run / "f1.waypoints", shorter_hold)
    with pytest.raises(SafetyError, match="f1.*off the common clock"):
        check_run(run)


def test_plan_file_must_match_and_fence_must_hold(tmp_path):
    run = geo_run(tmp_path)
    path = run / "leader.plan"
    good = json.loads(path.read_text())
    doc = json.loads(json.dumps(good))
    doc["mission"]["items"][-1]["params"][4] += 1e-4
    path.write_text(json.dumps(doc))
    with pytest.raises(SafetyError, match="vessel 'leader': leader.plan item .* differs"):
        check_run(run)
    doc = json.loads(json.dumps(good))
    inclusion = doc["geoFence"]["polygons"][0]["polygon"]
    lats = [v[0] for v in inclusion]
    # pull the fence's south edge north of the follower's channel
    mid = (max(lats) + min(lats)) / 2
    doc["geoFence"]["polygons"][0]["polygon"] = [[max(v[0], mid), v[1]] for v in inclusion]
    path.write_text(json.dumps(doc))
    with pytest.raises(SafetyError, match="geofence of leader.plan.*'f1'"):
        check_run(run)
    path.unlink()
    with pytest.raises(InputFileError, match="leader.plan"):
        check_run(run)
