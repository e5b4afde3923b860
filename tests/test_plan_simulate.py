import numpy as np
import pytest

from usvplan.plan.formation import formation_by_name
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.types import (
    CellPath,
    FleetMetrics,
    FleetPlan,
    FollowerSlot,
    Formation,
    Grid,
    PlaneXY,
    Track,
    Waypoint,
)


def grid_of(occ):
    occ = np.asarray(occ, dtype=bool)
    return Grid(occ, occ.astype(np.float32), np.zeros_like(occ), 1.0, None, 0.5, 0.0, None,
                "t", "")


def track(name, role, pts, times, vmax=1.2):
    pts = np.asarray(pts, dtype=float)
    wps = [Waypoint(PlaneXY(*pts[0]), times[0], 0.0)]
    for k in range(1, len(pts)):
        d = float(np.hypot(*(pts[k] - pts[k - 1])))
        wps.append(Waypoint(PlaneXY(*pts[k]), times[k], d / (times[k] - times[k - 1])))
    cells = np.array([[0, 0]] * len(pts))
    return Track(name, role, CellPath(cells), np.asarray(times, float), pts, tuple(wps),
                 0.0, 0.0, 0, 0, vmax)  # fmt: skip


METRICS = FleetMetrics(0, 0, 0, 0, None, 0, 0, 0, 0)


def plan_of(formation, tracks, sep=0.5, spacing=1.0, headings=None):
    resolved = {"min_separation_m": sep, "spacing_m": spacing}
    if headings is not None:
        resolved["heading_rad"] = headings
    return FleetPlan(formation, tuple(tracks), METRICS, (), {"resolved": resolved}, 0)


def test_straight_run_has_no_violation():
    g = grid_of(np.zeros((10, 40)))
    t = [0.0, 60.0]
    lead = track("leader", "leader", [[1.5, 5.5], [31.5, 5.5]], t)
    sim = simulate_fleet(g, plan_of(formation_by_name("single"), [lead]))
    assert sim.ok
    tr = sim.traces[0]
    assert np.allclose(tr.xy_m[-1], [31.5, 5.5], atol=0.05)
    assert tr.speed_mps.max() <= 1.2 + 1e-9
    assert sim.min_separation_m is None
    assert sim.min_clearance_m == pytest.approx(1.5, abs=0.05)  # no land: the grid's edge


def test_keeps_the_clock_and_turns_a_corner():
    g = grid_of(np.zeros((20, 20)))
    pts = [[2.5, 2.5], [10.5, 2.5], [10.5, 10.5]]
    lead = track("leader", "leader", pts, [0.0, 20.0, 40.0])
    sim = simulate_fleet(g, plan_of(formation_by_name("single"), [lead]))
    tr = sim.traces[0]
    k = int(np.searchsorted(tr.t_s, 20.0))
    assert np.hypot(*(tr.xy_m[k] - [10.5, 2.5])) < 0.6
    assert np.allclose(tr.xy_m[-1], [10.5, 10.5], atol=0.05)
    assert sim.ok


def test_grounding_names_vessel_time_and_place():
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 5] = True  # a wall at x in [5, 6]
    g = grid_of(occ)
    lead = track("boaty", "leader", [[1.5, 5.5], [8.5, 5.5]], [0.0, 20.0])
    sim = simulate_fleet(g, plan_of(formation_by_name("single"), [lead]))
    assert not sim.ok
    msg = sim.violations[0]
    assert "'boaty' runs aground" in msg and "obstacle cell (row" in msg and "col 5" in msg
    assert " s at (" in msg
    assert sim.min_clearance_m == 0.0


def test_separation_breach_names_both_vessels():
    g = grid_of(np.zeros((10, 20)))
    a = track("a", "leader", [[1.5, 5.0], [17.5, 5.0]], [0.0, 20.0])
    b = track("b", "follower", [[17.5, 5.3], [1.5, 5.3]], [0.0, 20.0])
    f = Formation("pair", (FollowerSlot("b", 0.0, 1.0),))
    sim = simulate_fleet(g, plan_of(f, [a, b], sep=0.5))
    assert not sim.ok
    assert "'a' and 'b' come" in sim.violations[0]
    assert "closer than the minimum separation 0.5 m" in sim.violations[0]
    assert sim.min_separation_m < 0.5


def test_formation_error_zero_in_perfect_formation():
    g = grid_of(np.zeros((20, 40)))
    f = formation_by_name("column")  # followers straight behind, l_d 1 and 2
    t = [0.0, 40.0]
    lead = track("leader", "leader", [[5.5, 10.5], [30.5, 10.5]], t)
    f1 = track("follower1", "follower", [[4.5, 10.5], [29.5, 10.5]], t)
    f2 = track("follower2", "follower", [[3.5, 10.5], [28.5, 10.5]], t)
    plan = plan_of(f, [lead, f1, f2], sep=0.5, spacing=1.0, headings=[0.0, 0.0])
    sim = simulate_fleet(g, plan)
    assert sim.ok
    assert sim.formation_error_m.max() < 0.05
    assert sim.min_separation_m == pytest.approx(1.0, abs=0.05)
    assert sim.t_s.shape == sim.formation_error_m.shape == sim.separation_m.shape
