"""Time-optimal routes in a current (issue 19, item 2): pruning, the taut string and the
smoothing keep the colony's fastest route instead of pulling it back to the shortest."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from tests.test_plan_timeopt import EAST, ISLAND_COLS, ISLAND_ROWS, VESSEL_MPS, WEST, reach
from usvplan.chart.grid import coordination_cells
from usvplan.frames import cells_to_xy_m
from usvplan.plan.current import polyline_cost, track_time_s, water_of
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.track.leader_route import leader_route
from usvplan.plan.track.prune import shortest_prune, tpoa_prune
from usvplan.types import Cell, Formation, Grid

CELL_M = 35.0
ROWS, COLS = 9, 30


def banked_channel() -> Grid:
    """Open water flowing east, 1.4 m/s mid-channel and 0.35 m/s along both banks."""
    occ = np.zeros((ROWS, COLS), dtype=bool)
    speed = np.full(ROWS, 1.4, dtype=np.float32)
    speed[:2] = speed[-2:] = 0.35
    current = np.zeros((ROWS, COLS, 2), dtype=np.float32)
    current[..., 0] = speed[:, None]
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), CELL_M, None, 0.5, 0.0,
                None, "banks", sha, current_mps=current)  # fmt: skip


def bank_path() -> np.ndarray:
    """Upstream (west) from mid-channel: out to the north bank, along it, back."""
    path = [(4, 28), (3, 27), (2, 26), (1, 25)]
    path += [(1, c) for c in range(24, 4, -1)]
    path += [(2, 3), (3, 2), (4, 1)]
    return np.array(path, dtype=np.int64)


def test_pruning_keeps_to_the_slow_bank_upstream() -> None:
    grid = banked_channel()
    water = water_of(grid, VESSEL_MPS)
    cells = bank_path()
    grid_f = cells[:, ::-1] + 0.5
    for prune in (tpoa_prune, shortest_prune):
        plain = prune(grid.occupancy, cells)
        timed = prune(grid.occupancy, cells, water=water)
        assert plain.tolist() == [0, len(cells) - 1]  # in still water: one straight leg
        assert all(cells[k, 0] <= 2 for k in timed[1:-1])  # in the current: along the bank
        assert polyline_cost(water, grid_f[timed]) <= polyline_cost(water, grid_f) + 1e-9
        assert polyline_cost(water, grid_f[timed]) < 0.5 * polyline_cost(water, grid_f[plain])


def test_leader_route_is_smoothed_for_time_in_a_current() -> None:
    grid = banked_channel()
    water = water_of(grid, VESSEL_MPS)
    cells = bank_path()
    raw_s = track_time_s(water, ROWS, cells_to_xy_m(cells, ROWS, CELL_M))
    fast = leader_route(grid, cells, FleetParams(), water_speed_mps=VESSEL_MPS)
    short = leader_route(grid, cells, FleetParams())
    assert fast.time_s is not None and short.time_s is None
    assert fast.time_s == pytest.approx(track_time_s(water, ROWS, fast.xy_m))
    assert fast.time_s <= raw_s
    assert track_time_s(water, ROWS, short.xy_m) > 1.5 * fast.time_s
    # the fast route keeps within the slow water along the bank between its ends
    y_bank = (ROWS - 2) * CELL_M  # the north bank's slow water is above this line
    inner = fast.xy_m[(fast.xy_m[:, 0] > 6 * CELL_M) & (fast.xy_m[:, 0] < 24 * CELL_M)]
    assert (inner[:, 1] >= y_bank - 1e-6).all()


def _leader_xy(grid: Grid, start: Cell, goal: Cell, seed: int) -> np.ndarray:
    formation = Formation("single", (), leader_max_speed_mps=VESSEL_MPS)
    plan = plan_fleet(grid, formation, start, goal, aco=AcoParams(ants=12, iterations=12),
                      fleet=FleetParams(), rng=seed)  # fmt: skip
    return np.asarray(plan.tracks[0].track_xy_m)


def _arm_of_track(grid: Grid, xy: np.ndarray) -> str:
    x0, x1 = ISLAND_COLS.start * CELL_M, ISLAND_COLS.stop * CELL_M
    mid = xy[(xy[:, 0] > x0) & (xy[:, 0] < x1)]
    y_north = (grid.rows - ISLAND_ROWS.start) * CELL_M  # the island's north edge
    y_south = (grid.rows - ISLAND_ROWS.stop) * CELL_M
    if (mid[:, 1] >= y_north).all():
        return "north"
    if (mid[:, 1] <= y_south).all():
        return "south"
    return "mixed"


@pytest.mark.parametrize("seed", [1, 2])
def test_the_plan_goes_up_the_slow_arm_and_down_the_fast_one(seed: int) -> None:
    grid = reach()
    assert _arm_of_track(grid, _leader_xy(grid, EAST, WEST, seed)) == "south"
    assert _arm_of_track(grid, _leader_xy(grid, WEST, EAST, seed)) == "north"


def test_a_triangle_goes_up_the_slow_arm() -> None:
    tri = formation_by_name("triangle")
    tri = dataclasses.replace(
        tri, leader_max_speed_mps=VESSEL_MPS,
        followers=tuple(dataclasses.replace(f, max_speed_mps=2.2) for f in tri.followers),
    )  # fmt: skip
    grid = reach()
    plan = plan_fleet(grid, tri, EAST, WEST, aco=AcoParams(ants=12, iterations=12),
                      fleet=FleetParams(spacing_m=30.0), rng=1)  # fmt: skip
    assert _arm_of_track(grid, np.asarray(plan.tracks[0].track_xy_m)) == "south"


def test_time_descent_moves_an_upstream_leg_into_the_slack_water_by_the_bank() -> None:
    from usvplan.plan.moves import first_blocked_segment
    from usvplan.plan.track.taut import descend_for_time

    grid = banked_channel()
    occ = np.zeros((ROWS, COLS), dtype=bool)
    occ[0] = True  # the north bank: land, no current, so the flow tapers across row 1's top half
    current = np.array(grid.current_mps)
    current[0] = 0.0
    water = water_of(dataclasses.replace(grid, occupancy=occ, current_mps=current), VESSEL_MPS)
    assert water is not None
    y_row1 = (ROWS - 1.5) * CELL_M
    leg = np.array([[25.5 * CELL_M, y_row1], [5.5 * CELL_M, y_row1]])  # upstream on row 1
    got = descend_for_time(occ, ROWS, CELL_M, leg, water, clearance_cells=0.1)
    assert track_time_s(water, ROWS, got) < 0.95 * track_time_s(water, ROWS, leg)  # 8 % faster
    assert len(got) <= 5  # the pieces it bent merged again where they line up
    assert (got[1:-1, 1] > y_row1 + 0.25 * CELL_M).all()  # up into the taper
    grid_f = np.column_stack([got[:, 0] / CELL_M, ROWS - got[:, 1] / CELL_M])
    assert first_blocked_segment(occ, grid_f, clearance_cells=0.1) is None
    assert got[0].tolist() == leg[0].tolist() and got[-1].tolist() == leg[-1].tolist()
