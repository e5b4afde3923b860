"""A winding synthetic channel with islands and a narrows, drawn in code for the fleet bench.

The channel meanders in three bends (a sine of two and a half periods) across
a 100 x 180 grid of 10 m cells. It is 17 cells wide except at a narrows of 5
cells in its middle bend, and two islands sit in its first and last bends (a
fleet passes each on one side). Its default start and goal are the channel's
two ends, on the centre line. A triangle at 20 m spacing (2 cells, a slot
about 1.4 cells to the side) holds its slots in the open channel and must go
single file through the narrows, which is what the crew figures measure.
"""

from __future__ import annotations

import hashlib

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.grid import coordination_cells
from usvplan.types import Cell, Grid

ROWS, COLS = 100, 180
CELL_M = 10.0
HALF_WIDTH_CELLS = 8.5
NARROWS_HALF_WIDTH_CELLS = 2.5
ISLAND_RADIUS_CELLS = 2.5


def _centre_row(col: NDArray[np.float64]) -> NDArray[np.float64]:
    """The channel's centre line, row as a function of column."""
    return 50.0 + 28.0 * np.sin(2.0 * np.pi * (col - 10.0) / 128.0)


def winding_channel_grid() -> Grid:
    """The winding channel as a :class:`~usvplan.types.Grid` (10 m cells, no geo-reference)."""
    rows, cols = np.mgrid[0:ROWS, 0:COLS].astype(np.float64)
    fine = np.linspace(0.0, COLS - 1.0, 4 * COLS)
    line = np.stack([_centre_row(fine), fine], axis=1)
    # distance of every cell centre to the centre line (sampled densely)
    d = np.full(rows.shape, np.inf)
    for r, c in line:
        d = np.minimum(d, np.hypot(rows - r, cols - c))
    half = np.full(rows.shape, HALF_WIDTH_CELLS)
    narrows = np.abs(cols - 90.0) < 6.0
    half[narrows] = NARROWS_HALF_WIDTH_CELLS
    water = d <= half
    for col in (42.0, 138.0):
        centre = (_centre_row(np.array([col]))[0], col)
        water &= np.hypot(rows - centre[0], cols - centre[1]) > ISLAND_RADIUS_CELLS
    water[:, :2] = False
    water[:, -2:] = False
    land = (~water).astype(np.float32)
    occ = ~water
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    start_col, goal_col = 3, COLS - 4
    start = Cell(int(round(float(_centre_row(np.array([start_col]))[0]))), start_col)
    goal = Cell(int(round(float(_centre_row(np.array([goal_col]))[0]))), goal_col)
    return Grid(occ, land, coordination_cells(occ), CELL_M, None, 0.5, 0.0, None,
                "winding_channel (synthetic)", sha, start, goal)  # fmt: skip
