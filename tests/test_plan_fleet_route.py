"""The formation leader's route: taut around the banks grown by the half-width (issue 11)."""

import hashlib

import numpy as np

from usvplan.chart.grid import coordination_cells
from usvplan.plan.params import FleetParams
from usvplan.plan.safety.checks import min_clearance_m
from usvplan.plan.track.fleet_route import fine_factor, formation_route, grown_obstacles
from usvplan.plan.track.leader_route import leader_route, obstacle_grid
from usvplan.plan.track.smooth import heading_change_rad
from usvplan.types import Cell, Grid

CELL_M = 10.0


def _grid(water: np.ndarray) -> Grid:
    occ = ~water
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), CELL_M, None, 0.5, 0.0,
                None, "test", sha, Cell(0, 0), Cell(0, 0))  # fmt: skip


def _bend() -> Grid:
    """An L channel 13 cells wide: east along rows 50-62, then north along cols 50-62."""
    water = np.zeros((70, 70), dtype=bool)
    water[50:63, 2:63] = True
    water[2:63, 50:63] = True
    return _grid(water)


def _hugging_path() -> np.ndarray:
    """A cell path that hugs the inside of the L's bend (as a taut colony path does)."""
    east = [(56, c) for c in range(4, 50)]
    diag = [(56 - k, 50 + k) for k in range(1, 4)]
    north = [(r, 53) for r in range(52, 3, -1)]
    return np.array(east + diag + north, dtype=np.int64)


def test_grown_obstacles_hold_the_chart_and_a_free_path():
    grid = _bend()
    k = fine_factor(1.2)
    grown, path = grown_obstacles(grid.occupancy, _hugging_path(), 1.2, k)
    assert grown.shape == (grid.rows * k, grid.cols * k)
    fine_chart = np.kron(grid.occupancy, np.ones((k, k), dtype=bool))
    assert np.all(grown[fine_chart])  # every chart obstacle stays one
    assert not grown[path[:, 0], path[:, 1]].any()
    assert np.all(np.abs(np.diff(path, axis=0)).max(axis=1) == 1)  # 8-connected
    # the water is grown along the banks: the cell at the bend's inner corner is fenced off,
    # the channel's middle is not
    mid = k // 2
    assert grown[50 * k + mid, 50 * k + mid]
    assert not grown[56 * k + mid, 20 * k + mid]


def test_in_a_wide_bend_the_route_keeps_off_the_inner_bank():
    grid = _bend()
    fleet = FleetParams()
    plain = leader_route(grid, _hugging_path(), fleet)
    half_m = 15.0
    route = formation_route(grid, _hugging_path(), half_m, fleet, plain)
    assert route is not None and route.level.startswith("taut, ")
    obstacles = obstacle_grid(grid)
    assert min_clearance_m(obstacles, plain.xy_m) < 0.2 * half_m  # the plain route hugs it
    assert min_clearance_m(obstacles, route.xy_m) >= 0.5 * half_m
    # as taut as the plain route: barely longer, turning no more than the bend asks
    assert route.length_m <= 1.015 * plain.length_m
    assert heading_change_rad(route.xy_m) <= 1.1 * heading_change_rad(plain.xy_m)


def test_a_narrows_narrower_than_the_formation_keeps_the_plain_clearance():
    water = np.zeros((25, 90), dtype=bool)
    water[4:21, 2:88] = True
    water[4:12, 40:50] = False
    water[13:21, 40:50] = False  # a narrows one cell wide at row 12
    grid = _grid(water)
    cells = np.array([(12, c) for c in range(4, 86)], dtype=np.int64)
    fleet = FleetParams()
    plain = leader_route(grid, cells, fleet)
    route = formation_route(grid, cells, 20.0, fleet, plain)
    assert route is not None
    assert min_clearance_m(obstacle_grid(grid), route.xy_m) >= fleet.track_clearance_cells * CELL_M
    in_narrows = (route.xy_m[:, 0] > 400) & (route.xy_m[:, 0] < 500)
    assert np.allclose(route.xy_m[in_narrows, 1], 125.0, atol=1e-6)  # through its middle
    assert heading_change_rad(route.xy_m) < 1e-6  # straight through, as the lone vessel


def test_no_route_when_every_share_of_the_width_is_too_long():
    grid = _bend()
    fleet = FleetParams()
    plain = leader_route(grid, _hugging_path(), fleet)
    assert formation_route(grid, _hugging_path(), 15.0, fleet, plain, max_ratio=1.0) is None
