"""The colony's state covers its start's water, not the chart (issue 23, item 2).

The same map with a rim of land, planned alone and inside a chart five times its size (a
land margin, a lake and a second river the start cannot reach), gives the same colony,
cell for cell, and the colony's per-cell state covers only the map and its rim.
"""

from __future__ import annotations

import numpy as np
import pytest

from usvplan.bench.baselines import AcaParams, plan_aca
from usvplan.bench.single import paper_problems
from usvplan.chart.grid import coordination_cells
from usvplan.errors import PlanningError
from usvplan.plan.colony.lfaco import AcoResult, plan_leader
from usvplan.plan.current import Water
from usvplan.plan.fleet.grid_fleet import FollowerWindow, followers_for
from usvplan.plan.fleet.setup import resolve_setup, validate_endpoints
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.types import Cell, Grid

PAD = 40  # rows and columns of chart round the 42x42 map on each side


def _map() -> tuple[np.ndarray, Cell, Cell]:
    """The paper's 40x40 map with a rim of land (the chart's edge is land in both)."""
    p40 = paper_problems(["paper_40x40"])[0]
    occ = np.pad(p40.occupancy, 1, constant_values=True)
    return occ, Cell(p40.start.row + 1, p40.start.col + 1), Cell(p40.goal.row + 1,
                                                                   p40.goal.col + 1)


def _moved(cell: Cell) -> Cell:
    return Cell(cell.row + PAD, cell.col + PAD)


def _padded(occ: np.ndarray) -> np.ndarray:
    """``occ`` inside a larger chart: land round it, a lake and a river it cannot reach."""
    rows, cols = occ.shape
    big = np.ones((rows + 2 * PAD, cols + 2 * PAD), dtype=bool)
    big[PAD:PAD + rows, PAD:PAD + cols] = occ
    big[5:30, 5:100] = False  # a lake above
    big[PAD + rows + 10:PAD + rows + 14, :] = False  # a river below, across the chart
    return big


def _same(a: AcoResult, b: AcoResult) -> None:
    assert a.cells is not None and b.cells is not None
    np.testing.assert_array_equal(a.cells.cells_rc + PAD, b.cells.cells_rc)
    assert (a.best_index, a.length_cells, a.turns, a.best_iteration) == \
        (b.best_index, b.length_cells, b.turns, b.best_iteration)
    assert [r.best_index for r in a.history] == [r.best_index for r in b.history]
    for ra, rb in zip(a.history, b.history, strict=True):
        if ra.best_cells_rc is not None:
            np.testing.assert_array_equal(ra.best_cells_rc + PAD, rb.best_cells_rc)
    assert b.colony_cells <= 42 * 42  # the map and a rim: the start's water, not the chart


@pytest.mark.parametrize("heuristic", ["geodesic", "index", "paper"])
def test_a_map_in_a_larger_chart_plans_the_same_colony_on_the_same_cells(heuristic):
    occ, start, goal = _map()
    big = _padded(occ)
    params = AcoParams(ants=20, iterations=15, heuristic=heuristic)
    alone = plan_leader(occ, coordination_cells(occ), start, goal, params, rng=3)
    inside = plan_leader(big, coordination_cells(big), _moved(start), _moved(goal), params,
                         rng=3)  # fmt: skip
    _same(alone, inside)
    free_outside = int((~big).sum()) - int((~occ).sum())
    assert inside.closed_cells == alone.closed_cells + free_outside  # the rest is unreachable
    assert big.size > 5 * occ.size


def test_the_classic_colony_and_a_current_plan_the_same_inside_a_larger_chart():
    occ, start, goal = _map()
    big = _padded(occ)
    aca = AcaParams(ants=20, iterations=10)  # no dead-end closure: max steps = free cells
    _same(plan_aca(occ, start, goal, aca, rng=1),
          plan_aca(big, _moved(start), _moved(goal), aca, rng=1))
    flow = np.zeros((*big.shape, 2))
    flow[..., 0] = np.linspace(-0.6, 0.6, big.shape[1])[None, :]  # east, growing eastwards
    flow[..., 1] = 0.3
    small = flow[PAD:PAD + occ.shape[0], PAD:PAD + occ.shape[1]].copy()
    params = AcoParams(ants=20, iterations=10)
    a = plan_leader(occ, coordination_cells(occ), start, goal, params, rng=2,
                    water=Water(small, 1.5, 10.0))
    b = plan_leader(big, coordination_cells(big), _moved(start), _moved(goal), params, rng=2,
                    water=Water(flow, 1.5, 10.0))
    _same(a, b)
    assert a.time_s == b.time_s and a.length_m == b.length_m
    np.testing.assert_array_equal(a.move_time_s, b.move_time_s)


def test_a_goal_in_other_water_is_refused_as_before():
    occ, start, _ = _map()
    with pytest.raises(PlanningError, match="cannot be reached from start cell"):
        plan_leader(_padded(occ), None, _moved(start), Cell(10, 10),
                    AcoParams(ants=4, iterations=2), rng=0)


def test_the_followers_of_the_colonys_feedback_move_on_the_block_as_on_the_chart():
    # F_k (eq. 12, 14): the grid followers behind each iteration's best leader, on the
    # block round the leader's water instead of the whole chart, give the same run
    occ, start, goal = _map()
    big = _padded(occ)
    grid = Grid(big, big.astype(np.float32), coordination_cells(big), 10.0, None, 0.05, 0.0,
                None, "padded", "0" * 64)
    s, g = _moved(start), _moved(goal)
    formation, fleet = formation_by_name("triangle"), FleetParams()
    labels = validate_endpoints(grid, s, g)
    setup = resolve_setup(grid, formation, s, g, fleet)
    block = FollowerWindow.of(grid, s, g)
    assert block is not None and block.occupancy.size < big.size / 4
    colony = plan_leader(big, coordination_cells(big), s, g, AcoParams(ants=20, iterations=8),
                         rng=5)  # fmt: skip
    compared = 0
    for record in colony.history:
        if record.best_cells_rc is None:
            continue
        whole = followers_for(grid, formation, setup, fleet, labels, record.best_cells_rc)
        inside = followers_for(grid, formation, setup, fleet, labels, record.best_cells_rc,
                               block)  # fmt: skip
        assert (whole is None) == (inside is None)
        if whole is None or inside is None:
            continue
        np.testing.assert_array_equal(whole[0].cells_rc, inside[0].cells_rc)
        np.testing.assert_array_equal(whole[0].leader_index, inside[0].leader_index)
        np.testing.assert_array_equal(whole[0].budget_cells, inside[0].budget_cells)
        assert whole[0].status == inside[0].status
        compared += 1
    assert compared >= 3
