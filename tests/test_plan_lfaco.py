"""The LF-ACO colony: parameters, pheromone update, determinism, interrupts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from usvplan.errors import ParameterError, PlanningError
from usvplan.plan.colony import lfaco
from usvplan.plan.colony.heuristic import dead_end_cells, geodesic_distance, index_to_go
from usvplan.plan.colony.lfaco import plan_leader
from usvplan.plan.moves import count_turns, path_length_cells
from usvplan.plan.params import AcoParams
from usvplan.types import Cell


def _coordination(occ: np.ndarray) -> np.ndarray:
    pad = np.pad(occ, 1, constant_values=False)
    near = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    return ~occ & near


def _wall_map() -> np.ndarray:
    occ = np.zeros((12, 12), dtype=bool)
    occ[2:10, 5] = True
    occ[4, 1:5] = True
    return occ


def test_defaults_are_table_2() -> None:
    p = AcoParams()
    assert (p.ants, p.iterations, p.alpha, p.beta, p.evaporation, p.deposit) == (
        50, 50, 1.0, 3.0, 0.3, 100.0,
    )  # fmt: skip
    assert (p.xi, p.psi, p.straight_bonus, p.enhancement) == (10.0, 1.0, 5.0, 20.0)
    assert (p.weight_length, p.weight_turns) == (1.0, 1.0)


def test_auto_heuristic_is_geodesic_for_one_vessel_and_index_for_a_fleet() -> None:
    p = AcoParams(ants=8, iterations=4)
    assert p.heuristic == "auto"
    assert (p.heuristic_for(1), p.heuristic_for(2), p.heuristic_for(8)) == (
        "geodesic", "index", "index",
    )  # fmt: skip
    assert p.for_vessels(3).heuristic == "index"
    assert dataclasses.replace(p, heuristic="paper").for_vessels(1).heuristic == "paper"
    # plan_leader on its own plans a lone vessel
    occ = np.zeros((9, 9), dtype=bool)
    occ[2:7, 4] = True
    auto = plan_leader(occ, _coordination(occ), Cell(4, 0), Cell(4, 8), p, rng=5)
    geo = plan_leader(occ, _coordination(occ), Cell(4, 0), Cell(4, 8),
                      dataclasses.replace(p, heuristic="geodesic"), rng=5)  # fmt: skip
    assert np.array_equal(auto.cells.cells_rc, geo.cells.cells_rc)
    assert [r.best_index for r in auto.history] == [r.best_index for r in geo.history]


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("ants", 0, "ants"),
        ("ants", 2.5, "ants"),
        ("iterations", -1, "iterations"),
        ("evaporation", 0.0, "rho"),
        ("evaporation", 1.5, "rho"),
        ("deposit", 0.0, "deposit"),
        ("beta", -1.0, "beta"),
        ("alpha", math.nan, "alpha"),
        ("heuristic", "bogus", "heuristic"),
        ("max_steps", 0, "max_steps"),
        ("tau_min", -1.0, "tau_min"),
    ],
)
def test_bad_parameters_are_named(field: str, value: object, needle: str) -> None:
    with pytest.raises(ParameterError, match=needle):
        AcoParams(**{field: value})


def test_inconsistent_parameters() -> None:
    with pytest.raises(ParameterError, match="tau_min"):
        AcoParams(tau_min=5.0, tau_max=1.0)
    with pytest.raises(ParameterError, match="weight"):
        AcoParams(weight_length=0.0, weight_turns=0.0)


def test_bad_start_goal_and_unreachable_goal() -> None:
    occ = _wall_map()
    with pytest.raises(PlanningError, match="obstacle"):
        plan_leader(occ, None, Cell(2, 5), Cell(0, 0), AcoParams(), rng=0)
    with pytest.raises(PlanningError, match="off the 12x12 grid"):
        plan_leader(occ, None, Cell(0, 0), Cell(12, 0), AcoParams(), rng=0)
    cut = occ.copy()
    cut[:, 5] = True
    with pytest.raises(PlanningError, match="cannot be reached"):
        plan_leader(cut, None, Cell(0, 0), Cell(0, 11), AcoParams(), rng=0)


@pytest.mark.parametrize("heuristic", ["index", "geodesic", "paper"])
def test_finds_a_legal_path_and_is_deterministic(heuristic: str) -> None:
    occ = _wall_map()
    coord = _coordination(occ)
    params = AcoParams(ants=20, iterations=15, heuristic=heuristic)
    a = plan_leader(occ, coord, Cell(0, 0), Cell(11, 11), params, rng=7)
    b = plan_leader(occ, coord, Cell(0, 0), Cell(11, 11), params, rng=np.random.default_rng(7))
    assert a.cells is not None and b.cells is not None
    np.testing.assert_array_equal(a.cells.cells_rc, b.cells.cells_rc)
    assert a.cells.start == Cell(0, 0) and a.cells.end == Cell(11, 11)
    cells = a.cells.cells_rc
    assert not occ[cells[:, 0], cells[:, 1]].any()
    assert math.isclose(a.length_cells, path_length_cells(cells))
    assert a.turns == count_turns(cells)
    assert math.isclose(a.best_index, a.length_cells + a.turns)
    assert len(a.history) == 15 and not a.interrupted
    assert 1 <= a.best_iteration <= 15
    # the reported best is the minimum over the iterations' bests
    bests = [r.best_index for r in a.history if r.best_index is not None]
    assert math.isclose(a.best_index, min(bests))
    for rec in a.history:
        assert rec.arrived + rec.dead == rec.ants == 20
    assert a.arrival_rate == a.history[-1].arrival_rate


def test_index_heuristic_finds_the_optimum_on_a_small_map() -> None:
    # the least a L + b T from start to goal, checked by hand: along row 0 to col 11,
    # then down: 11 + 11 steps and one turn
    occ = np.zeros((12, 12), dtype=bool)
    occ[1:12, 0:11] = True
    res = plan_leader(occ, _coordination(occ), Cell(0, 0), Cell(11, 11), AcoParams(ants=5,
                      iterations=3, heuristic="index"), rng=1)  # fmt: skip
    assert res.length_cells == 22.0 and res.turns == 1
    v = index_to_go(occ, _coordination(occ), (11, 11))
    assert v[0, 0, 2] == 23.0  # arrived heading east: 22 steps and the turn at (0, 11)
    assert res.arrival_rate == 1.0


def test_index_to_go_matches_hand_values() -> None:
    occ = np.zeros((3, 3), dtype=bool)
    occ[1, 1] = True
    v = index_to_go(occ, np.zeros_like(occ), (2, 2))
    # from (0, 0) heading east: 2 east, turn, 2 south = 4 + 1
    assert v[0, 0, 2] == 5.0
    # heading north-east (cannot continue): turn, then as above
    assert v[0, 0, 1] == 6.0
    assert np.isinf(v[1, 1]).all()
    geo = geodesic_distance(occ, np.zeros_like(occ), (2, 2))
    assert geo[0, 0] == 4.0


def test_dead_end_peeling_keeps_start_goal_and_the_through_route() -> None:
    occ = np.ones((5, 7), dtype=bool)
    occ[2, :] = False  # corridor start (2,0) to goal (2,6)
    occ[0:2, 3] = False  # a dead-end spur going up from (2, 3)
    closed = dead_end_cells(occ, np.zeros_like(occ), (2, 0), (2, 6))
    assert closed[0, 3] and closed[1, 3]
    assert not closed[2].any()


def test_follower_index_is_called_with_the_iteration_best_and_changes_pheromone() -> None:
    occ = _wall_map()
    seen: list[np.ndarray] = []

    def follower_index(cells: np.ndarray) -> float:
        seen.append(cells.copy())
        return 2.0 * len(cells)

    params = AcoParams(ants=10, iterations=6)
    res = plan_leader(occ, None, Cell(0, 0), Cell(11, 11), params, rng=3,
                      follower_index=follower_index)  # fmt: skip
    assert len(seen) == sum(1 for r in res.history if r.arrived)
    for rec, cells in zip([r for r in res.history if r.arrived], seen, strict=True):
        np.testing.assert_array_equal(rec.best_cells_rc, cells)
        assert cells.dtype == np.int64 and cells.shape[1] == 2


def test_none_from_follower_index_is_ignored() -> None:
    occ = _wall_map()
    params = AcoParams(ants=10, iterations=4)
    a = plan_leader(occ, None, Cell(0, 0), Cell(11, 11), params, rng=3)
    b = plan_leader(occ, None, Cell(0, 0), Cell(11, 11), params, rng=3,
                    follower_index=lambda cells: None)  # fmt: skip
    np.testing.assert_array_equal(a.cells.cells_rc, b.cells.cells_rc)


def test_pheromone_update_by_hand() -> None:
    # one 3-cell path east along row 0 deposits on (0,0,E) and (0,1,E)
    tau = np.full((2, 3, 8), 10.0)
    cells = np.array([[0, 0], [0, 1], [0, 2], [1, 0], [1, 1]], dtype=np.int32)
    offsets = np.array([0, 3, 5], dtype=np.int64)
    deposit = np.array([2.0, 0.0])
    lfaco._update_pheromone(tau, cells, offsets, deposit, 0, 1.0, 1, 4.0, 0.5, 0.5, 6.5)
    assert tau[0, 0, 2] == 6.5  # 5 + 2 + 1 = 8, clamped to tau_max
    assert tau[0, 1, 2] == 6.5
    assert tau[1, 0, 2] == 1.0  # 5 - 4
    assert tau[0, 2, 0] == 5.0  # evaporated only
    tau2 = np.full((2, 3, 8), 1.0)
    lfaco._update_pheromone(tau2, cells, offsets, np.zeros(2), -1, 0.0, 1, 5.0, 0.5, 0.2, 9.0)
    assert tau2[1, 0, 2] == 0.2  # clamped to tau_min
    assert tau2[0, 0, 0] == 0.5


def test_on_iteration_and_keyboard_interrupt_keeps_best() -> None:
    occ = _wall_map()
    records = []

    def stop_after_three(record) -> None:
        records.append(record)
        if record.iteration == 3:
            raise KeyboardInterrupt

    res = plan_leader(occ, None, Cell(0, 0), Cell(11, 11), AcoParams(ants=10, iterations=20),
                      rng=5, on_iteration=stop_after_three)  # fmt: skip
    assert res.interrupted
    assert [r.iteration for r in records] == [1, 2, 3]
    assert len(res.history) == 3
    assert res.cells is not None


def test_dead_ants_are_counted_when_the_paper_heuristic_is_lured() -> None:
    # a bay pointing at the goal: Euclidean ants walk in and die, geodesic ones do not
    occ = np.zeros((9, 14), dtype=bool)
    occ[1:8, 9] = True  # wall between bay and goal, open at top and bottom rows
    occ[1, 3:9] = True
    occ[7, 3:9] = True  # the bay: rows 2..6, cols 3..8, open to the west
    params = AcoParams(ants=30, iterations=2, heuristic="paper", close_dead_ends=False,
                       beta=6.0)  # fmt: skip
    paper = plan_leader(occ, None, Cell(4, 0), Cell(4, 13), params, rng=0)
    geo = plan_leader(occ, None, Cell(4, 0), Cell(4, 13),
                      dataclasses.replace(params, heuristic="index"), rng=0)  # fmt: skip
    assert paper.history[0].dead > geo.history[0].dead


def test_interrupt_mid_iteration_reports_only_completed_iterations() -> None:
    """Ctrl-C inside iteration 4 (here: while its followers are generated) keeps the best of 1-3."""
    occ = _wall_map()
    calls = {"n": 0}

    def followers(cells) -> float:
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return 100.0

    res = plan_leader(occ, None, Cell(0, 0), Cell(11, 11), AcoParams(ants=10, iterations=20),
                      rng=5, follower_index=followers)  # fmt: skip
    assert res.interrupted and len(res.history) == 3
    assert res.best_iteration is not None and res.best_iteration <= 3
    best = min(r.best_index for r in res.history if r.best_index is not None)
    assert res.best_index == best
