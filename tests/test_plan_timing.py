import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.errors import ParameterError
from usvplan.frames import cells_to_xy_m
from usvplan.plan.fleet.timing import VesselMotion, time_tracks
from usvplan.plan.moves import move_allowed
from usvplan.plan.track.prune import timing_keep_mask
from usvplan.plan.track.smooth import smooth_cells, smooth_track
from usvplan.types import Waypoint


def _motion(name, occ, cells, cell=1.0, vmax=1.2, **kw):
    cells = np.asarray(cells, dtype=np.int64)
    kept, sm = smooth_cells(occ, cell, cells, must_keep=timing_keep_mask(cells), **kw)
    return VesselMotion(name, cells, kept, sm, max_speed_mps=vmax)


def test_two_vessels_share_the_clock_and_the_fastest_leg_sets_it():
    occ = np.zeros((12, 12), bool)
    leader = [[10, 1], [9, 2], [8, 3], [7, 4], [6, 5]]  # diagonal: sqrt2 cells a tick
    follower = [[11, 1], [11, 2], [11, 3], [11, 4], [11, 5]]  # orthogonal: 1 cell a tick
    fleet = time_tracks([_motion("leader", occ, leader, 2.0), _motion("f", occ, follower, 2.0)])
    assert fleet.dt_s == pytest.approx(2.0 * math.sqrt(2) / 1.2)
    assert fleet.limiting_vessel == "leader"
    lt, ft = fleet.tracks
    assert lt.speed_mps[1:] == pytest.approx([1.2])
    assert ft.speed_mps[1:] == pytest.approx([1.2 / math.sqrt(2)])
    assert lt.t_s[-1] == pytest.approx(ft.t_s[-1]) == pytest.approx(4 * fleet.dt_s)
    # at every tick both are at their tick cell (straight legs: exact everywhere)
    for k in range(5):
        t = k * fleet.dt_s
        assert lt.position_at([t])[0] == pytest.approx(cells_to_xy_m([leader[k]], 12, 2.0)[0])
        assert ft.position_at([t])[0] == pytest.approx(cells_to_xy_m([follower[k]], 12, 2.0)[0])
    assert lt.tick_times_s == pytest.approx(np.arange(5) * fleet.dt_s)


def test_wait_holds_the_vessel_and_keeps_formation_times():
    occ = np.zeros((3, 8), bool)
    cells = [[1, 0], [1, 1], [1, 2], [1, 2], [1, 2], [1, 3], [1, 4]]
    fleet = time_tracks([_motion("v", occ, cells, vmax=1.0)])
    tr = fleet.tracks[0]
    assert fleet.dt_s == pytest.approx(1.0)
    assert tr.t_s.tolist() == pytest.approx([0, 2, 4, 6])
    assert tr.speed_mps.tolist() == pytest.approx([0, 1, 0, 1])
    assert tr.position_at([3.0])[0] == pytest.approx([2.5, 1.5])
    wps = tr.waypoints()
    assert all(isinstance(w, Waypoint) for w in wps) and wps[2].speed_mps == 0.0


def test_arc_times_are_linear_in_arc_length_and_tangent_points_on_schedule():
    occ = np.zeros((10, 10), bool)
    occ[4:9, 0:5] = True  # land inside the turn: the corner stays after pruning
    # east 5 cells then north 5 cells, one cell a tick
    cells = [[9, c] for c in range(6)] + [[r, 5] for r in range(8, 3, -1)]
    m = _motion("v", occ, cells, arc_spacing_m=0.3)
    sm = m.smoothed
    assert np.isfinite(sm.corner_radius_m[1])
    fleet = time_tracks([m])
    tr = fleet.tracks[0]
    # corner at tick 5; P is d before it on the first side, S d after it on the second
    d = sm.corner_radius_m[1]  # right angle: R = d
    arc = np.flatnonzero(np.isfinite(sm.leg_radius_m))
    p, s = arc[0] - 1, arc[-1]
    assert tr.tick[p] == pytest.approx(5 - d) and tr.tick[s] == pytest.approx(5 + d)
    span = sm.s_m[p:s + 1] - sm.s_m[p]
    assert tr.t_s[p:s + 1] - tr.t_s[p] == pytest.approx(span / span[-1] * (tr.t_s[s] - tr.t_s[p]))
    # the arc is shorter than the corner: slower than the straight legs, never faster
    assert np.all(tr.speed_mps[arc] < 1.2) and tr.speed_mps.max() == pytest.approx(1.2)
    assert tr.t_s[-1] == pytest.approx(10 * fleet.dt_s)


def test_turn_rate_limit_slows_small_arcs():
    occ = np.zeros((10, 10), bool)
    occ[4:9, 0:5] = True
    cells = [[9, c] for c in range(6)] + [[r, 5] for r in range(8, 3, -1)]
    m = _motion("v", occ, cells)
    r = m.smoothed.corner_radius_m[1]
    free = time_tracks([m])
    slow = time_tracks([m], max_turn_rate_rad_s=0.1)
    on_arc = np.isfinite(m.smoothed.leg_radius_m)
    assert slow.tracks[0].speed_mps[on_arc].max() <= 0.1 * r + 1e-12
    assert slow.dt_s > free.dt_s


def test_given_period_must_be_long_enough():
    occ = np.zeros((3, 3), bool)
    m = _motion("v", occ, [[0, 0], [0, 1], [0, 2]], cell=1.2)
    assert time_tracks([m], dt_s=2.0).dt_s == 2.0
    with pytest.raises(ParameterError, match="at least 1 s"):
        time_tracks([m], dt_s=0.5)


def test_nobody_moves():
    occ = np.zeros((3, 3), bool)
    fleet = time_tracks([_motion("v", occ, [[1, 1], [1, 1], [1, 1]])])
    assert fleet.dt_s == 1.0 and fleet.limiting_vessel is None
    assert fleet.tracks[0].t_s.tolist() == [0.0, 2.0]


def _walk(occ, rng, steps):
    free = np.argwhere(~occ)
    r, c = free[rng.integers(len(free))]
    coord = np.zeros_like(occ)
    dirs = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)]
    cells = [(r, c)]
    for _ in range(steps):
        if rng.random() < 0.2:
            cells.append((r, c))
            continue
        options = [k for k in range(8) if move_allowed(occ, coord, r, c, k, False)]
        if not options:
            cells.append((r, c))
            continue
        dr, dc = dirs[options[rng.integers(len(options))]]
        r, c = r + dr, c + dc
        cells.append((r, c))
    return np.array(cells, dtype=np.int64)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4))
def test_clock_properties(seed, vessels):
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 12)) < 0.15
    if occ.all():
        return
    cell = float(rng.choice([0.5, 1.0, 4.0]))
    motions = [
        _motion(f"v{i}", occ, _walk(occ, rng, int(rng.integers(1, 30))), cell,
                vmax=float(rng.uniform(0.5, 2.0)))
        for i in range(vessels)
    ]
    fleet = time_tracks(motions)
    for m, tr in zip(motions, fleet.tracks, strict=True):
        assert np.all(tr.speed_mps <= m.max_speed_mps * (1 + 1e-9))
        assert np.all(np.diff(tr.t_s) >= 0) and tr.t_s[0] == 0.0
        # leg speed times leg duration is the leg length
        assert np.diff(tr.t_s) * tr.speed_mps[1:] == pytest.approx(np.diff(m.smoothed.s_m))
        # at every kept waypoint not cut by an arc the vessel is at its tick cell at k dt
        centres = cells_to_xy_m(m.cells_rc[m.kept], occ.shape[0], cell)
        for i, k in enumerate(m.kept):
            if np.isnan(m.smoothed.corner_radius_m[i]):
                assert tr.position_at([k * fleet.dt_s])[0] == pytest.approx(centres[i])
    if fleet.limiting_vessel is not None:
        lim = fleet.track(fleet.limiting_vessel)
        assert lim.speed_mps.max() == pytest.approx(lim.max_speed_mps)


def test_uneven_tick_schedule():
    occ = np.zeros((3, 5), bool)
    m = _motion("v", occ, [[1, 0], [1, 1], [1, 2], [1, 3]], vmax=2.0)
    mk = np.ones(4, bool)
    kept, sm = smooth_cells(occ, 1.0, m.cells_rc, must_keep=mk)
    m = VesselMotion("v", m.cells_rc, kept, sm, max_speed_mps=2.0)
    fleet = time_tracks([m], tick_times_s=[0.0, 1.0, 3.0, 4.0, 9.0])
    tr = fleet.tracks[0]
    assert fleet.dt_s is None and fleet.limiting_vessel is None
    assert tr.t_s.tolist() == [0.0, 1.0, 3.0, 4.0]
    assert tr.speed_mps.tolist() == [0.0, 1.0, 0.5, 1.0]
    assert tr.tick_times_s.tolist() == [0.0, 1.0, 3.0, 4.0]
    with pytest.raises(ParameterError, match="'v'.*above its limit"):
        time_tracks([m], tick_times_s=[0.0, 0.25, 3.0, 4.0])
    with pytest.raises(ParameterError, match="one per tick"):
        time_tracks([m], tick_times_s=[0.0, 1.0])


def test_constant_speed_frees_the_kept_waypoints_from_their_ticks():
    # a taut vertex far from its tick: held to its tick, one leg is too fast
    occ = np.zeros((3, 9), bool)
    cells = np.array([[1, c] for c in range(9)], dtype=np.int64)
    track = smooth_track(occ, 3, 1.0, cells_to_xy_m(cells[[0, 7, 8]], 3, 1.0))
    lopsided = VesselMotion("v", cells, np.array([0, 1, 8]), track, max_speed_mps=1.0)
    ticks = np.arange(9, dtype=np.float64)
    with pytest.raises(ParameterError, match="above its limit"):
        time_tracks([lopsided], tick_times_s=ticks)
    tr = time_tracks([lopsided], tick_times_s=ticks, constant_speed=True).tracks[0]
    assert tr.t_s[0] == 0.0 and tr.t_s[-1] == 8.0
    assert np.allclose(tr.speed_mps[1:], 1.0)
    assert tr.tick.tolist() == tr.t_s.tolist()
    assert time_tracks([lopsided], constant_speed=True).dt_s == pytest.approx(1.0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([3.7, 10.0, 25.3]))
def test_large_chart_coordinates_do_not_break_the_clock(seed, cell):
    # shared sides split exactly between arcs must not leave a rounding-sized leg with no time
    from usvplan.plan.track.smooth import smooth_track

    rng = np.random.default_rng(seed)
    n, k = 483, 8
    occ = np.zeros((n, n), bool)
    cells = np.column_stack([rng.integers(0, n, k), rng.integers(0, n, k)])
    pts = cells_to_xy_m(cells, n, cell)
    sm = smooth_track(occ, n, cell, pts)
    kept = np.arange(k) * 10
    fleet = time_tracks([VesselMotion("v", np.zeros((kept[-1] + 1, 2), np.int64), kept, sm)])
    # arcs are never faster than the straight legs they join, so the period is at most what
    # the longest input leg needs (less when arcs took all of it)
    longest = np.hypot(*np.diff(pts, axis=0).T).max()
    assert 0 < fleet.dt_s <= longest / 10 / 1.2 * (1 + 1e-9)
    tr = fleet.tracks[0]
    assert tr.speed_mps.max() == pytest.approx(1.2)
    straight = np.isinf(sm.leg_radius_m[1:]) & (np.diff(sm.s_m) > 0)
    if straight.any():
        assert np.all(tr.speed_mps[1:][straight] <= 1.2 * (1 + 1e-9))
