"""Missions in a current on a geo-referenced chart: ground speeds written, ``check`` passes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from export_runs import write_run

from usvplan.chart.bundled import default_grid
from usvplan.export.missions.check import check_run
from usvplan.export.missions.items import MAV_CMD_DO_CHANGE_SPEED
from usvplan.export.missions.waypoints import read_waypoints
from usvplan.export.summary import read_summary
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams


def test_triangle_in_a_current_exports_ground_speeds_that_check_passes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = default_grid()
    cur = np.zeros((grid.rows, grid.cols, 2), dtype=np.float32)
    cur[..., 0], cur[..., 1] = 0.25, -0.1  # setting east-south-east across the route
    grid = replace(grid, current_mps=cur)
    assert grid.default_start is not None and grid.default_goal is not None
    plan = plan_fleet(grid, formation_by_name("triangle"), grid.default_start,
                      grid.default_goal, aco=AcoParams(), fleet=FleetParams(), rng=1)  # fmt: skip
    run = write_run(tmp_path / "run", grid, plan)
    report = check_run(run)  # water speeds of the mission's own chords, clock, separation
    assert len(report.vessels) == 3
    summary = read_summary(run)
    for vessel in summary["vessels"]:
        top = vessel["max_speed_mps"]
        assert max(leg["water_speed_mps"] for leg in vessel["legs"]) <= top * (1 + 1e-9)
    items = read_waypoints(run / "leader.waypoints")
    speeds = [i.params[1] for i in items if i.command == MAV_CMD_DO_CHANGE_SPEED]
    assert max(speeds) > plan.tracks[0].max_speed_mps  # helped by the current, over the ground
    assert all(i.params[0] == 1.0 for i in items if i.command == MAV_CMD_DO_CHANGE_SPEED)


def test_a_zero_current_plans_exactly_as_still_water() -> None:
    grid = default_grid()
    zero = replace(grid, current_mps=np.zeros((grid.rows, grid.cols, 2), dtype=np.float32))
    assert grid.default_start is not None and grid.default_goal is not None
    plans = [plan_fleet(g, formation_by_name("triangle"), grid.default_start, grid.default_goal,
                        aco=AcoParams(), fleet=FleetParams(), rng=3) for g in (grid, zero)]
    for a, b in zip(plans[0].tracks, plans[1].tracks, strict=True):
        assert a.waypoints == b.waypoints
