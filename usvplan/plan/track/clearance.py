"""Turning-point pruning that keeps a clearance from obstacles (TPOA variant, paper eq. 20).

The paper's G(Ta, Tb) (eq. 20) only asks that the straight segment touch no
obstacle; a pruned leg may then graze an obstacle corner at any small
distance, which a real vessel, off its track by its tracking error, would hit.
Here a leg is accepted only when the segment *and its two parallel copies
``clearance`` cells to either side* touch no obstacle cell (closed squares,
:func:`usvplan.plan.moves.segment_clear_f`). For ``clearance < sqrt(2)/4`` cell
that is the same as the whole band of half-width ``clearance`` around the leg
being free: a unit square meeting the band's interior without crossing either
edge line would have to fit inside a band narrower than itself, and the ends
of the band lie within ``clearance * sqrt(2) < 0.5`` of a free cell centre,
closer than any obstacle square.

The search is Algorithm 2's: from each kept point jump to the farthest later
point in sight, never past a ``must_keep`` point (waits on the fleet's clock).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt

from usvplan.plan.track.prune import tpoa_prune

MAX_CLEARANCE_CELLS = math.sqrt(2.0) / 4.0


def prune_with_clearance(
    occupancy: NDArray[np.bool_],
    cells_rc: ArrayLike,
    *,
    clearance_cells: float,
    must_keep: NDArray[np.bool_] | None = None,
) -> NDArray[np.int64]:
    """Indices of the cells of a path kept by clearance-aware TPOA.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    cells_rc : (n, 2) int
        The path (row, col), consecutive cells a legal move apart or equal.
    clearance_cells : float
        Least distance of a pruned leg from any obstacle cell, in cells, in
        ``[0, sqrt(2)/4]``; 0 is the paper's eq. 20.
    must_keep : (n,) bool, optional
        Points that may not be dropped; the ends are always kept.

    Returns
    -------
    (k,) int64
        Increasing indices, first 0 and last ``n - 1``. A leg between two
        consecutive cells of the input is always kept as it is (the input's
        own legs are never pruned below their own clearance).

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool); occ[2, 2] = True
    >>> path = [[0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [1, 4], [2, 4], [3, 4], [4, 4]]
    >>> prune_with_clearance(occ, path, clearance_cells=0.0).tolist()  # passes 0.22 cell off
    [0, 6, 8]
    >>> prune_with_clearance(occ, path, clearance_cells=0.3).tolist()
    [0, 5, 8]
    """
    if not 0.0 <= clearance_cells <= MAX_CLEARANCE_CELLS:
        raise ValueError(
            f"clearance_cells {clearance_cells} must be in [0, {MAX_CLEARANCE_CELLS:.3f}]"
        )
    return tpoa_prune(occupancy, cells_rc, must_keep=must_keep, clearance_cells=clearance_cells)


def room_mask(occupancy: NDArray[np.bool_], half_cells: float) -> NDArray[np.bool_]:
    """Cells where the water has room for a formation ``half_cells`` wide to either side.

    A cell has room when some point within ``half_cells`` of its centre is at
    least ``half_cells`` from every obstacle square (centre-to-centre distance
    less half a cell): a formation that wide fits there, centred near the cell,
    whichever way it faces (issue 20's "where the water had room").

    Examples
    --------
    >>> occ = np.ones((9, 12), dtype=bool); occ[2:7, 1:11] = False  # 5 cells of water
    >>> int(room_mask(occ, 2.0).sum())  # 4 cells wide: all 50 water cells but the 12 in corners
    38
    >>> bool(room_mask(occ, 3.0).any())  # 6 cells wide do not fit in 5
    False
    """
    occ = np.asarray(occupancy, dtype=bool)
    if not occ.any():
        return np.ones(occ.shape, dtype=bool)
    pad = np.pad(occ, 1, constant_values=True)  # off the chart counts as obstacle
    dist = np.asarray(distance_transform_edt(~pad), dtype=np.float64)[1:-1, 1:-1] - 0.5
    centres: NDArray[np.bool_] = dist >= half_cells - 1e-9
    if not centres.any():
        return np.zeros(occ.shape, dtype=bool)
    near = np.asarray(distance_transform_edt(~centres), dtype=np.float64) <= half_cells + 1e-9
    out: NDArray[np.bool_] = near & ~occ
    return out
