"""Clocks, schedule and missions in ground speed (issue 19 item 3), on the drawn river reach."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from usvplan.bench.reach import EAST, VESSEL_MPS, WEST, reach_grid
from usvplan.errors import PlanningError, SafetyError
from usvplan.export.summary import read_summary, summary_document, write_summary
from usvplan.plan.fleet.ground_speed import (
    PLAN_WATER_SHARE,
    Flow,
    check_water_speeds,
    leg_water_speeds,
    stretch_ground_speeds,
)
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.fleet.schedule import schedule_stations, timed_tracks
from usvplan.plan.fleet.timing import TimedTrack
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.types import Formation, Grid


def _open_grid(current: tuple[float, float] | None, rows: int = 6, cols: int = 30) -> Grid:
    occ = np.zeros((rows, cols), dtype=bool)
    cur = None
    if current is not None:
        cur = np.zeros((rows, cols, 2), dtype=np.float32)
        cur[..., 0], cur[..., 1] = current
    return Grid(occ, occ.astype(np.float32), occ.copy(), 10.0, None, 0.5, 0.0, None, "open", "0",
                current_mps=cur)  # fmt: skip


def _fleet(name: str) -> Formation:
    f = formation_by_name(name)
    return dataclasses.replace(
        f, leader_max_speed_mps=VESSEL_MPS,
        followers=tuple(dataclasses.replace(s, max_speed_mps=VESSEL_MPS) for s in f.followers),
    )  # fmt: skip


def _plan(name: str, upstream: bool, current: bool = True):  # type: ignore[no-untyped-def]
    start, goal = (EAST, WEST) if upstream else (WEST, EAST)
    fleet = FleetParams(spacing_m=20.0) if name != "single" else FleetParams()
    return plan_fleet(reach_grid(current), _fleet(name), start, goal, aco=AcoParams(),
                      fleet=fleet, rng=1)  # fmt: skip


def _arrival_s(plan, sim) -> float:  # type: ignore[no-untyped-def]
    """When the simulated leader first comes within 1 m of its last waypoint."""
    end = plan.tracks[0].waypoints[-1]
    d = np.hypot(*(sim.traces[0].xy_m - [end.xy.x_m, end.xy.y_m]).T)
    assert (d < 1.0).any(), "the simulated leader never reached its goal"
    return float(sim.t_s[np.argmax(d < 1.0)])


def _timed(plan) -> list[TimedTrack]:  # type: ignore[no-untyped-def]
    out = []
    for tr in plan.tracks:
        xy = [[w.xy.x_m, w.xy.y_m] for w in tr.waypoints]
        t = [w.t_s for w in tr.waypoints]
        out.append(TimedTrack(tr.name, xy, t, [w.speed_mps for w in tr.waypoints], t, t,
                              tr.max_speed_mps))  # fmt: skip
    return out


PLANS: dict[tuple[str, bool], object] = {}


def _cached(name: str, upstream: bool):  # type: ignore[no-untyped-def]
    key = (name, upstream)
    if key not in PLANS:
        PLANS[key] = _plan(name, upstream)
    return PLANS[key]


def test_upstream_stretch_takes_longer_than_still_water() -> None:
    pos = np.array([[[100.0, 30.0], [200.0, 30.0]]])  # 100 m east
    flow = Flow.of_grid(_open_grid((-1.0, 0.0)))  # against a 1 m/s westward current
    assert flow is not None
    g = stretch_ground_speeds(pos, [2.0], flow)
    v = 2.0 * PLAN_WATER_SHARE  # a thousandth in hand for the missions' rounding
    assert g[0, 0] == pytest.approx(v - 1.0)
    t = schedule_stations(pos, [2.0], 1.5, flow=flow)
    assert t[-1] == pytest.approx(100.0 / (v - 1.0))
    assert schedule_stations(pos, [2.0], 1.5)[-1] == pytest.approx(50.0)  # still water


def test_cross_current_crabs_and_ground_speed_is_kept() -> None:
    pos = np.array([[[100.0, 30.0], [200.0, 30.0]]])
    flow = Flow.of_grid(_open_grid((0.0, 1.0)))
    assert flow is not None
    t = schedule_stations(pos, [2.0], 1.5, flow=flow)
    v = 2.0 * PLAN_WATER_SHARE
    assert t[-1] == pytest.approx(100.0 / np.sqrt(v**2 - 1.0))
    legs = leg_water_speeds(pos[0], t, flow)
    assert legs.ground_mps[0] == pytest.approx(np.sqrt(v**2 - 1.0))
    assert legs.water_mps[0] == pytest.approx(v)


def test_a_current_the_vessel_cannot_stem_is_a_planning_error() -> None:
    pos = np.array([[[200.0, 30.0], [100.0, 30.0]]])
    flow = Flow.of_grid(_open_grid((2.5, 0.0)))
    assert flow is not None
    with pytest.raises(PlanningError, match="cannot stem the current"):
        schedule_stations(pos, [2.0], 1.5, flow=flow)


def test_zero_current_is_still_water() -> None:
    assert Flow.of_grid(_open_grid((0.0, 0.0))) is None
    assert Flow.of_grid(_open_grid(None)) is None


def test_legs_split_where_the_current_changes() -> None:
    grid = _open_grid(None)
    cur = np.zeros((6, 30, 2), dtype=np.float32)
    cur[:, 15:, 0] = -1.0  # the east half flows west at 1 m/s
    grid = dataclasses.replace(grid, current_mps=cur)
    flow = Flow.of_grid(grid)
    x = np.linspace(20.0, 280.0, 53)
    pos = np.stack([x, np.full_like(x, 30.0)], axis=1)[None]
    t = schedule_stations(pos, [2.0], 1.5, flow=flow)
    (track,) = timed_tracks(["v"], pos, t, [2.0], tol_m=0.1, flow=flow)
    speeds = track.speed_mps[1:]
    v = 2.0 * PLAN_WATER_SHARE
    assert speeds.max() == pytest.approx(v) and speeds.min() == pytest.approx(v - 1.0)
    assert len(track.xy_m) > 2  # one ground speed would idle in the still half
    assert check_water_speeds([track], flow) <= 1.0 + 1e-9
    (still,) = timed_tracks(["v"], pos, schedule_stations(pos, [2.0], 1.5), [2.0], tol_m=0.1)
    assert len(still.xy_m) == 2  # in still water a straight reach is one leg


def test_check_water_speeds_fails_a_leg_too_fast_for_the_current() -> None:
    flow = Flow.of_grid(_open_grid((-1.0, 0.0)))
    assert flow is not None
    tr = TimedTrack("v", [[100.0, 30.0], [200.0, 30.0]], [0.0, 60.0], [0.0, 100 / 60],
                    [0.0, 1.0], [0.0, 60.0], 2.0)  # fmt: skip
    with pytest.raises(SafetyError, match="through the water"):
        check_water_speeds([tr], flow)


@pytest.mark.parametrize("upstream", [True, False], ids=["upstream", "downstream"])
@pytest.mark.parametrize("name", ["single", "triangle"])
def test_clock_within_two_percent_of_the_simulation_in_the_current(name: str,
                                                                   upstream: bool) -> None:
    plan = _cached(name, upstream)
    sim = simulate_fleet(reach_grid(), plan, max_speed_mps=VESSEL_MPS)
    assert not sim.violations
    planned = plan.tracks[0].waypoints[-1].t_s
    assert _arrival_s(plan, sim) == pytest.approx(planned, rel=0.02)


def test_still_water_clock_is_wrong_in_the_current() -> None:
    """What the test above guards against: the still-water plan's clock in the current."""
    plan = _plan("single", upstream=True, current=False)
    sim = simulate_fleet(reach_grid(), plan, max_speed_mps=VESSEL_MPS, settle_s=3000.0)
    planned = plan.tracks[0].waypoints[-1].t_s
    assert _arrival_s(plan, sim) > 1.5 * planned


@pytest.mark.parametrize("upstream", [True, False], ids=["upstream", "downstream"])
@pytest.mark.parametrize("name", ["single", "triangle"])
def test_no_leg_needs_more_than_the_planned_speed_through_the_water(name: str,
                                                                    upstream: bool) -> None:
    plan = _cached(name, upstream)
    flow = Flow.of_grid(reach_grid())
    assert flow is not None
    assert check_water_speeds(_timed(plan), flow) <= 1.0 + 1e-9
    if not upstream:  # downstream the ground speed exceeds the speed through the water
        assert max(w.speed_mps for w in plan.tracks[0].waypoints) > VESSEL_MPS


def test_summary_has_per_leg_speeds(tmp_path) -> None:  # type: ignore[no-untyped-def]
    plan = _cached("triangle", True)
    grid = reach_grid()
    write_summary(tmp_path, grid, plan)
    doc = read_summary(tmp_path)
    for vessel, track in zip(doc["vessels"], plan.tracks, strict=True):
        legs = vessel["legs"]
        assert len(legs) == len(track.waypoints) - 1
        for leg, wp in zip(legs, track.waypoints[1:], strict=True):
            assert leg["ground_speed_mps"] == pytest.approx(wp.speed_mps, abs=1e-9)
            assert leg["water_speed_mps"] <= VESSEL_MPS * (1 + 1e-9)
            assert len(leg["current_mps"]) == 2
        moving = [leg for leg in legs if leg["ground_speed_mps"] > 0]
        assert any(leg["current_mps"][0] > 0.5 for leg in moving)
    still = summary_document(reach_grid(current=False), plan)
    assert "legs" not in still["vessels"][0]
    bad = json.loads((tmp_path / "summary.json").read_text())
    bad["vessels"][0]["legs"] = bad["vessels"][0]["legs"][:-1]
    (tmp_path / "summary.json").write_text(json.dumps(bad))
    with pytest.raises(Exception, match="legs"):
        read_summary(tmp_path)


def test_paper_followers_refuse_a_current_with_a_reason() -> None:
    with pytest.raises(PlanningError, match="still-water tick clock"):
        plan_fleet(reach_grid(), _fleet("triangle"), WEST, EAST, aco=AcoParams(),
                   fleet=FleetParams(spacing_m=20.0, followers="paper"), rng=1)  # fmt: skip
