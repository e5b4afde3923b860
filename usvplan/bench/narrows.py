"""Charts drawn in code for issue 20: a sound with narrows, a wide S-bend, a delta, an estuary.

- :func:`sound_grid`: a sound of 120 m cells (46 x 32) whose channel runs east,
  turns back north-west round a headland (a bend of about 140°), then east
  again (about 135°) to the goal. Its water (land grown by the clearance
  already) is about 3 cells wide, 2 at the two necks between headlands: a
  triangle at 150 m spacing (its followers about 106 m to either side) has
  room on the reaches and none at the necks and round the bends, where single
  file on the leader's track would back into the leader. Drawn as the
  planner sees it::

      ######################################......##
      ###############################.........G...##
      #######################...#.................##
      ###############.........................######
      ###########.....................##############
      ###########..............#####################
      ###########......#############################
      ############......############################
      ##############.....###########################
      ###############....###########################
      ################.....#########################
      ##################....########################
      ####################...#######################
      #####################....#####################
      #####################......###################
      #######################.....##################
      ########################.....#################
      #########################......###############
      #...............................##############
      #..S............................##############
      #...............................##############

- :func:`s_bend_grid`: a wide S-bend of 4 m cells, 21 cells (84 m) of water, a
  small island (12 m) in its first bend; a triangle at 14 m spacing is about
  20 m wide and has room all the way.

- :func:`delta_grid`: a braided delta of 10 m cells: a river 46 cells wide
  running east, split by three staggered rows of long islands into channels
  4-9 cells (40-90 m) wide that rejoin between the rows; a triangle at 25 m
  spacing is about 36 m wide with its margin, so it fits the wider channels
  and the reaches between the rows, not the narrowest.
- :func:`estuary_grid`: an estuary at coarse cells (100 m): a river mouth
  widening from 6 to 22 cells towards the sea, with four islands in it; a
  triangle at 150 m spacing.

All carry their default start and goal and no geo-reference.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.grid import coordination_cells
from usvplan.types import Cell, Grid

SOUND_CELL_M = 120.0
SOUND_SPACING_M = 150.0
"""The triangle's spacing the sound is drawn for."""
_SOUND_LINE = ((2.0, 26.0), (30.0, 26.0), (12.0, 12.0), (42.0, 8.0))  # (col, row) vertices
_SOUND_NECKS = ((21.0, 18.0), (28.0, 8.0))
S_BEND_CELL_M = 4.0
S_BEND_SPACING_M = 14.0


def _segment_distance(
    r: NDArray[np.float64], c: NDArray[np.float64], a: tuple[float, float], b: tuple[float, float]
) -> NDArray[np.float64]:
    """Distance (cells) of every cell centre to the segment ``a -> b`` (col, row)."""
    d = np.array(b) - np.array(a)
    t = np.clip(((c - a[0]) * d[0] + (r - a[1]) * d[1]) / float(d @ d), 0.0, 1.0)
    return np.asarray(np.hypot(c - (a[0] + t * d[0]), r - (a[1] + t * d[1])), dtype=np.float64)


def _grid(water: NDArray[np.bool_], cell_m: float, name: str, start: Cell, goal: Cell) -> Grid:
    occ = ~water
    sha = hashlib.sha256(occ.tobytes()).hexdigest()
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), cell_m, None, 0.5, 0.0,
                None, name, sha, start, goal)  # fmt: skip


def sound_grid() -> Grid:
    """The sound with two necks and two sharp bends (120 m cells)."""
    r, c = np.mgrid[0:32, 0:46].astype(np.float64)
    d = np.full(r.shape, np.inf)
    for a, b in zip(_SOUND_LINE[:-1], _SOUND_LINE[1:], strict=True):
        d = np.minimum(d, _segment_distance(r, c, a, b))
    half = np.full(r.shape, 1.6)
    for col, row in _SOUND_NECKS:
        half[np.hypot(c - col, r - row) < 3.0] = 1.0
    water = d <= half
    water[:, :1] = False
    water[:, -1:] = False
    return _grid(water, SOUND_CELL_M, "sound with narrows (synthetic)", Cell(26, 3), Cell(8, 40))


def s_bend_grid() -> Grid:
    """The wide S-bend with a small island (4 m cells)."""
    rows, cols = 90, 200
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    fine = np.linspace(0.0, cols - 1.0, 4 * cols)
    centre = 45.0 + 25.0 * np.sin(2.0 * np.pi * (fine - 20.0) / 160.0)
    d = np.full(r.shape, np.inf)
    for rr, cc in zip(centre, fine, strict=True):
        d = np.minimum(d, np.hypot(r - rr, c - cc))
    water = d <= 10.5
    island_col = 60.0
    island_row = 45.0 + 25.0 * np.sin(2.0 * np.pi * (island_col - 20.0) / 160.0)
    water &= np.hypot(r - island_row, c - island_col) > 1.5
    water[:, :2] = False
    water[:, -2:] = False

    def on_line(col: int) -> Cell:
        return Cell(int(round(45.0 + 25.0 * np.sin(2.0 * np.pi * (col - 20.0) / 160.0))), col)

    return _grid(water, S_BEND_CELL_M, "wide S-bend with an island (synthetic)", on_line(4),
                 on_line(cols - 5))  # fmt: skip


DELTA_CELL_M = 10.0
DELTA_SPACING_M = 25.0
_DELTA_ISLANDS = (  # (col, row, half-length, half-width) cells, three staggered rows
    (40, 14, 14, 2.5), (40, 30, 14, 3.0), (40, 44, 12, 2.0),
    (85, 8, 12, 2.0), (85, 22, 15, 3.0), (85, 37, 13, 2.5),
    (130, 15, 13, 3.0), (130, 29, 12, 2.0), (130, 42, 10, 2.0),
)
ESTUARY_CELL_M = 100.0
ESTUARY_SPACING_M = 150.0
_ESTUARY_ISLANDS = ((30, 22, 2.5, 1.5), (45, 15, 3.0, 1.8), (47, 29, 3.5, 2.0), (62, 22, 4.0, 2.5))


Island = tuple[float, float, float, float]
"""An elliptical island: (col, row, half-length, half-width), cells."""


def _islands(r: NDArray[np.float64], c: NDArray[np.float64],
             islands: tuple[Island, ...]) -> NDArray[np.bool_]:  # fmt: skip
    """Cells inside any of the elliptical islands ``(col, row, half-length, half-width)``."""
    land = np.zeros(r.shape, dtype=bool)
    for col, row, a, b in islands:
        land |= ((c - col) / a) ** 2 + ((r - row) / b) ** 2 <= 1.0
    return land


def delta_grid() -> Grid:
    """The braided delta: three staggered rows of islands in a river 46 cells wide (10 m)."""
    rows, cols = 56, 170
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    centre = 27.0 + 3.0 * np.sin(2.0 * np.pi * c / 170.0)
    water = (np.abs(r - centre) <= 23.0) & ~_islands(r, c, _DELTA_ISLANDS)
    water[:, :1] = False
    water[:, -1:] = False
    return _grid(water, DELTA_CELL_M, "braided delta (synthetic)", Cell(27, 4), Cell(27, cols - 5))


def estuary_grid() -> Grid:
    """The estuary with four islands at coarse cells (100 m), widening towards the sea (east)."""
    rows, cols = 44, 84
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    centre = 22.0 + 4.0 * np.sin(2.0 * np.pi * c / 60.0)
    half = 3.0 + 8.0 * np.clip(c / (cols - 10.0), 0.0, 1.0)
    water = (np.abs(r - centre) <= half) & ~_islands(r, c, _ESTUARY_ISLANDS)
    water[:, :1] = False
    water[:, -1:] = False
    goal_row = int(round(22.0 + 4.0 * np.sin(2.0 * np.pi * (cols - 4) / 60.0)))
    return _grid(water, ESTUARY_CELL_M, "estuary with islands at coarse cells (synthetic)",
                 Cell(22, 3), Cell(goal_row, cols - 4))  # fmt: skip


NARROWS_CHARTS: dict[str, tuple[str, Callable[[], Grid], float]] = {
    "sound": ("sound with narrows and two sharp bends", sound_grid, SOUND_SPACING_M),
    "s-bend": ("wide S-bend with a small island", s_bend_grid, S_BEND_SPACING_M),
    "delta": ("braided delta", delta_grid, DELTA_SPACING_M),
    "estuary": ("estuary with islands at coarse cells", estuary_grid, ESTUARY_SPACING_M),
}
"""The crew bench's cases of these charts by name: (label, grid, triangle spacing m)."""
