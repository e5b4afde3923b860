"""A cross-section of the channel that no vessel of a given speed can stem.

A vessel making ``V`` through the water can hold a ground direction ``d`` in a cell only where
the ground-speed law gives a positive speed along ``d`` (it crabs against the cross-current;
:func:`usvplan.plan.current.ground_speed_mps`, passed in by the caller so the chart stage does
not import the planner). Over the water cells, a move to one of the 8 neighbours is possible
when the vessel can hold its direction in both cells; the cells reachable from the start are
found breadth-first. When the goal is reachable in still water but not in the current, the
boundary of the reachable water is a cross-section where every cell's current runs at least
``V`` against the way the vessel must go: the plan is refused there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.chart.current.place import cell_place
from usvplan.errors import PlanningError
from usvplan.types import Cell, Grid

#: ``ground_speed(current (..., 2), direction (..., 2), speed) -> (...)``, NaN where blocked.
GroundSpeed = Callable[[ArrayLike, ArrayLike, ArrayLike], NDArray[np.float64]]

_MOVES = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))


@dataclass(frozen=True, slots=True)
class Section:
    """Where a current stops a vessel.

    Attributes
    ----------
    cells_rc : (n, 2) int
        The water cells just beyond the vessel's reach (row, col).
    worst : Cell
        The section's fastest cell.
    min_speed_mps, max_speed_mps : float
        Current speeds over the section.
    """

    cells_rc: NDArray[np.int64] = field(repr=False)
    worst: Cell
    min_speed_mps: float
    max_speed_mps: float


def unstemmable_section(
    grid: Grid,
    current_mps: NDArray[np.floating],
    start: Cell,
    goal: Cell,
    speed_mps: float,
    ground_speed: GroundSpeed,
) -> Section | None:
    """The section that stops a vessel of ``speed_mps`` from ``start`` to ``goal``, or None.

    None also when the goal is out of reach in still water (another check's business) or the
    start or goal is not water.
    """
    free = ~grid.occupancy
    if not (grid.contains(start) and grid.contains(goal)) or not (
        free[start.row, start.col] and free[goal.row, goal.col]
    ):
        return None
    still = _reach(free, np.zeros_like(current_mps, dtype=np.float64), start, speed_mps,
                   ground_speed)
    if not still[goal.row, goal.col]:
        return None
    reached = _reach(free, np.asarray(current_mps, dtype=np.float64), start, speed_mps,
                     ground_speed)
    if reached[goal.row, goal.col]:
        return None
    near = np.zeros_like(reached)
    for dr, dc in _MOVES:
        near |= _shift(reached, dr, dc)
    beyond = near & free & ~reached
    cells = np.argwhere(beyond)
    speed = np.hypot(current_mps[..., 0], current_mps[..., 1])[beyond]
    k = int(np.argmax(speed))
    return Section(cells.astype(np.int64), Cell(int(cells[k, 0]), int(cells[k, 1])),
                   float(speed.min()), float(speed.max()))


def check_stemmable(
    grid: Grid,
    start: Cell,
    goal: Cell,
    speed_mps: float,
    ground_speed: GroundSpeed,
    *,
    who: str = "a vessel",
) -> None:
    """Refuse a plan whose route crosses a section the vessels cannot stem.

    Raises
    ------
    PlanningError
        Naming the section's fastest cell and its position, the speeds there and ``speed_mps``.
    """
    if grid.current_mps is None:
        return
    section = unstemmable_section(grid, grid.current_mps, start, goal, speed_mps, ground_speed)
    if section is None:
        return
    raise PlanningError(
        f"the current cannot be stemmed: from start ({start.row}, {start.col}) to goal "
        f"({goal.row}, {goal.col}) every way crosses water running "
        f"{section.min_speed_mps:.2f}-{section.max_speed_mps:.2f} m/s against {who} making "
        f"{speed_mps:.2f} m/s through the water, across the channel at "
        f"{cell_place(grid, section.worst.row, section.worst.col)} "
        f"({len(section.cells_rc)} cells); plan downstream, or with faster vessels"
    )


def _reach(
    free: NDArray[np.bool_],
    current: NDArray[np.float64],
    start: Cell,
    speed_mps: float,
    ground_speed: GroundSpeed,
) -> NDArray[np.bool_]:
    """Cells reachable from ``start`` by moves the vessel can hold in both cells."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    rows, cols = free.shape
    ids = np.arange(rows * cols).reshape(rows, cols)
    tails, heads = [], []
    for dr, dc in _MOVES:
        d = np.array([dc, -dr], dtype=np.float64) / np.hypot(dr, dc)  # east, north
        holds = np.isfinite(ground_speed(current, d, speed_mps)) & free
        src = (slice(max(0, -dr), rows - max(0, dr)), slice(max(0, -dc), cols - max(0, dc)))
        dst = (slice(max(0, dr), rows + min(0, dr)), slice(max(0, dc), cols + min(0, dc)))
        ok = holds[src] & holds[dst]
        tails.append(ids[src][ok])
        heads.append(ids[dst][ok])
    tail, head = np.concatenate(tails), np.concatenate(heads)
    graph = coo_matrix((np.ones(tail.size), (tail, head)), shape=(rows * cols,) * 2).tocsr()
    order = breadth_first_order(graph, int(ids[start.row, start.col]), directed=True,
                                return_predecessors=False)
    reached = np.zeros(rows * cols, dtype=bool)
    reached[order] = True
    return reached.reshape(rows, cols)


def _shift(mask: NDArray[np.bool_], dr: int, dc: int) -> NDArray[np.bool_]:
    """``mask`` moved by (dr, dc) cells, False shifted in."""
    out = np.zeros_like(mask)
    rows, cols = mask.shape
    src = (slice(max(0, -dr), rows - max(0, dr)), slice(max(0, -dc), cols - max(0, dc)))
    dst = (slice(max(0, dr), rows + min(0, dr)), slice(max(0, dc), cols + min(0, dc)))
    out[dst] = mask[src]
    return out
