"""A 1.4 km river reach with an island and a current, drawn in code for the current bench.

The reach runs west to east over 1.4 km (a 40 x 150 grid of 10 m cells), 300 m
between its banks, and the river flows east. An island in its middle (500 m
long) splits it into a wide northern arm on the reach's centre line (the
shortest route) flowing 1.4 m/s mid-arm and a narrow southern arm round the
island's far side flowing 0.35 m/s; elsewhere mid-channel runs 1.0 m/s. Across
every section the current falls off towards the banks as ``1 - exp(-d / 15 m)``
with ``d`` the distance to the nearest bank (the bank profile), scaled so the
section's middle runs at its stated speed, and the arms'
speeds blend into the reach's over 100 m at either end of the island.
"""

from __future__ import annotations

import hashlib

import numpy as np
from scipy import ndimage

from usvplan.chart.grid import coordination_cells
from usvplan.types import Cell, Grid

ROWS, COLS = 40, 150
CELL_M = 10.0
BANK_ROWS = (5, 34)  # the reach's water rows (inclusive)
REACH_COLS = (5, 144)  # its water columns (inclusive): 1.4 km
ISLAND_ROWS = (21, 30)  # the island: the wide arm north of it, the narrow arm south
ISLAND_COLS = (50, 99)
NARROW_ROWS = (31, 37)  # the narrow arm bulges south of the reach's bank
MID_MPS = 1.0
WIDE_ARM_MPS = 1.4
NARROW_ARM_MPS = 0.35
BANK_SCALE_M = 15.0
BLEND_M = 100.0
VESSEL_MPS = 1.8
WEST = Cell(20, 8)
EAST = Cell(20, 141)


def reach_water() -> np.ndarray:
    """The reach's water mask (rows, cols)."""
    water = np.zeros((ROWS, COLS), dtype=bool)
    water[BANK_ROWS[0] : BANK_ROWS[1] + 1, REACH_COLS[0] : REACH_COLS[1] + 1] = True
    water[NARROW_ROWS[0] : NARROW_ROWS[1] + 1, ISLAND_COLS[0] - 5 : ISLAND_COLS[1] + 6] = True
    water[ISLAND_ROWS[0] : ISLAND_ROWS[1] + 1, ISLAND_COLS[0] : ISLAND_COLS[1] + 1] = False
    return water


def reach_current(water: np.ndarray) -> np.ndarray:
    """The current (rows, cols, 2) m/s: eastward, the arms' speeds, the bank profile."""
    rows, cols = np.mgrid[0:ROWS, 0:COLS].astype(np.float64)
    # how far inside the island's columns (1 inside, 0 beyond BLEND_M of them)
    outside = np.maximum(ISLAND_COLS[0] - cols, cols - ISLAND_COLS[1]).clip(min=0) * CELL_M
    inside = np.clip(1.0 - outside / BLEND_M, 0.0, 1.0)
    arm = np.where(rows < ISLAND_ROWS[0], WIDE_ARM_MPS, NARROW_ARM_MPS)
    mid = MID_MPS + inside * (arm - MID_MPS)
    bank = ndimage.distance_transform_edt(water) * CELL_M
    profile = 1.0 - np.exp(-bank / BANK_SCALE_M)
    # each section (a column, or one arm of it beside the island) peaks at its stated speed
    in_island = (cols >= ISLAND_COLS[0]) & (cols <= ISLAND_COLS[1])
    section = np.where(in_island, np.where(rows < ISLAND_ROWS[0], 1, 2), 0)
    peak = np.ones_like(profile)
    for c in range(COLS):
        for k in (0, 1, 2):
            cells = water[:, c] & (section[:, c] == k)
            if cells.any():
                peak[cells, c] = profile[cells, c].max()
    speed = mid * profile / peak
    cur = np.zeros((ROWS, COLS, 2), dtype=np.float32)
    cur[..., 0] = np.where(water, speed, 0.0)
    return cur


def reach_grid(current: bool = True) -> Grid:
    """The reach as a :class:`~usvplan.types.Grid` (10 m cells), with its current or without."""
    water = reach_water()
    occ = ~water
    land = occ.astype(np.float32)
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, land, coordination_cells(occ), CELL_M, None, 0.5, 0.0, None,
                "river reach with an island (synthetic)", sha, WEST, EAST,
                current_mps=reach_current(water) if current else None)  # fmt: skip
