import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.plan.moves import cells_in_sight, move_allowed, path_length_cells
from usvplan.plan.track.prune import shortest_prune, timing_keep_mask, tpoa_prune


def _random_walk(occ, rng, steps, wait_p=0.0):
    """A legal 8-connected walk (no corner cutting) from a random free cell, with waits."""
    free = np.argwhere(~occ)
    r, c = free[rng.integers(len(free))]
    coord = np.zeros_like(occ)
    cells = [(r, c)]
    dirs = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)]
    for _ in range(steps):
        if rng.random() < wait_p:
            cells.append((r, c))
            continue
        options = [k for k in range(8) if move_allowed(occ, coord, r, c, k, False)]
        if not options:
            break
        dr, dc = dirs[options[rng.integers(len(options))]]
        r, c = r + dr, c + dc
        cells.append((r, c))
    return np.array(cells, dtype=np.int64)


def test_hand_checked_l_around_a_block():
    occ = np.zeros((3, 3), bool)
    occ[1, 1] = True
    path = [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]
    assert tpoa_prune(occ, path).tolist() == [0, 2, 4]


def test_straight_open_water_keeps_only_the_ends():
    occ = np.zeros((5, 5), bool)
    path = [[0, 0], [1, 1], [2, 2], [2, 3], [3, 4], [4, 4]]
    assert tpoa_prune(occ, path).tolist() == [0, 5]


def test_farthest_point_in_sight_not_first_blocked():
    # Algorithm 2 scans b from the end: a point seen again after a blocked one is taken
    occ = np.zeros((4, 7), bool)
    occ[1, 3] = True
    path = [[2, 0], [1, 1], [0, 2], [0, 3], [0, 4], [1, 5], [2, 6]]
    kept = tpoa_prune(occ, path).tolist()
    assert kept[0] == 0 and kept[-1] == 6
    assert cells_in_sight(occ, path[0], path[kept[1]])
    # (2,0) -> (2,6) runs along row 2, below the block at row 1: clear, so one leg
    assert kept == [0, 6]


def test_must_keep_points_survive_and_bound_the_jumps():
    occ = np.zeros((5, 5), bool)
    path = np.array([[0, 0], [0, 1], [0, 2], [0, 3], [0, 4]])
    mk = np.zeros(5, bool)
    mk[2] = True
    assert tpoa_prune(occ, path, must_keep=mk).tolist() == [0, 2, 4]


def test_waits_kept_with_timing_mask():
    occ = np.zeros((3, 6), bool)
    path = np.array([[1, 0], [1, 1], [1, 2], [1, 2], [1, 2], [1, 3], [1, 4], [1, 5]])
    mk = timing_keep_mask(path)
    assert mk.tolist() == [True, False, True, False, True, False, False, True]
    assert tpoa_prune(occ, path, must_keep=mk).tolist() == [0, 2, 4, 7]
    assert tpoa_prune(occ, path).tolist() == [0, 7]


def test_speed_change_mask():
    path = np.array([[0, 0], [0, 1], [1, 2], [1, 4], [1, 6]])  # steps 1, sqrt2, 2, 2
    # 1 -> sqrt2 is within the ratio 1.5, sqrt2 -> 2 is not (ratio sqrt2 too): none kept
    assert timing_keep_mask(path, speed_ratio_tol=1.5).tolist() == [True] + [False] * 3 + [True]
    path = np.array([[0, 0], [0, 1], [0, 2], [0, 4], [0, 6]])  # steps 1, 1, 2, 2
    assert timing_keep_mask(path, speed_ratio_tol=1.5).tolist() == [True, False, True, False, True]
    assert timing_keep_mask(path).tolist() == [True, False, False, False, True]


def test_rejects_corner_cutting_and_obstacles():
    occ = np.zeros((3, 3), bool)
    occ[0, 1] = True
    with pytest.raises(ValueError, match="not in sight"):
        tpoa_prune(occ, [[1, 0], [0, 1 - 1], [1, 1], [0, 2]])
    with pytest.raises(ValueError, match="obstacle"):
        tpoa_prune(occ, [[0, 0], [0, 1]])
    with pytest.raises(ValueError, match="off the"):
        tpoa_prune(occ, [[0, 0], [0, -1]])


def test_single_cell_path():
    assert tpoa_prune(np.zeros((2, 2), bool), [[1, 1]]).tolist() == [0]


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.35), st.integers(1, 60), st.floats(0, 0.3))
def test_pruning_properties(seed, density, steps, wait_p):
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 14)) < density
    if occ.all():
        return
    path = _random_walk(occ, rng, steps, wait_p)
    mk = timing_keep_mask(path) if rng.random() < 0.5 else None
    kept = tpoa_prune(occ, path, must_keep=mk)
    assert kept[0] == 0 and kept[-1] == len(path) - 1
    assert np.all(np.diff(kept) > 0) or len(path) == 1
    assert path_length_cells(path[kept]) <= path_length_cells(path) + 1e-9
    for a, b in zip(kept[:-1], kept[1:], strict=True):
        assert cells_in_sight(occ, path[a], path[b])
    if mk is not None:
        assert set(np.flatnonzero(mk)) <= set(kept.tolist())


def _sight_tests(prune, occ, path, **kw):
    """The kept indices and the number of sight tests (eq. 20) the pruning made."""
    work = np.zeros(1, np.int64)
    kept = prune(occ, path, work=work, **kw)
    return kept, int(work[0])


def test_greedy_counts_its_sight_tests():
    occ = np.zeros((3, 3), bool)
    occ[1, 1] = True
    path = np.array([[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]])
    kept, tests = _sight_tests(tpoa_prune, occ, path)
    # from 0: to 4 and 3 blocked by the block, 2 in sight; from 2: 4 in sight
    assert kept.tolist() == [0, 2, 4] and tests == 4
    straight = np.array([[0, 0], [0, 1], [0, 2]])
    kept, tests = _sight_tests(tpoa_prune, occ, straight)
    assert kept.tolist() == [0, 2] and tests == 1
    with pytest.raises(ValueError, match="work"):
        tpoa_prune(occ, path, work=np.zeros(1, np.int32))


def _long_walk():
    occ = np.zeros((483, 483), bool)
    occ[100:380, 240] = True
    return occ, _random_walk(occ, np.random.default_rng(0), 3000)


def test_greedy_on_a_long_path_scans_as_algorithm_2():
    # Algorithm 2 from each kept a tests b = n-1, n-2, ... down to the first in sight
    # (a + 1 needs no test): its cost is the sum of those scans, counted exactly here and
    # timed in benchmarks/bench_kernels.py
    occ, path = _long_walk()
    n = len(path)
    kept, tests = _sight_tests(tpoa_prune, occ, path)
    legs = zip(kept[:-1], kept[1:], strict=True)
    assert tests == sum(n - b if b > a + 1 else n - 2 - a for a, b in legs)
    assert len(kept) < n // 20


# ---------------------------------------------------------------- shortest pruning (ours)


def _brute_force_shortest(occ, path, must_keep):
    """Length of the shortest in-sight subsequence that skips no must-keep point (O(n^2))."""
    n = len(path)
    keep = np.zeros(n, bool) if must_keep is None else must_keep.copy()
    keep[0] = keep[-1] = True
    dist = [0.0] + [math.inf] * (n - 1)
    for a in range(n - 1):
        for b in range(a + 1, n):
            if cells_in_sight(occ, path[a], path[b]):
                dist[b] = min(dist[b], dist[a] + math.dist(path[a], path[b]))
            if keep[b]:
                break  # no leg may jump over a must-keep point
    return dist[-1]


def test_shortest_turns_earlier_than_greedy():
    occ = np.zeros((4, 6), bool)
    occ[[0, 0, 1, 2, 3, 3], [1, 2, 5, 5, 1, 4]] = True
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [3, 3], [2, 3], [1, 3]])
    greedy, short = tpoa_prune(occ, path), shortest_prune(occ, path)
    assert greedy.tolist() == [0, 3, 7] and short.tolist() == [0, 1, 7]
    assert path_length_cells(path[short]) == pytest.approx(4.0)
    assert path_length_cells(path[greedy]) == pytest.approx(2 * math.sqrt(5.0))
    mk = np.zeros(len(path), bool)
    mk[4] = True  # a must-keep point bounds the legs as for the greedy pruning
    assert shortest_prune(occ, path, must_keep=mk).tolist() == [0, 1, 4, 7]


def test_shortest_rejects_bad_bounds_and_handles_one_cell():
    occ = np.zeros((3, 3), bool)
    for kw in ({"max_misses": 0}, {"window": 0}):
        with pytest.raises(ValueError, match=">= 1"):
            shortest_prune(occ, [[0, 0], [0, 1]], **kw)
    assert shortest_prune(occ, [[1, 1]]).tolist() == [0]
    occ[1, 1] = True
    with pytest.raises(ValueError, match="not in sight"):
        shortest_prune(occ, [[0, 0], [2, 2]])


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.35), st.integers(1, 60), st.floats(0, 0.3),
       st.sampled_from([None, 1, 3, 64]), st.sampled_from([None, 2, 7]))
def test_shortest_pruning_properties(seed, density, steps, wait_p, max_misses, window):
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 14)) < density
    if occ.all():
        return
    path = _random_walk(occ, rng, steps, wait_p)
    mk = timing_keep_mask(path) if rng.random() < 0.5 else None
    kept = shortest_prune(occ, path, must_keep=mk, max_misses=max_misses, window=window)
    assert kept[0] == 0 and kept[-1] == len(path) - 1
    assert np.all(np.diff(kept) > 0)
    for a, b in zip(kept[:-1], kept[1:], strict=True):
        assert cells_in_sight(occ, path[a], path[b])
    if mk is not None:
        assert set(np.flatnonzero(mk)) <= set(kept.tolist())
    length = path_length_cells(path[kept])
    # never longer than the greedy pruning (whose legs are always in the graph) nor the path
    assert length <= path_length_cells(path[tpoa_prune(occ, path, must_keep=mk)]) + 1e-9
    assert length <= path_length_cells(path) + 1e-9
    optimum = _brute_force_shortest(occ, path, mk)
    assert length >= optimum - 1e-9
    if max_misses is None and window is None:
        assert length == pytest.approx(optimum, abs=1e-9)  # the unbounded scan is exact


def test_shortest_tests_only_legs_that_could_shorten_the_way():
    # in open water point 0 sees every later point and reaches it straight, so no later
    # leg can shorten a way: 0's n - 2 legs are tested, and a few more where rounding
    # makes a collinear way a hair shorter; a window W leaves more to test (from each
    # point the points W ahead are reached first by it) but never every leg in it; the
    # timing of the 3000-step case is in benchmarks/bench_kernels.py
    occ, path = _long_walk()
    path = path[:801]
    n = len(path)
    _, greedy = _sight_tests(tpoa_prune, occ, path)
    kept, full = _sight_tests(shortest_prune, occ, path, max_misses=None)
    assert kept.tolist() == [0, n - 1]
    assert n - 2 <= full - greedy < 1.05 * n  # every leg tried would be (n-1)(n-2)/2
    window = 50
    kept, windowed = _sight_tests(shortest_prune, occ, path, max_misses=None, window=window)
    assert windowed - greedy < 0.2 * sum(min(n - 1, a + window) - a - 1 for a in range(n - 1))
    assert kept.tolist() == [0, n - 1]  # the greedy leg 0 -> n - 1 is in the graph
    # in open water every later point stays in sight: the miss bound ends no scan
    assert shortest_prune(occ, path).tolist() == [0, n - 1]


def _channel_route(length, shape):
    """A channel three cells wide running east, and a route along it: straight or zigzag."""
    occ = np.ones((5, length), bool)
    occ[1:4] = False
    zigzag = [2 + (0, -1, 0, 1)[c % 4] for c in range(length)]
    rows = [2] * length if shape == "straight" else zigzag
    return occ, np.array([(r, c) for c, r in enumerate(rows)])


def _dogleg_route(length):
    """A channel three cells wide east ``length`` cells, north, east again; its middle."""
    occ = np.ones((length + 9, 2 * length + 9), bool)
    r0 = length + 5
    cells = [(r0, c) for c in range(2, length + 2)]
    cells += [(r, length + 1) for r in range(r0 - 1, r0 - length - 1, -1)]
    cells += [(r0 - length, c) for c in range(length + 2, 2 * length + 2)]
    for r, c in cells:
        occ[r - 1:r + 2, c - 1:c + 2] = False
    return occ, np.array(cells)


@pytest.mark.parametrize("route", ["straight", "zigzag", "dogleg"])
def test_shortest_sight_tests_grow_linearly_with_the_route(route):
    # issue 23: every leg in sight tried grows as n^2 where the route stays in sight
    # (these routes, a long reach of river); the tests counted (the greedy pass's too)
    # on a route four times longer are at most 4.5 times as many (16 times on main)
    def tests(n):
        occ, path = _dogleg_route(n) if route == "dogleg" else _channel_route(n, route)
        counts = []
        for half in (0.0, 0.105):  # the paper's sight, and the lone vessel's band
            kept, count = _sight_tests(shortest_prune, occ, path, clearance_cells=half)
            assert path_length_cells(path[kept]) == pytest.approx(
                _brute_force_shortest(occ, path, None), abs=1e-9) or half > 0
            counts.append(count)
        return np.array(counts)

    assert np.all(tests(400) <= 4.5 * tests(100))


def test_shortest_miss_bound_ends_scans_behind_a_wall():
    # down one side of the wall, round its end, up the other side: from the first side
    # the far side is out of sight, and 64 misses in a row end each scan
    occ, _ = _long_walk()
    down = [(r, 239) for r in range(110, 381)]
    up = [(380, 240)] + [(r, 241) for r in range(380, 109, -1)]
    path = np.array(down + up)
    full_kept, full = _sight_tests(shortest_prune, occ, path, max_misses=None)
    kept, bounded = _sight_tests(shortest_prune, occ, path)
    assert bounded < 0.7 * full  # 90 584 of 147 156
    optimum = path_length_cells(path[full_kept])  # the unbounded scan is exact
    assert path_length_cells(path[kept]) == pytest.approx(optimum)
    assert optimum <= path_length_cells(path[tpoa_prune(occ, path)]) + 1e-9
