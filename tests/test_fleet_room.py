"""Issue 20, item 2: the leader's route leaves room for the formation where the water has it.

On the wide S-bend (:func:`usvplan.bench.narrows.s_bend_grid`) a lone vessel hugs
the inside of each bend; with the route held within 1.5 % of the plain one the
leader still did, and the follower on that side was pressed off its slot (mean
formation error 0.09-0.105 of the spacing). With ``formation_room_ratio`` the
route may be up to 5 % longer where that buys the formation room: the width
first, the length second.
"""

from __future__ import annotations

import pytest

from usvplan.bench.narrows import (
    DELTA_SPACING_M,
    ESTUARY_SPACING_M,
    S_BEND_SPACING_M,
    SOUND_SPACING_M,
    delta_grid,
    estuary_grid,
    s_bend_grid,
    sound_grid,
)
from usvplan.export.summary import summary_document
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.plan.track.smooth import heading_change_rad

ROOMY = 1.05
"""The issue's allowance over a lone vessel's route."""


def _plans(grid, spacing_m, room, seed=0):
    fleet = FleetParams(spacing_m=spacing_m, formation_room_ratio=room)
    ends = grid.default_start, grid.default_goal
    tri = plan_fleet(grid, formation_by_name("triangle"), *ends, aco=AcoParams(), fleet=fleet,
                     rng=seed)  # fmt: skip
    lone = plan_fleet(grid, formation_by_name("single"), *ends, aco=AcoParams(), fleet=fleet,
                      rng=seed)  # fmt: skip
    return tri, lone


@pytest.fixture(scope="module")
def s_bend():
    grid = s_bend_grid()
    return grid, *_plans(grid, S_BEND_SPACING_M, ROOMY)


def test_round_the_wide_bend_the_triangle_keeps_its_shape(s_bend):
    grid, plan, lone = s_bend
    spacing = float(plan.parameters["resolved"]["spacing_m"])
    assert plan.metrics.formation_error_mean_m <= 0.05 * spacing
    assert plan.metrics.out_of_formation_share <= 0.01
    assert plan.parameters["resolved"]["formation_error_max_off_single_file_m"] <= 0.1 * spacing
    assert plan.tracks[0].length_m <= ROOMY * lone.tracks[0].length_m
    assert simulate_fleet(grid, plan).ok


def test_summary_json_says_how_much_longer_and_where(s_bend):
    grid, plan, lone = s_bend
    room = summary_document(grid, plan)["parameters"]["resolved"]["leader_route_room"]
    assert room["length_ratio"] <= ROOMY
    assert room["extra_m"] > 0
    assert room["room_share"] >= 0.95 > room["room_share_plain"]
    assert room["stretches"]  # the bends, where the route keeps off the inside bank
    for stretch in room["stretches"]:
        assert 0.0 <= stretch["from_m"] <= stretch["to_m"] <= plan.tracks[0].length_m + 1e-6
        assert stretch["offset_max_m"] > 0


def test_with_ratio_one_the_route_is_no_longer_than_before():
    grid = s_bend_grid()
    plan, _ = _plans(grid, S_BEND_SPACING_M, 1.0)
    resolved = plan.parameters["resolved"]
    assert resolved["leader_route"] == "taut, 50% of the formation width"
    assert resolved["leader_route_room"]["length_ratio"] <= 1.015


def test_by_default_the_route_takes_the_issues_allowance_whatever_the_speed_margin():
    # the arrival budget is over the route at the planned speed: the margin does not eat it
    # (it was 1.15 x 0.9 = 1.035, and the sound kept its plain route)
    assert FleetParams().room_ratio() == pytest.approx(ROOMY)
    assert FleetParams(speed_margin=0.8).room_ratio() == pytest.approx(ROOMY)
    assert FleetParams(formation_room_ratio=1.0).room_ratio() is None
    grid = s_bend_grid()
    plan, lone = _plans(grid, S_BEND_SPACING_M, None)
    spacing = float(plan.parameters["resolved"]["spacing_m"])
    assert plan.metrics.formation_error_mean_m <= 0.05 * spacing  # 0.10 within 1.5 %
    assert plan.tracks[0].length_m <= ROOMY * lone.tracks[0].length_m


def test_in_the_sound_the_room_on_the_reaches_keeps_the_fleet_in_formation_longer():
    grid = sound_grid()
    plan, lone = _plans(grid, SOUND_SPACING_M, ROOMY)
    assert plan.metrics.out_of_formation_share < 0.3  # 0.35 with the route within 1.5 %
    assert plan.tracks[0].length_m <= ROOMY * lone.tracks[0].length_m
    assert simulate_fleet(grid, plan).ok


def test_a_room_ratio_below_one_is_refused():
    with pytest.raises(ValueError, match="formation_room_ratio"):
        FleetParams(formation_room_ratio=0.9)


def test_through_the_delta_the_route_keeps_to_water_with_room_for_the_triangle():
    grid = delta_grid()
    plan, lone = _plans(grid, DELTA_SPACING_M, ROOMY)
    resolved = plan.parameters["resolved"]
    spacing = float(resolved["spacing_m"])
    # within 1.5 % and the plain turning: mean error 0.15 of the spacing, out 23 % of the time
    assert plan.metrics.formation_error_mean_m <= 0.10 * spacing
    assert resolved["out_of_formation_share_with_room"] == 0.0
    assert plan.tracks[0].length_m <= ROOMY * lone.tracks[0].length_m
    assert simulate_fleet(grid, plan).ok


def test_out_of_formation_with_room_counts_only_where_the_water_is_wide_enough():
    grid = sound_grid()
    plan, _ = _plans(grid, SOUND_SPACING_M, 1.0)  # the plain route: off the slots with room too
    resolved = plan.parameters["resolved"]
    share = resolved["out_of_formation_share_with_room"]
    assert 0.0 < share < plan.metrics.out_of_formation_share  # the necks have no room


def test_in_the_estuary_the_leader_turns_a_little_to_keep_the_triangle_round_the_islands():
    # the lone vessel's route is all but straight (3 degrees), so a ratio of turning says
    # little: the leader turns some 30 degrees more in all over 7.7 km to give the triangle
    # room round the islands; on the plain route the followers were pressed off their slots
    # (error mean 0.056, max 0.29 of the spacing)
    import math

    grid = estuary_grid()
    plan, lone = _plans(grid, ESTUARY_SPACING_M, None)
    resolved = plan.parameters["resolved"]
    spacing = float(resolved["spacing_m"])
    assert plan.metrics.formation_error_mean_m <= 0.02 * spacing
    assert plan.metrics.formation_error_max_m <= 0.1 * spacing
    assert resolved["out_of_formation_share_with_room"] == 0.0
    extra_deg = math.degrees(heading_change_rad(plan.tracks[0].track_xy_m)
                             - heading_change_rad(lone.tracks[0].track_xy_m))  # fmt: skip
    assert extra_deg <= 45.0
    assert plan.tracks[0].length_m <= ROOMY * lone.tracks[0].length_m
    assert simulate_fleet(grid, plan).ok


def test_the_room_is_the_waters_not_where_the_leaders_line_put_the_slots():
    # on the plain route the delta's leader hugs the islands and presses a follower onto the
    # wake where the channel is wide enough for the triangle: that counts as out of formation
    # with room (with the default route the share is 0, as above)
    grid = delta_grid()
    plan, _ = _plans(grid, DELTA_SPACING_M, 1.0)
    resolved = plan.parameters["resolved"]
    assert resolved["out_of_formation_share_with_room"] > 0.02
    assert resolved["formation_error_mean_with_room_m"] > 0.05 * DELTA_SPACING_M
