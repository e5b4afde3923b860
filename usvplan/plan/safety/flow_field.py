"""The current at any plane point: bilinear between the cell centres of ``Grid.current_mps``.

One sampler for every stage that sails in the current, so the schedule's clock
(:mod:`usvplan.plan.fleet.ground_speed`), the plan's check simulation
(:mod:`usvplan.plan.safety.simulate`) and the simulated boat see the same water.

Cell ``(r, c)`` has its centre at ``x = (c + 1/2) h``, ``y = (rows - r - 1/2) h``
(``h`` the cell size); between centres the current is bilinear, beyond the outer
centres it is held. Obstacle cells carry zero current (:class:`usvplan.types.Grid`),
so the flow tapers to zero across the last half cell before a bank.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.current import current_bilinear
from usvplan.plan.jit import kernel
from usvplan.types import Grid


@kernel
def current_at(cur: NDArray[np.float64], x: float, y: float, cell: float) -> tuple[float, float]:
    """The current ``(u east, v north)`` m/s at plane point ``(x, y)`` m (bilinear).

    :func:`usvplan.plan.current.current_bilinear` at the point's grid coordinates, so the
    planner's time costs and every sailing stage sample the same water.
    """
    return current_bilinear(cur, x / cell, cur.shape[0] - y / cell)


@kernel
def _currents_at(
    cur: NDArray[np.float64], xy: NDArray[np.float64], cell: float
) -> NDArray[np.float64]:
    out = np.empty((xy.shape[0], 2))
    for i in range(xy.shape[0]):
        out[i, 0], out[i, 1] = current_at(cur, xy[i, 0], xy[i, 1], cell)
    return out


def grid_current(grid: Grid) -> NDArray[np.float64] | None:
    """The grid's current as a C-contiguous float64 array, or None for still water (all zero)."""
    cur = grid.current_mps
    if cur is None or not bool(np.any(cur)):
        return None
    return np.ascontiguousarray(cur, dtype=np.float64)


def currents_at(cur: NDArray[np.float64], xy_m: ArrayLike, cell_m: float) -> NDArray[np.float64]:
    """The current (..., 2) m/s at plane points ``xy_m`` (..., 2) m.

    Examples
    --------
    >>> cur = np.zeros((2, 2, 2)); cur[:, 1, 0] = 1.0   # the east column flows east at 1 m/s
    >>> currents_at(cur, [[1.0, 1.0], [0.5, 1.0], [0.0, 0.0]], 1.0).tolist()
    [[0.5, 0.0], [0.0, 0.0], [0.0, 0.0]]
    """
    pts = np.asarray(xy_m, dtype=np.float64)
    flat = np.ascontiguousarray(pts.reshape(-1, 2))
    return _currents_at(cur, flat, float(cell_m)).reshape(pts.shape)
