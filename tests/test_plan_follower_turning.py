"""A follower's turning stays close to the leader's (issue 11): smooth shares of the slot."""

import hashlib

import numpy as np
import pytest

from usvplan.bench.winding import winding_channel_grid
from usvplan.chart.grid import coordination_cells
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.fleet.track_followers import RAMP_BLENDS, SINGLE_FILE_LIMIT, share_profile
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.plan.track.smooth import heading_change_rad
from usvplan.types import Cell, Grid

FAST = AcoParams(ants=20, iterations=15)


def _plan(grid: Grid, spacing_m: float, seed: int = 1):
    return plan_fleet(grid, formation_by_name("triangle"), grid.default_start, grid.default_goal,
                      aco=FAST, fleet=FleetParams(spacing_m=spacing_m), rng=seed)  # fmt: skip


def _turning(plan) -> list[float]:
    """Every vessel's total heading change, degrees (the leader first)."""
    return [float(np.degrees(heading_change_rad(t.track_xy_m))) for t in plan.tracks]


@pytest.fixture(scope="module")
def winding_plan():
    grid = winding_channel_grid()
    return grid, _plan(grid, 20.0)


@pytest.fixture(scope="module")
def narrows_plan():
    """A straight channel 17 cells wide with a narrows 1 cell wide (x 400-500 m)."""
    water = np.zeros((25, 90), dtype=bool)
    water[4:21, 2:88] = True
    water[4:12, 40:50] = False
    water[13:21, 40:50] = False
    occ = ~water
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    grid = Grid(occ, occ.astype(np.float32), coordination_cells(occ), 10.0, None, 0.5, 0.0,
                None, "test", sha, Cell(12, 4), Cell(12, 85))  # fmt: skip
    return grid, _plan(grid, 20.0)


def test_on_the_winding_channel_a_follower_turns_about_as_the_leader(winding_plan):
    grid, plan = winding_plan
    lead, *followers = _turning(plan)
    # the kinked shares of the slot turned the followers 6.4x the leader's 179 degrees
    assert max(followers) <= 1.8 * lead
    assert len(simulate_fleet(grid, plan).violations) == 0


def test_through_a_narrows_a_follower_turns_only_to_fall_in_and_back_out(narrows_plan):
    grid, plan = narrows_plan
    lead, *followers = _turning(plan)
    assert lead < 5.0  # the leader's route is straight
    # in and out of the file: four gentle bends (each about 15 degrees, the share of the slot
    # changing by 1 over 4 spacings), not a zig-zag at every tenth of the slot (128-133 degrees)
    assert max(followers) <= 75.0
    single = plan.parameters["resolved"]["single_file_s"]
    assert all(single[t.name] for t in plan.tracks[1:])
    assert len(simulate_fleet(grid, plan).violations) == 0


def test_the_share_stays_within_the_room_and_bends_gently():
    s = np.arange(0.0, 400.0, 2.5)
    rng = np.random.default_rng(3)
    room = np.ones(s.shape[0])
    room[60:70] = 0.5
    room[100:104] = np.round(rng.uniform(0.6, 0.9, 4), 1)
    room[120] = 0.8
    share = share_profile(s, room, 40.0)
    assert np.all(share <= room + 1e-12)
    assert share[65] == SINGLE_FILE_LIMIT  # single file in the narrows, exactly
    slope = np.diff(share) / np.diff(s)
    assert np.abs(slope).max() <= 1.0 / (RAMP_BLENDS * 40.0) + 1e-9
    # no corner: the slope changes by a bounded amount from one station to the next
    # (a ramp's corner would change it by the whole 1 / (RAMP_BLENDS * 40) at one station)
    assert np.abs(np.diff(slope)).max() <= 0.4 / (RAMP_BLENDS * 40.0) + 1e-9
    assert share[0] == share[-1] == 1.0
