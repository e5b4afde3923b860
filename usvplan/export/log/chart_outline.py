"""Exact outlines of a grid's obstacle cells, as polygons with holes.

The outline follows cell edges, so it is exact: a polygon's vertices are cell
corners in fractional grid coordinates ``(col_f, row_f)`` (cell ``(r, c)`` spans
``[c, c + 1] x [r, r + 1]``, row axis pointing down, see :mod:`usvplan.frames`).
Obstacle cells that touch only at a corner belong to separate polygons (the
planner never cuts a corner either).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class OutlinePolygon:
    """One connected obstacle region.

    Attributes
    ----------
    exterior : (n, 2) float
        Outer ring, ``(col_f, row_f)`` cell-corner coordinates, not closed (the
        first vertex is not repeated), collinear vertices removed.
    holes : tuple of (k, 2) float
        Rings of free cells enclosed by the region, same form.
    """

    exterior: NDArray[np.float64]
    holes: tuple[NDArray[np.float64], ...]


def obstacle_outlines(mask: NDArray[np.bool_]) -> list[OutlinePolygon]:
    """Outline the True cells of ``mask`` exactly along cell edges.

    Parameters
    ----------
    mask : (rows, cols) bool
        True for obstacle cells.

    Returns
    -------
    list of OutlinePolygon
        One polygon per 4-connected obstacle region, in the order their outer
        rings are first met scanning cell corners row by row.

    Examples
    --------
    >>> m = np.ones((3, 3), dtype=bool); m[1, 1] = False
    >>> [p.exterior.tolist() for p in obstacle_outlines(m)]
    [[[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]]
    >>> obstacle_outlines(m)[0].holes[0].tolist()
    [[1.0, 1.0], [1.0, 2.0], [2.0, 2.0], [2.0, 1.0]]
    """
    occ = np.asarray(mask, dtype=bool)
    if occ.ndim != 2:
        raise ValueError(f"mask must be 2-D, got shape {occ.shape}")
    pts, offsets = _simplify(*_trace_rings(occ))
    if pts.shape[0] == 0:
        return []
    # The 4-connected region of the obstacle cell beside a ring's first edge owns the ring.
    _, labels = cv2.connectedComponents(occ.astype(np.uint8), connectivity=4)
    cols, rows = _obstacle_cells(pts, offsets)
    regions = labels[rows, cols].tolist()
    outer = (signed_areas(pts, offsets) > 0).tolist()
    polygons: dict[int, NDArray[np.float64]] = {}
    holes: dict[int, list[NDArray[np.float64]]] = {}
    for k, ring in enumerate(np.split(pts, offsets[1:-1])):
        if outer[k]:
            polygons[regions[k]] = ring
        else:
            holes.setdefault(regions[k], []).append(ring)
    return [OutlinePolygon(ext, tuple(holes.get(region, []))) for region, ext in polygons.items()]


def _trace_rings(occ: NDArray[np.bool_]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed rings of the boundary edges of the True cells, one after another.

    Returns the rings' vertices ``(col_f, row_f)`` in walk order and the offsets
    where each ring starts (and the end).

    Every obstacle cell contributes its sides that face a free cell (or the
    outside), walked clockwise on screen (row axis down): top left-to-right,
    right downwards, bottom right-to-left, left upwards. Inner sides cancel, so
    the remaining directed edges form closed rings, obstacles on the right-hand
    side of travel on screen: outer rings have positive shoelace area in
    ``(col_f, row_f)``, holes negative. Only cells with a free side are read, and
    each edge's successor is found for all edges at once, so the cost follows
    the outlines' length, not the chart's area.
    """
    pad = np.pad(occ, 1, constant_values=False)
    core = pad[1:-1, 1:-1]
    # (start_col, start_row, end_col, end_row) per side, in unpadded corner coordinates.
    sides = (
        (~pad[:-2, 1:-1], (0, 0, 1, 0)),  # top: neighbour above free
        (~pad[1:-1, 2:], (1, 0, 1, 1)),  # right
        (~pad[2:, 1:-1], (1, 1, 0, 1)),  # bottom
        (~pad[1:-1, :-2], (0, 1, 0, 0)),  # left
    )
    edge_cell = core & (sides[0][0] | sides[1][0] | sides[2][0] | sides[3][0])
    rows, cols = np.nonzero(edge_cell)
    del edge_cell
    starts: list[NDArray[np.int64]] = []
    ends: list[NDArray[np.int64]] = []
    for free_neighbour, (sc, sr, ec, er) in sides:
        sel = free_neighbour[rows, cols]
        r, c = rows[sel].astype(np.int64), cols[sel].astype(np.int64)
        starts.append(np.stack([c + sc, r + sr], axis=1))
        ends.append(np.stack([c + ec, r + er], axis=1))
    del pad, core, sides
    start = np.concatenate(starts)
    end = np.concatenate(ends)
    if start.shape[0] == 0:
        return np.zeros((0, 2)), np.zeros(1, dtype=np.int64)
    # Order edges by start vertex (row, then column) for a deterministic walk.
    order = np.lexsort((start[:, 0], start[:, 1]))
    start, end = start[order], end[order]
    succ = _successors(start, end, occ.shape[1] + 2).tolist()
    used = bytearray(len(succ))
    walk: list[int] = []
    offsets = [0]
    for first in range(len(succ)):
        if used[first]:
            continue
        edge = first
        while True:
            used[edge] = 1
            walk.append(edge)
            edge = succ[edge]
            if edge == first:
                break
        offsets.append(len(walk))
    return start[np.asarray(walk, dtype=np.int64)].astype(np.float64), np.asarray(offsets)


def _successors(start: NDArray[np.int64], end: NDArray[np.int64], width: int) -> NDArray[np.int64]:
    """The edge leaving each edge's end: at a corner-touch, the one turning with travel.

    ``start`` is sorted by vertex (row, then column). Turning with the walk's own
    rotation (cross product > 0) keeps obstacle cells that touch only at a corner in
    separate rings; with no such turn the first edge leaving the vertex is taken.
    """
    key = start[:, 1] * width + start[:, 0]
    end_key = end[:, 1] * width + end[:, 0]
    first = np.searchsorted(key, end_key, side="left")
    count = np.searchsorted(key, end_key, side="right") - first
    direction = end - start
    nxt = first.copy()
    chosen = count <= 1
    for k in range(int(count.max())):
        cand = np.minimum(first + k, start.shape[0] - 1)
        turn = (direction[:, 0] * direction[cand, 1] - direction[:, 1] * direction[cand, 0]) > 0
        take = ~chosen & (k < count) & turn
        nxt[take] = cand[take]
        chosen |= take
    return nxt


def _cyclic(offsets: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Index of each vertex's predecessor and successor within its own ring."""
    idx = np.arange(offsets[-1], dtype=np.int64)
    prev, nxt = idx - 1, idx + 1
    prev[offsets[:-1]] = offsets[1:] - 1
    nxt[offsets[1:] - 1] = offsets[:-1]
    return prev, nxt


def _simplify(pts: NDArray[np.float64], offsets: NDArray[np.int64]
              ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:  # fmt: skip
    """Drop vertices where a ring goes straight on (every ring turns at least 4 times)."""
    prev, nxt = _cyclic(offsets)
    d_in = pts - pts[prev]
    d_out = pts[nxt] - pts
    keep = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0] != 0
    kept_before = np.concatenate([[0], np.cumsum(keep)])
    return pts[keep], kept_before[offsets]


def signed_areas(pts: NDArray[np.float64], offsets: NDArray[np.int64]) -> NDArray[np.float64]:
    """Shoelace area of each ring (positive = counter-clockwise in the ring's own axes).

    Vertices are cell corners (integers), so every sum is exact.
    """
    _, nxt = _cyclic(offsets)
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * np.add.reduceat(x * y[nxt] - x[nxt] * y, offsets[:-1])


def _obstacle_cells(pts: NDArray[np.float64], offsets: NDArray[np.int64]
                    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:  # fmt: skip
    """``(cols, rows)`` of the obstacle cell beside the first edge of each ring.

    Obstacles lie on the right-hand side of travel on screen (row axis down).
    """
    a, b = pts[offsets[:-1]], pts[offsets[:-1] + 1]
    d = np.sign(b - a)
    point = a + 0.5 * d - 0.5 * np.stack([d[:, 1], -d[:, 0]], axis=1)
    cell = np.floor(point).astype(np.int64)
    return cell[:, 0], cell[:, 1]
