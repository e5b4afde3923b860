from __future__ import annotations

import json

import pytest
from export_fixtures import channel_tracks, make_grid, make_plan, make_track

from usvplan.errors import InputFileError, ParameterError
from usvplan.export.missions.fence_build import water_fence
from usvplan.export.missions.items import mission_items
from usvplan.export.missions.qgc_plan import (
    plan_document,
    read_plan,
    validate_plan_document,
    write_plan,
)
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.export.missions.write import vessel_stems, write_missions


@pytest.fixture
def setup():
    grid = make_grid()
    tracks = channel_tracks(grid)
    return grid, tracks, water_fence(grid, tracks)


def test_document_keys_and_types(setup):
    grid, tracks, fence = setup
    start = tracks[0].waypoints[0].latlon
    doc = plan_document(tracks[0], fence, [start])
    validate_plan_document(doc)
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["groundStation"] == "usvplan"
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 3, 11)
    assert m["plannedHomePosition"] == [start.lat_deg, start.lon_deg, 0.0]
    assert m["cruiseSpeed"] == pytest.approx(1.0)
    items = mission_items(tracks[0])
    assert len(m["items"]) == len(items) - 1  # home is not an item
    for json_item, item in zip(m["items"], items[1:], strict=True):
        assert json_item["type"] == "SimpleItem"
        assert json_item["autoContinue"] is True
        assert len(json_item["params"]) == 7
        assert json_item["command"] == item.command and json_item["frame"] == item.frame
        assert json_item["params"][4:6] == [item.lat_deg, item.lon_deg]
    ids = [i["doJumpId"] for i in m["items"]]
    assert len(set(ids)) == len(ids)
    g = doc["geoFence"]
    assert g["version"] == 2 and g["circles"] == []
    assert [p["inclusion"] for p in g["polygons"]] == [True, False]
    assert all(p["version"] == 1 and len(p["polygon"]) >= 3 for p in g["polygons"])
    assert doc["rallyPoints"] == {"version": 2, "points": [[start.lat_deg, start.lon_deg, 0.0]]}
    json.dumps(doc, allow_nan=False)


def test_write_and_read_back(tmp_path, setup):
    _, tracks, fence = setup
    path = write_plan(tmp_path / "leader.plan", tracks[0], fence, [])
    doc = read_plan(path)
    assert doc == plan_document(tracks[0], fence, [])


def test_bad_plan_files(tmp_path, setup):
    _, tracks, fence = setup
    good = plan_document(tracks[0], fence, [])
    path = tmp_path / "x.plan"
    variants = []
    v = json.loads(json.dumps(good))
    v["mission"]["items"][0]["autoContinue"] = 1
    variants.append((v, "autoContinue"))
    v = json.loads(json.dumps(good))
    v["geoFence"]["version"] = 1
    variants.append((v, "version 2"))
    v = json.loads(json.dumps(good))
    v["geoFence"]["polygons"][0]["polygon"].append(v["geoFence"]["polygons"][0]["polygon"][0])
    variants.append((v, "repeats"))
    v = json.loads(json.dumps(good))
    v["mission"]["items"][1]["params"] = v["mission"]["items"][1]["params"][:6]
    variants.append((v, "7 params"))
    for doc, needle in variants:
        path.write_text(json.dumps(doc))
        with pytest.raises(InputFileError, match=needle):
            read_plan(path)
    path.write_text(json.dumps(good).replace("1.0", "NaN", 1))
    with pytest.raises(InputFileError, match="NaN"):
        read_plan(path)
    with pytest.raises(InputFileError, match="not found"):
        read_plan(tmp_path / "none.plan")


def test_write_missions_writes_every_vessel(tmp_path):
    grid = make_grid()
    plan = make_plan(channel_tracks(grid))
    files = write_missions(tmp_path, grid, plan)
    assert [p.name for p in files] == ["leader.waypoints", "leader.plan", "f1.waypoints",
                                       "f1.plan"]
    for track in plan.tracks:
        items = read_waypoints(tmp_path / f"{track.name}.waypoints")
        doc = read_plan(tmp_path / f"{track.name}.plan")
        assert len(doc["mission"]["items"]) == len(items) - 1
        assert doc["geoFence"]["polygons"]  # the same fleet fence in every plan
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_text_grid_writes_no_missions(tmp_path):
    grid = make_grid(geo=False)
    t = make_track(grid, "x", "leader", [(2.5, 14.5), (20.5, 14.5)], 1.0)
    assert write_missions(tmp_path, grid, make_plan((t,))) == []
    assert list(tmp_path.iterdir()) == []


def test_odd_names_stay_in_the_folder(tmp_path):
    grid = make_grid()
    leader, f1 = channel_tracks(grid)
    import dataclasses

    odd = dataclasses.replace(f1, name="../evil/boat")
    files = write_missions(tmp_path, grid, make_plan((leader, odd)))
    assert all(p.parent == tmp_path for p in files)
    assert len(files) == 4


def test_case_clash_is_refused():
    with pytest.raises(ParameterError, match="case-insensitive"):
        vessel_stems(["Boat", "boat"])


def test_a_failing_vessel_leaves_no_missions(tmp_path):
    import dataclasses

    from usvplan.types import Waypoint

    grid = make_grid()
    leader, f1 = channel_tracks(grid)
    # the follower's last waypoint comes before the one it follows: no usable speed
    wps = list(f1.waypoints)
    last = wps[-1]
    wps[-1] = Waypoint(last.xy, wps[-2].t_s, last.speed_mps, last.latlon)
    bad = dataclasses.replace(f1, waypoints=tuple(wps))
    with pytest.raises(ValueError, match="no usable speed"):
        write_missions(tmp_path, grid, make_plan((leader, bad)))
    assert list(tmp_path.iterdir()) == []
