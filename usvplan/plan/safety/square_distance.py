"""Exact distances from segments and points to unit grid squares, compiled.

The geometry under :mod:`usvplan.plan.safety.checks`'s clearance checks. Cell
``(r, c)`` is the closed square ``[c, c + 1] x [r, r + 1]`` in grid units
``(col, row)``; a square is named by its corner ``(c, r)``. Two disjoint
convex polygons are closest between a vertex of one and the other, so a
segment's distance to a square is the least of its ends' distances to the
square and the square's corners' distances to the segment; contact (distance
0) is found by separating axes (x, y and the segment's normal).

Every kernel does its floating-point operations one by one in a fixed order
(no fused or reordered arithmetic), so a clearance is the same number however
the loop around it is written.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.jit import kernel


@kernel
def _end_gap(px: float, py: float, cx: float, cy: float) -> float:
    """Distance from point ``(px, py)`` to the square with corner ``(cx, cy)``."""
    gx = max(max(cx - px, px - (cx + 1.0)), 0.0)
    gy = max(max(cy - py, py - (cy + 1.0)), 0.0)
    return math.hypot(gx, gy)


@kernel
def segment_square_distance(p0x: float, p0y: float, p1x: float, p1y: float,
                            cx: float, cy: float) -> float:  # fmt: skip
    """Distance (grid units) from segment ``p0 p1`` to the square with corner ``(cx, cy)``."""
    best = min(_end_gap(p0x, p0y, cx, cy), _end_gap(p1x, p1y, cx, cy))
    dx = p1x - p0x
    dy = p1y - p0y
    dd = dx * dx + dy * dy
    for k in range(4):
        qx = cx + float(k % 2)
        qy = cy + float(k // 2)
        t = ((qx - p0x) * dx + (qy - p0y) * dy) / dd if dd > 0.0 else 0.0
        t = min(max(t, 0.0), 1.0)
        best = min(best, math.hypot(qx - (p0x + t * dx), qy - (p0y + t * dy)))
    touch = min(p0x, p1x) <= cx + 1.0 and max(p0x, p1x) >= cx
    touch = touch and min(p0y, p1y) <= cy + 1.0 and max(p0y, p1y) >= cy
    reach = 0.5 * (abs(-dy) + abs(dx))
    if touch and abs((cx + 0.5 - p0x) * -dy + (cy + 0.5 - p0y) * dx) <= reach:
        return 0.0
    return best


@kernel
def _distances(p0: NDArray[np.float64], p1: NDArray[np.float64],
               corners: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    out = np.empty(corners.shape[0])
    for j in range(corners.shape[0]):
        out[j] = segment_square_distance(p0[j, 0], p0[j, 1], p1[j, 0], p1[j, 1],
                                         corners[j, 0], corners[j, 1])  # fmt: skip
    return out


def segment_square_distances(p0: NDArray[np.float64], p1: NDArray[np.float64],
                             corners: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """:func:`segment_square_distance` over arrays of ``(col, row)`` that broadcast.

    One segment against ``(k, 2)`` squares, or ``(k, 2)`` segments against their
    ``(k, 2)`` squares; zero where a segment touches its square.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (p0, p1, corners)))
    shape = a.shape[:-1]
    flat = [np.array(x.reshape(-1, 2)) for x in (a, b, c)]  # copies: broadcast views are read-only
    return np.asarray(_distances(*flat).reshape(shape), dtype=np.float64)


@kernel
def clearances_near(pad: NDArray[np.bool_], k: int, p0: NDArray[np.float64],
                    p1: NDArray[np.float64], row: NDArray[np.int64], col: NDArray[np.int64],
                    out: NDArray[np.float64], points: bool, r0: int, c0: int) -> None:  # fmt: skip
    """Lower ``out[j]`` to segment j's distance to every obstacle square within ``k`` cells.

    ``pad`` is a block of the occupancy whose cell ``[0, 0]`` is the grid's ``(r0, c0)``,
    cells off the grid obstacles, holding every cell within ``k`` of the midpoints;
    ``(row[j], col[j])`` the (on-grid) cell of segment j's midpoint. With
    ``points`` the segments have zero length and only their ends' gaps count
    (the same numbers: a corner of the square is never nearer than the gap).
    """
    for j in range(p0.shape[0]):
        for dr in range(-k, k + 1):
            r = row[j] + dr
            for dc in range(-k, k + 1):
                c = col[j] + dc
                if not pad[r - r0, c - c0]:
                    continue
                if points:
                    d = _end_gap(p0[j, 0], p0[j, 1], float(c), float(r))
                else:
                    d = segment_square_distance(p0[j, 0], p0[j, 1], p1[j, 0], p1[j, 1],
                                                float(c), float(r))  # fmt: skip
                if d < out[j]:
                    out[j] = d


@kernel
def pieces_bound(land: NDArray[np.bool_], p0: NDArray[np.float64], p1: NDArray[np.float64],
                 bound: float) -> tuple[float, int]:  # fmt: skip
    """The least distance of pieces ``p0[i] p1[i]`` to the land squares, if below ``bound``.

    For each piece in turn only the land squares within the current bound of
    its bounding box are measured, and the bound falls to the nearest of them.
    Returns the bound and the number of squares measured (the search's work).
    """
    rows, cols = land.shape
    examined = 0
    for i in range(p0.shape[0]):
        if bound <= 0.0:
            break
        ax, ay, bx, by = p0[i, 0], p0[i, 1], p1[i, 0], p1[i, 1]
        c_lo = max(int(math.floor(min(ax, bx) - bound)) - 1, 0)
        c_hi = min(int(math.ceil(max(ax, bx) + bound)) + 1, cols)
        r_lo = max(int(math.floor(min(ay, by) - bound)) - 1, 0)
        r_hi = min(int(math.ceil(max(ay, by) + bound)) + 1, rows)
        least = math.inf
        for r in range(r_lo, r_hi):
            for c in range(c_lo, c_hi):
                if land[r, c]:
                    examined += 1
                    least = min(least, segment_square_distance(ax, ay, bx, by, float(c), float(r)))
        bound = min(bound, least)
    return bound, examined
