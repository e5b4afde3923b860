"""The block of the chart a colony can use: its start's water and a rim (issue 23, item 2).

An ant moves to one of the 8 neighbours of its cell, so it never leaves the 8-connected
water region of its start. The colony's per-cell state (pheromone on 8 headings, the
heuristics, tabu stamps and move costs: about 250 bytes a cell) is therefore sized to that
region's bounding box grown by one cell of the chart, so that every cell an ant can stand
on sees the same neighbours (land, or the chart's edge) as on the whole chart. Every cell
left out is land or water the start cannot reach, which the colony closes anyway, so the
colony's results are the whole chart's, moved by the window's corner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import label

_EIGHT = np.ones((3, 3), dtype=bool)
_T = TypeVar("_T", bound=np.generic)


@dataclass(frozen=True)
class ColonyWindow:
    """Rows ``r0:r1`` and columns ``c0:c1`` of the chart."""

    r0: int
    r1: int
    c0: int
    c1: int

    @property
    def cells(self) -> int:
        """Cells in the window."""
        return (self.r1 - self.r0) * (self.c1 - self.c0)

    def grown(self, cells: int, rows: int, cols: int) -> ColonyWindow:
        """The window with ``cells`` more on every side, within a ``rows x cols`` chart."""
        return ColonyWindow(max(self.r0 - cells, 0), min(self.r1 + cells, rows),
                            max(self.c0 - cells, 0), min(self.c1 + cells, cols))

    def crop(self, a: NDArray[_T]) -> NDArray[_T]:
        """The window of a per-cell array (its first two axes), C-contiguous."""
        return np.ascontiguousarray(a[self.r0:self.r1, self.c0:self.c1])

    def to_window(self, rc: tuple[int, int]) -> tuple[int, int]:
        """A chart cell in the window's frame."""
        return rc[0] - self.r0, rc[1] - self.c0

    def to_chart(self, cells_rc: NDArray[np.integer[Any]]) -> NDArray[np.int64]:
        """Window cells ``(n, 2)`` in the chart's frame."""
        return np.asarray(cells_rc, dtype=np.int64) + np.array([self.r0, self.c0], dtype=np.int64)


def colony_window(occupancy: NDArray[np.bool_], start_rc: tuple[int, int],
                  goal_rc: tuple[int, int]) -> ColonyWindow | None:
    """The window round the start's water, or None when the goal lies in other water.

    Examples
    --------
    >>> occ = np.ones((6, 8), dtype=bool); occ[2, 1:4] = False; occ[4, 6] = False
    >>> colony_window(occ, (2, 1), (2, 3))
    ColonyWindow(r0=1, r1=4, c0=0, c1=5)
    >>> colony_window(occ, (2, 1), (4, 6)) is None
    True
    """
    labels, _ = label(~occupancy, structure=_EIGHT)
    mine = labels == labels[start_rc]
    del labels
    if not mine[goal_rc]:
        return None
    rows = np.flatnonzero(mine.any(axis=1))
    cols = np.flatnonzero(mine.any(axis=0))
    n_rows, n_cols = occupancy.shape
    return ColonyWindow(max(int(rows[0]) - 1, 0), min(int(rows[-1]) + 2, n_rows),
                        max(int(cols[0]) - 1, 0), min(int(cols[-1]) + 2, n_cols))
