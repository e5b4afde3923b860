"""Time-optimal routes in a current (issue 19, item 2): the colony minimises travel time.

The reach: a channel flowing east with an island splitting it into a wide north arm
(1.4 m/s) and a narrow south arm (0.35 m/s), 1.0 m/s elsewhere; the vessel makes 1.8 m/s
through the water. Start and goal lie on the north arm's line, so it is the shortest way.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from usvplan.chart.grid import coordination_cells
from usvplan.errors import PlanningError
from usvplan.plan.colony.costs import move_costs
from usvplan.plan.colony.heuristic import geodesic_distance, index_to_go, time_to_go
from usvplan.plan.colony.lfaco import plan_leader
from usvplan.plan.current import Water, water_of
from usvplan.plan.moves import DIRECTIONS_RC
from usvplan.plan.params import AcoParams
from usvplan.types import Cell, Grid

CELL_M = 35.0
VESSEL_MPS = 1.8
ROWS, COLS = 12, 40
ISLAND_ROWS, ISLAND_COLS = slice(4, 8), slice(10, 30)
NORTH, SOUTH = slice(0, 4), slice(8, 12)  # the wide (here: as wide, but fast) and slow arms
WEST, EAST = Cell(1, 1), Cell(1, 38)


def reach(north_mps: float = 1.4, south_mps: float = 0.35, *, toward: float = 1.0) -> Grid:
    """The reach flowing east (``toward=1``) or west (``-1``); the narrow south arm is slow."""
    occ = np.zeros((ROWS, COLS), dtype=bool)
    occ[ISLAND_ROWS, ISLAND_COLS] = True
    occ[SOUTH.start + 2 :, ISLAND_COLS] = True  # the south arm two cells wide
    speed = np.full((ROWS, COLS), 1.0, dtype=np.float32)
    speed[NORTH, ISLAND_COLS] = north_mps
    speed[SOUTH, ISLAND_COLS] = south_mps
    current = np.zeros((ROWS, COLS, 2), dtype=np.float32)
    current[..., 0] = toward * speed
    current[occ] = 0.0
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), CELL_M, None, 0.5, 0.0,
                None, "reach", sha, current_mps=current)  # fmt: skip


def still(grid: Grid) -> Grid:
    return Grid(grid.occupancy, grid.land_fraction, grid.coordination, grid.cell_size_m, None,
                0.5, 0.0, None, "reach", grid.source_sha256)  # fmt: skip


PARAMS = AcoParams(ants=12, iterations=12)


def _colony(grid: Grid, start: Cell, goal: Cell, seed: int = 3, heuristic: str = "auto"):
    params = AcoParams(ants=PARAMS.ants, iterations=PARAMS.iterations, heuristic=heuristic)
    return plan_leader(grid.occupancy, grid.coordination, start, goal, params, rng=seed,
                       water=water_of(grid, VESSEL_MPS))  # fmt: skip


def _arm(cells_rc: np.ndarray) -> str:
    """Which arm a cell path passes the island by."""
    mid = cells_rc[(cells_rc[:, 1] >= ISLAND_COLS.start) & (cells_rc[:, 1] < ISLAND_COLS.stop)]
    rows = set(mid[:, 0].tolist())
    if rows and max(rows) < ISLAND_ROWS.start:
        return "north"
    if rows and min(rows) >= ISLAND_ROWS.stop:
        return "south"
    return "mixed"


@pytest.mark.parametrize("heuristic", ["geodesic", "index"])
@pytest.mark.parametrize("seed", [1, 2])
def test_upstream_takes_the_slow_arm_downstream_the_fast_one(heuristic: str, seed: int) -> None:
    grid = reach()  # flowing east
    up = _colony(grid, EAST, WEST, seed, heuristic)  # against the current
    down = _colony(grid, WEST, EAST, seed, heuristic)
    assert _arm(np.asarray(up.cells.cells_rc)) == "south"
    assert _arm(np.asarray(down.cells.cells_rc)) == "north"
    # the shortest way is the north arm: in still water the colony takes it both ways
    plain = _colony(still(grid), EAST, WEST, seed, heuristic)
    assert _arm(np.asarray(plain.cells.cells_rc)) == "north"
    # the result reports the time, and upstream through the slow arm is the faster way
    assert up.time_s == pytest.approx(float(up.move_time_s.sum()))
    shortest = geodesic_distance(grid.occupancy, grid.coordination, (WEST.row, WEST.col))
    assert up.length_m > shortest[EAST.row, EAST.col] * CELL_M + 5 * CELL_M
    assert up.time_s < _path_time_s(grid, np.asarray(plain.cells.cells_rc))


def _path_time_s(grid: Grid, cells: np.ndarray) -> float:
    water = water_of(grid, VESSEL_MPS)
    cost = move_costs(water, grid.occupancy)
    total = 0.0
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:], strict=True):
        d = int(np.flatnonzero((DIRECTIONS_RC == (r1 - r0, c1 - c0)).all(axis=1))[0])
        total += float(cost[r0, c0, d])
    return water.seconds(total)


def test_a_move_against_a_current_faster_than_the_boat_is_never_taken() -> None:
    # the short north arm runs 2.5 m/s, faster than the boat: upstream it is blocked
    grid = reach(north_mps=2.5)
    cost = move_costs(water_of(grid, VESSEL_MPS), grid.occupancy)
    assert np.isinf(cost[1, 20, 6])  # west, against 2.5 m/s
    assert np.isfinite(cost[1, 20, 2])  # east, with it
    for seed in (1, 2, 3):
        res = _colony(grid, EAST, WEST, seed)
        cells = np.asarray(res.cells.cells_rc)
        assert _arm(cells) == "south"
        assert np.isfinite(res.time_s)
    # with the whole reach faster than the boat, the goal upstream cannot be reached
    fast = reach(north_mps=2.5, south_mps=2.5)
    fast_current = np.array(fast.current_mps)
    fast_current[..., 0] = np.where(fast.occupancy, 0.0, 2.5)
    fast = Grid(fast.occupancy, fast.land_fraction, fast.coordination, CELL_M, None, 0.5, 0.0,
                None, "reach", fast.source_sha256, current_mps=fast_current)  # fmt: skip
    with pytest.raises(PlanningError, match="current is faster than the vessel"):
        _colony(fast, EAST, WEST)


def test_time_fields_are_the_geodesic_in_still_water() -> None:
    grid = reach()
    occ, coord = grid.occupancy, grid.coordination
    zero = Water(np.zeros((ROWS, COLS, 2)), VESSEL_MPS, CELL_M)
    cost = move_costs(zero, occ)
    geo = geodesic_distance(occ, coord, (1, 38))
    assert np.allclose(time_to_go(occ, coord, (1, 38), cost), geo, rtol=1e-6)
    assert np.allclose(index_to_go(occ, coord, (1, 38), move_cost=cost),
                       index_to_go(occ, coord, (1, 38)), rtol=1e-6)  # fmt: skip


def test_still_water_colony_is_unchanged_by_water() -> None:
    grid = still(reach())
    water = Water(np.zeros((ROWS, COLS, 2)), VESSEL_MPS, CELL_M)
    a = plan_leader(grid.occupancy, grid.coordination, WEST, EAST, PARAMS, rng=5)
    b = plan_leader(grid.occupancy, grid.coordination, WEST, EAST, PARAMS, rng=5, water=water)
    assert np.array_equal(a.cells.cells_rc, b.cells.cells_rc)
    assert a.best_index == b.best_index and a.history == b.history
    assert a.time_s is None and b.time_s == pytest.approx(b.length_m / VESSEL_MPS)
