"""``usvplan check`` in a current: the top speed bounds the speed through the water (issue 19)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from export_fixtures import centre, make_grid, make_plan, make_track
from export_runs import write_run

from usvplan.errors import SafetyError
from usvplan.export.missions.check import check_run
from usvplan.types import Grid


def _with_current(grid: Grid, east_mps: float) -> Grid:
    cur = np.zeros((grid.rows, grid.cols, 2), dtype=np.float32)
    cur[..., 0] = east_mps
    return replace(grid, current_mps=cur)


def _run(tmp_path, grid: Grid, speed: float):  # type: ignore[no-untyped-def]
    lead = make_track(grid, "leader", "leader", [centre(grid, 5, c) for c in (2, 8, 20, 27)],
                      speed)  # fmt: skip
    foll = make_track(grid, "f1", "follower", [centre(grid, 14, c) for c in (2, 14, 27)], speed)
    return write_run(tmp_path / "run", grid, make_plan((lead, foll)))


def test_ground_speed_above_top_speed_passes_in_a_following_current(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = _with_current(make_grid(), 0.6)
    report = check_run(_run(tmp_path, grid, 2.0))
    assert max(v.max_leg_speed_mps for v in report.vessels) == pytest.approx(2.0, rel=1e-3)


def test_ground_speed_above_top_speed_fails_in_still_water(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SafetyError, match="top speed"):
        check_run(_run(tmp_path, make_grid(), 2.0))


def test_a_leg_stemming_the_current_too_fast_fails(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = _with_current(make_grid(), -0.6)
    with pytest.raises(SafetyError, match="through the water"):
        check_run(_run(tmp_path, grid, 1.0))
