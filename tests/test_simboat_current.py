"""The sim-boat in a current: ground speed held as ArduPilot Rover does, the chart's current."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from export_fixtures import make_grid

from usvplan.chart.store import save_grid
from usvplan.errors import ParameterError
from usvplan.frames import GeoFrame
from usvplan.plan.safety.flow_field import currents_at
from usvplan.simboat.boat_model import BoatLimits, BoatState, Demand, Water, step
from usvplan.simboat.config import chart_current


def _settle(water: Water, demand_mps: float, heading: float = 0.0) -> BoatState:
    s = BoatState(0.0, 0.0, heading, 0.0)
    for _ in range(400):
        s = step(s, Demand(heading, demand_mps), BoatLimits(1.2, 1.5, 1.0), water, 0.05)
    return s


def test_a_following_current_is_taken_off_the_speed_through_the_water() -> None:
    s = _settle(Water(0.4, 0.0), 1.0)
    assert s.speed_mps == pytest.approx(0.6)
    assert s.ground_velocity_mps(Water(0.4, 0.0)) == pytest.approx((1.0, 0.0))


def test_stemming_a_current_runs_flat_out_and_no_faster() -> None:
    s = _settle(Water(-0.5, 0.0), 1.0)
    assert s.speed_mps == pytest.approx(1.2)
    assert s.ground_velocity_mps(Water(-0.5, 0.0))[0] == pytest.approx(0.7)


def test_still_water_speed_loop_is_unchanged() -> None:
    s = _settle(Water(), 1.0)
    assert s.speed_mps == 1.0


def test_a_current_field_pushes_where_the_boat_is() -> None:
    water = Water(flow=lambda x, y: (0.0, 0.3 if x > 5.0 else 0.0))
    s = BoatState(10.0, 0.0, 0.0, 0.0)
    after = step(s, Demand.motors_off(), BoatLimits(), water, 1.0)
    assert (after.x_m, after.y_m) == pytest.approx((10.0, 0.3))
    assert step(replace(s, x_m=0.0), Demand.motors_off(), BoatLimits(), water, 1.0).y_m == 0.0


def test_chart_current_samples_the_grid_as_the_planner_does(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = make_grid()
    cur = np.zeros((grid.rows, grid.cols, 2), dtype=np.float32)
    cur[..., 0] = np.linspace(0.0, 1.0, grid.cols)[None, :]
    cur[..., 1] = -0.2
    grid = replace(grid, current_mps=cur)
    path = tmp_path / "c.grid.npz"
    save_grid(grid, path)
    at = chart_current(str(path))
    geo = GeoFrame.for_grid(grid)
    xy = np.array([[0.37 * grid.cols * grid.cell_size_m, 0.5 * grid.rows * grid.cell_size_m]])
    lat, lon = geo.xy_m_to_latlon(xy)[0]
    want = currents_at(np.asarray(grid.current_mps, dtype=np.float64), xy, grid.cell_size_m)[0]
    assert at(lat, lon) == pytest.approx(tuple(want), abs=1e-6)
    assert not math.isclose(want[0], 0.0)
    save_grid(replace(grid, current_mps=None), tmp_path / "still.grid.npz")
    with pytest.raises(ParameterError, match="no current"):
        chart_current(str(tmp_path / "still.grid.npz"))
