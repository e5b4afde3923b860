import math

import numpy as np
import pytest

from usvplan.chart.bundled import bundled_map_path
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import ParameterError, PlanningError
from usvplan.plan.fleet.orchestrate import plan_fleet, validate_endpoints
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.checks import check_fleet
from usvplan.types import Cell, Grid

FAST = AcoParams(ants=20, iterations=10)


def text_grid(rows):
    occ = np.array([[ch == "@" for ch in row] for row in rows], dtype=bool)
    coord = np.zeros_like(occ)
    return Grid(occ, occ.astype(np.float32), coord, 1.0, None, 0.5, 0.0, None, "t.txt", "")


@pytest.fixture(scope="module")
def narrow():
    return ingest_chart(bundled_map_path("formation_4_narrow")).grid


class Timed:
    def __init__(self, tr):
        self.name = tr.name
        self.t_s = np.array([w.t_s for w in tr.waypoints])
        self.xy_m = np.array([[w.xy.x_m, w.xy.y_m] for w in tr.waypoints])


def test_validation_before_the_colony():
    g = text_grid(["....", ".@@.", "@@@@", "...."])
    calls = []
    kw = dict(aco=FAST, fleet=FleetParams(), rng=0, on_iteration=calls.append)
    with pytest.raises(PlanningError, match=r"outside the 4x4 grid"):
        plan_fleet(g, formation_by_name("single"), Cell(0, 9), Cell(0, 3), **kw)
    with pytest.raises(PlanningError, match=r"start cell \(1, 1\) is on land.*nearest water cell"):
        plan_fleet(g, formation_by_name("single"), Cell(1, 1), Cell(0, 3), **kw)
    with pytest.raises(PlanningError, match="different water regions"):
        plan_fleet(g, formation_by_name("single"), Cell(0, 0), Cell(3, 0), **kw)
    assert calls == []


def test_nearest_water_named():
    g = text_grid(["@@@.", "@@@.", "@@@.", "...."])
    with pytest.raises(PlanningError, match=r"nearest water cell is \(0, 3\)"):
        validate_endpoints(g, Cell(0, 2), Cell(3, 3))


def test_single_vessel(narrow):
    plan = plan_fleet(narrow, formation_by_name("single"), narrow.default_start,
                      narrow.default_goal, aco=FAST, fleet=FleetParams(), rng=1)
    assert len(plan.tracks) == 1 and plan.tracks[0].role == "leader"
    assert plan.metrics.min_separation_m is None
    lead = plan.tracks[0]
    assert lead.cells.start == narrow.default_start and lead.cells.end == narrow.default_goal
    assert lead.length_m <= lead.length_raw_m + 1e-9
    assert lead.waypoints[-1].t_s == pytest.approx(lead.times_s[-1])
    assert plan.parameters["aco"]["heuristic"] == "geodesic"  # "auto" for one vessel


@pytest.mark.parametrize("seed", [0, 1])
def test_a_lone_vessels_track_is_taut_yet_keeps_the_clearance(seed):
    from usvplan.bench.baselines import theta_star
    from usvplan.plan.safety.checks import min_clearance_m

    grid = ingest_chart(bundled_map_path("paper_20x20")).grid
    fleet = FleetParams()
    plan = plan_fleet(grid, formation_by_name("single"), grid.default_start, grid.default_goal,
                      aco=AcoParams(), fleet=fleet, rng=seed)  # fmt: skip
    (lead,) = plan.tracks
    theta = theta_star(grid.occupancy, grid.default_start, grid.default_goal)
    assert lead.length_m <= theta.length_cells * grid.cell_size_m
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in lead.waypoints])
    assert min_clearance_m(grid, xy) >= fleet.track_clearance_cells * grid.cell_size_m
    assert plan.parameters["resolved"]["leader_route"] == "taut"  # no stretch stepped back
    speeds = [w.speed_mps for w in lead.waypoints[1:]]
    planned = fleet.speed_margin * lead.max_speed_mps
    assert max(speeds) <= planned * (1 + 1e-9)
    # the planned speed (no formation to keep), eased only where an arc would need more than
    # the planned share of the top turn rate (paper 6.5)
    assert max(speeds) == pytest.approx(planned, rel=1e-9)


def test_triangle_keeps_the_rules(narrow):
    fleet = FleetParams()
    plan = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                      narrow.default_goal, aco=FAST, fleet=fleet, rng=3)
    assert [t.name for t in plan.tracks] == ["leader", "follower1", "follower2"]
    times = plan.tracks[0].times_s
    for tr in plan.tracks:
        assert np.array_equal(tr.times_s, times)  # one clock
        speeds = [w.speed_mps for w in tr.waypoints]
        assert max(speeds) <= tr.max_speed_mps + 1e-9
        ts = [w.t_s for w in tr.waypoints]
        assert ts == sorted(ts)
    sep = plan.parameters["resolved"]["min_separation_m"]
    assert sep == pytest.approx(0.5)
    assert plan.parameters["aco"]["heuristic"] == "index"  # "auto" for a fleet
    safety = check_fleet(narrow, [Timed(t) for t in plan.tracks], sep)
    assert safety.min_separation_m >= sep
    assert plan.metrics.min_separation_m == pytest.approx(safety.min_separation_m)
    assert plan.metrics.formation_error_max_m >= plan.metrics.formation_error_mean_m >= 0
    assert 0 <= plan.metrics.out_of_formation_share <= 1
    # the paper's grid followers start behind the leader on both sides (paper 6.2)
    plan = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                      narrow.default_goal, aco=FAST, fleet=FleetParams(followers="paper"), rng=3)
    assert plan.tracks[1].cells.start == Cell(18, 0)
    assert plan.tracks[2].cells.start == Cell(19, 1)
    assert plan.tracks[1].cells.end == Cell(0, 18)
    assert plan.tracks[2].cells.end == Cell(1, 19)


def test_deterministic(narrow):
    a = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                   narrow.default_goal, aco=FAST, fleet=FleetParams(), rng=np.random.default_rng(7))
    b = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                   narrow.default_goal, aco=FAST, fleet=FleetParams(), rng=np.random.default_rng(7))
    for ta, tb in zip(a.tracks, b.tracks, strict=True):
        assert np.array_equal(ta.cells.cells_rc, tb.cells.cells_rc)
        assert np.array_equal(ta.track_xy_m, tb.track_xy_m)
    assert a.seed == 7


def test_follower_feedback_changes_the_colony(narrow):
    seen = {}
    for fb in (True, False):
        recs = []
        plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                   narrow.default_goal, aco=FAST, fleet=FleetParams(follower_feedback=fb),
                   rng=5, on_iteration=recs.append)  # fmt: skip
        seen[fb] = [r.mean_index for r in recs]
    assert seen[True] != seen[False]  # Q / F_k went into the pheromone


def test_interrupt_keeps_best_so_far(narrow):
    def stop(rec):
        if rec.iteration == 3:
            raise KeyboardInterrupt

    plan = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                      narrow.default_goal, aco=FAST, fleet=FleetParams(), rng=2, on_iteration=stop)
    assert plan.interrupted
    assert plan.metrics.iterations == 3 < FAST.iterations
    assert plan.tracks[0].cells.end == narrow.default_goal


def test_chart_frame_uses_fixed_offsets(narrow):
    plan = plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                      narrow.default_goal, aco=FAST, fleet=FleetParams(frame="chart"), rng=4)
    heads = plan.parameters["resolved"]["heading_rad"]
    assert np.allclose(heads, math.pi / 4)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        (dict(spacing_m=-1.0), "spacing_m"),
        (dict(catch_up_ratio=0.5), "catch_up_ratio"),
        (dict(frame="polar"), "frame"),
        (dict(lam=1.5), "lam"),
        (dict(heading_window=0), "heading_window"),
    ],
)
def test_bad_fleet_params(kw, needle):
    with pytest.raises(ParameterError, match=needle):
        FleetParams(**kw)


def test_separation_not_below_spacing(narrow):
    with pytest.raises(ParameterError, match="min_separation_m"):
        plan_fleet(narrow, formation_by_name("triangle"), narrow.default_start,
                   narrow.default_goal, aco=FAST, fleet=FleetParams(min_separation_m=1.0), rng=0)


def test_formation_too_wide_for_a_closed_pond():
    g = text_grid(["@@@@@@@", "@.....@", "@@@@@@@"])
    with pytest.raises(PlanningError, match="triangle"):
        plan_fleet(g, formation_by_name("triangle"), Cell(1, 1), Cell(1, 5), aco=FAST,
                   fleet=FleetParams(), rng=0)


def random_case(case):
    from scipy import ndimage

    from usvplan.plan.formation import BUNDLED_FORMATIONS

    rng = np.random.default_rng(case)
    n = int(rng.integers(15, 45))
    occ = rng.random((n, n)) < 0.06
    if rng.random() < 0.5:
        occ = ndimage.binary_dilation(occ)
    coord = ndimage.binary_dilation(occ, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]]) & ~occ
    cell = float(rng.choice([1.0, 5.0, 20.0]))
    g = Grid(occ, occ.astype(np.float32), coord, cell, None, 0.5, 0.0, None, f"r{case}", "")
    free = np.argwhere(~occ)
    s = Cell(*map(int, free[rng.integers(len(free))]))
    e = Cell(*map(int, free[rng.integers(len(free))]))
    form = formation_by_name(str(rng.choice(BUNDLED_FORMATIONS)))
    fleet = FleetParams(frame=str(rng.choice(["heading", "chart"])),
                        spacing_cells=float(rng.choice([1.0, 1.5, 2.0])))  # fmt: skip
    return g, form, s, e, fleet


# 64, 96 and 196 deadlocked before the followers learned to make way and to settle
@pytest.mark.parametrize("case", [3, 11, 27, 40, 64, 96, 133, 196])
def test_random_charts_plan_and_fly_safely(case):
    from usvplan.plan.safety.simulate import simulate_fleet

    g, form, s, e, fleet = random_case(case)
    try:
        plan = plan_fleet(g, form, s, e, aco=FAST, fleet=fleet, rng=case)
    except PlanningError as exc:
        assert "different water regions" in str(exc)
        return
    sim = simulate_fleet(g, plan)
    assert sim.ok, sim.violations
    assert [t.cells.end for t in plan.tracks][0] == e


def test_start_equals_goal():
    g = text_grid(["....", "....", "...."])
    with pytest.raises(PlanningError, match="same cell"):
        validate_endpoints(g, Cell(1, 1), Cell(1, 1))
