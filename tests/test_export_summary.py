from __future__ import annotations

import json

import pytest
from export_fixtures import channel_tracks, make_grid, make_plan, make_track

from usvplan.errors import InputFileError
from usvplan.export.summary import read_summary, write_summary


@pytest.fixture
def run(tmp_path):
    grid = make_grid()
    plan = make_plan(channel_tracks(grid))
    return tmp_path, grid, plan, write_summary(tmp_path, grid, plan)


def test_round_trip(run):
    _, grid, plan, path = run
    doc = read_summary(path)
    assert doc["format_version"] == 1
    assert doc["grid"]["rows"] == grid.rows and doc["grid"]["crs"] == "EPSG:4326"
    assert doc["grid"]["transform"] == list(grid.georef.transform)
    assert doc["grid"]["default_start"] == [5, 2]
    assert doc["parameters"]["seed"] == 7
    assert doc["parameters"]["tau_max"] is None  # inf is not strict JSON
    assert [v["name"] for v in doc["vessels"]] == ["leader", "f1"]
    leader = doc["vessels"][0]
    track = plan.tracks[0]
    assert leader["role"] == "leader"
    assert leader["cells"] == track.cells.cells_rc.tolist()
    assert leader["times_s"] == track.times_s.tolist()
    assert leader["track_xy_m"] == track.track_xy_m.tolist()
    assert leader["max_speed_mps"] == 1.5
    wp = leader["waypoints"][-1]
    assert wp["lat"] == track.waypoints[-1].latlon.lat_deg
    assert wp["t_s"] == track.waypoints[-1].t_s
    assert set(doc["metrics"]) >= {"runtime_s", "iterations", "best_iteration", "arrival_rate",
                                   "min_separation_m", "min_clearance_m",
                                   "formation_error_mean_m", "formation_error_max_m",
                                   "out_of_formation_share"}
    assert doc["convergence"][0] == {"iteration": 0, "best_index": 30.0, "mean_index": 35.0,
                                     "arrived": 8, "dead": 2}
    assert read_summary(path.parent) == doc  # a run folder works too


def test_strict_json(run):
    text = run[3].read_text()
    assert "NaN" not in text and "Infinity" not in text
    json.loads(text, parse_constant=lambda c: pytest.fail(c))


def test_text_grid_has_null_latlon(tmp_path):
    grid = make_grid(geo=False)
    t = make_track(grid, "solo", "leader", [(2.5, 14.5), (20.5, 14.5)], 1.0)
    doc = read_summary(write_summary(tmp_path, grid, make_plan((t,))))
    assert doc["grid"]["crs"] is None and doc["grid"]["transform"] is None
    assert all(w["lat"] is None and w["lon"] is None for w in doc["vessels"][0]["waypoints"])
    assert doc["metrics"]["min_separation_m"] is None


def test_missing_and_corrupt(tmp_path, run):
    with pytest.raises(InputFileError, match="summary.json.*not found"):
        read_summary(tmp_path / "nothing" / "summary.json")
    path = run[3]
    doc = json.loads(path.read_text())
    cases = {
        "{": "not valid JSON",
        json.dumps({**doc, "format_version": 99}): "version 99",
        json.dumps({**doc, "vessels": []}): "no vessels",
        path.read_text().replace('"runtime_s": 1.5', '"runtime_s": NaN'): "NaN",
    }
    bad_vessel = json.loads(json.dumps(doc))
    bad_vessel["vessels"][1]["times_s"] = bad_vessel["vessels"][1]["times_s"][:-1]
    cases[json.dumps(bad_vessel)] = "one times_s entry per cell"
    no_key = json.loads(json.dumps(doc))
    del no_key["vessels"][0]["waypoints"][0]["lat"]
    cases[json.dumps(no_key)] = "lacks lat"
    for text, needle in cases.items():
        path.write_text(text)
        with pytest.raises(InputFileError, match=needle) as info:
            read_summary(path)
        assert str(path) in str(info.value)
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(InputFileError):
        read_summary(path)


def test_non_finite_track_value_is_refused(tmp_path):
    grid = make_grid()
    leader, f1 = channel_tracks(grid)
    plan = make_plan((leader, f1))
    object.__setattr__(plan.metrics, "formation_error_max_m", float("nan"))
    with pytest.raises(ValueError, match="formation_error_max_m"):
        write_summary(tmp_path, grid, plan)
    assert not (tmp_path / "summary.json").exists()
