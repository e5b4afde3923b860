"""The plan clock: planned position, progress, lag and slot error on hand-checked tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usvplan.plan.formation import formation_by_name
from usvplan.sail.plan_clock import FormationRef, PlannedTrack, formation_error_m, slot_errors_m


def l_track(hold_s: float = 0.0) -> PlannedTrack:
    # (0,0) -> (100,0) at 1 m/s, hold, -> (100,50) at 0.5 m/s; items: 1, 3, 5 (DO items at 2, 4)
    return PlannedTrack.from_legs("v", "leader", points_xy_m=[(0, 0), (100, 0), (100, 50)],
                                  nav_seq=[1, 3, 5], leg_speed_mps=[1.0, 0.5],
                                  hold_s=[0.0, hold_s], top_speed_mps=1.2)


def test_timing_and_position():
    tr = l_track(hold_s=10.0)
    assert tr.arrive_t_s.tolist() == [0.0, 100.0, 210.0]
    assert tr.depart_t_s.tolist() == [0.0, 110.0, 210.0]
    assert tr.position_at(50.0) == (50.0, 0.0)
    assert tr.position_at(105.0) == (100.0, 0.0)  # holding
    assert tr.position_at(130.0) == (100.0, 10.0)
    assert tr.position_at(500.0) == (100.0, 50.0)
    assert tr.progress_at(-3.0) == 0.0


def test_lag_is_positive_behind_and_zero_inside_a_hold():
    tr = l_track(hold_s=10.0)
    # at t = 60 s the vessel has made 50 m: it is where the plan was at 50 s, 10 s behind
    assert 60.0 - tr.time_of(50.0, 60.0) == pytest.approx(10.0)
    # 70 m at t = 60: 10 s ahead
    assert 60.0 - tr.time_of(70.0, 60.0) == pytest.approx(-10.0)
    # waiting at the corner during the planned hold: on time
    assert 104.0 - tr.time_of(100.0, 104.0) == 0.0
    # still at the corner after the hold should have ended: 5 s late
    assert 115.0 - tr.time_of(100.0, 115.0) == pytest.approx(5.0)
    # on the slow leg, 10 m up at t = 140: plan had it there at 130
    assert 140.0 - tr.time_of(100.0 + 10.0, 140.0) == pytest.approx(10.0)


def test_locate_projects_on_the_leg_it_heads_for():
    tr = l_track()
    p = tr.locate((40.0, 3.0), current_seq=3)
    assert (p.s_m, p.cross_m, p.leg) == (pytest.approx(40.0), pytest.approx(3.0), 1)
    # a DO item's seq (4) means the leg to the NAV at seq 5
    p = tr.locate((97.0, 20.0), current_seq=4)
    assert p.leg == 2 and p.s_m == pytest.approx(120.0) and p.cross_m == pytest.approx(3.0)
    # the same point while heading for seq 3 projects on the first leg (clamped at its end)
    p = tr.locate((97.0, 20.0), current_seq=3)
    assert p.s_m == pytest.approx(97.0) and p.cross_m == pytest.approx(20.0)
    # reached the corner: its progress is the corner's
    assert tr.locate((98.5, 0.5), current_seq=3, reached_seq=3).s_m == 100.0


def test_planned_speed_of_leg():
    tr = l_track()
    assert tr.planned_speed_mps(1) == 1.0 and tr.planned_speed_mps(2) == 0.5
    assert tr.planned_speed_mps(9) == 0.5


def test_bad_track_rejected():
    with pytest.raises(ValueError, match="leg speeds"):
        PlannedTrack.from_legs("v", "leader", points_xy_m=[(0, 0), (1, 0)], nav_seq=[1, 2],
                               leg_speed_mps=[0.0], hold_s=[0.0], top_speed_mps=1.0)


def test_slot_error_is_eq19_next_to_the_actual_leader():
    tri = formation_by_name("triangle")
    # heading north (pi/2) from t = 0, east (0) from t = 100
    ref = FormationRef(tri, ("follower1", "follower2"), 10.0, np.array([0.0, 100.0]),
                       np.array([math.pi / 2, 0.0]))
    s = math.sqrt(0.5) * 10.0
    # heading north, eq. 19: follower1 (phi -45 deg) behind-left, follower2 behind-right
    slots = ref.slots_xy_m((0.0, 0.0), 50.0)
    assert slots[0] == pytest.approx([-s, -s]) and slots[1] == pytest.approx([s, -s])
    # heading east at t = 150: both slots behind (west of) the leader
    slots = ref.slots_xy_m((100.0, 0.0), 150.0)
    assert slots[0] == pytest.approx([100.0 - s, s]) and slots[1] == pytest.approx([100.0 - s, -s])
    err = slot_errors_m(ref, (100.0, 0.0), 150.0, [(100.0 - s, s + 3.0), (100.0 - s + 4, -s)])
    assert err == pytest.approx([3.0, 4.0])
    assert formation_error_m(err) == pytest.approx(4.0)
    assert formation_error_m([]) == 0.0
