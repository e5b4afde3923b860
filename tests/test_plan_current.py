"""The ground-speed law of a vessel in a current, and the grid's current field on disk."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from usvplan.chart.store import load_grid, save_grid
from usvplan.plan.current import ground_speed_mps, water_speed_needed_mps
from usvplan.types import Grid

speeds = st.floats(0.1, 5.0)
currents = st.floats(-3.0, 3.0)
angles = st.floats(-np.pi, np.pi)


@given(cu=currents, cv=currents, theta=angles, v=speeds)
def test_ground_speed_needs_exactly_the_water_speed(cu, cv, theta, v) -> None:
    d = np.array([np.cos(theta), np.sin(theta)])
    g = ground_speed_mps([cu, cv], d, v)
    if np.isnan(g):
        # blocked: the cross-current exceeds v, or v cannot stem the current along d
        cross = cu * d[1] - cv * d[0]
        along = cu * d[0] + cv * d[1]
        assert abs(cross) > v - 1e-9 or along + np.sqrt(max(v * v - cross * cross, 0)) <= 1e-9
    else:
        assert g > 0
        need = water_speed_needed_mps(g * d, [cu, cv])
        assert need == pytest.approx(v, rel=1e-9, abs=1e-9)


def test_still_water_is_the_boat_speed_every_way() -> None:
    d = np.stack([np.cos(np.linspace(0, 6, 13)), np.sin(np.linspace(0, 6, 13))], axis=1)
    assert np.allclose(ground_speed_mps(np.zeros((13, 2)), d, 1.7), 1.7)


def test_current_field_round_trips_and_is_zero_on_land(tmp_path) -> None:
    occ = np.zeros((3, 4), dtype=bool)
    occ[0, 0] = True
    uv = np.full((3, 4, 2), 0.5, dtype=np.float32)
    grid = Grid(occ, occ.astype(np.float32), np.zeros_like(occ), 10.0, None, 0.05, 0.0, None,
                "t", "0" * 64, current_mps=uv)
    assert grid.current_mps is not None and grid.current_mps[0, 0].tolist() == [0.0, 0.0]
    back = load_grid(save_grid(grid, tmp_path / "g.grid.npz"))
    assert back.current_mps is not None
    assert np.array_equal(back.current_mps, grid.current_mps)


def test_current_field_refuses_nan_on_water_and_a_wrong_shape() -> None:
    occ = np.zeros((2, 2), dtype=bool)
    args = (occ, occ.astype(np.float32), occ, 1.0, None, 0.05, 0.0, None, "t", "0" * 64)
    with pytest.raises(ValueError, match="finite"):
        Grid(*args, current_mps=np.full((2, 2, 2), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="rows, cols, 2"):
        Grid(*args, current_mps=np.zeros((2, 2), dtype=np.float32))
