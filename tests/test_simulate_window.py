"""The fleet simulation maps the nearest land round the vessels' reach, not the chart (issue 23).

A run on the window must give the whole chart's results to the bit: its nearest land
where it holds (:func:`usvplan.plan.safety.land_window.nearest_holds`, against scipy's
transform of the whole chart, ties included), every result of the test cases with windows
cut down to a few cells, and a rerun on the whole chart when a vessel's nearest land lies
beyond the window.
"""

from __future__ import annotations

import numpy as np
import pytest
from export_fixtures import CELL_M, make_grid, make_track
from test_corridor import _reach
from test_plan_simulate import grid_of, plan_of, track

from usvplan.plan.formation import formation_by_name
from usvplan.plan.safety import land_window as lw
from usvplan.plan.safety import simulate
from usvplan.plan.safety.simulate import SimulationWork, simulate_fleet
from usvplan.types import SimulationResult


def _whole(grid, plan, monkeypatch, **kw) -> SimulationResult:
    with monkeypatch.context() as m:
        m.setattr(simulate, "land_window", lambda grid, *_: (0, grid.rows, 0, grid.cols))
        return simulate_fleet(grid, plan, **kw)


def assert_identical(a: SimulationResult, b: SimulationResult) -> None:
    assert a.violations == b.violations
    assert a.min_separation_m == b.min_separation_m
    assert a.min_clearance_m == b.min_clearance_m
    for x, y in ((a.t_s, b.t_s), (a.separation_m, b.separation_m),
                 (a.formation_error_m, b.formation_error_m)):  # fmt: skip
        np.testing.assert_array_equal(x, y)
    for p, q in zip(a.traces, b.traces, strict=True):
        assert p.name == q.name
        for x, y in ((p.xy_m, q.xy_m), (p.heading_rad, q.heading_rad), (p.speed_mps, q.speed_mps)):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("seed", range(8))
def test_window_nearest_land_is_the_whole_charts_where_it_holds(seed):
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(20, 60)), int(rng.integers(20, 60))
    if seed % 2:  # a lattice of rocks: nearest land ties everywhere
        land = np.zeros((rows, cols), dtype=bool)
        land[:: int(rng.integers(2, 7)), :: int(rng.integers(2, 7))] = True
    else:
        land = rng.random((rows, cols)) < rng.uniform(0.005, 0.1)
        land[0, 0] = True
    whole = lw.nearest_land(land, 0, 0)
    lists = lw.land_candidates(whole, 0.7, 0, 0, rows, cols)
    held = 0
    for _ in range(20):
        r0, c0 = int(rng.integers(0, rows - 2)), int(rng.integers(0, cols - 2))
        r1, c1 = int(rng.integers(r0 + 2, rows + 1)), int(rng.integers(c0 + 2, cols + 1))
        part = land[r0:r1, c0:c1]
        if not part.any():
            continue
        near = lw.nearest_land(part, r0, c0)
        for r in range(r1 - r0):
            for c in range(c1 - c0):
                lr, lc = near[r, c]
                if lw.nearest_holds(r0 + r, c0 + c, lr, lc, r0, c0, r1 - r0, c1 - c0,
                                           rows, cols):  # fmt: skip
                    held += 1
                    assert (lr, lc) == tuple(whole[r0 + r, c0 + c])
        # a cell's land candidates where they are marked exact: the whole chart's
        part_lists = lw.land_candidates(near, 0.7, r0, c0, rows, cols)
        exact = part_lists[1] >= 0
        for mine, chart in zip(part_lists, lists, strict=True):
            np.testing.assert_array_equal(mine[exact], chart[r0:r1, c0:c1][exact])
    assert held > 0


def _random_plan(seed: int):
    rng = np.random.default_rng(seed)
    rows, cols = 16, 24
    occ = rng.random((rows, cols)) < 0.08
    tracks = []
    for k, name in enumerate(("leader", "f1", "f2")):
        n = int(rng.integers(2, 7))
        pts = np.column_stack([rng.uniform(0.5, cols - 0.5, n), rng.uniform(0.5, rows - 0.5, n)])
        times = np.concatenate([[0.0], np.cumsum(rng.uniform(2.0, 12.0, n - 1))])
        tracks.append(track(name, "leader" if k == 0 else "follower", pts, list(times),
                            vmax=float(rng.uniform(0.6, 1.2))))  # fmt: skip
    return grid_of(occ), plan_of(formation_by_name("triangle"), tracks, sep=0.5)


def _corner_plan(rows: int = 30, cols: int = 40):
    occ = np.zeros((rows, cols), dtype=bool)
    occ[rows - 18:rows - 15, 18:22] = True  # a rock by the turn
    occ[:, 0] = True
    occ[rows - 1, :] = rows > 30  # a south shore on the larger chart
    pts = [[2.5, 20.5], [15.5, 20.5], [15.5, 5.5], [35.5, 5.5]]
    lead = track("leader", "leader", pts, [0.0, 14.0, 30.0, 52.0])
    return grid_of(occ), plan_of(formation_by_name("single"), [lead])


@pytest.mark.parametrize("pad", [1, 3, 8])
@pytest.mark.parametrize("case", ["corner", *range(6)])
def test_small_windows_give_the_whole_charts_results(monkeypatch, case, pad):
    grid, plan = _corner_plan() if case == "corner" else _random_plan(int(case))
    monkeypatch.setattr(lw, "LAND_PAD_CELLS", pad)
    monkeypatch.setattr(lw, "TRACK_CELLS", 1)
    work = SimulationWork()
    assert_identical(simulate_fleet(grid, plan, work=work), _whole(grid, plan, monkeypatch))
    assert work.land_cells < 2 * grid.rows * grid.cols  # a window, then maybe the chart


def test_small_windows_are_used_without_a_rerun(monkeypatch):
    grid, plan = _corner_plan(60, 90)
    monkeypatch.setattr(lw, "LAND_PAD_CELLS", 8)
    work = SimulationWork()
    assert_identical(simulate_fleet(grid, plan, work=work), _whole(grid, plan, monkeypatch))
    assert work.fallbacks == 0 and 0 < work.land_cells < grid.rows * grid.cols


@pytest.mark.parametrize("rock", [False, True])
def test_land_beyond_the_window_falls_back_to_the_whole_chart(monkeypatch, rock):
    occ = np.zeros((80, 80), dtype=bool)
    occ[0, :] = True  # far north of a lake crossed in its south
    occ[66:68, 12:14] = rock  # land by the start, in the window: the run stops further east
    grid = grid_of(occ)
    lead = track("leader", "leader", [[10.5, 10.5], [60.5, 12.5]], [0.0, 50.0])
    plan = plan_of(formation_by_name("single"), [lead])
    work = SimulationWork()
    sim = simulate_fleet(grid, plan, work=work)
    assert work.fallbacks == 1
    assert work.land_cells > grid.rows * grid.cols * rock  # the window's, then the chart's
    assert_identical(sim, _whole(grid, plan, monkeypatch))
    if not rock:
        assert sim.min_clearance_m == pytest.approx(80 - 1 - 12.5, abs=0.1)


def _reach_run(pad: int) -> tuple[SimulationResult, SimulationWork, object, object]:
    grid = make_grid(occupancy=_reach(pad))
    cells = np.array([[14, 4], [14, 85], [45, 85], [45, 100], [43, 118], [45, 150]]) + pad
    xy = [((c + 0.5) * CELL_M, (grid.rows - r - 0.5) * CELL_M) for r, c in cells]
    plan = plan_of(formation_by_name("single"), [make_track(grid, "leader", "leader", xy, 1.0)])
    work = SimulationWork()
    return simulate_fleet(grid, plan, work=work), work, grid, plan


def test_the_same_reach_maps_the_same_land_cells_on_a_larger_chart(monkeypatch):
    small, small_work, small_grid, _ = _reach_run(60)
    big, big_work, big_grid, big_plan = _reach_run(200)
    assert big_grid.rows * big_grid.cols > 4 * small_grid.rows * small_grid.cols
    assert small_work.fallbacks == big_work.fallbacks == 0
    assert big_work.land_cells == small_work.land_cells
    assert big_work.land_cells < small_grid.rows * small_grid.cols
    assert big.violations == small.violations == ()
    # (the charts' frames differ, so the traces only to the last digits)
    assert big.min_clearance_m == pytest.approx(small.min_clearance_m, abs=1e-6)
    assert_identical(big, _whole(big_grid, big_plan, monkeypatch))
