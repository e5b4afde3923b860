"""Cells from a land mask: the expansion rate (paper 2.1), exact areas, clearance, T^h."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.chart.grid import (
    apply_rate,
    area_fractions,
    build_cells,
    cell_layout,
    coordination_cells,
    grow_land,
    water_regions,
)
from usvplan.errors import ParameterError


def _cells(land, n, rate=0.05, clearance=0.0, px_m=1.0):
    layout = cell_layout(land.shape[1], land.shape[0], n, n)
    return build_cells(
        land, layout, expansion_rate=rate, clearance_m=clearance, pixel_w_m=px_m, pixel_h_m=px_m
    )


def test_rate_rule_four_percent_stays_free_six_percent_is_obstacle():
    # two 10x10-pixel cells side by side: 4 land pixels in the left, 6 in the right
    land = np.zeros((10, 20), bool)
    land[0, 0:4] = True
    land[0, 10:16] = True
    cells = _cells(land, 10, rate=0.05)
    assert cells.land_fraction.tolist() == [[pytest.approx(0.04), pytest.approx(0.06)]]
    assert cells.occupancy.tolist() == [[False, True]]


def test_rate_exactly_r_is_an_obstacle_and_rate_one_needs_all_land():
    land = np.zeros((10, 10), bool)
    land[0, :5] = True  # 5 %
    assert _cells(land, 10, rate=0.05).occupancy[0, 0]
    land[:9] = True  # 90 %
    assert not _cells(land, 10, rate=1.0).occupancy[0, 0]


def test_rate_outside_range_is_refused():
    for rate in (0.0, -0.1, 1.5):
        with pytest.raises(ParameterError):
            apply_rate(np.zeros((2, 2)), rate)


def test_partial_edge_cells_count_their_in_chart_area():
    # 10 px wide at 4 px a cell: cells 4, 4 and 2 px wide; the last is half in the chart
    land = np.zeros((4, 10), bool)
    land[:, 8] = True  # one column of land in the 2-px edge cell: half its in-chart area
    layout = cell_layout(10, 4, 4, 4)
    assert (layout.rows, layout.cols) == (1, 3)
    frac = area_fractions(land, layout)
    assert frac.tolist() == [[0.0, 0.0, 0.5]]


def test_fractional_cells_use_exact_overlaps():
    # cells of 2.5 px: pixel 2 is split half/half between cell 0 and cell 1
    land = np.zeros((5, 5), bool)
    land[:, 2] = True
    layout = cell_layout(5, 5, 2.5, 2.5)
    frac = area_fractions(land, layout)
    assert layout.rows == layout.cols == 2
    assert np.allclose(frac, [[0.2, 0.2], [0.2, 0.2]])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(5, 40), st.integers(5, 40), st.floats(1.0, 5.0), st.floats(1.0, 5.0),
    st.integers(0, 2**31 - 1),
)
def test_area_fractions_conserve_land_area(h, w, sx, sy, seed):
    rng = np.random.default_rng(seed)
    land = rng.random((h, w)) < 0.3
    if sx > w or sy > h:
        return
    layout = cell_layout(w, h, sx, sy)
    frac = area_fractions(land, layout)
    # in-chart area of each cell, from the layout
    col_w = np.clip(w - np.arange(layout.cols) * layout.cell_px_x, 0, layout.cell_px_x)
    row_h = np.clip(h - np.arange(layout.rows) * layout.cell_px_y, 0, layout.cell_px_y)
    assert np.isclose((frac * np.outer(row_h, col_w)).sum(), land.sum())
    assert ((frac >= 0) & (frac <= 1)).all()


@pytest.mark.parametrize("sx, sy", [(2.5, 2.5), (1.5, 3.5), (4.0, 2.5), (3.0, 3.0)])
def test_fractional_cells_match_a_supersampled_count(sx, sy):
    # repeat every pixel twice along each axis: then cells of 2*s pixels are whole pixels
    rng = np.random.default_rng(3)
    land = rng.random((37, 41)) < 0.4
    frac = area_fractions(land, cell_layout(41, 37, sx, sy))
    big = np.repeat(np.repeat(land, 2, axis=0), 2, axis=1)
    bx, by = int(2 * sx), int(2 * sy)
    rows, cols = -(-big.shape[0] // by), -(-big.shape[1] // bx)
    padded = np.zeros((rows * by, cols * bx))
    inside = np.zeros_like(padded)
    padded[: big.shape[0], : big.shape[1]] = big
    inside[: big.shape[0], : big.shape[1]] = 1
    count = padded.reshape(rows, by, cols, bx).sum(axis=(1, 3))
    area = inside.reshape(rows, by, cols, bx).sum(axis=(1, 3))
    assert frac.shape == (rows, cols)
    assert np.allclose(frac, count / area, atol=1e-12)


def test_cell_bigger_than_chart_or_smaller_than_pixel_is_refused():
    with pytest.raises(ParameterError, match="bigger than"):
        cell_layout(10, 10, 11, 11)
    with pytest.raises(ParameterError, match="smaller than a pixel"):
        cell_layout(10, 10, 0.5, 0.5)


def test_clearance_grows_land_in_metres_not_cells():
    land = np.zeros((40, 40), bool)
    land[:, :10] = True
    grown = grow_land(land, clearance_m=6.0, pixel_w_m=2.0, pixel_h_m=2.0)
    assert grown[:, :13].all() and not grown[:, 13:].any()  # 3 pixels of 2 m
    # the same margin with 2 px or 5 px cells blocks the same ground
    for n in (2, 5):
        cells = _cells(land, n, rate=0.05, clearance=6.0, px_m=2.0)
        free_from_px = np.argmax(~cells.occupancy[0]) * n
        assert 13 <= free_from_px < 13 + n


def test_clearance_uses_both_pixel_sizes():
    land = np.zeros((41, 41), bool)
    land[20, 20] = True
    grown = grow_land(land, clearance_m=10.0, pixel_w_m=1.0, pixel_h_m=2.0)
    rows, cols = np.nonzero(grown)
    assert cols.min() == 10 and cols.max() == 30  # 10 px of 1 m along x
    assert rows.min() == 15 and rows.max() == 25  # 5 px of 2 m along y


def test_land_fraction_is_before_clearance_occupancy_after():
    land = np.zeros((20, 20), bool)
    land[:, :5] = True
    cells = _cells(land, 5, rate=0.05, clearance=3.0)
    assert cells.land_fraction[:, 1].max() == 0.0
    assert cells.occupancy[:, 1].all()


def test_coordination_cells_are_free_and_four_adjacent_to_obstacles():
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    th = coordination_cells(occ)
    assert set(zip(*np.nonzero(th), strict=True)) == {(1, 2), (3, 2), (2, 1), (2, 3)}
    assert not coordination_cells(np.zeros((3, 3), bool)).any()  # the border is no obstacle


def test_water_regions_are_four_connected():
    occ = np.ones((4, 4), bool)
    occ[0, 0] = occ[1, 1] = False  # diagonal neighbours only: two regions (no corner cutting)
    occ[3, :] = False
    regions = water_regions(occ)
    assert regions.count == 3
    assert regions.largest_share == pytest.approx(4 / 6)
