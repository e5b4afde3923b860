"""Geo-reference: world files in EPSG:4326, EPSG:3857 and UTM; pixel <-> lat/lon round trips."""

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart
from pyproj import Transformer

from usvplan.chart.ingest import ingest_chart
from usvplan.frames import GeoFrame, affine_apply, affine_invert, world_file_to_affine
from usvplan.types import LatLon

LAT, LON = 30.55, 114.30


def _write_chart(tmp_path, world, name="chart.png"):
    image, _ = atlas_chart(200)
    path = tmp_path / name
    cv2.imwrite(str(path), image[:, :, ::-1])
    path.with_suffix(".pgw").write_text("\n".join(f"{v:.12f}" for v in world) + "\n")
    return path


def _world_4326(px_m=5.0):
    lat_step = px_m / 110_850.0
    lon_step = px_m / 95_900.0
    return [lon_step, 0.0, 0.0, -lat_step, LON, LAT]


def _world_3857(px_m=5.0):
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:3857", always_xy=True).transform(LON, LAT)
    scale = 1 / np.cos(np.radians(LAT))  # Web Mercator metres per ground metre
    return [px_m * scale, 0.0, 0.0, -px_m * scale, x, y]


@pytest.mark.parametrize("world, crs", [(_world_4326(), "EPSG:4326"), (_world_3857(), "EPSG:3857")])
def test_pixel_latlon_round_trip(tmp_path, world, crs):
    path = _write_chart(tmp_path, world)
    result = ingest_chart(path, cell_px=4, crs=crs)
    grid, sy = result.grid, result.cell_px_y
    frame = GeoFrame.for_grid(grid)
    # the centre of pixel (0, 0) is the world file's C, F
    px_transform = world_file_to_affine(*world)
    x, y = affine_apply(px_transform, 0.5, 0.5)
    assert (x, y) == pytest.approx((world[4], world[5]))
    lat, lon = frame.grid_f_to_latlon(0.5 / 4, 0.5 / sy)
    assert float(lat) == pytest.approx(LAT, abs=1e-7)
    assert float(lon) == pytest.approx(LON, abs=1e-7)
    # pixel -> lat/lon -> pixel, all over the chart
    rng = np.random.default_rng(1)
    cols, rows = rng.uniform(0, 200, 50), rng.uniform(0, 200, 50)
    lat, lon = frame.grid_f_to_latlon(cols / 4, rows / sy)
    back_c, back_r = frame.latlon_to_grid_f(lat, lon)
    assert np.allclose(back_c * 4, cols, atol=1e-6) and np.allclose(back_r * sy, rows, atol=1e-6)
    # and pixel -> lat/lon agrees with pyproj on the pixel transform directly
    x, y = affine_apply(px_transform, cols, rows)
    lon2, lat2 = Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(x, y)
    assert np.allclose(lat, lat2, atol=1e-9) and np.allclose(lon, lon2, atol=1e-9)
    # the cell size is the ground size: 4 px of 5 m
    assert grid.cell_size_m == pytest.approx(20.0, rel=2e-3)


def test_utm_world_file(tmp_path):
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32650", always_xy=True).transform(LON, LAT)
    path = _write_chart(tmp_path, [5.0, 0.0, 0.0, -5.0, x, y])
    grid = ingest_chart(path, cell_m=10.0, crs="EPSG:32650").grid
    assert grid.cell_size_m == 10.0
    assert grid.cell_px == pytest.approx(2.0, rel=2e-3)  # UTM scale factor ~0.9997
    lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon(0.25, 0.25)
    assert (float(lat), float(lon)) == pytest.approx((LAT, LON), abs=1e-7)


def test_non_square_pixels_give_square_metre_cells(tmp_path):
    # pixels 4 m wide and 8 m tall: 3 px along x is 12 m, which is 1.5 px along y
    lat_step, lon_step = 8.0 / 110_850.0, 4.0 / 95_900.0
    path = _write_chart(tmp_path, [lon_step, 0.0, 0.0, -lat_step, LON, LAT])
    result = ingest_chart(path, cell_px=3)
    assert result.cell_px_x == 3.0
    assert result.cell_px_y == pytest.approx(1.5, rel=5e-3)
    assert result.rows == int(np.ceil(200 / result.cell_px_y))
    assert result.cols == 67
    # the cell transform spans 3 px along x and cell_px_y along y
    t = result.grid.georef.transform
    assert t[1] == pytest.approx(3 * lon_step)
    assert t[5] == pytest.approx(-result.cell_px_y * lat_step)


def test_bounds_give_a_north_up_transform(tmp_path):
    image, _ = atlas_chart(200)
    path = tmp_path / "b.png"
    cv2.imwrite(str(path), image[:, :, ::-1])
    result = ingest_chart(path, bounds=(30.50, 114.20, 30.51, 114.21), cell_px=5)
    grid = result.grid
    frame = GeoFrame.for_grid(grid)
    lat, lon = frame.grid_f_to_latlon(200 / 5, 200 / result.cell_px_y)  # bottom-right corner
    assert (float(lat), float(lon)) == pytest.approx((30.50, 114.21))
    assert frame.latlon_to_cell(LatLon(30.5099, 114.2001)).row == 0


def test_affine_invert_is_the_inverse():
    t = world_file_to_affine(0.5, 0.1, 0.2, -0.5, 100.0, 200.0)
    c, r = affine_invert(t, *affine_apply(t, 12.25, 7.5))
    assert (float(c), float(r)) == pytest.approx((12.25, 7.5))


def _geotiff(path, image, tags):
    from PIL import Image, TiffImagePlugin

    ifd = TiffImagePlugin.ImageFileDirectory_v2()
    for tag, (kind, values) in tags.items():
        ifd[tag] = values
        ifd.tagtype[tag] = kind
    Image.fromarray(image).save(path, tiffinfo=ifd)
    return path


def test_geotiff_tags_in_utm(tmp_path):
    image, _ = atlas_chart(200)
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32650", always_xy=True).transform(LON, LAT)
    path = _geotiff(tmp_path / "utm.tif", image, {
        33550: (12, (5.0, 5.0, 0.0)),
        33922: (12, (0.0, 0.0, 0.0, x, y, 0.0)),
        34735: (3, (1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 32650)),
    })
    result = ingest_chart(path, cell_m=10.0)  # the CRS comes from the file, not --crs
    assert result.georef_source == "GeoTIFF tags"
    assert result.grid.georef.crs == "EPSG:32650"
    lat, lon = GeoFrame.for_grid(result.grid).grid_f_to_latlon(0.0, 0.0)
    assert (float(lat), float(lon)) == pytest.approx((LAT, LON), abs=1e-7)


def test_geotiff_pixel_is_point_and_transformation_matrix(tmp_path):
    image, _ = atlas_chart(200)
    step = 5.0 / 110_850.0
    point = _geotiff(tmp_path / "point.tif", image, {
        33550: (12, (step, step, 0.0)),
        33922: (12, (0.0, 0.0, 0.0, LON, LAT, 0.0)),
        34735: (3, (1, 1, 0, 3, 1024, 0, 1, 2, 1025, 0, 1, 2, 2048, 0, 1, 4326)),
    })
    matrix = _geotiff(tmp_path / "matrix.tif", image, {
        34264: (12, (step, 0.0, 0.0, LON - step / 2, 0.0, -step, 0.0, LAT + step / 2,
                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)),
    })
    a = ingest_chart(point, cell_px=4).grid.georef.transform
    b = ingest_chart(matrix, cell_px=4).grid.georef.transform
    assert a == pytest.approx(b)
    assert a[0] == pytest.approx(LON - step / 2) and a[3] == pytest.approx(LAT + step / 2)
