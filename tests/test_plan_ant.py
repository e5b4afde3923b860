"""The ant walk: compiled kernel vs plain-Python reference, and walk properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_ant import walk_ant_reference

from usvplan.plan.colony.ant import (
    MODE_CLASSIC,
    MODE_LFACO,
    WalkSettings,
    ant_walk,
    walk_colony,
)
from usvplan.plan.colony.heuristic import euclidean_distance, geodesic_distance
from usvplan.plan.moves import DIRECTIONS_RC, move_allowed


def _coordination(occ: np.ndarray) -> np.ndarray:
    """Free cells 4-adjacent to an obstacle (off-grid does not count)."""
    pad = np.pad(occ, 1, constant_values=False)
    near = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    return ~occ & near


def _random_case(seed: int, shape: tuple[int, int] = (12, 14), density: float = 0.22):
    rng = np.random.default_rng(seed)
    occ = rng.random(shape) < density
    start, goal = (0, 0), (shape[0] - 1, shape[1] - 1)
    occ[start] = occ[goal] = False
    coord = _coordination(occ)
    tau = rng.uniform(0.05, 3.0, size=(*shape, 8))
    seeds = rng.integers(0, 2**64 - 1, size=20, dtype=np.uint64, endpoint=True)
    return occ, coord, start, goal, tau, seeds


def _step_ok(occ, coord, a, b, use_coordination) -> bool:
    d = [tuple(x) for x in DIRECTIONS_RC.tolist()].index((b[0] - a[0], b[1] - a[1]))
    return bool(move_allowed(occ, coord, int(a[0]), int(a[1]), d, use_coordination))


@pytest.mark.parametrize("mode", [MODE_LFACO, MODE_CLASSIC])
@pytest.mark.parametrize("case", range(6))
def test_kernel_matches_reference_step_for_step(mode: int, case: int) -> None:
    occ, coord, start, goal, tau, seeds = _random_case(case)
    geo = geodesic_distance(occ, coord, goal) if case % 2 else euclidean_distance(occ.shape, goal)
    closed = np.zeros_like(occ)
    s = WalkSettings(alpha=1.3, beta=3.0, mode=mode, use_coordination=case < 3, max_steps=150)
    walk = walk_colony(occ, coord, closed, geo, tau, start, goal, seeds, s)
    for k in range(len(seeds)):
        ref_cells, ref_arrived = walk_ant_reference(
            occ, coord, closed, geo, tau, start, goal, int(seeds[k]), s
        )
        np.testing.assert_array_equal(walk.path(k), ref_cells)
        assert bool(walk.arrived[k]) == ref_arrived


def test_per_heading_field_and_single_ant_wrapper_match_reference() -> None:
    from usvplan.plan.colony.heuristic import index_to_go

    occ, coord, start, goal, tau, seeds = _random_case(21)
    field = index_to_go(occ, coord, goal, weight_length=1.0, weight_turns=0.7)
    s = WalkSettings(alpha=1.0, beta=3.0, weight_turns=0.7, max_steps=200)
    closed = np.zeros_like(occ)
    for seed in seeds[:8]:
        cells, ok = ant_walk(occ, coord, closed, field, tau, start, goal, int(seed), s)
        ref, ref_ok = walk_ant_reference(occ, coord, closed, field, tau, start, goal, int(seed), s)
        np.testing.assert_array_equal(cells, ref)
        assert ok == ref_ok


@pytest.mark.parametrize("budget", [3, 1000])
@pytest.mark.parametrize("case", range(8))
def test_trap_test_kernel_matches_reference(case: int, budget: int) -> None:
    occ, coord, start, goal, tau, seeds = _random_case(100 + case, (13, 15), 0.27)
    dist = euclidean_distance(occ.shape, goal)
    s = WalkSettings(alpha=1.0, beta=2.0, trap_budget=budget, max_steps=300,
                     use_coordination=case % 2 == 0)  # fmt: skip
    walk = walk_colony(occ, coord, np.zeros_like(occ), dist, tau, start, goal, seeds, s)
    for k in range(len(seeds)):
        ref, ok = walk_ant_reference(occ, coord, np.zeros_like(occ), dist, tau, start, goal,
                                     int(seeds[k]), s)  # fmt: skip
        np.testing.assert_array_equal(walk.path(k), ref)
        assert bool(walk.arrived[k]) == ok


def test_trap_test_keeps_ants_out_of_a_sealed_pocket() -> None:
    # the start (1, 3) is a gap in a wall; once the ant leaves it (tabu), the south
    # row is cut off from the goal. Euclidean d(j, E) does not know that.
    occ = np.zeros((3, 7), dtype=bool)
    occ[1, :] = True
    occ[1, 3] = False
    dist = euclidean_distance(occ.shape, (0, 6))
    tau = np.ones((3, 7, 8))
    seeds = np.arange(40, dtype=np.uint64)
    base = dict(alpha=1.0, beta=0.0)  # heuristic-blind: without the test half go south
    blind = walk_colony(occ, _coordination(occ), np.zeros_like(occ), dist, tau, (1, 3), (0, 6),
                        seeds, WalkSettings(**base))  # fmt: skip
    safe = walk_colony(occ, _coordination(occ), np.zeros_like(occ), dist, tau, (1, 3), (0, 6),
                       seeds, WalkSettings(**base, trap_budget=100))  # fmt: skip
    assert not blind.arrived.all()
    assert safe.arrived.all()
    assert 2 not in safe.cells_rc[:, 0]


def test_same_seed_same_walk_and_reused_tabu_store() -> None:
    occ, coord, start, goal, tau, seeds = _random_case(11)
    dist = euclidean_distance(occ.shape, goal)
    closed = np.zeros_like(occ)
    s = WalkSettings(alpha=1.0, beta=3.0)
    a = walk_colony(occ, coord, closed, dist, tau, start, goal, seeds, s)
    stamp = np.zeros(occ.shape, dtype=np.int64)
    walk_colony(occ, coord, closed, dist, tau, start, goal, seeds, s, stamp=stamp, mark0=1)
    b = walk_colony(occ, coord, closed, dist, tau, start, goal, seeds, s, stamp=stamp, mark0=21)
    np.testing.assert_array_equal(a.cells_rc, b.cells_rc)
    np.testing.assert_array_equal(a.offsets, b.offsets)


def test_walk_in_corridor_is_forced() -> None:
    # a 1-wide corridor: every ant goes straight to the goal, length 4, no turns
    occ = np.ones((3, 5), dtype=bool)
    occ[1, :] = False
    coord = _coordination(occ)
    tau = np.ones((3, 5, 8))
    seeds = np.arange(5, dtype=np.uint64)
    walk = walk_colony(
        occ, coord, np.zeros_like(occ), euclidean_distance(occ.shape, (1, 4)), tau,
        (1, 0), (1, 4), seeds, WalkSettings(alpha=1, beta=3),
    )  # fmt: skip
    assert walk.arrived.all()
    np.testing.assert_allclose(walk.length_cells, 4.0)
    assert (walk.turns == 0).all()
    np.testing.assert_array_equal(walk.path(0), [[1, 0], [1, 1], [1, 2], [1, 3], [1, 4]])


def test_ant_dies_in_dead_end_and_closed_cells_are_avoided() -> None:
    # start at the bottom of a pocket whose only exit is closed: the ant is stuck
    occ = np.array(
        [
            [0, 0, 0, 0],
            [1, 1, 0, 1],
            [1, 0, 0, 1],
            [1, 1, 1, 1],
        ],
        dtype=bool,
    )
    coord = _coordination(occ)
    closed = np.zeros_like(occ)
    closed[1, 2] = True
    walk = walk_colony(
        occ, coord, closed, euclidean_distance(occ.shape, (0, 0)), np.ones((4, 4, 8)),
        (2, 1), (0, 0), np.arange(3, dtype=np.uint64), WalkSettings(alpha=1, beta=3),
    )  # fmt: skip
    assert not walk.arrived.any()
    for k in range(3):
        assert [1, 2] not in walk.path(k).tolist()


def test_max_steps_kills_the_ant() -> None:
    occ = np.zeros((1, 10), dtype=bool)
    walk = walk_colony(
        occ, np.zeros_like(occ), np.zeros_like(occ), euclidean_distance(occ.shape, (0, 9)),
        np.ones((1, 10, 8)), (0, 0), (0, 9), np.arange(2, dtype=np.uint64),
        WalkSettings(alpha=1, beta=3, max_steps=4),
    )  # fmt: skip
    assert not walk.arrived.any()
    assert len(walk.path(0)) == 5


def test_cells_at_infinite_distance_are_never_entered() -> None:
    occ = np.zeros((5, 5), dtype=bool)
    dist = euclidean_distance(occ.shape, (4, 4))
    dist[1:4, 1:4] = np.inf  # as if these could not reach the goal
    walk = walk_colony(
        occ, np.zeros_like(occ), np.zeros_like(occ), dist, np.ones((5, 5, 8)),
        (0, 0), (4, 4), np.arange(30, dtype=np.uint64), WalkSettings(alpha=1, beta=3),
    )  # fmt: skip
    assert walk.arrived.any()
    inner = {(r, c) for r in range(1, 4) for c in range(1, 4)}
    assert not inner & {tuple(x) for x in walk.cells_rc.tolist()}


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    use_coordination=st.booleans(),
    density=st.floats(0.0, 0.35),
)
def test_paths_are_legal(seed: int, use_coordination: bool, density: float) -> None:
    occ, coord, start, goal, tau, seeds = _random_case(seed, (9, 11), density)
    dist = euclidean_distance(occ.shape, goal)
    s = WalkSettings(alpha=1.0, beta=3.0, use_coordination=use_coordination)
    walk = walk_colony(occ, coord, np.zeros_like(occ), dist, tau, start, goal, seeds, s)
    for k in range(walk.ants):
        cells = walk.path(k)
        assert tuple(cells[0]) == start
        assert not occ[cells[:, 0], cells[:, 1]].any()  # in water
        assert len({tuple(c) for c in cells.tolist()}) == len(cells)  # tabu: no revisit
        steps = np.abs(np.diff(cells, axis=0))
        assert (steps.max(axis=1) == 1).all()  # 8-connected
        for a, b in zip(cells[:-1], cells[1:], strict=True):
            # no corner cut, and the T^h rule when asked for
            assert _step_ok(occ, coord, a, b, use_coordination)
        if walk.arrived[k]:
            assert tuple(cells[-1]) == goal
