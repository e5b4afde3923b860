"""The colony's path refined for time in a corridor round it (issue 19, item 2).

The colony chooses the way round every obstacle (which arm of a river, which side
of an island), but its ants walk a sampled path: a cell off the slack water by a
bank here, a zigzag across the fast mid-channel there, each costing time in a
current. Here the least-time 8-move path (:func:`usvplan.plan.colony.costs.move_costs`,
Dijkstra from the goal, :func:`usvplan.plan.colony.heuristic.time_to_go`) is found
inside a corridor of :data:`CORRIDOR_CELLS` cells round the colony's path: a local
search that keeps the colony's choice of route, since a corridor that narrow
cannot reach round an obstacle the colony passed on its other side unless the
colony's path already touches it there.

Only with a current: in still water the colony's path is used as it is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.colony.costs import move_costs
from usvplan.plan.colony.heuristic import time_to_go
from usvplan.plan.current import Water
from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, move_allowed

CORRIDOR_CELLS = 3
"""The corridor reaches this many cells (Chebyshev) either side of the colony's path."""


@kernel
def _descend(
    occupancy: NDArray[np.bool_], cost: NDArray[np.float32], value: NDArray[np.float64],
    r0: int, c0: int, gr: int, gc: int,
) -> NDArray[np.int64]:  # fmt: skip
    """The least-time path from ``(r0, c0)`` down ``value`` to the goal (empty if stuck)."""
    rows, cols = occupancy.shape
    out = np.empty((rows * cols, 2), dtype=np.int64)
    out[0, 0], out[0, 1] = r0, c0
    n = 1
    r, c = r0, c0
    while (r != gr or c != gc) and n < rows * cols:
        best = np.inf
        bd = -1
        for d in range(8):
            if not move_allowed(occupancy, occupancy, r, c, d, False):
                continue
            step = float(cost[r, c, d])
            if not np.isfinite(step):
                continue
            v = step + value[r + DIRECTIONS_RC[d, 0], c + DIRECTIONS_RC[d, 1]]
            if v < best:
                best, bd = v, d
        if bd < 0 or not best < value[r, c] + 1e-6 * (1.0 + value[r, c]):
            return out[:0]
        r += DIRECTIONS_RC[bd, 0]
        c += DIRECTIONS_RC[bd, 1]
        out[n, 0], out[n, 1] = r, c
        n += 1
    if r != gr or c != gc:
        return out[:0]
    return out[:n].copy()


def corridor(shape: tuple[int, int], cells_rc: NDArray[np.int64], radius: int) -> NDArray[np.bool_]:
    """Cells within ``radius`` (Chebyshev) of any cell of the path."""
    band = np.zeros(shape, dtype=bool)
    for r, c in np.asarray(cells_rc, dtype=np.int64):
        band[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1] = True
    return band


def refine_in_corridor(occupancy: NDArray[np.bool_], cells_rc: NDArray[np.int64], water: Water,
                       *, radius: int = CORRIDOR_CELLS) -> NDArray[np.int64] | None:  # fmt: skip
    """The least-time 8-move path between the path's ends inside its corridor, or None.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        Obstacle cells.
    cells_rc : (n, 2) int
        The colony's cell path (row, col), start to goal.
    water : Water
        The current and the planned speed through the water.
    radius : int
        Corridor half-width, cells.

    Returns
    -------
    (m, 2) int64 or None
        The path (start and goal kept); None when the corridor has none.

    Examples
    --------
    >>> occ = np.zeros((3, 6), dtype=bool)
    >>> cur = np.zeros((3, 6, 2)); cur[1, :, 0] = 1.0  # the middle row flows east
    >>> path = np.array([[1, c] for c in range(5, -1, -1)])  # upstream along it
    >>> got = refine_in_corridor(occ, path, Water(cur, 2.0, 1.0))
    >>> bool((got[1:-1, 0] != 1).all())  # off the fast row
    True
    """
    occ = np.asarray(occupancy, dtype=bool)
    cells = np.asarray(cells_rc, dtype=np.int64)
    if len(cells) < 3:
        return None
    inside = occ | ~corridor(occ.shape, cells, int(radius))
    inside = np.ascontiguousarray(inside)
    cost = move_costs(water, inside)
    goal = (int(cells[-1, 0]), int(cells[-1, 1]))
    value = time_to_go(inside, np.zeros_like(inside), goal, cost, use_coordination=False)
    r0, c0 = int(cells[0, 0]), int(cells[0, 1])
    if not np.isfinite(value[r0, c0]):
        return None
    path = _descend(inside, cost, value, r0, c0, *goal)
    if len(path) < 2:
        return None
    return path
