import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usvplan.frames import (
    GeoFrame,
    affine_apply,
    affine_invert,
    cell_to_xy,
    cells_to_xy_m,
    pixel_size_m,
    world_file_to_affine,
    xy_m_to_cells,
    xy_to_cell,
)
from usvplan.types import Cell, GeoRef, Grid


def _grid(rows=20, cols=30, cell=2.5, georef=None):
    occ = np.zeros((rows, cols), bool)
    return Grid(occ, occ.astype(np.float32), occ, cell, None, 0.05, 0.0, georef, "t", "0")


def test_cell_centres_follow_paper_eq1():
    # paper 6.1: start (0.5, 19.5) is the top-left cell of a 20x20 map
    assert cells_to_xy_m([[0, 0]], 20, 1.0).tolist() == [[0.5, 19.5]]
    assert cells_to_xy_m([[19, 19]], 20, 1.0).tolist() == [[19.5, 0.5]]


@given(st.integers(0, 19), st.integers(0, 29))
def test_cell_xy_round_trip(row, col):
    grid = _grid()
    assert xy_to_cell(cell_to_xy(Cell(row, col), grid), grid) == Cell(row, col)


def test_xy_to_cells_vectorised():
    xy = cells_to_xy_m([[3, 4], [0, 0]], 10, 5.0)
    assert xy_m_to_cells(xy, 10, 5.0).tolist() == [[3, 4], [0, 0]]


def test_world_file_centre_vs_corner():
    t = world_file_to_affine(10.0, 0.0, 0.0, -10.0, 1005.0, 2995.0)
    assert t == (1000.0, 10.0, 0.0, 3000.0, 0.0, -10.0)
    c, r = affine_invert(t, *affine_apply(t, 3.25, 7.5))
    assert (float(c), float(r)) == pytest.approx((3.25, 7.5))


@pytest.mark.parametrize(
    "crs, transform",
    [
        ("EPSG:4326", (114.0, 1e-4, 0.0, 30.6, 0.0, -9e-5)),
        ("EPSG:3857", (12690000.0, 9.55, 0.0, 3582000.0, 0.0, -9.55)),
        ("EPSG:32650", (230000.0, 5.0, 0.0, 3390000.0, 0.0, -5.0)),
    ],
)
def test_geo_round_trip(crs, transform):
    grid = _grid(georef=GeoRef(crs, transform))
    frame = GeoFrame.for_grid(grid)
    xy = np.array([[0.0, 0.0], [12.3, 45.6], [74.9, 49.9]])
    back = frame.latlon_to_xy_m(frame.xy_m_to_latlon(xy))
    assert np.allclose(back, xy, atol=1e-6)


def test_pixel_size_differs_in_x_and_y_for_geographic():
    w, h = pixel_size_m("EPSG:4326", (114.0, 1e-4, 0.0, 30.6, 0.0, -1e-4), 0.0, 0.0)
    assert w == pytest.approx(9.6, rel=0.01)  # cos(30.6 deg) * 11.13 m
    assert h == pytest.approx(11.09, rel=0.01)


def test_web_mercator_pixel_is_shrunk_by_cos_lat():
    w, _ = pixel_size_m("EPSG:3857", (12690000.0, 10.0, 0.0, 3582000.0, 0.0, -10.0), 0, 0)
    assert w == pytest.approx(10.0 * np.cos(np.radians(30.6)), rel=0.01)
