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

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.moves import segment_clear_f

MAX_CLEARANCE_CELLS = math.sqrt(2.0) / 4.0


@numba.njit(cache=True, nogil=True)
def _band_clear(occ: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float,
                half: float) -> bool:  # fmt: skip
    if not segment_clear_f(occ, c0, r0, c1, r1):
        return False
    dc = c1 - c0
    dr = r1 - r0
    length = math.sqrt(dc * dc + dr * dr)
    if length == 0.0 or half == 0.0:
        return True
    nc = -dr / length * half
    nr = dc / length * half
    if not segment_clear_f(occ, c0 + nc, r0 + nr, c1 + nc, r1 + nr):
        return False
    return segment_clear_f(occ, c0 - nc, r0 - nr, c1 - nc, r1 - nr)


@numba.njit(cache=True, nogil=True)
def _prune_kernel(occ: NDArray[np.bool_], pts: NDArray[np.float64], limit: NDArray[np.int64],
                  half: float) -> NDArray[np.int64]:  # fmt: skip
    n = pts.shape[0]
    kept = np.empty(n, dtype=np.int64)
    kept[0] = 0
    count = 1
    a = 0
    while a < n - 1:
        b = limit[a]
        while b > a + 1:
            if _band_clear(occ, pts[a, 0], pts[a, 1], pts[b, 0], pts[b, 1], half):
                break
            b -= 1
        kept[count] = b
        count += 1
        a = b
    return kept[:count].copy()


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
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    cells = np.asarray(cells_rc, dtype=np.int64).reshape(-1, 2)
    n = cells.shape[0]
    if n == 1:
        return np.zeros(1, dtype=np.int64)
    keep = np.zeros(n, dtype=bool)
    if must_keep is not None:
        keep |= np.asarray(must_keep, dtype=bool).reshape(n)
    keep[0] = keep[-1] = True
    idx = np.flatnonzero(keep)
    after = np.searchsorted(idx, np.arange(n), side="right").clip(max=len(idx) - 1)
    limit = np.ascontiguousarray(idx[after], dtype=np.int64)
    pts = np.ascontiguousarray(cells[:, ::-1].astype(np.float64) + 0.5)
    return _prune_kernel(occ, pts, limit, float(clearance_cells))
