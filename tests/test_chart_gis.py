"""GIS charts (issue 13): vector polygons, rasters, depth with a draft, on real files."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import shapely
from gis_fixtures import (
    CRS,
    X0,
    Y0,
    bow_tie,
    depth_survey,
    river_geometry,
    write_raster,
    write_vector,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Transformer

from usvplan.chart.gis.cellframe import CellFrame, utm_crs
from usvplan.chart.gis.overlay import area_share
from usvplan.chart.gis.sources import GisOptions
from usvplan.chart.ingest import ingest_chart
from usvplan.chart.store import grid_to_bytes, load_grid
from usvplan.errors import ParameterError, PlanningError
from usvplan.types import Cell, DepthRule, Grid


def _exact_water_share(grid: Grid, geometry, extent=None) -> np.ndarray:
    """Each cell's water share of its part inside ``extent`` (default: the geometry's
    bounds), by one shapely intersection per cell: the slow, sure way."""
    box = shapely.box(*(extent or geometry.bounds))
    x0, a, _, y0, _, e = grid.georef.transform
    share = np.zeros((grid.rows, grid.cols))
    for r in range(grid.rows):
        for c in range(grid.cols):
            cell = shapely.box(x0 + c * a, y0 + (r + 1) * e, x0 + (c + 1) * a, y0 + r * e)
            cell = cell.intersection(box)
            share[r, c] = cell.intersection(geometry).area / cell.area
    return share


@pytest.fixture
def river_gpkg(tmp_path):
    return write_vector(tmp_path / "river.gpkg", [river_geometry()])


def test_land_share_is_the_exact_polygon_area_per_cell(river_gpkg):
    result = ingest_chart(river_gpkg, cell_m=15.0)
    grid = result.grid
    assert grid.georef.crs == CRS and grid.cell_size_m == 15.0
    water = _exact_water_share(grid, river_geometry())
    np.testing.assert_allclose(grid.land_fraction, 1.0 - water, atol=1e-6)
    # holes and the second polygon count: the island is land, the lake is water
    assert 0.0 < grid.land_fraction.mean() < 1.0
    assert grid.occupancy.tolist() == (grid.land_fraction >= 0.05 - 1e-9).tolist()
    assert result.water_regions == 2  # the river (around the island) and the lake


@pytest.mark.parametrize("suffix", [".shp", ".geojson", ".fgb"])
def test_every_vector_format_gives_the_same_grid(tmp_path, river_gpkg, suffix):
    other = write_vector(tmp_path / f"river{suffix}", [river_geometry()])
    a = ingest_chart(river_gpkg, cell_m=20.0).grid
    b = ingest_chart(other, cell_m=20.0).grid
    np.testing.assert_allclose(a.land_fraction, b.land_fraction, atol=1e-6)
    assert a.georef == b.georef
    assert b.sources[0].kind == "vector" and b.sources[0].name == other.name


def test_geographic_polygons_go_to_the_utm_zone_of_their_centre(tmp_path):
    to_wgs = Transformer.from_crs(CRS, "EPSG:4326", always_xy=True)
    lonlat = shapely.transform(
        shapely.segmentize(river_geometry(), 5.0),
        lambda xy: np.column_stack(to_wgs.transform(xy[:, 0], xy[:, 1])),
    )
    path = write_vector(tmp_path / "river_wgs84.geojson", [lonlat], crs="EPSG:4326")
    grid = ingest_chart(path, cell_m=10.0).grid
    assert grid.georef.crs == "EPSG:32633"  # 15°E, northern hemisphere
    water_m2 = (1.0 - grid.land_fraction.astype(float)).sum() * 100.0
    assert water_m2 == pytest.approx(river_geometry().area, rel=1e-3)


def test_land_polygons_are_the_complement(tmp_path, river_gpkg):
    west, south, east, north = river_geometry().bounds
    land = shapely.box(west, south, east, north).difference(river_geometry())
    path = write_vector(tmp_path / "banks.gpkg", [land])
    water_grid = ingest_chart(river_gpkg, cell_m=20.0).grid
    land_grid = ingest_chart(path, cell_m=20.0, gis=GisOptions(polygons="land")).grid
    np.testing.assert_allclose(land_grid.land_fraction, water_grid.land_fraction, atol=1e-6)


def test_polygons_of_unknown_kind_are_asked_for_by_name(tmp_path):
    path = write_vector(tmp_path / "features.gpkg", [river_geometry()])
    with pytest.raises(ParameterError, match="--polygons water or --polygons land"):
        ingest_chart(path, cell_m=20.0)


def test_invalid_ring_is_repaired_to_its_two_triangles(tmp_path, caplog):
    path = write_vector(tmp_path / "bowtie_water.gpkg", [bow_tie()])
    with caplog.at_level(logging.WARNING):
        grid = ingest_chart(path, cell_m=20.0).grid
    assert "feature 0" in caplog.text and "Self-intersection" in caplog.text
    repaired = shapely.make_valid(bow_tie())
    assert repaired.geom_type == "MultiPolygon"
    assert repaired.area == pytest.approx(40_000.0)  # two triangles of 400 m x 100 m
    np.testing.assert_allclose(
        grid.land_fraction, 1.0 - _exact_water_share(grid, repaired), atol=1e-6
    )


def test_clearance_erodes_water_polygons_exactly(river_gpkg):
    grid = ingest_chart(river_gpkg, cell_m=20.0, clearance_m=25.0).grid
    eroded = river_geometry().buffer(-25.0)
    extent = river_geometry().bounds
    expected = (1.0 - _exact_water_share(grid, eroded, extent)) >= 0.05 - 1e-9
    assert grid.occupancy.tolist() == expected.tolist()
    assert grid.occupancy.sum() > (grid.land_fraction >= 0.05).sum()


def test_bounds_crop_the_layer(river_gpkg):
    to_wgs = Transformer.from_crs(CRS, "EPSG:4326", always_xy=True)
    lon0, lat0 = to_wgs.transform(X0 + 300, Y0 + 150)
    lon1, lat1 = to_wgs.transform(X0 + 900, Y0 + 450)
    grid = ingest_chart(river_gpkg, cell_m=20.0, bounds=(lat0, lon0, lat1, lon1)).grid
    full = ingest_chart(river_gpkg, cell_m=20.0).grid
    assert grid.cols < full.cols and grid.rows <= full.rows
    extent = Transformer.from_crs("EPSG:4326", CRS, always_xy=True).transform_bounds(
        lon0, lat0, lon1, lat1, densify_pts=21
    )
    assert grid.georef.transform[0] == pytest.approx(extent[0])
    np.testing.assert_allclose(
        grid.land_fraction, 1.0 - _exact_water_share(grid, river_geometry(), extent), atol=1e-6
    )


# --- depth ------------------------------------------------------------------------------------


def _block_share(bad: np.ndarray, k: int) -> np.ndarray:
    rows, cols = bad.shape[0] // k, bad.shape[1] // k
    return bad[: rows * k, : cols * k].reshape(rows, k, cols, k).mean(axis=(1, 3))


def test_depth_survey_alone_applies_the_rule_cell_by_cell(tmp_path):
    survey = depth_survey()
    path = write_raster(tmp_path / "survey.tif", survey)
    rule = DepthRule(1.2, 0.5)  # 1.5 m river too shallow, 4 m channel deep enough
    grid = ingest_chart(
        path, cell_px=2, expansion_rate=0.3, gis=GisOptions(draft_m=1.2, under_keel_m=0.5)
    ).grid
    nodata = survey == -9999.0
    bad = nodata | (survey < rule.min_depth_m)
    land_cells = _block_share(nodata, 2) >= 0.3 - 1e-9
    depth_cells = _block_share(bad, 2) >= 0.3 - 1e-9
    assert grid.occupancy.tolist() == (land_cells | depth_cells).tolist()
    assert grid.shallow.tolist() == (depth_cells & ~land_cells).tolist()
    assert grid.depth_rule == rule
    # the dredged channel stays open, the rest of the river is blocked
    assert not grid.occupancy[10:12, :].any() and grid.shallow[15, :].all()


def test_depth_on_a_vector_chart_cell_by_cell(tmp_path, river_gpkg):
    survey = depth_survey()
    path = write_raster(tmp_path / "survey.tif", survey)
    base = ingest_chart(river_gpkg, cell_m=20.0).grid
    grid = ingest_chart(river_gpkg, cell_m=20.0, gis=GisOptions(depth=path, draft_m=1.0)).grid
    # the vector grid's top-left corner (X0, Y0 + 430) is survey pixel (row 17, col 0)
    assert base.georef.transform[0] == X0 and base.georef.transform[3] == Y0 + 430
    bad = (survey == -9999.0) | (survey < 1.0)
    share = _block_share(bad[17:, :], 2)[: grid.rows, : grid.cols]
    depth_cells = share >= 0.05 - 1e-9
    assert grid.occupancy.tolist() == (base.occupancy | depth_cells).tolist()
    assert grid.shallow.tolist() == (depth_cells & ~base.occupancy).tolist()
    assert grid.shallow.any()  # the 0.5 m shoal and the unsurveyed lake
    np.testing.assert_array_equal(grid.land_fraction, base.land_fraction)
    assert [s.role for s in grid.sources] == ["chart", "depth"]


def test_class_raster_with_water_values(tmp_path):
    classes = np.zeros((60, 120), dtype=np.uint8)  # 0 land, 1 river, 2 lake, 255 nodata
    classes[17:43, :] = 1
    classes[45:55, 10:30] = 2
    classes[0:5, :] = 255
    path = write_raster(tmp_path / "classes.tif", classes, nodata=255)
    grid = ingest_chart(path, cell_px=2, gis=GisOptions(water_values=(1.0, 2.0))).grid
    water = (classes == 1) | (classes == 2)
    np.testing.assert_allclose(grid.land_fraction, 1.0 - _block_share(water, 2), atol=1e-6)
    assert grid.georef.crs == CRS and grid.cell_size_m == pytest.approx(20.0, rel=1e-3)


def test_shallow_default_start_is_refused_naming_a_deep_cell(tmp_path, river_gpkg):
    path = write_raster(tmp_path / "survey.tif", depth_survey())
    (tmp_path / "river.json").write_text('{"start_cell": [9, 42], "goal_cell": [5, 50]}')
    with pytest.raises(PlanningError, match=r"default start 9,42 .* nearest deep-enough cell is"):
        ingest_chart(river_gpkg, cell_m=20.0, gis=GisOptions(depth=path, draft_m=1.0))


def test_grid_file_keeps_shallow_sources_and_rule(tmp_path, river_gpkg):
    path = write_raster(tmp_path / "survey.tif", depth_survey())
    grid = ingest_chart(river_gpkg, cell_m=20.0, gis=GisOptions(depth=path, draft_m=1.0)).grid
    out = tmp_path / "r.grid.npz"
    out.write_bytes(grid_to_bytes(grid))
    back = load_grid(out)
    assert back.shallow.tolist() == grid.shallow.tolist()
    assert back.sources == grid.sources and back.depth_rule == grid.depth_rule
    assert back.is_shallow(Cell(*np.argwhere(grid.shallow)[0]))


@settings(max_examples=25, deadline=None)
@given(
    cell_m=st.floats(3.0, 40.0),
    west=st.floats(-30.0, 30.0),
    north=st.floats(170.0, 230.0),
    seed=st.integers(0, 10_000),
)
def test_overlay_equals_per_cell_intersections(cell_m, west, north, seed):
    rng = np.random.default_rng(seed)
    blobs = [shapely.Point(*rng.uniform(0, 200, 2)).buffer(rng.uniform(5, 60), 8)
             for _ in range(4)]
    geometry = shapely.union_all(blobs).difference(shapely.Point(100, 100).buffer(15))
    frame = CellFrame(CRS, west, north, cell_m, cell_m, int(250 // cell_m), int(250 // cell_m))
    share = area_share(geometry, frame)
    expected = np.zeros_like(share)
    for r in range(frame.rows):
        for c in range(frame.cols):
            cell = shapely.box(west + c * cell_m, north - (r + 1) * cell_m,
                               west + (c + 1) * cell_m, north - r * cell_m)
            expected[r, c] = cell.intersection(geometry).area / cell.area
    np.testing.assert_allclose(share, expected, atol=1e-9)


@pytest.mark.parametrize(("lon", "lat", "crs"), [
    (15.0, 45.2, "EPSG:32633"), (114.3, 30.6, "EPSG:32650"), (-58.4, -34.6, "EPSG:32721"),
    (-180.0, 10.0, "EPSG:32601"), (179.9, -10.0, "EPSG:32760"),
])
def test_utm_zone_of_the_centre(lon, lat, crs):
    assert utm_crs(lon, lat) == crs
