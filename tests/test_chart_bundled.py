"""The bundled charts: the default chart (Fig. 15 redrawn), the Table 6 chart, the text maps."""

import json

import cv2
import numpy as np
import pytest

from usvplan.chart.bundled import (
    YANGTZE_WUHAN_CHART,
    bundled_chart_grid,
    bundled_chart_path,
    bundled_map_names,
    bundled_map_path,
    default_chart_path,
    default_grid,
)
from usvplan.chart.grid import water_regions
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import ParameterError
from usvplan.frames import GeoFrame


def test_default_grid_is_170_by_170_with_start_and_goal_in_one_water_region():
    grid = default_grid()
    assert (grid.rows, grid.cols) == (170, 170)
    assert grid.cell_px == 3.0 and grid.expansion_rate == 0.05
    assert grid.cell_size_m == pytest.approx(24.0, rel=1e-3)
    start, goal = grid.default_start, grid.default_goal
    assert grid.is_free(start) and grid.is_free(goal)
    labels = water_regions(grid.occupancy).labels
    assert labels[start.row, start.col] == labels[goal.row, goal.col]
    assert abs(start.row - goal.row) + abs(start.col - goal.col) > 150  # far apart
    assert grid.coordination.any()


def test_default_chart_makes_the_route_bend_and_pass_a_narrows():
    grid = default_grid()
    free = ~grid.occupancy
    start, goal = grid.default_start, grid.default_goal
    # the straight line from start to goal crosses land: the route must bend
    n = 400
    rows = np.round(np.linspace(start.row, goal.row, n)).astype(int)
    cols = np.round(np.linspace(start.col, goal.col, n)).astype(int)
    assert grid.occupancy[rows, cols].mean() > 0.3
    # every way from start to goal passes water under 3 cells across: a triangle at
    # one cell spacing (3 cells abreast) cannot pass, so it goes single file
    abreast = cv2.erode(free.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    labels = water_regions(~abreast).labels
    near_start = labels[start.row - 3:start.row + 4, start.col - 3:start.col + 4]
    near_goal = labels[goal.row - 3:goal.row + 4, goal.col - 3:goal.col + 4]
    assert near_start.any() and near_goal.any()  # open water at both ends
    assert not set(near_start[near_start > 0].tolist()) & set(near_goal[near_goal > 0].tolist())
    # islands: holes of the river that the route has to go round
    land = grid.occupancy.astype(np.uint8)
    count, _ = cv2.connectedComponents(land, connectivity=8)
    assert count - 1 >= 4  # the banks and at least three islands


def test_default_chart_is_on_the_yangtze_below_wuhan():
    grid = default_grid()
    lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon(grid.cols / 2, grid.rows / 2)
    assert 30.6 < float(lat) < 30.75 and 114.3 < float(lon) < 114.5
    sidecar = json.loads(default_chart_path().with_suffix(".json").read_text())
    assert set(sidecar["start"]) == {"lat", "lon"}


def test_table6_chart_stays_bundled_at_the_paper_sizes():
    grid = bundled_chart_grid(YANGTZE_WUHAN_CHART)
    assert (grid.rows, grid.cols) == (161, 161)
    lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon(grid.cols / 2, grid.rows / 2)
    assert 30.4 < float(lat) < 30.7 and 114.1 < float(lon) < 114.5
    with pytest.raises(ParameterError, match="yangtze_wuhan.png"):
        bundled_chart_path("nonexistent.png")


def test_paper_granularities():
    # paper 6.4: 10, 5 and 3 px a cell; partial edge cells are kept (483/10 -> 49)
    path = bundled_chart_path(YANGTZE_WUHAN_CHART)
    sizes = {n: ingest_chart(path, cell_px=n).rows for n in (10, 5, 3)}
    assert sizes == {10: 49, 5: 97, 3: 161}
    coarse_20 = ingest_chart(path, cell_px=10, expansion_rate=0.20).grid.occupancy.sum()
    coarse_05 = ingest_chart(path, cell_px=10, expansion_rate=0.05).grid.occupancy.sum()
    assert coarse_05 > coarse_20  # a lower rate blocks more cells (paper: map 2 vs map 1)


EXPECTED = {
    "paper_20x20": ((20, 20), (0, 0), (19, 19)),
    "paper_40x40": ((40, 40), (5, 5), (34, 29)),
    "formation_1_open": ((20, 20), (18, 1), (0, 19)),
    "formation_2_obstacle": ((20, 20), (18, 1), (0, 19)),
    "formation_3_follower_obstacles": ((20, 20), (18, 1), (0, 19)),
    "formation_4_narrow": ((20, 20), (18, 1), (0, 19)),
    "paper_10x10": ((10, 10), (8, 1), (0, 9)),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_paper_maps(name):
    shape, start, goal = EXPECTED[name]
    grid = ingest_chart(bundled_map_path(name)).grid
    assert (grid.rows, grid.cols) == shape
    assert (grid.default_start.row, grid.default_start.col) == start
    assert (grid.default_goal.row, grid.default_goal.col) == goal
    labels = water_regions(grid.occupancy).labels
    assert labels[start] == labels[goal] != 0


def test_formation_maps_differ_as_the_paper_says():
    occ = {n: ingest_chart(bundled_map_path(n)).grid.occupancy for n in EXPECTED}
    assert not occ["formation_1_open"].any()
    # map 2 blocks the leader's straight diagonal from (18, 1) to (0, 19)
    diagonal = [(18 - k, 1 + k) for k in range(19)]
    assert any(occ["formation_2_obstacle"][rc] for rc in diagonal)
    assert (occ["formation_3_follower_obstacles"] >= occ["formation_2_obstacle"]).all()
    # map 4: a wall with a single one-cell gap
    wall = occ["formation_4_narrow"][9]
    assert (~wall).sum() == 1


def test_u_trap_on_the_40x40():
    occ = ingest_chart(bundled_map_path("paper_40x40")).grid.occupancy
    assert occ[27:29, 8:29].all() and occ[8:29, 27:29].all()  # the bottom and right of the U
    assert not occ[12:25, 12:25].any()  # the inside of the trap is open


def test_movingai_maps_and_unknown_names():
    names = bundled_map_names()
    assert {"movingai/arena", "movingai/Berlin_0_256", "movingai/maze512-32-9"} <= set(names)
    grid = ingest_chart(bundled_map_path("movingai/arena")).grid
    assert (grid.rows, grid.cols) == (49, 49)
    assert bundled_map_path("movingai/arena").with_suffix(".map.scen").is_file()
    with pytest.raises(ParameterError, match="paper_20x20"):
        bundled_map_path("nonexistent")
    assert np.isfinite(grid.land_fraction).all()
