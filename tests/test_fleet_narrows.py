"""Issue 20, item 1: through narrows and sharp bends without a fallback that doubles the voyage.

On the sound (:func:`usvplan.bench.narrows.sound_grid`) rigid slots on the common
clock cannot hold: single file on the leader's track would back into the
leader round the sharp bends. Before issue 20 the plan then fell back to the
paper's grid followers and arrived more than twice as late as the route at top
speed; now the followers sail their paths a time gap behind, waiting or slowing
on the track where they must.

The arrival budget, 1.15 times the route, is over the route at the planned
speed: the speed the boats can hold, issue 19's margin (0.9 of top speed) below
their top speed. Where the water has room the fleet keeps its triangle
(``formation_error_mean_with_room_m``); at the necks it is single file.
"""

from __future__ import annotations

import numpy as np
import pytest

from usvplan.bench.baselines import theta_star
from usvplan.bench.narrows import SOUND_SPACING_M, sound_grid
from usvplan.errors import PlanningError
from usvplan.export.summary import summary_document
from usvplan.plan.fleet import orchestrate
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.fleet.time_gap import Voyage, clear_while, free_after_s, retime
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet

FAST = AcoParams(ants=20, iterations=15)
"""The settings the issue's figures were taken with (2.14x on today's code at seed 1)."""


@pytest.fixture(scope="module")
def sound():
    return sound_grid()


def _plan(grid, seed=1):
    return plan_fleet(grid, formation_by_name("triangle"), grid.default_start, grid.default_goal,
                      aco=FAST, fleet=FleetParams(spacing_m=SOUND_SPACING_M), rng=seed)  # fmt: skip


@pytest.fixture(scope="module")
def sound_plan(sound):
    return _plan(sound)


def _route_at_planned_speed_s(grid, plan) -> float:
    route = theta_star(grid.occupancy, grid.default_start, grid.default_goal)
    slowest = min(plan.parameters["resolved"]["planned_speed_mps"].values())
    return route.length_cells * grid.cell_size_m / slowest


def _arrival_s(plan) -> float:
    return max(t.waypoints[-1].t_s for t in plan.tracks)


def test_the_sound_is_planned_without_the_paper_followers(sound_plan):
    resolved = sound_plan.parameters["resolved"]
    assert resolved["followers"] == "track"
    assert resolved["follower_strategy"] == "time gap"
    assert "track_followers_failed" not in resolved
    assert "even single file" in resolved["rigid_slots_failed"]


def test_the_sound_arrives_within_15_percent_of_the_route_at_the_planned_speed(sound, sound_plan):
    assert _arrival_s(sound_plan) <= 1.15 * _route_at_planned_speed_s(sound, sound_plan)


def test_where_the_water_has_room_the_sound_keeps_its_triangle(sound_plan):
    # with the route within 1.5 % and the slower blends before: 0.104 of the spacing
    resolved = sound_plan.parameters["resolved"]
    spacing = resolved["spacing_m"]
    assert 0.5 < resolved["room_time_share"] < 0.95  # the necks and bends have none
    assert resolved["formation_error_mean_with_room_m"] <= 0.10 * spacing
    assert resolved["formation_error_max_with_room_m"] <= 1.0 * spacing
    assert resolved["out_of_formation_share_with_room"] == 0.0
    assert sound_plan.metrics.formation_error_mean_m > resolved["formation_error_mean_with_room_m"]


@pytest.mark.parametrize("seed", [2, 3])
def test_other_seeds_arrive_as_soon_too(sound, seed):
    plan = _plan(sound, seed)
    assert plan.parameters["resolved"]["followers"] == "track"
    assert _arrival_s(plan) <= 1.15 * _route_at_planned_speed_s(sound, plan)
    assert simulate_fleet(sound, plan).ok


def test_the_sound_keeps_separation_and_clearance_in_simulation(sound, sound_plan):
    sim = simulate_fleet(sound, sound_plan)
    assert sim.ok, sim.violations[:3]
    min_sep = sound_plan.parameters["resolved"]["min_separation_m"]
    assert sound_plan.metrics.min_separation_m >= min_sep
    assert sim.min_separation_m >= min_sep
    assert sound_plan.metrics.min_clearance_m > 0


def test_the_followers_re_form_after_the_narrows(sound_plan):
    # behind their places only in stretches, not to the end: the fleet arrives together
    resolved = sound_plan.parameters["resolved"]
    arrival = _arrival_s(sound_plan)
    lead = sound_plan.tracks[0].waypoints[-1].t_s
    for name, spans in resolved["time_gap_s"].items():
        for t0, t1 in spans:
            assert t1 < lead - 60.0, (name, t0, t1)
    assert arrival - lead < 0.1 * lead
    assert sound_plan.metrics.out_of_formation_share < 0.6


def test_the_strategy_and_its_stretches_are_in_summary_json(sound, sound_plan):
    doc = summary_document(sound, sound_plan)
    resolved = doc["parameters"]["resolved"]
    assert resolved["follower_strategy"] == "time gap"
    gaps = resolved["time_gap_s"]
    assert set(gaps) == {"follower1", "follower2"}
    assert any(gaps.values())
    for spans in (*gaps.values(), *resolved["single_file_s"].values()):
        for t0, t1 in spans:
            assert 0.0 <= t0 <= t1 <= doc["metrics"]["arrival_s"]


def test_where_track_followers_cannot_hold_the_candidates_are_compared(sound, monkeypatch):
    def fails(ctx):
        raise PlanningError("no room (a test)")

    monkeypatch.setitem(orchestrate.FOLLOWER_STAGES, "track", fails)
    plan = _plan(sound)
    resolved = plan.parameters["resolved"]
    cands = resolved["strategy_candidates"]
    assert set(cands) == {"single file", "paper"}
    held = {k: v["arrival_s"] for k, v in cands.items() if "arrival_s" in v}
    assert resolved["follower_strategy"] == min(held, key=held.get)
    assert resolved["track_followers_failed"] == "no room (a test)"
    assert _arrival_s(plan) == pytest.approx(min(held.values()))
    assert simulate_fleet(sound, plan).ok


def test_the_plan_table_says_which_strategy_and_where(sound_plan):
    from usvplan.cli.tables import strategy_lines

    lines = strategy_lines(sound_plan.parameters["resolved"])
    assert lines[0].startswith("followers: time gap")
    assert any("behind its place" in line for line in lines)
    assert strategy_lines({"followers": "track"}) == []


def test_the_plan_table_gives_the_formation_where_the_water_had_room(sound_plan):
    from usvplan.cli.tables import room_lines

    resolved = sound_plan.parameters["resolved"]
    (line,) = room_lines(resolved)
    assert line.startswith("where the water had room for the formation (")
    assert f"mean {resolved['formation_error_mean_with_room_m']:.2f} m" in line
    assert room_lines({**resolved, "room_time_share": 1.0}) == []  # then the plan's own figures


# --- the time-gap clock on its own ---------------------------------------------------------


def _voyage(xy, t):
    xy = np.asarray(xy, float)
    t = np.asarray(t, float)
    return Voyage(xy, t, t)


def test_free_after_is_the_last_moment_a_vessel_ahead_is_in_reach():
    # a vessel sails east along y = 0 from x = 0 to 100 in 100 s; a point at (50, 0) is
    # within 10 m of it until it reaches x = 60 (t = 60 s)
    lead = _voyage([[0.0, 0.0], [100.0, 0.0]], [0.0, 100.0])
    got = free_after_s(np.array([[50.0, 0.0], [50.0, 30.0], [95.0, 0.0]]), [lead], 10.0)
    assert got[0] == pytest.approx(60.0)
    assert got[1] == -np.inf  # never in reach
    assert got[2] == np.inf  # it rests within reach at its end


def test_a_follower_waits_for_a_crossing_vessel_and_then_sails_at_top_speed():
    # a vessel crosses the follower's way (x = 50) southwards from t = 30 to 90 s, just as the
    # follower (1 m/s) would pass there
    cross = _voyage([[50.0, 20.0], [50.0, -20.0], [50.0, -200.0]], [30.0, 90.0, 270.0])
    xy = np.stack([np.linspace(0.0, 100.0, 11), np.zeros(11)], axis=1)
    got = retime(xy, np.zeros(11), np.full(10, 10.0), [cross], 10.0)
    moving = [clear_while(xy[i], xy[i + 1], got.depart_s[i], got.arrive_s[i + 1],
                          [cross.times_points()], 10.0 - 1e-6)
              for i in range(10)]  # fmt: skip
    assert all(moving)
    assert got.arrive_s[-1] > 100.0  # it waited
    assert np.all(np.diff(got.arrive_s) >= 10.0 - 1e-9)  # never faster than its top speed


@pytest.fixture(scope="module")
def u_turn():
    """Two wide reaches side by side, a row of land between, joined by a U-turn two cells wide."""
    import hashlib

    from usvplan.chart.grid import coordination_cells
    from usvplan.types import Cell, Grid

    water = np.zeros((30, 120), dtype=bool)
    water[2:12, 2:70] = True
    water[13:28, 2:70] = True
    water[5:21, 70:72] = True
    occ = ~water
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), 10.0, None, 0.5, 0.0, None,
                "u-turn", hashlib.sha256(occ.tobytes()).hexdigest(), Cell(3, 4), Cell(26, 4))


def test_round_a_u_turn_the_first_to_arrive_of_the_candidates_is_taken(u_turn):
    # a triangle at 50 m cannot even form up at the start beside the bank: track followers
    # cannot hold, the paper's followers cannot reach their goals (before issue 20 the plan
    # failed); single file a time gap behind holds
    plan = plan_fleet(u_turn, formation_by_name("triangle"), u_turn.default_start,
                      u_turn.default_goal, aco=FAST, fleet=FleetParams(spacing_m=50.0),
                      rng=0)  # fmt: skip
    resolved = plan.parameters["resolved"]
    cands = resolved["strategy_candidates"]
    assert resolved["follower_strategy"] == "single file"
    held = [v["arrival_s"] for v in cands.values() if "arrival_s" in v]
    assert cands["single file"]["arrival_s"] == min(held)
    assert _arrival_s(plan) <= 1.15 * _route_at_planned_speed_s(u_turn, plan)
    assert simulate_fleet(u_turn, plan).ok


def test_the_leader_waits_for_a_follower_that_fell_behind_so_the_fleet_re_forms():
    # the leader sails east at 1 m/s; its follower, 30 m behind and 20 m to the side,
    # zigzags on part of its way (longer than the leader's) and falls behind its place
    from usvplan.plan.fleet.time_gap import common_ticks, time_gap_motion

    x = np.arange(0.0, 410.0, 10.0)
    lead = np.stack([x, np.zeros_like(x)], axis=1)
    fol = np.stack([x - 30.0, np.full_like(x, -20.0)], axis=1)
    fol[5:11, 1] += [0.0, 15.0, -15.0, 15.0, -15.0, 0.0]
    got = time_gap_motion(np.stack([lead, fol]), x / 1.0, [1.0, 1.0], 1.5, 10.0, [0], 30.0)
    lag = got[1].arrive_s - got[0].arrive_s
    assert lag.max() > 30.0  # it fell behind ...
    assert np.all(lag[15:] <= 0.5)  # ... and is back in its place after the leader waited
    waited = got[0].depart_s - got[0].arrive_s
    assert waited.max() == pytest.approx(lag.max(), abs=1.0)
    pos, _ = common_ticks(got)
    assert np.hypot(*(pos[0] - pos[1]).T).min() >= 10.0


def test_in_a_current_the_followers_sail_a_time_gap_behind_too(sound):
    # before issue 20 a fleet whose track followers could not hold in a current had no
    # plan at all (no paper fleet in a current); the time gap sails on ground speeds
    from dataclasses import replace

    cur = np.zeros((sound.rows, sound.cols, 2), np.float32)
    cur[..., 0] = 0.3  # 0.3 m/s east everywhere
    cur[sound.occupancy] = np.nan
    grid = replace(sound, current_mps=cur)
    plan = _plan(grid)
    assert plan.parameters["resolved"]["follower_strategy"] == "time gap"
    assert simulate_fleet(grid, plan).ok
