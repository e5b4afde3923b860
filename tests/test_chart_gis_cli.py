"""``usvplan ingest`` on GIS files, end to end: summary, bad inputs (one line, exit 2,
nothing written), and ingest -> plan --fleet triangle -> check on a vector chart."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import rasterio
from affine import Affine
from conftest import assert_one_line_error
from gis_fixtures import CRS, X0, Y0, depth_survey, river_geometry, write_raster, write_vector
from rasterio.features import rasterize

from usvplan.chart.store import load_grid


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_vector(tmp_path / "river.gpkg", [river_geometry()])
    write_raster(tmp_path / "survey.tif", depth_survey())
    return tmp_path


def _nothing_written(workdir):
    assert not (workdir / "charts").exists()
    assert not list(workdir.glob("*.grid.*"))


def test_vector_chart_summary_and_files(workdir, run_cli):
    result = run_cli("ingest", "river.gpkg", "--cell-m", "20", "--depth", "survey.tif",
                     "--draft-m", "1.2", "--under-keel-m", "0.5")
    assert result.code == 0, result.err
    assert "water polygons, layer 'river' in EPSG:32633" in result.out
    assert "draft 1.2 m + under-keel 0.5 m, water under 1.7 m deep blocked" in result.out
    grid = load_grid(workdir / "charts" / "river.grid.npz")
    assert grid.depth_rule.min_depth_m == pytest.approx(1.7)
    assert [(s.role, s.name) for s in grid.sources] == [("chart", "river.gpkg"),
                                                        ("depth", "survey.tif")]
    assert (workdir / "charts" / "river.grid.png").is_file()


def test_json_sidecar_is_not_read_as_geojson(workdir, run_cli):
    (workdir / "river.json").write_text('{"start_cell": [3, 3]}')
    write_vector(workdir / "lake.geojson", [river_geometry()])
    (workdir / "lake.geojson").rename(workdir / "lake.json")
    assert run_cli("ingest", "lake.json", "--cell-m", "20", "--polygons", "water").code == 0
    result = run_cli("ingest", "river.json")
    assert_one_line_error(result, "river.json", "not GeoJSON")


def test_image_chart_with_a_depth_survey(workdir, run_cli):
    # the river painted at 5 m a pixel over the survey's extent, with a world file in UTM
    water = rasterize([(river_geometry(), 1)], out_shape=(120, 240),
                      transform=Affine(5.0, 0.0, X0, 0.0, -5.0, Y0 + 600)).astype(bool)
    image = np.where(water[:, :, None], [200, 120, 40], [60, 160, 60]).astype(np.uint8)  # BGR
    cv2.imwrite(str(workdir / "reach.png"), image)
    (workdir / "reach.pgw").write_text(f"5\n0\n0\n-5\n{X0 + 2.5}\n{Y0 + 600 - 2.5}\n")
    result = run_cli("ingest", "reach.png", "--crs", CRS, "--cell-px", "4",
                     "--depth", "survey.tif", "--draft-m", "1.0")
    assert result.code == 0, result.err
    grid = load_grid(workdir / "charts" / "reach.grid.npz")
    survey = depth_survey()
    bad = (survey == -9999.0) | (survey < 1.0)
    share = bad.reshape(30, 2, 60, 2).mean(axis=(1, 3))  # 20 m cells = 2 x 2 survey pixels
    depth_cells = share >= 0.05 - 1e-9
    land_cells = grid.land_fraction >= 0.05 - 1e-9
    assert grid.occupancy.tolist() == (land_cells | depth_cells).tolist()
    assert grid.shallow.tolist() == (depth_cells & ~land_cells).tolist()


def _bad_inputs(workdir):
    (workdir / "garbage.gpkg").write_bytes(b"not a geopackage at all" * 10)
    (workdir / "empty_water.geojson").write_text('{"type": "FeatureCollection", "features": []}')
    write_vector(workdir / "nocrs_water.shp", [river_geometry()], crs=None)
    (workdir / "nocrs_water.prj").unlink(missing_ok=True)
    write_raster(workdir / "plain.tif", np.ones((20, 20), np.uint8), crs=None, nodata=None)
    write_raster(workdir / "far.tif", depth_survey(), x0=X0 + 50_000)
    rgb = np.zeros((3, 20, 20), np.uint8)
    with rasterio.open(workdir / "rgb.tif", "w", driver="GTiff", width=20, height=20, count=3,
                       dtype="uint8", crs=CRS, transform=Affine(10, 0, X0, 0, -10, Y0)) as dst:
        dst.write(rgb)
    return {
        "unreadable layer": (("garbage.gpkg",), ("garbage.gpkg", "not a readable vector")),
        "empty layer": (("empty_water.geojson", "--cell-m", "20"), ("empty",)),
        "missing layer": (("river.gpkg", "--layer", "roads"), ("no layer 'roads'",)),
        "no polygons in extent": (
            ("river.gpkg", "--cell-m", "20", "--bounds", "46.5,15.0,46.51,15.01"),
            ("no polygons", "extent"),
        ),
        "unknown crs": (("river.gpkg", "--crs", "EPSG:999999"), ("EPSG:999999",)),
        "layer without crs": (("nocrs_water.shp",), ("no CRS",)),
        "raster without geo-reference": (
            ("plain.tif", "--water-values", "1"), ("plain.tif", "no geo-reference"),
        ),
        "draft without depth": (("river.gpkg", "--draft-m", "1.5"), ("--draft-m", "--depth")),
        "depth without draft": (("river.gpkg", "--depth", "survey.tif"), ("--draft-m",)),
        "depth not overlapping": (
            ("river.gpkg", "--cell-m", "20", "--depth", "far.tif", "--draft-m", "1"),
            ("far.tif", "does not overlap"),
        ),
        "too many cells": (
            ("river.gpkg", "--cell-m", "0.01"), ("million", "--max-megapixels"),
        ),
        "raster too large": (
            ("survey.tif", "--draft-m", "1", "--max-megapixels", "0.001"),
            ("survey.tif", "--max-megapixels"),
        ),
        "vector with --cell-px": (("river.gpkg", "--cell-px", "3"), ("--cell-m",)),
        "bad water values": (("survey.tif", "--water-values", "1,x"), ("--water-values",)),
        "draft on a colour GeoTIFF": (("rgb.tif", "--draft-m", "1"), ("--draft-m", "--depth")),
        "water values on a vector": (
            ("river.gpkg", "--water-values", "1"), ("river.gpkg", "--water-values"),
        ),
        "layer on a raster": (
            ("survey.tif", "--draft-m", "1", "--layer", "x"), ("survey.tif", "--layer"),
        ),
    }


@pytest.mark.parametrize("case", [
    "unreadable layer", "empty layer", "missing layer", "no polygons in extent", "unknown crs",
    "layer without crs", "raster without geo-reference", "draft without depth",
    "depth without draft", "depth not overlapping", "too many cells", "raster too large",
    "vector with --cell-px", "bad water values", "draft on a colour GeoTIFF",
    "water values on a vector", "layer on a raster",
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(workdir, run_cli, case):
    args, needles = _bad_inputs(workdir)[case]
    result = run_cli("ingest", *args)
    assert_one_line_error(result, *needles)
    _nothing_written(workdir)


def test_shallow_sidecar_default_is_refused_at_ingest(workdir, run_cli):
    (workdir / "river.json").write_text('{"start_cell": [9, 42], "goal_cell": [5, 50]}')
    result = run_cli("ingest", "river.gpkg", "--cell-m", "20", "--depth", "survey.tif",
                     "--draft-m", "1")
    assert_one_line_error(result, "default start 9,42", "nearest deep-enough cell")
    _nothing_written(workdir)


def test_ingest_plan_check_on_a_vector_chart_with_depth(workdir, run_cli):
    ingest = run_cli("ingest", "river.gpkg", "--cell-m", "20", "--depth", "survey.tif",
                     "--draft-m", "1.0", "-o", "river.grid.npz")
    assert ingest.code == 0, ingest.err
    shallow = run_cli("plan", "river.grid.npz", "--fleet", "triangle", "--start-cell", "9,42",
                      "--goal-cell", "5,57", "--out", "bad")
    assert_one_line_error(shallow, "start 9,42", "too shallow", "nearest deep-enough cell")
    assert not (workdir / "bad").exists()
    plan = run_cli("plan", "river.grid.npz", "--fleet", "triangle", "--start-cell", "5,1",
                   "--goal-cell", "5,57", "--ants", "10", "--iterations", "4", "--seed", "3",
                   "--out", "run", "--no-log")
    assert plan.code == 0, plan.err
    summary = json.loads((workdir / "run" / "summary.json").read_text())
    assert summary["depth_limit"]["min_depth_m"] == 1.0
    assert summary["depth_limit"]["survey"] == "survey.tif"
    assert summary["grid"]["crs"] == CRS and summary["grid"]["sources"][1]["role"] == "depth"
    assert all(wp["lat"] is not None for wp in summary["vessels"][0]["waypoints"])
    grid = load_grid(workdir / "river.grid.npz")
    for vessel in summary["vessels"]:
        assert not any(grid.occupancy[r, c] for r, c in vessel["cells"])
    assert (workdir / "run" / "route.png").is_file()
    check = run_cli("check", "run")
    assert check.code == 0, check.err
