"""Moves on the 8-grid, the T^h rule, and exact line of sight (DESIGN.md, LF-ACO).

Directions are numbered 0..7 clockwise from north; even numbers are the
orthogonal moves and odd numbers the diagonal ones, as in the paper's Fig. 2(b):
from a formation-coordination cell (T^h) an even (orthogonal) move may enter
T^h or T^f, an odd (diagonal) move only T^f.

Line of sight treats cells as closed squares: a segment is clear only when it
touches no obstacle cell, not even at a corner, and stays on the grid.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.jit import kernel

# (d_row, d_col) per direction; index parity: even = orthogonal, odd = diagonal.
DIRECTIONS_RC: NDArray[np.int64] = np.array(
    [[-1, 0], [-1, 1], [0, 1], [1, 1], [1, 0], [1, -1], [0, -1], [-1, -1]], dtype=np.int64
)
DIRECTIONS_RC.setflags(write=False)
STEP_LENGTH: NDArray[np.float64] = np.array([1.0, math.sqrt(2.0)] * 4)
STEP_LENGTH.setflags(write=False)
_EPS = 1e-9


@kernel
def is_obstacle(occupancy: NDArray[np.bool_], row: int, col: int) -> bool:
    """Off-grid cells count as obstacles."""
    rows, cols = occupancy.shape
    if row < 0 or col < 0 or row >= rows or col >= cols:
        return True
    return bool(occupancy[row, col])


@kernel
def step_allowed(occupancy: NDArray[np.bool_], row: int, col: int, dr: int, dc: int) -> bool:
    """Whether the 8-move by ``(dr, dc)`` is legal, the T^h rule aside.

    The target is a free cell on the grid, and a diagonal move cuts no corner
    (both orthogonal neighbours it passes are free).
    """
    if is_obstacle(occupancy, row + dr, col + dc):
        return False
    if dr != 0 and dc != 0:
        return not (is_obstacle(occupancy, row + dr, col) or is_obstacle(occupancy, row, col + dc))
    return True


@kernel
def move_allowed(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    row: int,
    col: int,
    direction: int,
    use_coordination: bool,
) -> bool:
    """Whether the move from ``(row, col)`` in ``direction`` is legal.

    Legal: the target is a free cell on the grid; a diagonal move cuts no corner
    (both orthogonal neighbours it passes are free); and, when
    ``use_coordination``, a diagonal move out of a T^h cell enters a T^f cell
    (free and not T^h).
    """
    dr = DIRECTIONS_RC[direction, 0]
    dc = DIRECTIONS_RC[direction, 1]
    if not step_allowed(occupancy, row, col, dr, dc):
        return False
    if use_coordination and direction % 2 == 1:
        return not (coordination[row, col] and coordination[row + dr, col + dc])
    return True


@kernel
def column_rows(
    c0: float, r0: float, c1: float, r1: float, col: int
) -> tuple[int, int]:
    """Rows ``lo..hi`` of the cells of column ``col`` the segment touches (``lo > hi``: none).

    The cells :func:`segment_clear_f` tests in that column, with its 1e-9 cell margin.
    """
    xmin = min(c0, c1) - _EPS
    xmax = max(c0, c1) + _EPS
    # the part of the segment whose x lies in this column's closed strip
    xa = max(float(col), xmin)
    xb = min(float(col + 1), xmax)
    if xa > xb:
        return 0, -1
    dx = c1 - c0
    if abs(dx) < 1e-15:
        ya = min(r0, r1)
        yb = max(r0, r1)
    else:
        ta = min(max((xa - c0) / dx, 0.0), 1.0)
        tb = min(max((xb - c0) / dx, 0.0), 1.0)
        y_at_a = r0 + ta * (r1 - r0)
        y_at_b = r0 + tb * (r1 - r0)
        ya = min(y_at_a, y_at_b)
        yb = max(y_at_a, y_at_b)
    return int(math.ceil(ya - _EPS)) - 1, int(math.floor(yb + _EPS))


@kernel
def segment_columns(c0: float, c1: float) -> tuple[int, int]:
    """First and last column a segment from ``c0`` to ``c1`` (col_f) may touch."""
    return int(math.ceil(min(c0, c1) - _EPS)) - 1, int(math.floor(max(c0, c1) + _EPS))


@kernel
def segment_blocker_f(
    occupancy: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float
) -> tuple[bool, int, int]:
    """The first obstacle cell :func:`segment_clear_f` meets: ``(True, row, col)``.

    ``(False, 0, 0)`` when the segment is clear. Columns west to east, rows in each;
    off-grid cells are obstacles.
    """
    col_lo, col_hi = segment_columns(c0, c1)
    for col in range(col_lo, col_hi + 1):
        row_lo, row_hi = column_rows(c0, r0, c1, r1, col)
        for row in range(row_lo, row_hi + 1):
            if is_obstacle(occupancy, row, col):
                return True, row, col
    return False, 0, 0


@kernel
def segment_clear_f(
    occupancy: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float
) -> bool:
    """Whether the segment between fractional grid points touches no obstacle cell.

    Points are ``(col_f, row_f)``; cell ``(r, c)`` is the closed square
    ``[c, c + 1] x [r, r + 1]``. The test is exact up to a 1e-9 cell margin that
    errs on the side of safety.
    """
    return not segment_blocker_f(occupancy, c0, r0, c1, r1)[0]


@kernel
def segment_touches(c0: float, r0: float, c1: float, r1: float, row: int, col: int) -> bool:
    """Whether cell ``(row, col)`` is among the cells :func:`segment_clear_f` tests: O(1)."""
    col_lo, col_hi = segment_columns(c0, c1)
    if col < col_lo or col > col_hi:
        return False
    row_lo, row_hi = column_rows(c0, r0, c1, r1, col)
    return row_lo <= row <= row_hi


@kernel
def band_offset(c0: float, r0: float, c1: float, r1: float, half: float) -> tuple[float, float]:
    """The shift ``(d_col, d_row)`` of :func:`band_clear`'s side copies; ``(0, 0)``: none."""
    dc = c1 - c0
    dr = r1 - r0
    length = math.sqrt(dc * dc + dr * dr)
    if length == 0.0 or half == 0.0:
        return 0.0, 0.0
    return -dr / length * half, dc / length * half


@kernel
def band_blocker(
    occupancy: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float, half: float
) -> tuple[bool, int, int]:
    """:func:`band_clear` with the obstacle cell that blocks it: ``(blocked, row, col)``."""
    hit = segment_blocker_f(occupancy, c0, r0, c1, r1)
    nc, nr = band_offset(c0, r0, c1, r1, half)
    if hit[0] or (nc == 0.0 and nr == 0.0):
        return hit
    hit = segment_blocker_f(occupancy, c0 + nc, r0 + nr, c1 + nc, r1 + nr)
    if hit[0]:
        return hit
    return segment_blocker_f(occupancy, c0 - nc, r0 - nr, c1 - nc, r1 - nr)


@kernel
def band_clear(
    occupancy: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float, half: float
) -> bool:
    """Whether a segment and its two parallel copies ``half`` cells to either side are clear.

    ``half = 0`` is the paper's G(Ta, Tb) (eq. 20); between cell centres and below ``sqrt(2)/4``
    cell this is the same as the whole band being free (:mod:`usvplan.plan.track.clearance`).
    """
    return not band_blocker(occupancy, c0, r0, c1, r1, half)[0]


@kernel
def band_clear_memo(
    occupancy: NDArray[np.bool_], c0: float, r0: float, c1: float, r1: float, half: float,
    memo: NDArray[np.int64],
) -> bool:  # fmt: skip
    """:func:`band_clear`, the same answer, remembering in ``memo`` an obstacle cell it met.

    ``memo`` is ``(known, row, col)``: a band that touches that cell (O(1) to tell,
    :func:`segment_touches`) is blocked without a walk along it, so the legs out of sight
    of one point past one bank cost a walk or two between them, not one each.
    """
    if memo[0] == 1:
        nc, nr = band_offset(c0, r0, c1, r1, half)
        row, col = memo[1], memo[2]
        if segment_touches(c0, r0, c1, r1, row, col) or ((nc != 0.0 or nr != 0.0) and (
                segment_touches(c0 + nc, r0 + nr, c1 + nc, r1 + nr, row, col)
                or segment_touches(c0 - nc, r0 - nr, c1 - nc, r1 - nr, row, col))):  # fmt: skip
            return False
    blocked, row, col = band_blocker(occupancy, c0, r0, c1, r1, half)
    if blocked:
        memo[0], memo[1], memo[2] = 1, row, col
    return not blocked


@kernel
def _polyline_clear(
    occupancy: NDArray[np.bool_], points_cr: NDArray[np.float64], half: float
) -> int:
    """Index of the first blocked segment of a polyline, or -1 when all are clear."""
    for i in range(points_cr.shape[0] - 1):
        if not band_clear(
            occupancy, points_cr[i, 0], points_cr[i, 1], points_cr[i + 1, 0], points_cr[i + 1, 1],
            half,
        ):  # fmt: skip
            return i
    return -1


def cells_in_sight(occupancy: NDArray[np.bool_], a_rc: ArrayLike, b_rc: ArrayLike) -> bool:
    """Line of sight between the centres of two cells (paper eq. 20, G(Ta, Tb)).

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> cells_in_sight(occ, (0, 0), (0, 2)), cells_in_sight(occ, (0, 0), (2, 2))
    (True, False)
    """
    a = np.asarray(a_rc, dtype=np.float64)
    b = np.asarray(b_rc, dtype=np.float64)
    return bool(segment_clear_f(occupancy, a[1] + 0.5, a[0] + 0.5, b[1] + 0.5, b[0] + 0.5))


def first_blocked_segment(
    occupancy: NDArray[np.bool_], points_cr: ArrayLike, *, clearance_cells: float = 0.0
) -> int | None:
    """Index of the first blocked segment of a polyline, or None when all are clear.

    ``points_cr`` is ``(n, 2)`` fractional grid coordinates (col_f, row_f); a
    segment is blocked when it touches an obstacle cell or leaves the grid, or
    when a copy of it moved ``clearance_cells`` to either side does
    (:func:`band_clear`).
    """
    if not (math.isfinite(clearance_cells) and clearance_cells >= 0.0):
        raise ValueError(f"clearance_cells must be >= 0, got {clearance_cells}")
    pts = np.ascontiguousarray(np.asarray(points_cr, dtype=np.float64).reshape(-1, 2))
    if pts.shape[0] == 1:
        pts = np.vstack([pts, pts])
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    index = int(_polyline_clear(occ, pts, float(clearance_cells)))
    return None if index < 0 else index


def path_length_cells(cells_rc: ArrayLike) -> float:
    """Length of a cell path in cell units (paper eq. 15 with Lgrid = 1)."""
    rc = np.asarray(cells_rc, dtype=np.float64).reshape(-1, 2)
    if rc.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(rc, axis=0).T).sum())


def count_turns(points: ArrayLike, *, angle_tol_rad: float = 1e-6) -> int:
    """Number of turning points of a path or polyline (paper eq. 16).

    A vertex is a turning point when the direction of travel changes there by
    more than ``angle_tol_rad``; repeated points (waiting) are skipped.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    steps = np.diff(pts, axis=0)
    steps = steps[np.hypot(steps[:, 0], steps[:, 1]) > 1e-12]
    if steps.shape[0] < 2:
        return 0
    heading = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.abs(np.angle(np.exp(1j * np.diff(heading))))
    return int(np.count_nonzero(change > angle_tol_rad))
