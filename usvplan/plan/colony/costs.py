"""Per-move travel-time costs on the 8-grid in a current (issue 19, item 2).

The colony's length index becomes a time index in a current (:mod:`usvplan.plan.current`):
each 8-move (:data:`usvplan.plan.moves.DIRECTIONS_RC`) costs ``l V / g`` still-water cells.
The costs are computed once per plan, ``(rows, cols, 8)`` float32, and passed to the ant
kernel and the heuristics' Dijkstra.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.current import Water, ground_speed
from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH


@kernel
def _move_costs(
    current: NDArray[np.float64], occupancy: NDArray[np.bool_], speed: float
) -> NDArray[np.float32]:
    rows, cols = occupancy.shape
    out = np.full((rows, cols, 8), np.inf, dtype=np.float32)
    for r in range(rows):
        for c in range(cols):
            if occupancy[r, c]:
                continue
            for d in range(8):
                r2 = r + DIRECTIONS_RC[d, 0]
                c2 = c + DIRECTIONS_RC[d, 1]
                if r2 < 0 or c2 < 0 or r2 >= rows or c2 >= cols or occupancy[r2, c2]:
                    continue
                length = STEP_LENGTH[d]
                east = DIRECTIONS_RC[d, 1] / length
                north = -DIRECTIONS_RC[d, 0] / length
                g0 = ground_speed(current[r, c, 0], current[r, c, 1], east, north, speed)
                g1 = ground_speed(current[r2, c2, 0], current[r2, c2, 1], east, north, speed)
                if math.isfinite(g0) and math.isfinite(g1):
                    out[r, c, d] = 0.5 * length * speed / g0 + 0.5 * length * speed / g1
    return out


def move_costs(water: Water, occupancy: NDArray[np.bool_]) -> NDArray[np.float32]:
    """Time index of every 8-move, ``(rows, cols, 8)`` float32 in still-water cells.

    ``[r, c, d]`` is the move from cell ``(r, c)`` in direction ``d``
    (:data:`usvplan.plan.moves.DIRECTIONS_RC`): half its length timed in the start cell's
    current and half in the target's, ``l V / g``; ``inf`` where the target is off the grid
    or an obstacle, or the vessel cannot make the move good in either cell's current. The
    corner and T^h rules are the move graph's (:func:`usvplan.plan.moves.move_allowed`).

    Examples
    --------
    >>> w = Water(np.tile([1.0, 0.0], (1, 3, 1)), 2.0, 1.0)  # 1 m/s east, vessel 2 m/s
    >>> cost = move_costs(w, np.zeros((1, 3), dtype=bool))
    >>> float(cost[0, 1, 2]), float(cost[0, 1, 6])  # east: 3 m/s over the ground; west: 1 m/s
    (0.6666666865348816, 2.0)
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    cur = np.ascontiguousarray(water.current_mps, dtype=np.float64)
    if cur.shape != (*occ.shape, 2):
        raise ValueError(f"current has shape {cur.shape}, the grid {(*occ.shape, 2)}")
    return _move_costs(cur, occ, float(water.water_speed_mps))
