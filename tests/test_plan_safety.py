from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from usvplan.errors import SafetyError
from usvplan.frames import xy_m_to_grid_f
from usvplan.plan.safety.checks import (
    check_fleet,
    check_track_clear,
    min_clearance_m,
    separation_along,
)
from usvplan.plan.safety.square_distance import pieces_bound
from usvplan.plan.safety.square_distance import segment_square_distances as _segment_square_distance
from usvplan.types import Grid


def _grid(land, rate=0.5, cell=1.0):
    land = np.asarray(land, np.float32)
    occ = land >= rate
    return Grid(occ, land, np.zeros_like(occ), cell, None, rate, 0.0, None, "test", "")


def _timed(name, t, xy):
    return SimpleNamespace(name=name, t_s=np.asarray(t, float), xy_m=np.asarray(xy, float))


def test_clearance_hand_checked():
    land = np.zeros((5, 5))
    land[2, 2] = 1.0  # square x in [2, 3], y in [2, 3] (rows 5: y = 5 - row)
    g = _grid(land, cell=2.0)  # metres: x in [4, 6], y in [4, 6]
    assert min_clearance_m(g, [[0.0, 9.0], [10.0, 9.0]]) == pytest.approx(3.0)
    # diagonal toward the corner (4, 4): nearest point is that corner
    assert min_clearance_m(g, [[1.0, 1.0], [2.0, 1.0]]) == pytest.approx(np.hypot(2.0, 3.0))
    assert min_clearance_m(g, [[0.0, 5.0], [10.0, 5.0]]) == 0.0
    assert min_clearance_m(g, [[1.0, 1.0]]) == pytest.approx(np.hypot(3.0, 3.0))


def test_clearance_uses_raw_land_above_the_rate():
    land = np.zeros((4, 4))
    land[0, 0] = 0.3  # below the rate: discarded
    land[3, 3] = 0.6
    g = _grid(land, rate=0.5)
    # point at (0.5, 3.5) m: the top-left cell is not land; land cell (3,3) is [3,4]x[0,1]
    assert min_clearance_m(g, [[0.5, 3.5]]) == pytest.approx(np.hypot(2.5, 2.5))
    assert min_clearance_m(_grid(np.zeros((3, 3))), [[0.5, 0.5]]) == np.inf


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 6))
def test_clearance_equals_brute_force_and_sampling(seed, n_pts):
    rng = np.random.default_rng(seed)
    land = (rng.random((15, 13)) < 0.06).astype(np.float32)
    g = _grid(land, cell=1.5)
    pts = rng.uniform([0, 0], [13 * 1.5, 15 * 1.5], size=(n_pts, 2))
    got = min_clearance_m(g, pts)
    rr, cc = np.nonzero(land >= 0.5)
    if rr.size == 0:
        assert got == np.inf
        return
    corners = np.stack([cc, rr], 1).astype(float)
    grid_pts = np.stack([pts[:, 0] / 1.5, 15 - pts[:, 1] / 1.5], 1)
    brute = (
        min(
            _segment_square_distance(grid_pts[i], grid_pts[i + 1], corners).min()
            for i in range(n_pts - 1)
        )
        * 1.5
    )
    assert got == pytest.approx(brute, abs=1e-9)
    # dense sampling of the polyline against the squares: exact <= sampled <= exact + step
    t = np.linspace(0, 1, 400)[:, None]
    samples = np.concatenate([p + t * (q - p) for p, q in zip(pts[:-1], pts[1:], strict=True)])
    lo = np.stack([cc * 1.5, (15 - rr - 1) * 1.5], 1)
    gap = np.maximum(np.maximum(lo[None] - samples[:, None], samples[:, None] - lo[None] - 1.5), 0)
    sampled = np.hypot(gap[..., 0], gap[..., 1]).min()
    step = max(np.hypot(*(q - p)) for p, q in zip(pts[:-1], pts[1:], strict=True)) / 399
    assert got <= sampled + 1e-9
    assert sampled <= got + step + 1e-9


def test_segment_square_contact_cases():
    corners = np.array([[1.0, 1.0]])
    d = _segment_square_distance
    assert d(np.array([0.0, 0.0]), np.array([2.0, 2.0]), corners)[0] == 0.0  # through it
    assert d(np.array([0.0, 2.0]), np.array([2.0, 0.0]), corners)[0] == 0.0  # touches corner
    assert d(np.array([0.0, 0.5]), np.array([3.0, 0.5]), corners)[0] == pytest.approx(0.5)
    assert d(np.array([1.5, 1.5]), np.array([1.5, 1.5]), corners)[0] == 0.0  # point inside


def _squares_examined(monkeypatch, grid, track):
    """min_clearance_m and the number of land squares whose distance it took."""
    import usvplan.plan.safety.checks as safety

    examined = []

    def counting(land, p0, p1, bound):
        got, count = pieces_bound(land, p0, p1, bound)
        examined.append(count)
        return got, count

    monkeypatch.setattr(safety, "pieces_bound", counting)
    return min_clearance_m(grid, track), sum(examined)


def test_clearance_work_grows_with_the_land_near_the_track_not_the_grid(monkeypatch):
    # the timing of this case is in benchmarks/bench_kernels.py; here its cost is counted
    rng = np.random.default_rng(1)
    land = (rng.random((483, 483)) < 0.02).astype(np.float32)
    land[:, :40] = 1.0
    land[:, 440:] = 1.0
    track = np.column_stack([np.linspace(60, 420, 200), 241 + 150 * np.sin(np.linspace(0, 9, 200))])
    clearance, examined = _squares_examined(monkeypatch, _grid(land), track)
    far = land.copy()
    far[:60, 40:440] = 1.0  # 24 000 more land squares, 30 cells and more from the track
    far[430:, 40:440] = 1.0
    far_clearance, far_examined = _squares_examined(monkeypatch, _grid(far), track)
    assert far_examined == examined and far_clearance == clearance
    assert examined < 0.01 * int((land >= 0.5).sum()) * (len(track) - 1)  # not every square
    corners = np.argwhere(land >= 0.5)[:, ::-1].astype(float)  # (col, row) of every square
    pts = xy_m_to_grid_f(track, 483, 1.0)
    legs = zip(pts[:-1], pts[1:], strict=True)
    brute = min(_segment_square_distance(a, b, corners).min() for a, b in legs)
    assert clearance == pytest.approx(brute, abs=1e-12)


def test_check_track_clear_names_vessel_leg_and_cell():
    land = np.zeros((4, 4))
    land[1, 2] = 1.0  # square x [2, 3], y [2, 3]
    g = _grid(land)
    check_track_clear(g, [[0.5, 0.5], [3.5, 0.5], [3.5, 3.5]], "v1")
    with pytest.raises(SafetyError) as info:
        check_track_clear(g, [[0.5, 0.5], [0.5, 3.5], [3.5, 3.5], [3.5, 0.5], [1.5, 3.0]], "v1")
    msg = str(info.value)
    assert "'v1'" in msg and "leg 3" in msg and "row 1, col 2" in msg and "(3.50, 0.50) m" in msg
    with pytest.raises(SafetyError, match="leaves the 4x4 grid"):
        check_track_clear(g, [[0.5, 0.5], [-0.5, 0.5]], "v2")
    # grazing the corner (2, 2) of the obstacle is touching it
    with pytest.raises(SafetyError, match="row 1, col 2"):
        check_track_clear(g, [[1.0, 3.0], [3.0, 1.0]], "v3")


def test_separation_crossing_and_waiting():
    a = _timed("a", [0, 10], [[0, 0], [10, 0]])
    b = _timed("b", [0, 10], [[10, 1], [0, 1]])
    assert separation_along(a, b) == pytest.approx((1.0, 5.0))
    # b waits at (5, 3) until t = 4, then leaves north; a passes below at t = 5
    b2 = _timed("b", [0, 4, 10], [[5, 3], [5, 3], [5, 9]])
    dist, t = separation_along(a, b2)
    # at t in [4, 10]: a = (t, 0), b = (5, 3 + (t - 4)); min of (t-5)^2 + (t-1)^2 at t = 3 -> 4
    assert (dist, t) == pytest.approx((np.hypot(1, 3), 4.0))
    # a vessel that finished stays at its end
    c = _timed("c", [0, 2], [[10, 5], [10, 0.5]])
    assert separation_along(a, c) == pytest.approx((0.5, 10.0))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1))
@example(745)
def test_separation_matches_dense_sampling(seed):
    rng = np.random.default_rng(seed)

    def rand_path(name):
        n = rng.integers(1, 6)
        t = np.sort(rng.uniform(0, 10, n))
        t[0] = 0.0
        if n > 2 and rng.random() < 0.5:
            t[2] = t[1]  # a repeated time
        xy = rng.uniform(-5, 5, (n, 2))
        if n > 2:
            xy[2] = xy[1]
        return _timed(name, t, xy)

    a, b = rand_path("a"), rand_path("b")
    dist, t = separation_along(a, b)
    ts = np.linspace(0, 10.5, 20001)

    def pos(p, tt):
        return np.stack([np.interp(tt, p.t_s, p.xy_m[:, k]) for k in range(2)], 1)

    d = np.hypot(*(pos(a, ts) - pos(b, ts)).T)
    assert dist <= d.min() + 1e-9  # never above what dense sampling finds
    # and attained: the vessels are that close at the reported time (so not too low). Dense
    # sampling alone can miss the closest point of a leg shorter than its step (seed 745: a
    # vessel crosses 1.5 m in 50 us, and the exact minimum is 0.08 m below the sampled one).
    assert np.hypot(*(pos(a, np.array([t])) - pos(b, np.array([t])))[0]) == pytest.approx(dist)


def test_check_fleet_names_both_vessels_time_and_place():
    g = _grid(np.zeros((20, 20)))
    a = _timed("leader", [0, 10], [[1, 1], [11, 1]])
    b = _timed("port", [0, 10], [[1, 3], [11, 3]])
    c = _timed("starboard", [0, 10], [[11, 1.5], [1, 1.5]])
    ok = check_fleet(g, [a, b], 1.5)
    assert ok.min_separation_m == pytest.approx(2.0) and ok.pair == ("leader", "port")
    assert ok.min_clearance_m == np.inf
    with pytest.raises(SafetyError) as info:
        check_fleet(g, [a, b, c], 1.5)
    msg = str(info.value)
    assert "'leader'" in msg and "'starboard'" in msg and "t = 5.00 s" in msg
    assert "(6.00, 1.00) m" in msg and "0.50 m apart" in msg
    assert check_fleet(g, [a], 1.5).min_separation_m is None


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.5, 1.3, 2.7]))
def test_point_clearances_are_the_zero_length_segments_clearances(seed, reach):
    from usvplan.plan.safety.checks import point_clearances_cells, segment_clearances_cells

    rng = np.random.default_rng(seed)
    occ = rng.random((12, 15)) < rng.uniform(0.05, 0.5)
    p = np.column_stack([rng.uniform(-2, 17, 200), rng.uniform(-2, 14, 200)])
    p[:60] = np.round(p[:60] * 2) / 2  # on cell edges and corners too
    assert np.array_equal(point_clearances_cells(occ, p, reach_cells=reach),
                          segment_clearances_cells(occ, p, p, reach_cells=reach))  # fmt: skip
