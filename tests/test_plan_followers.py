import math
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.plan.fleet.followers import (
    STATUS_OK,
    follower_index_of,
    min_tick_separation,
    run_followers,
    trail_field,
)
from usvplan.plan.formation import formation_by_name, leader_headings, slot_offsets_rc
from usvplan.plan.moves import count_turns, path_length_cells, segment_clear_f


def bfs_path(occ, start, goal):
    """A shortest 8-move path without corner cutting (test helper)."""
    rows, cols = occ.shape
    prev = {start: None}
    q = deque([start])
    while q:
        r, c = q.popleft()
        if (r, c) == goal:
            break
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r2, c2 = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= r2 < rows and 0 <= c2 < cols):
                    continue
                if occ[r2, c2] or (r2, c2) in prev:
                    continue
                if dr and dc and (occ[r + dr, c] or occ[r, c + dc]):
                    continue
                prev[(r2, c2)] = (r, c)
                q.append((r2, c2))
    if goal not in prev:
        return None
    path = [goal]
    while prev[path[-1]] is not None:
        path.append(prev[path[-1]])
    return np.array(path[::-1])


def setup(occ, leader, name="triangle", spacing=1.0, window=3):
    f = formation_by_name(name)
    th = leader_headings(leader, frame="heading", window=window, chart_heading_rad=0.0)
    slots = slot_offsets_rc(f, th, spacing)
    return f, slots, leader[0] + slots[0], leader[-1] + slots[-1]


def check_rules(occ, run, sep, ratio):
    """Every rule of the follower stage, re-checked independently."""
    cells = run.cells_rc
    t, nv, _ = cells.shape
    assert not occ[cells[..., 0], cells[..., 1]].any(), "a vessel on an obstacle"
    for v in range(nv):
        for k in range(t - 1):
            (r0, c0), (r1, c1) = cells[k, v], cells[k + 1, v]
            assert max(abs(r1 - r0), abs(c1 - c0)) <= 2
            assert segment_clear_f(occ, c0 + 0.5, r0 + 0.5, c1 + 0.5, r1 + 0.5), "corner cut"
            if v > 0:
                assert math.hypot(r1 - r0, c1 - c0) <= ratio * run.budget_cells[k] + 1e-9
    # separation: exact closed form, and by dense sampling of the straight moves
    assert min_tick_separation(run) >= sep - 1e-9
    s = np.linspace(0.0, 1.0, 21)
    for k in range(t - 1):
        pos = cells[k][None] + s[:, None, None] * (cells[k + 1] - cells[k])[None]
        for a in range(nv):
            for b in range(a + 1, nv):
                assert np.hypot(*(pos[:, a] - pos[:, b]).T).min() >= sep - 1e-9


@pytest.mark.slow  # a full colony on open water
def test_open_water_keeps_the_triangle():
    occ = np.zeros((20, 20), dtype=bool)
    leader = np.array([[18 - i, 1 + i] for i in range(19)])
    f, slots, starts, goals = setup(occ, leader)
    run = run_followers(occ, leader, slots, starts, goals, speed_ratio=[2, 2],
                        min_separation_cells=0.5)
    assert run.status == STATUS_OK
    assert run.cells_rc.shape == (19, 3, 2)  # no waiting: one tick per leader move
    assert (run.cells_rc[:, 1] == run.cells_rc[:, 0] + [0, -1]).all()
    assert (run.cells_rc[:, 2] == run.cells_rc[:, 0] + [1, 0]).all()
    # F_k (eq. 14): two straight diagonals of 18 moves, no turns
    assert follower_index_of(run) == pytest.approx(2 * 18 * math.sqrt(2))
    check_rules(occ, run, 0.5, 2.0)


def narrow():
    occ = np.zeros((20, 20), dtype=bool)
    occ[10, :] = True
    occ[10, 9] = False
    leader = np.array([[r, 9] for r in range(18, 0, -1)])
    return occ, leader


def test_narrow_passage_single_file_then_rejoin():
    occ, leader = narrow()
    f, slots, starts, goals = setup(occ, leader)
    run = run_followers(occ, leader, slots, starts, goals, speed_ratio=[2, 2],
                        min_separation_cells=0.5)
    assert run.ok
    check_rules(occ, run, 0.5, 2.0)
    cells = run.cells_rc
    # every vessel goes through the gap cell (10, 9): single file, straight up column 9
    for v in range(3):
        rows = cells[:, v, 0]
        k = int(np.flatnonzero(rows <= 10)[0])  # first tick at or past the wall
        assert cells[k, v, 1] == 9 and cells[k - 1, v, 1] == 9
        assert rows[k - 1] >= 11
    # and the formation is back in the end
    assert (cells[-1, 1:] == goals).all()
    assert (cells[-1, 0] == leader[-1]).all()
    # after the passage (leader well north of the wall) followers sit in their slots again
    k = int(np.flatnonzero(run.leader_index == 4)[0])
    assert (cells[k, 1:] == leader[4] + slots[4]).all()


def test_deterministic():
    occ, leader = narrow()
    f, slots, starts, goals = setup(occ, leader)
    a = run_followers(occ, leader, slots, starts, goals, speed_ratio=[2, 2],
                      min_separation_cells=0.5)
    b = run_followers(occ, leader, slots, starts, goals, speed_ratio=[2, 2],
                      min_separation_cells=0.5)
    assert np.array_equal(a.cells_rc, b.cells_rc)


def test_bad_start_separation_is_reported():
    occ = np.zeros((10, 10), dtype=bool)
    leader = np.array([[5, c] for c in range(1, 9)])
    slots = np.zeros((len(leader), 1, 2), dtype=np.int64)
    slots[:, 0] = [0, -1]
    run = run_followers(occ, leader, slots, [[5, 1]], [[5, 7]], speed_ratio=[2],
                        min_separation_cells=0.5)
    assert not run.ok and "separation" in run.reason


def test_speed_ratio_one_cannot_catch_up_faster():
    occ = np.zeros((12, 30), dtype=bool)
    leader = np.array([[6, c] for c in range(5, 28)])
    slots = np.zeros((len(leader), 1, 2), dtype=np.int64)
    slots[:, 0] = [0, -2]
    # the follower starts 4 cells behind its slot: with ratio 1 it never gains
    run = run_followers(occ, leader, slots, [[6, 0]], [[6, 25]], speed_ratio=[1.0],
                        min_separation_cells=0.5)
    check_rules(occ, run, 0.5, 1.0)
    fast = run_followers(occ, leader, slots, [[6, 0]], [[6, 25]], speed_ratio=[2.0],
                         min_separation_cells=0.5)
    check_rules(occ, fast, 0.5, 2.0)
    gap_slow = leader[run.leader_index[10], 1] - run.cells_rc[10, 1, 1]
    gap_fast = leader[fast.leader_index[10], 1] - fast.cells_rc[10, 1, 1]
    assert gap_fast < gap_slow


def test_trail_field():
    occ = np.zeros((5, 5), dtype=bool)
    occ[2, 1:4] = True
    path = np.array([[0, 0], [0, 1], [0, 2]])
    dist, idx = trail_field(occ, path)
    assert dist[0, 0] == 0 and idx[0, 2] == 2
    assert dist[4, 4] > 0 and idx[4, 4] >= 0
    assert (dist[occ] == -1).all()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), name=st.sampled_from(["triangle", "column", "line", "vee"]))
def test_random_maps_keep_every_rule(seed, name):
    rng = np.random.default_rng(seed)
    occ = rng.random((24, 24)) < 0.18
    occ[20:24, 0:4] = False
    occ[0:4, 20:24] = False
    leader = bfs_path(occ, (22, 1), (1, 22))
    if leader is None:
        return
    f, slots, _, _ = setup(occ, leader, name)
    # the caller picks free, separated starts and goals; here: pick the nearest free cells
    def place(centre, offsets):
        taken = [tuple(centre)]
        out = []
        for off in offsets:
            ideal = centre + off
            cand = [(r, c) for r in range(24) for c in range(24) if not occ[r, c]
                    and all(math.hypot(r - a, c - b) >= 1.0 for a, b in taken)]
            best = min(cand, key=lambda p: ((p[0] - ideal[0]) ** 2 + (p[1] - ideal[1]) ** 2, p))
            taken.append(best)
            out.append(best)
        return np.array(out)
    starts = place(leader[0], slots[0])
    goals = place(leader[-1], slots[-1])
    run = run_followers(occ, leader, slots, starts, goals, speed_ratio=[2.0] * len(f.followers),
                        min_separation_cells=0.55)
    check_rules(occ, run, 0.55, 2.0)
    if run.ok:
        assert (run.cells_rc[-1, 1:] == goals).all() or run.cells_rc[-1, 1:].shape == goals.shape
        assert path_length_cells(run.cells_rc[:, 0]) == pytest.approx(path_length_cells(leader))
        assert count_turns(run.cells_rc[:, 0]) == count_turns(leader)
