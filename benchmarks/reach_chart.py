"""A drawn river reach: a winding channel of fixed width in a chart padded with land and lakes.

The same reach (same route) can be drawn into charts of different areas: ``pad`` adds land
(with a few far lakes) round it, so a stage whose work depends on the chart's area, not on
the route, shows up at once (issue 23).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.grid import coordination_cells
from usvplan.types import Cell, GeoRef, Grid


def reach_mask(length_cells: int, width_cells: float, *, bends: float = 3.0,
               amplitude_cells: float = 12.0, pad: int = 0) -> NDArray[np.bool_]:  # fmt: skip
    """Land mask (True = land) of a channel winding from west to east, ``pad`` cells of margin.

    The channel's centreline is ``row = mid + amplitude * sin(2 pi bends col / length)``;
    lakes are dug in the padding far (more than ``8 * width``) from the channel.
    """
    height = int(2 * amplitude_cells + 4 * width_cells + 8)
    rows, cols = height + 2 * pad, length_cells + 2 * pad
    rr = np.arange(rows, dtype=np.float64)[:, None]
    cc = np.arange(cols, dtype=np.float64)[None, :]
    x = np.clip(cc - pad, 0.0, length_cells - 1.0)
    centre = pad + height / 2.0 + amplitude_cells * np.sin(2.0 * math.pi * bends * x / length_cells)
    water = np.abs(rr - centre) <= width_cells / 2.0
    water &= (cc >= pad) & (cc < pad + length_cells)
    if pad > 0:  # far lakes: water the route can never reach, which a whole-chart stage visits
        lake = ((rr % 40) < 25) & ((cc % 40) < 25)
        far = np.abs(rr - centre) > 8 * width_cells + amplitude_cells
        water |= lake & far
    return ~water


def reach_grid(length_cells: int, width_cells: float, *, cell_m: float = 25.0,
               pad: int = 0, bends: float = 3.0) -> Grid:  # fmt: skip
    """A geo-referenced :class:`Grid` of :func:`reach_mask`, start and goal at the reach's ends."""
    land = reach_mask(length_cells, width_cells, bends=bends, pad=pad)
    rows = land.shape[0]

    def mid_water(col: int) -> Cell:
        free = np.flatnonzero(~land[:, col])
        return Cell(int(free[len(free) // 2]), col)

    start, goal = mid_water(pad + 2), mid_water(pad + length_cells - 3)
    deg_lat = cell_m / 111_320.0
    lat0 = 30.0
    deg_lon = cell_m / (111_320.0 * math.cos(math.radians(lat0)))
    georef = GeoRef("EPSG:4326", (114.0, deg_lon, 0.0, lat0 + rows * deg_lat, 0.0, -deg_lat))
    return Grid(land, land.astype(np.float32), coordination_cells(land), cell_m, 1.0, 0.5, 0.0,
                georef, f"reach_{length_cells}x{width_cells:g}_pad{pad}.png", "0" * 64,
                default_start=start, default_goal=goal)  # fmt: skip
