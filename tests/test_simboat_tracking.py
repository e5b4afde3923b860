"""The separation room ``usvplan plan`` keeps for a Rover's tracking error (issue 19)."""

from __future__ import annotations

import json

import pytest
from chart_synth import channel_with_island_grid

from usvplan.plan.fleet.margins import tracking_error
from usvplan.simboat.tracking import rover_tracking_error


def test_the_sim_boat_strays_farther_than_the_unicycle_and_within_its_wp_radius():
    # 4 m cells at 1.08 m/s (a 1.2 m/s boat at the 0.9 margin): a Rover turns for the next
    # waypoint 2 m before it; the plan's unicycle follows the timed track point by point
    rover = rover_tracking_error(1.08, 1.5, 4.0, 1.2)
    unicycle = tracking_error(1.08, 1.5, 4.0, 1.2).error_m
    assert rover > 2.0 * unicycle
    assert rover < 2.0  # about the WP_RADIUS at most: the boat cuts a corner, no more
    # with a 0.5 m WP_RADIUS it cuts less
    assert rover_tracking_error(1.08, 1.5, 4.0, 1.2, 0.5) < rover


@pytest.fixture(scope="module")
def channel(tmp_path_factory):
    return channel_with_island_grid(tmp_path_factory.mktemp("channel"))


def _allowance(run_cli, grid, out, *extra):
    res = run_cli("plan", grid, "--fleet", "triangle", "--spacing-m", "14",
                  "--min-separation-m", "7", "--start-cell", "17,1", "--goal-cell", "17,103",
                  "--ants", "10", "--iterations", "5", "--no-figures", "--no-log", "-q",
                  "--out", out, *extra)  # fmt: skip
    assert res.code == 0, res.err
    doc = json.loads((out / "summary.json").read_text())
    return doc["parameters"]["resolved"]["separation_allowance"]


def test_plan_keeps_twice_the_sim_boats_error_and_says_so(tmp_path, run_cli, channel):
    got = _allowance(run_cli, channel, tmp_path / "measured")
    assert "sim-boat" in got["derived"]
    assert got["tracking_error_m"] > 0
    assert got["allowance_m"] >= 2 * got["tracking_error_m"] - 1e-9
    assert got["relaxed"] is None
    given = _allowance(run_cli, channel, tmp_path / "given", "--tracking-error-m", "0.05")
    assert given["tracking_error_m"] == 0.05
    assert given["allowance_m"] < got["allowance_m"]
