"""No planned leg of any vessel is faster than its top speed (the fleet's clock, end to end).

The reproducer of the bug: on the bundled Yangtze chart the fleet's own timing
put arc vertices at times linear in the pruned polyline's parameter, so an arc
spanning a slow leg and a fast one asked up to 1.3x the top speed (1.8 m/s of
1.2 m/s with the full colony). These cases showed it with the small colony.
"""

import math
from functools import partial

import numpy as np
import pytest

import usvplan.plan.fleet.grid_fleet as fleet_mod
from usvplan.chart.bundled import YANGTZE_WUHAN_CHART, bundled_chart_grid, bundled_map_path
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import SafetyError
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.fleet.timing import TimedTrack, VesselMotion, check_leg_speeds, time_tracks
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.track.smooth import smooth_track
from usvplan.types import Cell

# these tests hold the paper's grid followers on the tick clock to their rules
PaperFleet = partial(FleetParams, followers="paper")

FAST = AcoParams(ants=20, iterations=10)


@pytest.fixture(scope="module")
def yangtze():
    return bundled_chart_grid(YANGTZE_WUHAN_CHART)


def _leg_speeds(track):
    """Distance over time between consecutive waypoints, as the mission check derives it."""
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in track.waypoints])
    t = np.array([w.t_s for w in track.waypoints])
    length = np.hypot(*np.diff(xy, axis=0).T)
    dt = np.diff(t)
    assert np.all(dt >= 0)
    assert not np.any((length > 1e-9) & (dt <= 0)), f"{track.name}: a leg with no time"
    return np.where(length > 1e-9, length / np.where(dt > 0, dt, 1.0), 0.0)


def _assert_within_top_speed(plan):
    cruise = plan.parameters["resolved"]["cruise_speed_mps"]
    for tr in plan.tracks:
        speeds = _leg_speeds(tr)
        assert speeds.max() <= tr.max_speed_mps + 1e-9, (tr.name, speeds.max())
        written = np.array([w.speed_mps for w in tr.waypoints])
        assert written.max() <= tr.max_speed_mps + 1e-9
        assert written[1:] == pytest.approx(speeds, rel=1e-9, abs=1e-12)
        if tr.role == "leader":  # the leader never runs faster than the cruise speed
            assert speeds.max() <= cruise * (1 + 1e-9), (tr.name, speeds.max(), cruise)


@pytest.mark.parametrize(
    ("name", "spacing", "seed"),
    [
        ("triangle", 2, 0),  # 1.32x the top speed before the fix
        ("triangle", 1, 1),  # 1.31x before the fix
        ("triangle", 3, 1),
        ("diamond", 2, 0),
        ("vee", 3, 1),
        ("line", 1, 0),
    ],
)
def test_yangtze_fleet_legs_within_top_speed(yangtze, name, spacing, seed):
    plan = plan_fleet(
        yangtze, formation_by_name(name), Cell(36, 1), Cell(152, 150), aco=FAST,
        fleet=PaperFleet(spacing_cells=spacing), rng=np.random.default_rng(seed),
    )  # fmt: skip
    _assert_within_top_speed(plan)


@pytest.mark.parametrize("chart", ["formation_2_obstacle", "formation_4_narrow"])
@pytest.mark.parametrize("name", ["triangle", "diamond"])
def test_bundled_formation_maps_legs_within_top_speed(chart, name):
    grid = ingest_chart(bundled_map_path(chart)).grid
    plan = plan_fleet(grid, formation_by_name(name), grid.default_start, grid.default_goal,
                      aco=FAST, fleet=PaperFleet(spacing_cells=2), rng=0)  # fmt: skip
    _assert_within_top_speed(plan)


def test_final_gate_refuses_a_too_fast_plan(yangtze, monkeypatch):
    real = fleet_mod._timed_tracks

    def rushed(*args, **kwargs):
        tracks, *rest = real(*args, **kwargs)
        fast = [
            TimedTrack(tr.name, tr.xy_m, tr.t_s / 3.0, tr.speed_mps * 3.0, tr.tick,
                       tr.tick_times_s / 3.0, tr.max_speed_mps)  # fmt: skip
            for tr in tracks
        ]
        return (fast, *rest)

    monkeypatch.setattr(fleet_mod, "_timed_tracks", rushed)
    with pytest.raises(SafetyError, match=r"vessel 'leader': leg \d+ .* more than its top speed"):
        plan_fleet(yangtze, formation_by_name("triangle"), Cell(36, 1), Cell(152, 150),
                   aco=FAST, fleet=PaperFleet(spacing_cells=2), rng=0)  # fmt: skip


def test_check_leg_speeds():
    ok = TimedTrack("a", [[0, 0], [3, 4], [3, 4]], [0, 5, 9], [0, 1, 0], [0, 1, 2], [0, 5, 9], 1.0)
    assert check_leg_speeds([ok]) == pytest.approx(1.0)
    fast = TimedTrack("b", [[0, 0], [3, 4]], [0, 4], [0, 1.25], [0, 1], [0, 4], 1.2)
    with pytest.raises(SafetyError, match=r"'b': leg 1 .* 1\.250 m/s, more than its top speed"):
        check_leg_speeds([ok, fast])
    jump = TimedTrack("c", [[0, 0], [1, 0]], [0, 0], [0, 0], [0, 0], [0, 0], 1.2)
    with pytest.raises(SafetyError, match="'c': leg 1"):
        check_leg_speeds([jump])


def test_uneven_ticks_keep_legs_and_arcs_at_constant_speed():
    # a corner between a slow leg (8 cells in 16 s over ticks of 1 s, then 3 s) and a
    # fast one (4 cells in 2 s): the tangent point on the slow leg is reached at the
    # leg's mean speed (not at a time linear in the fractional tick, which needs up to
    # 1 m/s there), and the arc is flown at one speed (its vertices do not inherit the
    # fast leg's rate)
    occ = np.zeros((10, 10), dtype=bool)
    pts = [[0.5, 5.5], [8.5, 5.5], [8.5, 9.5]]
    sm = smooth_track(occ, 10, 1.0, pts, arc_spacing_m=0.2)
    assert sm.arcs == 1 and not sm.arc_interior[1]
    cells = np.array([[4, c] for c in range(9)] + [[r, 8] for r in range(3, -1, -1)])
    m = VesselMotion("v", cells, np.array([0, 8, 12]), sm, max_speed_mps=2.0)
    schedule = np.concatenate([[0.0], np.cumsum([1.0] * 4 + [3.0] * 4 + [0.5] * 4)])
    tr = time_tracks([m], tick_times_s=schedule).tracks[0]
    assert tr.speed_mps[1] == pytest.approx(0.5)  # start to the first tangent point
    arc = np.flatnonzero(sm.arc_interior)
    v_arc = tr.speed_mps[arc[0] : arc[-1] + 2]
    assert v_arc == pytest.approx(np.full(v_arc.shape, v_arc[0]), rel=1e-6)
    assert 0.5 < v_arc[0] < 2.0
    assert check_leg_speeds([tr]) <= 1.0 + 1e-9
    assert math.isclose(tr.t_s[-1], 18.0)


@pytest.mark.parametrize(("name", "seed"), [("triangle", 0), ("vee", 1), ("line", 0)])
def test_spacing_one_is_smoothed_not_raw_and_keeps_the_rules(yangtze, name, seed):
    # the whole-fleet level used to fall back to the raw tick motion here (length == raw);
    # now only the ticks where a rule would break are flown raw
    plan = plan_fleet(
        yangtze, formation_by_name(name), Cell(36, 1), Cell(152, 150), aco=FAST,
        fleet=PaperFleet(spacing_cells=1), rng=np.random.default_rng(seed),
    )  # fmt: skip
    _assert_within_top_speed(plan)
    share = plan.parameters["resolved"]["raw_tick_share"]
    for tr in plan.tracks:
        assert tr.length_m < tr.length_raw_m - 1.0, tr.name
        assert 0.0 <= share[tr.name] < 1.0
    sep = plan.parameters["resolved"]["min_separation_m"]
    assert plan.metrics.min_separation_m >= sep
    assert plan.metrics.min_clearance_m > 0.0


@pytest.mark.parametrize(("name", "spacing", "seed"), [("triangle", 3, 0), ("diamond", 1, 0),
                                                       ("triangle", 2, 2)])  # fmt: skip
def test_smoothing_keeps_the_formation_about_as_well_as_the_tick_motion(yangtze, name, spacing,
                                                                        seed):  # fmt: skip
    # levels 0-1 average catch-up steps over long legs: shorter by < 1 %, but up to 61 % of
    # the ticks out of formation where the tick motion had 5 % (50 ants); they are refused
    kw = dict(aco=AcoParams(ants=50, iterations=25), rng=np.random.default_rng(seed))
    cells = (Cell(36, 1), Cell(152, 150))
    smooth = plan_fleet(yangtze, formation_by_name(name), *cells,
                        fleet=PaperFleet(spacing_cells=spacing), **kw)  # fmt: skip
    kw["rng"] = np.random.default_rng(seed)
    raw = plan_fleet(yangtze, formation_by_name(name), *cells,
                     fleet=PaperFleet(spacing_cells=spacing, smooth=False), **kw)  # fmt: skip
    assert [tr.cells.cells_rc.tolist() for tr in smooth.tracks] == [
        tr.cells.cells_rc.tolist() for tr in raw.tracks
    ]
    assert smooth.metrics.out_of_formation_share <= (
        raw.metrics.out_of_formation_share + fleet_mod.FORMATION_SLACK + 1e-12
    )
    assert sum(tr.length_m for tr in smooth.tracks) < sum(tr.length_m for tr in raw.tracks)
