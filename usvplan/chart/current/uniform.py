"""A uniform current: one speed flowing toward one bearing over all the water."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.types import Grid


def uniform_field(grid: Grid, speed_mps: float, toward_deg: float) -> NDArray[np.float64]:
    """``(rows, cols, 2)``: ``speed_mps`` toward ``toward_deg`` (clockwise from north), 0 on land.

    Examples
    --------
    >>> from usvplan.types import Grid
    >>> g = Grid(np.zeros((1, 1), bool), np.zeros((1, 1), np.float32), np.zeros((1, 1), bool),
    ...          1.0, None, 0.05, 0.0, None, "x", "")
    >>> uniform_field(g, 2.0, 90.0).round(6).tolist()  # toward the east
    [[[2.0, 0.0]]]
    """
    theta = math.radians(toward_deg)
    uv = np.zeros((grid.rows, grid.cols, 2), dtype=np.float64)
    uv[..., 0] = speed_mps * math.sin(theta)
    uv[..., 1] = speed_mps * math.cos(theta)
    uv[grid.occupancy] = 0.0
    return uv
