"""The speed law with numbers: catch up within the horizon, never above top speed, ease the rest."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from usvplan.errors import ParameterError
from usvplan.sail.control import SpeedLaw, VesselSchedule, fleet_speeds

LAW = SpeedLaw(tolerance_s=5.0, tolerance_m=50.0, horizon_s=20.0)


def test_on_schedule_keeps_planned_speed():
    orders, ref = fleet_speeds(LAW, [VesselSchedule("a", 3.0, 0.6, 1.2),
                                     VesselSchedule("b", -4.0, 0.6, 1.2)])
    assert ref == 0.0
    assert orders["a"].speed_mps == 0.6 and not orders["a"].correcting
    assert orders["b"].speed_mps == 0.6 and orders["b"].reason == "on schedule"


def test_behind_speeds_up_to_regain_within_horizon():
    orders, ref = fleet_speeds(LAW, [VesselSchedule("a", 0.0, 0.6, 1.2),
                                     VesselSchedule("b", 10.0, 0.6, 1.2)])
    assert ref == 0.0
    assert orders["b"].speed_mps == pytest.approx(0.6 * (1 + 10 / 20))  # 0.9
    assert orders["b"].reason == "behind" and orders["b"].correcting
    assert orders["a"].speed_mps == 0.6


def test_ahead_slows_down_but_keeps_steerage():
    orders, _ = fleet_speeds(LAW, [VesselSchedule("a", -8.0, 0.6, 1.2)])
    assert orders["a"].speed_mps == pytest.approx(0.6 * (1 - 8 / 20))
    orders, _ = fleet_speeds(LAW, [VesselSchedule("a", -80.0, 0.6, 1.2)])
    assert orders["a"].speed_mps == pytest.approx(0.6 * LAW.min_factor)


def test_one_that_cannot_catch_up_sets_the_pace_and_the_others_are_eased():
    # b is planned at its top speed and 10 s late: it cannot regain; a and c follow its clock
    orders, ref = fleet_speeds(LAW, [VesselSchedule("a", 0.0, 1.0, 1.2),
                                     VesselSchedule("b", 10.0, 1.0, 1.0),
                                     VesselSchedule("c", 2.0, 1.0, 1.2)])
    assert ref == pytest.approx(10.0)
    assert orders["b"].speed_mps == 1.0 and orders["b"].reason == "at top speed"
    assert orders["a"].speed_mps == pytest.approx(1.0 * (1 - 10 / 20))
    assert orders["a"].reason == "eased"
    assert orders["c"].speed_mps == pytest.approx(1.0 * (1 - 8 / 20))


def test_partial_catch_up_residual_is_the_reference():
    # planned 0.8, top 1.2: at top it regains (1.5 - 1) * 20 = 10 s of its 16 s
    orders, ref = fleet_speeds(LAW, [VesselSchedule("a", 0.0, 0.8, 1.2),
                                     VesselSchedule("b", 16.0, 0.8, 1.2)])
    assert ref == pytest.approx(6.0)
    assert orders["b"].speed_mps == pytest.approx(1.2)
    assert orders["a"].speed_mps == pytest.approx(0.8 * (1 - 6 / 20))


def test_hysteresis_releases_within_half_tolerance():
    # 4 s behind: inside the tolerance, but it was correcting and 4 > 0.5 * 5: it goes on
    orders, _ = fleet_speeds(LAW, [VesselSchedule("a", 4.0, 0.6, 1.2, correcting=True)])
    assert orders["a"].correcting and orders["a"].speed_mps > 0.6
    orders, _ = fleet_speeds(LAW, [VesselSchedule("a", 2.0, 0.6, 1.2, correcting=True)])
    assert not orders["a"].correcting and orders["a"].speed_mps == 0.6


def test_along_track_tolerance_in_metres():
    law = SpeedLaw(tolerance_s=100.0, tolerance_m=3.0, horizon_s=20.0)
    orders, _ = fleet_speeds(law, [VesselSchedule("a", 4.0, 1.0, 1.2)])  # 4 m behind
    assert orders["a"].correcting and orders["a"].speed_mps == pytest.approx(1.2)


@given(st.lists(st.tuples(st.floats(-500, 500), st.floats(0.05, 2.0), st.floats(0.05, 2.0)),
                min_size=1, max_size=8))
def test_never_above_top_speed(rows):
    vessels = [VesselSchedule(f"v{k}", lag, min(p, top), top) for k, (lag, p, top) in
               enumerate(rows)]
    orders, ref = fleet_speeds(LAW, vessels)
    assert ref >= 0
    for v in vessels:
        assert 0 < orders[v.name].speed_mps <= v.top_speed_mps


def test_bad_law_rejected():
    with pytest.raises(ParameterError, match="horizon"):
        SpeedLaw(horizon_s=0.0)
