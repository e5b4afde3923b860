"""Track followers on a schedule at top speed (issue 11): what a crew relies on."""

import hashlib
import json

import numpy as np
import pytest

from usvplan.bench.baselines import theta_star
from usvplan.chart.grid import coordination_cells
from usvplan.export.summary import summary_document
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.fleet.schedule import schedule_stations
from usvplan.plan.fleet.timing import check_leg_speeds
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.checks import min_clearance_m, position_at, separation_along
from usvplan.plan.track.leader_route import obstacle_grid
from usvplan.types import Cell, FollowerSlot, Formation, Grid

FAST = AcoParams(ants=20, iterations=15)
CELL_M = 10.0


def _grid(water: np.ndarray, start: Cell, goal: Cell) -> Grid:
    occ = ~water
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), CELL_M, None, 0.5, 0.0,
                None, "test", sha, start, goal)  # fmt: skip


@pytest.fixture(scope="module")
def reach() -> Grid:
    """A straight reach, 15 cells wide and 60 long."""
    water = np.zeros((21, 64), dtype=bool)
    water[3:18, 2:62] = True
    return _grid(water, Cell(10, 3), Cell(10, 60))


@pytest.fixture(scope="module")
def narrows() -> Grid:
    """A wide channel with a narrows one cell wide in its middle (x 400-500 m)."""
    water = np.zeros((25, 90), dtype=bool)
    water[4:21, 2:88] = True
    water[4:12, 40:50] = False
    water[13:21, 40:50] = False
    return _grid(water, Cell(12, 4), Cell(12, 85))


@pytest.fixture(scope="module")
def bend() -> Grid:
    """An L-shaped channel, 13 cells wide: east, then a right-angle turn north."""
    water = np.zeros((70, 70), dtype=bool)
    water[50:63, 2:63] = True
    water[2:63, 50:63] = True
    return _grid(water, Cell(56, 4), Cell(4, 56))


def _plan(grid, fleet=None, formation="triangle", seed=1, aco=FAST):
    form = formation if isinstance(formation, Formation) else formation_by_name(formation)
    fleet = fleet or FleetParams(spacing_m=20.0)
    return plan_fleet(grid, form, grid.default_start, grid.default_goal, aco=aco, fleet=fleet,
                      rng=seed)  # fmt: skip


def _arrival(plan) -> float:
    return max(t.waypoints[-1].t_s for t in plan.tracks)


def _timed(track):
    t = np.array([w.t_s for w in track.waypoints])
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in track.waypoints])
    return t, xy


def _route_s(grid, speed_mps) -> float:
    route = theta_star(grid.occupancy, grid.default_start, grid.default_goal)
    return route.length_cells * grid.cell_size_m / speed_mps


MARGIN = FleetParams().speed_margin  # plans sail at this share of the top speed


def test_a_straight_reach_is_sailed_at_the_planned_speed(reach):
    plan = _plan(reach)
    top = MARGIN * min(t.max_speed_mps for t in plan.tracks)
    assert _arrival(plan) <= 1.02 * _route_s(reach, top)
    at = np.linspace(0.2, 0.8, 50) * _arrival(plan)
    for track in plan.tracks:
        pos = position_at(_AsTimed(track), at)
        speed = np.hypot(*np.diff(pos, axis=0).T) / np.diff(at)
        assert np.allclose(speed, top, rtol=1e-3)  # the whole middle of the reach
    check_leg_speeds([_AsTimed(t) for t in plan.tracks])


class _AsTimed:
    """A Track's waypoints as the timed path check_leg_speeds and separation_along take."""

    def __init__(self, track):
        self.name = track.name
        self.t_s, self.xy_m = _timed(track)
        self.max_speed_mps = track.max_speed_mps


def test_followers_slower_than_the_leader_set_the_pace(reach):
    slow = Formation("slow triangle", (FollowerSlot("f1", -np.pi / 4, 1.0, 0.8),
                                       FollowerSlot("f2", np.pi / 4, 1.0, 0.8)),
                     leader_max_speed_mps=1.2)  # fmt: skip
    plan = _plan(reach, formation=slow)
    assert _arrival(plan) <= 1.02 * _route_s(reach, MARGIN * 0.8)
    at = np.linspace(0.2, 0.8, 50) * _arrival(plan)
    for track in plan.tracks:  # the whole fleet at the slow followers' planned speed
        pos = position_at(_AsTimed(track), at)
        speed = np.hypot(*np.diff(pos, axis=0).T) / np.diff(at)
        assert np.allclose(speed, MARGIN * 0.8, rtol=1e-3)
    check_leg_speeds([_AsTimed(t) for t in plan.tracks])


def test_on_a_bend_the_outer_follower_sets_the_pace():
    # the leader turns left round (0, 0); the outer follower (on its right) sails farther
    ang = np.linspace(0.0, np.pi / 2, 20)
    lead = np.stack([10 * np.cos(ang), 10 * np.sin(ang)], axis=1)
    outer = np.stack([14 * np.cos(ang), 14 * np.sin(ang)], axis=1)
    inner = np.stack([6 * np.cos(ang), 6 * np.sin(ang)], axis=1)
    t = schedule_stations(np.array([lead, outer, inner]), [1.2, 1.2, 1.2], 10.0)
    step = np.diff(t)
    speed_outer = np.hypot(*np.diff(outer, axis=0).T) / step
    speed_lead = np.hypot(*np.diff(lead, axis=0).T) / step
    assert np.allclose(speed_outer, 1.2)
    assert np.allclose(speed_lead, 1.2 * 10 / 14)  # the leader eases off


def test_the_outer_follower_sets_the_pace_round_a_real_bend(bend):
    plan = _plan(bend)
    t_lead, xy_lead = _timed(plan.tracks[0])
    speeds = np.array([w.speed_mps for w in plan.tracks[0].waypoints[1:]])
    planned = MARGIN * 1.2
    assert speeds.max() == pytest.approx(planned, rel=1e-3)  # straight reaches, planned speed
    assert speeds.min() < 0.9 * planned  # the leader eases off round the bend
    # while it does, a follower sails at its planned speed
    slow = np.flatnonzero(speeds < 0.9 * planned)
    mid = 0.5 * (t_lead[slow[len(slow) // 2]] + t_lead[slow[len(slow) // 2] + 1])
    fastest = 0.0
    for track in plan.tracks[1:]:
        t, xy = _timed(track)
        k = int(np.searchsorted(t, mid)) - 1
        fastest = max(fastest, float(np.hypot(*(xy[k + 1] - xy[k])) / (t[k + 1] - t[k])))
    # planned speed between stations; a waypoint leg merging a few stations of a curving
    # track is a chord of them, so a few thousandths slower
    assert fastest == pytest.approx(planned, rel=5e-3)


def test_a_narrows_is_passed_single_file_and_the_slot_regained(narrows):
    plan = _plan(narrows)
    single = plan.parameters["resolved"]["single_file_s"]
    lead_t, lead_xy = _timed(plan.tracks[0])
    for track in plan.tracks[1:]:
        spans = single[track.name]
        assert len(spans) >= 1
        t, xy = _timed(track)
        # in the narrows (x 400-500 m) the follower is on the leader's track
        at = np.linspace(lead_t[0], lead_t[-1], 2000)
        pos = position_at(_AsTimed(track), at)
        inside = (pos[:, 0] > 420) & (pos[:, 0] < 480)
        assert inside.any()
        assert np.all(np.abs(pos[inside, 1] - 125.0) < 6.0)  # the narrows' centre line y
    # past the narrows every follower is back in its slot
    err = _errors_at(plan, 0.85)
    assert np.all(err < 0.05 * 20.0)


def _errors_at(plan, share):
    """Each follower's distance from its slot at ``share`` of the voyage, metres."""
    heads = np.asarray(plan.parameters["resolved"]["heading_rad"])
    lead = plan.tracks[0]
    k = int(share * (len(lead.times_s) - 1))
    t = lead.times_s[k]
    lead_xy = position_at(_AsTimed(lead), [t])[0]
    out = []
    for f, track in zip(plan.formation.followers, plan.tracks[1:], strict=True):
        ang = heads[k] + f.angle_rad
        slot = lead_xy - 20.0 * f.distance * np.array([np.cos(ang), np.sin(ang)])
        out.append(float(np.hypot(*(position_at(_AsTimed(track), [t])[0] - slot))))
    return np.array(out)


@pytest.mark.parametrize("which", ["reach", "narrows", "bend"])
def test_no_leg_in_the_clearance_and_separation_at_all_times(which, request):
    grid = request.getfixturevalue(which)
    fleet = FleetParams(spacing_m=20.0)
    plan = _plan(grid, fleet=fleet)
    obstacles = obstacle_grid(grid)
    for track in plan.tracks:
        _, xy = _timed(track)
        assert min_clearance_m(obstacles, xy) >= 0.5 * fleet.track_clearance_cells * CELL_M
    sep = float(plan.parameters["resolved"]["min_separation_m"])
    paths = [_AsTimed(t) for t in plan.tracks]
    for a in range(len(paths)):
        for b in range(a + 1, len(paths)):
            assert separation_along(paths[a], paths[b])[0] >= sep


def test_the_same_seed_gives_byte_identical_missions(narrows):
    docs = [summary_document(narrows, _plan(narrows, seed=4)) for _ in range(2)]
    for d in docs:
        d["metrics"].pop("runtime_s")
    assert json.dumps(docs[0], sort_keys=True) == json.dumps(docs[1], sort_keys=True)


def test_paper_followers_keep_the_tick_clock(reach):
    plan = _plan(reach, fleet=FleetParams(spacing_m=20.0, followers="paper"))
    assert plan.parameters["resolved"]["followers"] == "paper"
    # every tick at the cruise speed, half the top speed (catch_up_ratio 2)
    assert _arrival(plan) > 1.8 * _route_s(reach, 1.2)


def test_the_planner_times_its_stages_and_the_summary_its_arrivals(reach):
    plan = _plan(reach)
    assert list(plan.stage_times_s) == ["colony", "smoothing", "followers", "schedule", "checks"]
    paper = _plan(reach, fleet=FleetParams(spacing_m=20.0, followers="paper"))
    assert set(paper.stage_times_s) == set(plan.stage_times_s)
    doc = summary_document(reach, plan)
    arrivals = [v["arrival_s"] for v in doc["vessels"]]
    assert doc["metrics"]["arrival_s"] == pytest.approx(max(arrivals))
    assert arrivals[0] == pytest.approx(plan.tracks[0].waypoints[-1].t_s)


@pytest.fixture(scope="module")
def hairpin() -> Grid:
    """A channel one cell wide that runs east, turns back and runs west (a hairpin)."""
    water = np.zeros((14, 40), dtype=bool)
    water[3:6, 2:8] = True  # a basin at the start
    water[4, 2:34] = True  # east, one cell wide
    water[4:11, 33] = True
    water[10, 2:34] = True  # back west
    water[9:12, 2:8] = True  # a basin at the goal
    return _grid(water, Cell(4, 4), Cell(10, 4))


def test_where_even_single_file_breaks_a_rule_the_followers_wait_on_a_time_gap(hairpin):
    # single file on the leader's track would sail east while the leader, past the
    # hairpin, sails west: no share of the slot resolves that on the common clock, so
    # the followers sail their paths a time gap behind, waiting on the track before the
    # hairpin, instead of the paper's grid followers (issue 20)
    from usvplan.plan.safety.simulate import simulate_fleet

    plan = _plan(hairpin, fleet=FleetParams())
    resolved = plan.parameters["resolved"]
    assert resolved["followers"] == "track"
    assert resolved["follower_strategy"] == "time gap"
    assert "even single file" in resolved["rigid_slots_failed"]
    assert any(resolved["time_gap_s"].values())
    assert [t.cells.end for t in plan.tracks][0] == hairpin.default_goal
    assert simulate_fleet(hairpin, plan).ok
