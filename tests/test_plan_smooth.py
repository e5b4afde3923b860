import heapq
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.frames import cells_to_xy_m, xy_m_to_grid_f
from usvplan.plan.moves import (
    DIRECTIONS_RC,
    STEP_LENGTH,
    count_turns,
    first_blocked_segment,
    move_allowed,
    path_length_cells,
)
from usvplan.plan.track.prune import timing_keep_mask, tpoa_prune
from usvplan.plan.track.smooth import smooth_cells, smooth_track

CHARTS = Path(__file__).resolve().parents[1] / "charts"


def _length(xy):
    return float(np.hypot(*np.diff(np.asarray(xy), axis=0).T).sum())


def _shortest_8_path(occ, start, goal):
    """Dijkstra on the 8-grid with the no-corner-cutting rule (test helper)."""
    coord = np.zeros_like(occ)
    dist = {start: 0.0}
    prev = {}
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == goal:
            break
        if d > dist[(r, c)]:
            continue
        for k in range(8):
            if not move_allowed(occ, coord, r, c, k, False):
                continue
            nxt = (r + int(DIRECTIONS_RC[k, 0]), c + int(DIRECTIONS_RC[k, 1]))
            nd = d + float(STEP_LENGTH[k])
            if nd < dist.get(nxt, math.inf) - 1e-12:
                dist[nxt] = nd
                prev[nxt] = (r, c)
                heapq.heappush(heap, (nd, nxt))
    path = [goal]
    while path[-1] != start:
        path.append(prev[path[-1]])
    return np.array(path[::-1], dtype=np.int64)


def _clear(occ, xy, cell=1.0):
    return first_blocked_segment(occ, xy_m_to_grid_f(xy, occ.shape[0], cell)) is None


def test_right_angle_in_open_water_gets_the_full_arc():
    occ = np.zeros((10, 10), bool)
    pts = np.array([[0.5, 0.5], [5.5, 0.5], [5.5, 5.5]])
    st_ = smooth_track(occ, 10, 1.0, pts, arc_spacing_m=0.25)
    # shorter side 5 (the last side ends at the goal, so all of it is available): R = 5 tan 45°
    assert st_.corner_radius_m[1] == pytest.approx(5.0)
    centre = np.array([0.5, 5.5])
    r = np.hypot(*(st_.track_xy_m - centre).T)
    assert np.allclose(r, 5.0)
    # chords no longer than the spacing; arc length 5 pi / 2
    assert np.hypot(*np.diff(st_.track_xy_m, axis=0).T).max() <= 0.25 + 1e-12
    assert st_.length_m == pytest.approx(5 * math.pi / 2, rel=1e-3)
    assert st_.length_m <= 5 * math.pi / 2
    assert st_.input_length_m == pytest.approx(10.0)
    assert st_.arcs == 1 and st_.turns == 1
    assert st_.input_param[0] == 0.0 and st_.input_param[-1] == 2.0
    assert np.all(np.diff(st_.input_param) >= 0)
    assert st_.arc_interior[0] is np.False_ and not st_.arc_interior[-1]
    assert np.isinf(st_.leg_radius_m[0]) and np.allclose(st_.leg_radius_m[1:], 5.0)


def test_shared_side_is_split_between_two_corners():
    occ = np.zeros((12, 12), bool)
    pts = np.array([[0.5, 0.5], [6.5, 0.5], [6.5, 4.5], [10.5, 4.5]])  # sides 6, 4, 4
    st_ = smooth_track(occ, 12, 1.0, pts)
    # corner 1: min(6, 4 / 2) = 2; corner 2: min(4 - 2, 4) = 2 -> both radius 2
    assert st_.corner_radius_m[1] == pytest.approx(2.0)
    assert st_.corner_radius_m[2] == pytest.approx(2.0)
    assert st_.length_m < st_.input_length_m


def test_obstacle_in_the_corner_shrinks_the_arc_by_eq25():
    occ = np.zeros((10, 10), bool)
    occ[8, 4] = True  # square x [4, 5], y [1, 2]: on the full arc, clear of both sides
    pts = np.array([[0.5, 0.5], [5.5, 0.5], [5.5, 5.5]])
    paper = smooth_track(occ, 10, 1.0, pts, refine_steps=0)
    # d = 5 is blocked; eq. 25 moves P 95 % of the way to the corner: d = 0.25 -> R = 0.25
    assert paper.corner_radius_m[1] == pytest.approx(0.25)
    assert _clear(occ, paper.track_xy_m)
    refined = smooth_track(occ, 10, 1.0, pts)
    assert 0.25 <= refined.corner_radius_m[1] < 5.0
    assert _clear(occ, refined.track_xy_m)
    assert refined.length_m <= paper.length_m + 1e-12
    # the full arc would have touched the obstacle
    free = smooth_track(np.zeros_like(occ), 10, 1.0, pts)
    assert not _clear(occ, free.track_xy_m)
    # lam = 0.5 halves the tangent distance each time: 5 -> 2.5 -> 1.25, the first clear one
    half = smooth_track(occ, 10, 1.0, pts, lam=0.5, refine_steps=0)
    assert half.corner_radius_m[1] in (pytest.approx(2.5), pytest.approx(1.25))
    assert _clear(occ, half.track_xy_m)


def test_corner_kept_when_no_arc_fits():
    occ = np.zeros((10, 10), bool)
    occ[8, 4] = True
    pts = np.array([[0.5, 0.5], [5.5, 0.5], [5.5, 5.5]])
    st_ = smooth_track(occ, 10, 1.0, pts, refine_steps=0, min_tangent_m=1.0)
    assert np.isnan(st_.corner_radius_m[1]) and st_.arcs == 0
    assert np.array_equal(st_.track_xy_m, pts)
    assert st_.length_m == pytest.approx(10.0)


def test_waits_and_straight_points_pass_through():
    occ = np.zeros((6, 6), bool)
    pts = np.array([[0.5, 0.5], [2.5, 0.5], [2.5, 0.5], [4.5, 0.5], [4.5, 2.5]])
    st_ = smooth_track(occ, 6, 1.0, pts)
    # the repeated point is two vertices at one place (a wait), then a rounded corner
    assert np.isnan(st_.corner_radius_m[1]) and np.isnan(st_.corner_radius_m[2])
    assert np.isfinite(st_.corner_radius_m[3])
    same = np.flatnonzero(np.all(np.diff(st_.track_xy_m, axis=0) == 0, axis=1))
    assert len(same) == 1
    assert st_.input_param[same[0]] == 1.0 and st_.input_param[same[0] + 1] == 2.0


def test_rejects_a_blocked_input():
    occ = np.zeros((4, 4), bool)
    occ[1, 1] = True
    with pytest.raises(ValueError, match="touches an obstacle"):
        smooth_track(occ, 4, 1.0, [[0.5, 3.5], [3.5, 0.5]])
    with pytest.raises(ValueError, match="lam"):
        smooth_track(occ, 4, 1.0, [[0.5, 0.5]], lam=1.0)


def _read_text_grid(path):
    rows = [ln.strip() for ln in path.read_text().splitlines() if ln.strip()]
    return np.array([[ch == "@" for ch in row] for row in rows], dtype=bool)


def test_paper_20x20_example_shape():
    occ = _read_text_grid(CHARTS / "paper_20x20.txt")
    raw = _shortest_8_path(occ, (0, 0), (19, 19))
    kept, st_ = smooth_cells(occ, 1.0, raw)
    pruned = cells_to_xy_m(raw[kept], 20, 1.0)
    # the paper's example: raw 28.63 / 4 turns -> 27.56 / 3 after smoothing; the straight
    # line from (0.5, 19.5) to (19.5, 0.5) is 26.87, the bound nothing can beat
    assert path_length_cells(raw) >= _length(pruned) >= st_.length_m >= 19 * math.sqrt(2) - 1e-9
    assert count_turns(pruned) <= count_turns(raw)
    assert _clear(occ, st_.track_xy_m)
    assert st_.track_xy_m[0].tolist() == [0.5, 19.5] and st_.track_xy_m[-1].tolist() == [19.5, 0.5]
    assert st_.length_m < path_length_cells(raw) * 0.99


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.3), st.sampled_from([0.5, 1.0, 7.5]))
def test_smoothing_properties(seed, density, cell):
    rng = np.random.default_rng(seed)
    occ = rng.random((14, 14)) < density
    free = np.argwhere(~occ)
    if len(free) < 2:
        return
    a, b = free[rng.choice(len(free), 2, replace=False)]
    try:
        raw = _shortest_8_path(occ, tuple(a), tuple(b))
    except KeyError:  # not connected
        return
    if rng.random() < 0.3 and len(raw) > 3:  # a wait in the middle
        k = int(rng.integers(1, len(raw) - 1))
        raw = np.insert(raw, k, raw[k], axis=0)
    mk = timing_keep_mask(raw)
    kept = tpoa_prune(occ, raw, must_keep=mk)
    pts = cells_to_xy_m(raw[kept], 14, cell)
    lam = float(rng.uniform(0.3, 0.99))
    st_ = smooth_track(occ, 14, cell, pts, lam=lam, refine_steps=int(rng.integers(0, 5)))
    assert _clear(occ, st_.track_xy_m, cell)
    assert st_.length_m <= _length(pts) + 1e-9
    assert np.array_equal(st_.track_xy_m[0], pts[0]) and np.array_equal(st_.track_xy_m[-1], pts[-1])
    assert np.all(np.diff(st_.input_param) >= -1e-12)
    assert np.hypot(*np.diff(st_.track_xy_m, axis=0).T).max(initial=0) <= max(
        _length(pts), 1e-9
    )
    # every input vertex that was not rounded is in the output, at its parameter
    for i in np.flatnonzero(np.isnan(st_.corner_radius_m)):
        j = np.flatnonzero(np.isclose(st_.input_param, i, atol=1e-12))
        assert j.size == 1 and np.allclose(st_.track_xy_m[j[0]], pts[i])
    # the arc chords respect the stated spacing
    on_arc = np.isfinite(st_.leg_radius_m)
    chords = np.hypot(*np.diff(st_.track_xy_m, axis=0).T)[on_arc[1:]]
    assert np.all(chords <= st_.arc_spacing_m + 1e-9)


def test_tighten_pulls_a_cell_centre_turn_onto_the_obstacle_corner():
    from usvplan.plan.track.taut import tighten_polyline

    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    pts = np.array([[0.5, 2.5], [2.5, 3.5], [4.5, 2.5]])
    xy, src = tighten_polyline(occ, 5, 1.0, pts)
    # one vertex: the best is where both legs graze the block's top corners, at (2.5, 2 + 5/6)
    assert _length(xy) == pytest.approx(2 * math.hypot(2.0, 2.0 / 3.0), abs=1e-5)
    assert _length(xy) < _length(pts)
    assert src.tolist() == [0, 1, 2] and _clear(occ, xy)
    pinned, _ = tighten_polyline(occ, 5, 1.0, pts, fixed=[False, True, False])
    assert np.array_equal(pinned, pts)


def test_tightened_paper_20x20_beats_its_theta_star_bound():
    from usvplan.bench.baselines import theta_star
    from usvplan.types import Cell

    occ = _read_text_grid(CHARTS / "paper_20x20.txt")
    raw = _shortest_8_path(occ, (0, 0), (19, 19))
    kept, st_ = smooth_cells(occ, 1.0, raw, tighten=True)
    plain_kept, plain = smooth_cells(occ, 1.0, raw)
    assert st_.length_m < plain.length_m
    assert st_.length_m <= theta_star(occ, Cell(0, 0), Cell(19, 19)).length_cells
    assert _clear(occ, st_.track_xy_m)
    assert kept[0] == 0 and kept[-1] == len(raw) - 1 and np.all(np.diff(kept) > 0)
    assert len(kept) == st_.input_xy_m.shape[0]


def test_tightening_with_a_clearance_keeps_off_the_corners_it_wraps():
    from usvplan.bench.baselines import theta_star
    from usvplan.plan.safety.checks import min_clearance_m
    from usvplan.types import Cell, Grid

    occ = _read_text_grid(CHARTS / "paper_20x20.txt")
    grid = Grid(occ, occ.astype(np.float32), np.zeros_like(occ), 1.0, None, 0.5, 0.0, None,
                "paper_20x20.txt", "")  # fmt: skip
    raw = _shortest_8_path(occ, (0, 0), (19, 19))
    theta = theta_star(occ, Cell(0, 0), Cell(19, 19)).length_cells
    _, touching = smooth_cells(occ, 1.0, raw, pruning="shortest", tighten=True)
    assert min_clearance_m(grid, touching.track_xy_m) < 1e-6  # taut round the corners
    for clearance in (0.1, 0.2):
        _, kept_off = smooth_cells(occ, 1.0, raw, pruning="shortest", tighten=True,
                                   clearance_cells=clearance)  # fmt: skip
        assert min_clearance_m(grid, kept_off.track_xy_m) >= clearance
        assert touching.length_m < kept_off.length_m <= theta
        # no cluster of vertices a hair apart where the band wraps a corner
        legs = np.hypot(*np.diff(kept_off.input_xy_m, axis=0).T)
        assert legs.min() > 0.5 and kept_off.turns <= touching.turns + 1


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.35), st.integers(1, 70),
       st.floats(0.0, 0.3), st.sampled_from([1.0, 9.5]))
def test_smoothing_with_a_clearance_properties(seed, density, steps, clearance, cell):
    rng = np.random.default_rng(seed)
    occ = rng.random((13, 15)) < density
    if occ.all():
        return
    raw = _walk(occ, rng, steps, 0.0)
    kept, track = smooth_cells(occ, cell, raw, pruning="shortest", tighten=True,
                               clearance_cells=clearance)  # fmt: skip
    grid_f = xy_m_to_grid_f(track.track_xy_m, 13, cell)
    assert first_blocked_segment(occ, grid_f, clearance_cells=clearance) is None
    assert np.array_equal(track.track_xy_m[[0, -1]], cells_to_xy_m(raw[[0, -1]], 13, cell))
    assert kept[0] == 0 and kept[-1] == len(raw) - 1 and np.all(np.diff(kept) > 0)
    assert track.length_m <= path_length_cells(raw) * cell + 1e-9


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 0.35), st.sampled_from([1.0, 9.5]))
def test_tighten_properties(seed, density, cell):
    from usvplan.plan.track.taut import tighten_polyline

    rng = np.random.default_rng(seed)
    occ = rng.random((16, 16)) < density
    free = np.argwhere(~occ)
    if len(free) < 2:
        return
    a, b = free[rng.choice(len(free), 2, replace=False)]
    try:
        raw = _shortest_8_path(occ, tuple(a), tuple(b))
    except KeyError:
        return
    pts = cells_to_xy_m(raw[tpoa_prune(occ, raw)], 16, cell)
    xy, src = tighten_polyline(occ, 16, cell, pts)
    assert _clear(occ, xy, cell)
    assert _length(xy) <= _length(pts) + 1e-9
    assert np.array_equal(xy[0], pts[0]) and np.array_equal(xy[-1], pts[-1])
    assert src[0] == 0 and src[-1] == len(pts) - 1 and np.all(np.diff(src) > 0)
    # and what smooth_track builds on it stays clear and no longer
    st_ = smooth_track(occ, 16, cell, xy)
    assert _clear(occ, st_.track_xy_m, cell) and st_.length_m <= _length(xy) + 1e-9


def _walk(occ, rng, steps, wait_p):
    """A legal 8-connected random walk (no corner cutting, loops allowed), with waits."""
    coord = np.zeros_like(occ)
    free = np.argwhere(~occ)
    r, c = (int(v) for v in free[rng.integers(len(free))])
    cells = [(r, c)]
    for _ in range(steps):
        if rng.random() < wait_p:
            cells.append((r, c))
            continue
        options = [k for k in range(8) if move_allowed(occ, coord, r, c, k, False)]
        if not options:
            break
        k = options[rng.integers(len(options))]
        r, c = r + int(DIRECTIONS_RC[k, 0]), c + int(DIRECTIONS_RC[k, 1])
        cells.append((r, c))
    return np.array(cells, dtype=np.int64)


def test_smooth_cells_rejects_an_unknown_pruning():
    with pytest.raises(ValueError, match="pruning must be one of greedy, shortest"):
        smooth_cells(np.zeros((3, 3), bool), 1.0, [[0, 0], [0, 1]], pruning="best")


def test_shortest_pruning_and_tightening_on_the_hand_example():
    occ = np.zeros((4, 6), bool)
    occ[[0, 0, 1, 2, 3, 3], [1, 2, 5, 5, 1, 4]] = True
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [3, 3], [2, 3], [1, 3]])
    kg, greedy = smooth_cells(occ, 1.0, path)
    ks, short = smooth_cells(occ, 1.0, path, pruning="shortest")
    assert kg.tolist() == [0, 3, 7] and ks.tolist() == [0, 1, 7]
    assert short.input_length_m == pytest.approx(4.0)
    kt, taut = smooth_cells(occ, 1.0, path, pruning="shortest", tighten=True)
    # taut: the corner slides to the free corner of cell (0, 0) by the block (0, 1): the
    # straight line (0.5, 3.5) -> (3.5, 2.5) in plane metres would touch it, so one bend
    assert taut.length_m < short.length_m and _clear(occ, taut.track_xy_m)
    assert taut.length_m > math.hypot(3.0, 1.0)
    assert kt[0] == 0 and kt[-1] == 7


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.35), st.integers(1, 70), st.floats(0, 0.2),
       st.sampled_from(["greedy", "shortest"]), st.sampled_from([1.0, 9.5]))
def test_smooth_cells_tightened_properties(seed, density, steps, wait_p, pruning, cell):
    rng = np.random.default_rng(seed)
    occ = rng.random((13, 15)) < density
    if occ.all():
        return
    raw = _walk(occ, rng, steps, wait_p)
    mk = timing_keep_mask(raw) if rng.random() < 0.5 else None
    plain_kept, plain = smooth_cells(occ, cell, raw, must_keep=mk, pruning=pruning)
    kept, st_ = smooth_cells(occ, cell, raw, must_keep=mk, pruning=pruning, tighten=True)
    start_goal = cells_to_xy_m(raw[[0, -1]], 13, cell)
    for k, track in ((plain_kept, plain), (kept, st_)):
        assert _clear(occ, track.track_xy_m, cell)
        assert np.array_equal(track.track_xy_m[[0, -1]], start_goal)
        assert k[0] == 0 and k[-1] == len(raw) - 1 and np.all(np.diff(k) > 0)
        assert len(k) == track.input_xy_m.shape[0]
        assert track.length_m <= path_length_cells(raw) * cell + 1e-9
        if mk is not None:  # every must-keep tick is a vertex, at its own cell centre
            assert set(np.flatnonzero(mk)) <= set(k.tolist())
            at = np.flatnonzero(mk[k])
            assert np.array_equal(track.input_xy_m[at], cells_to_xy_m(raw[k[at]], 13, cell))
    # tightening only ever picks a shorter track; with the shortest pruning, also shorter
    # than the paper's section 5 as written (Algorithm 2 and arcs)
    assert st_.length_m <= plain.length_m + 1e-9
    if pruning == "shortest":
        paper = smooth_cells(occ, cell, raw, must_keep=mk)[1]
        assert st_.length_m <= paper.length_m + 1e-9
