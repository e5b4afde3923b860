"""The current bench's single-vessel upstream case, pinned (issue 19, items 2 and 5).

Upstream through the reach of :mod:`usvplan.bench.reach` one vessel must arrive within
:data:`usvplan.bench.current.TARGET_SINGLE` of the time-optimal lattice reference, timed at
the plan's own planned speed through the water. Before the colony's path was refined for
time and pulled into the banks' slack water it took 1.06-1.10x (seeds 1-3, bench defaults);
now 1.00-1.01x, and 1.005x with the small colony here.
"""

from __future__ import annotations

import pytest

from usvplan.bench.current import TARGET_CLOCK, TARGET_SINGLE, planned_water_mps, run_case
from usvplan.bench.reach import VESSEL_MPS
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams

SMALL = AcoParams(ants=20, iterations=15)


def test_reference_is_timed_at_the_planned_water_speed() -> None:
    formation = formation_by_name("single")
    assert planned_water_mps(None, formation, FleetParams(speed_margin=0.9)) == pytest.approx(
        0.9 * formation.leader_max_speed_mps)
    assert VESSEL_MPS * FleetParams().speed_margin < VESSEL_MPS


def test_single_upstream_is_within_the_target_of_the_reference() -> None:
    rows = {r.planner: r for r in run_case("single", True, 2, SMALL)}
    plan = rows["plan"]
    assert plan.ratio <= TARGET_SINGLE
    assert plan.ratio <= 1.03  # what the refinement gives (1.005x; 1.096x before it)
    assert plan.clock_error is not None and abs(plan.clock_error) <= TARGET_CLOCK
    assert plan.water_ratio is not None and plan.water_ratio <= 1.0 + 1e-6
    assert rows["shortest route (lattice)"].ratio > 1.3  # the case is one where routing matters
