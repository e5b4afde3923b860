"""Run-time safety rules: each one broken by numbers, and the order they are named in."""

from __future__ import annotations

import numpy as np
import pytest

from usvplan.errors import ParameterError
from usvplan.sail.rules import FencePolygonXY, RuleLimits, check_rules, off_track_limit_m

SQUARE = FencePolygonXY(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]))
ISLAND = FencePolygonXY(np.array([[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]]),
                        inclusion=False)
LIMITS = RuleLimits(link_timeout_s=3.0, min_separation_m=10.0, off_track_m=5.0,
                    fences={"a": (SQUARE, ISLAND), "b": (SQUARE,)})
OK_POS = {"a": (10.0, 10.0), "b": (30.0, 10.0)}


def check(**kw):
    args = {"heartbeat_age_s": {"a": 0.5, "b": 0.5}, "positions_xy_m": OK_POS,
            "cross_track_m": {"a": 1.0, "b": 1.0}} | kw
    return check_rules(LIMITS, **args)


def test_all_rules_hold():
    assert check() is None


def test_silent_link():
    hold = check(heartbeat_age_s={"a": 0.5, "b": 3.5})
    assert (hold.rule, hold.vessel) == ("link", "b") and "3.5 s" in hold.detail


def test_separation():
    hold = check(positions_xy_m={"a": (10.0, 10.0), "b": (18.0, 10.0)})
    assert hold.rule == "separation" and hold.vessel == "a+b" and "8.0 m apart" in hold.detail


def test_outside_fence_and_inside_island():
    hold = check(positions_xy_m={"a": (10.0, 10.0), "b": (30.0, 103.0)})
    assert (hold.rule, hold.vessel) == ("fence", "b") and "by 3.0 m" in hold.detail
    hold = check(positions_xy_m={"a": (45.0, 50.0), "b": (30.0, 10.0)})
    assert (hold.rule, hold.vessel) == ("fence", "a") and "exclusion" in hold.detail


def test_off_track():
    hold = check(cross_track_m={"a": 1.0, "b": 5.5})
    assert (hold.rule, hold.vessel) == ("track", "b")


def test_link_is_named_first():
    hold = check(heartbeat_age_s={"a": 9.0, "b": 0.1},
                 positions_xy_m={"a": (10.0, 10.0), "b": (11.0, 10.0)})
    assert hold.rule == "link"


def test_off_track_limit_and_bad_limits():
    assert off_track_limit_m(6.0, 4.5) == 6.0
    with pytest.raises(ParameterError):
        RuleLimits(link_timeout_s=0.0, min_separation_m=1.0, off_track_m=1.0)
