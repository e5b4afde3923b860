"""TPOA turning-point pruning (paper 5.1, eq. 20, Algorithm 2).

From each kept point the pruning jumps to the farthest later point of the path
that it sees (eq. 20: ``G(Ta, Tb) = 1`` when the straight segment between the
two cell centres touches no obstacle cell, corners included, and stays on the
grid; :func:`usvplan.plan.moves.segment_clear_f`). Algorithm 2 scans ``b`` from
the end of the path down to ``a + 1`` and keeps the first ``b`` in sight; the
points between ``a`` and ``b`` are dropped.

Dropping points replaces a sub-path by the straight segment between its ends,
so by the triangle inequality the pruned path is never longer than the input.

For a vessel on the fleet's common clock (DESIGN.md, Smoothing) some points
must survive: where it waits (a repeated cell) the kept path has to hold it
there for the waiting ticks, and where its speed changes a leg may not blend two
speeds. ``must_keep`` names such points; :func:`timing_keep_mask` builds it from
the tick-indexed cells. The pruning never jumps over a ``must_keep`` point.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.moves import segment_clear_f


@numba.njit(cache=True, nogil=True)
def _tpoa_kernel(
    occupancy: NDArray[np.bool_], points_cr: NDArray[np.float64], limit: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Kept indices: from ``a`` the farthest ``b <= limit[a]`` in sight (Algorithm 2)."""
    n = points_cr.shape[0]
    kept = np.empty(n, dtype=np.int64)
    kept[0] = 0
    count = 1
    a = 0
    while a < n - 1:
        b = limit[a]
        while b > a + 1:
            if segment_clear_f(
                occupancy, points_cr[a, 0], points_cr[a, 1], points_cr[b, 0], points_cr[b, 1]
            ):
                break
            b -= 1
        kept[count] = b
        count += 1
        a = b
    return kept[:count].copy()


def _check_cells(occupancy: NDArray[np.bool_], cells_rc: ArrayLike) -> NDArray[np.int64]:
    occ = np.asarray(occupancy)
    if occ.ndim != 2:
        raise ValueError(f"occupancy must be a 2-D array, got shape {occ.shape}")
    cells = np.asarray(cells_rc)
    if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] == 0:
        raise ValueError(f"cells_rc must have shape (n>0, 2), got {cells.shape}")
    if not np.issubdtype(cells.dtype, np.integer):
        raise ValueError(f"cells_rc must be integer (row, col) cells, got dtype {cells.dtype}")
    rows, cols = occ.shape
    off = (cells[:, 0] < 0) | (cells[:, 0] >= rows) | (cells[:, 1] < 0) | (cells[:, 1] >= cols)
    if off.any():
        i = int(np.argmax(off))
        raise ValueError(f"path cell {i} {tuple(cells[i])} lies off the {rows}x{cols} grid")
    on_obstacle = occ[cells[:, 0], cells[:, 1]].astype(bool)
    if on_obstacle.any():
        i = int(np.argmax(on_obstacle))
        raise ValueError(f"path cell {i} {tuple(cells[i])} is an obstacle cell")
    return cells.astype(np.int64)


def tpoa_prune(
    occupancy: NDArray[np.bool_],
    cells_rc: ArrayLike,
    *,
    must_keep: NDArray[np.bool_] | None = None,
) -> NDArray[np.int64]:
    """Indices of the points of a cell path kept by TPOA (paper eq. 20, Algorithm 2).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    cells_rc : (n, 2) int
        The path as grid cells (row, col); consecutive cells may repeat (a wait).
        Every consecutive pair must be in sight of each other (legal 8-moves are).
    must_keep : (n,) bool, optional
        Points the pruning may not drop (waits, speed changes; see
        :func:`timing_keep_mask`). The endpoints are always kept.

    Returns
    -------
    (k,) int64
        Strictly increasing indices into ``cells_rc``, first 0 and last ``n - 1``;
        every segment between consecutive kept cell centres is clear of
        obstacles (closed squares) and on the grid.

    Raises
    ------
    ValueError
        When a cell is off the grid or an obstacle, or two consecutive cells
        are not in sight of each other (the input is not a path).

    References
    ----------
    Yang, Fu et al., "LF-ACO: an effective formation path planning for
    multi-mobile robot", section 5.1, eq. 20 and Algorithm 2.

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> tpoa_prune(occ, [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]).tolist()
    [0, 2, 4]
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    cells = _check_cells(occ, cells_rc)
    n = cells.shape[0]
    points_cr = np.ascontiguousarray(cells[:, ::-1].astype(np.float64) + 0.5)
    for i in range(n - 1):
        if not segment_clear_f(occ, *points_cr[i], *points_cr[i + 1]):
            raise ValueError(
                f"path cells {i} {tuple(cells[i])} and {i + 1} {tuple(cells[i + 1])} are not in "
                "sight of each other; the path cuts an obstacle corner or is not connected"
            )
    if n == 1:
        return np.zeros(1, dtype=np.int64)
    keep = np.zeros(n, dtype=bool)
    if must_keep is not None:
        mk = np.asarray(must_keep, dtype=bool)
        if mk.shape != (n,):
            raise ValueError(f"must_keep must have shape ({n},), got {mk.shape}")
        keep |= mk
    keep[0] = keep[-1] = True
    # limit[a]: the next must-keep index after a (the pruning may not jump past it)
    kept_idx = np.flatnonzero(keep)
    after = np.searchsorted(kept_idx, np.arange(n), side="right").clip(max=len(kept_idx) - 1)
    limit = np.ascontiguousarray(kept_idx[after], dtype=np.int64)
    return _tpoa_kernel(occ, points_cr, limit)


def timing_keep_mask(
    cells_rc: ArrayLike, *, speed_ratio_tol: float | None = None
) -> NDArray[np.bool_]:
    """Points of a tick-indexed cell path that timed pruning must keep.

    Parameters
    ----------
    cells_rc : (n, 2) int
        The cell at every tick (tick k is row k); a repeated cell is a wait.
    speed_ratio_tol : float, optional
        Also keep every point where the step length per tick (cell units, the
        vessel's speed at a fixed tick period) changes by more than this ratio,
        ``max(s_prev, s) / min(s_prev, s) > speed_ratio_tol``. None (default)
        keeps only the waits. ``1.5`` ignores orthogonal/diagonal changes (ratio
        sqrt 2) but keeps a catch-up step of two cells after a step of one.

    Returns
    -------
    (n,) bool
        True at both ends of the path, and at the first and the last tick of
        every run of waiting ticks (and at speed changes when asked), so a
        pruned path keeps the vessel still exactly while it waits.

    Examples
    --------
    >>> timing_keep_mask([[0, 0], [0, 1], [0, 1], [0, 1], [0, 2], [0, 3]]).tolist()
    [True, True, False, True, False, True]
    """
    cells = np.asarray(cells_rc, dtype=np.float64).reshape(-1, 2)
    n = cells.shape[0]
    keep = np.zeros(n, dtype=bool)
    if n == 0:
        return keep
    keep[0] = keep[-1] = True
    if n < 2:
        return keep
    step = np.hypot(*np.diff(cells, axis=0).T)  # step[k]: from tick k to k + 1
    still = step == 0.0
    # a wait run is a maximal run of zero steps; keep the tick where it starts and ends
    keep[:-1] |= still & ~np.concatenate([[False], still[:-1]])
    keep[1:] |= still & ~np.concatenate([still[1:], [False]])
    if speed_ratio_tol is not None:
        if not speed_ratio_tol >= 1.0:
            raise ValueError(f"speed_ratio_tol must be >= 1, got {speed_ratio_tol}")
        prev, nxt = step[:-1], step[1:]
        lo, hi = np.minimum(prev, nxt), np.maximum(prev, nxt)
        with np.errstate(divide="ignore", invalid="ignore"):
            changed = (lo == 0.0) & (hi > 0.0) | (hi > speed_ratio_tol * lo)
        keep[1:-1] |= changed
    return keep
