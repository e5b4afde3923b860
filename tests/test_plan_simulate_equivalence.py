"""The simulation kernel against the stepping loop it replaced (tests/sim_reference.py).

Same traces (to 1e-9 m, rad, m/s), same verdicts (groundings, first breach,
minima) on small plans: hand-made ones that run aground, breach the separation,
wait, and turn sharp corners; random ones over random obstacles; and a real
fleet plan of the colony.
"""

from __future__ import annotations

import numpy as np
import pytest
from sim_reference import reference_simulate
from test_plan_simulate import grid_of, plan_of, track

from usvplan.chart.bundled import bundled_map_path
from usvplan.chart.ingest import ingest_chart
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety import simulate
from usvplan.types import FollowerSlot, Formation, SimulationResult


def both(grid, plan, monkeypatch, **kw) -> tuple[SimulationResult, SimulationResult]:
    new = simulate.simulate_fleet(grid, plan, **kw)
    with monkeypatch.context() as m:
        m.setattr(simulate, "_simulate", reference_simulate)  # on the whole chart, as it was
        m.setattr(simulate, "land_window", lambda grid, *_: (0, grid.rows, 0, grid.cols))
        old = simulate.simulate_fleet(grid, plan, **kw)
    return new, old


def assert_same(new: SimulationResult, old: SimulationResult) -> None:
    assert new.violations == old.violations
    assert new.min_separation_m == old.min_separation_m
    assert new.min_clearance_m == old.min_clearance_m
    np.testing.assert_array_equal(new.t_s, old.t_s)
    np.testing.assert_allclose(new.separation_m, old.separation_m, rtol=0, atol=1e-9)
    np.testing.assert_allclose(new.formation_error_m, old.formation_error_m, rtol=0, atol=1e-9)
    for a, b in zip(new.traces, old.traces, strict=True):
        assert a.name == b.name
        np.testing.assert_allclose(a.xy_m, b.xy_m, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.heading_rad, b.heading_rad, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.speed_mps, b.speed_mps, rtol=0, atol=1e-9)


def pair_formation() -> Formation:
    return Formation("pair", (FollowerSlot("b", 0.0, 1.0),))


def test_grounding_breach_and_waits_match(monkeypatch):
    occ = np.zeros((12, 30), dtype=bool)
    occ[:, 14] = True  # a wall the leader sails into
    occ[2:5, 3:6] = True  # land near the start: clearance matters
    g = grid_of(occ)
    # a wait (zero-length leg), a sharp turn, then into the wall
    lead = track("a", "leader", [[1.5, 6.0], [8.5, 6.0], [8.5, 6.0], [8.5, 10.0], [20.0, 10.0]],
                 [0.0, 10.0, 14.0, 20.0, 35.0])  # fmt: skip
    other = track("b", "follower", [[8.5, 1.0], [8.5, 11.0], [2.0, 11.0]], [0.0, 24.0, 34.0])
    new, old = both(g, plan_of(pair_formation(), [lead, other], sep=0.8), monkeypatch)
    assert any("runs aground" in v for v in new.violations)
    assert any("come" in v for v in new.violations)
    assert_same(new, old)


def test_every_step_recorded_matches(monkeypatch):
    g = grid_of(np.zeros((20, 20)))
    pts = [[2.5, 2.5], [10.5, 2.5], [10.5, 10.5], [3.5, 15.5]]
    lead = track("leader", "leader", pts, [0.0, 10.0, 20.0, 30.0])
    new, old = both(g, plan_of(formation_by_name("single"), [lead]), monkeypatch,
                    max_samples=10**6)  # fmt: skip
    assert len(new.t_s) > 5000  # every 0.01 s step
    assert_same(new, old)


@pytest.mark.parametrize("seed", range(6))
def test_random_fleets_over_random_land_match(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    rows, cols = 16, 24
    occ = rng.random((rows, cols)) < 0.08
    g = grid_of(occ)
    tracks = []
    for k, name in enumerate(("leader", "f1", "f2")):
        n = int(rng.integers(2, 7))
        pts = np.column_stack([rng.uniform(0.5, cols - 0.5, n), rng.uniform(0.5, rows - 0.5, n)])
        times = np.concatenate([[0.0], np.cumsum(rng.uniform(2.0, 12.0, n - 1))])
        if n > 2:  # a wait: a repeated point
            pts[2] = pts[1]
        tracks.append(track(name, "leader" if k == 0 else "follower", pts, list(times),
                            vmax=float(rng.uniform(0.6, 1.2))))  # fmt: skip
    plan = plan_of(formation_by_name("triangle"), tracks, sep=float(rng.uniform(0.3, 2.0)),
                   headings=None)  # fmt: skip
    new, old = both(g, plan, monkeypatch, max_samples=int(rng.integers(50, 3000)))
    assert_same(new, old)


def test_a_colony_fleet_plan_matches(monkeypatch):
    grid = ingest_chart(bundled_map_path("paper_20x20")).grid
    formation = formation_by_name("triangle")
    plan = plan_fleet(grid, formation, grid.default_start, grid.default_goal,
                      aco=AcoParams(ants=10, iterations=5), fleet=FleetParams(),
                      rng=np.random.default_rng(3))  # fmt: skip
    new, old = both(grid, plan, monkeypatch)
    assert new.ok
    assert_same(new, old)
