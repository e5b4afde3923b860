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
    rings = [_simplify(ring) for ring in _trace_rings(occ)]
    if not rings:
        return []
    # The 4-connected region of the obstacle cell beside a ring's first edge owns the ring.
    _, labels = cv2.connectedComponents(occ.astype(np.uint8), connectivity=4)
    polygons: dict[int, NDArray[np.float64]] = {}
    holes: dict[int, list[NDArray[np.float64]]] = {}
    for ring in rings:
        col, row = _obstacle_cell(ring)
        region = int(labels[row, col])
        if _signed_area(ring) > 0:
            polygons[region] = ring
        else:
            holes.setdefault(region, []).append(ring)
    return [OutlinePolygon(ext, tuple(holes.get(region, []))) for region, ext in polygons.items()]


def _trace_rings(occ: NDArray[np.bool_]) -> list[NDArray[np.float64]]:
    """Closed rings of the boundary edges of the True cells.

    Every obstacle cell contributes its sides that face a free cell (or the
    outside), walked clockwise on screen (row axis down): top left-to-right,
    right downwards, bottom right-to-left, left upwards. Inner sides cancel, so
    the remaining directed edges form closed rings, obstacles on the right-hand
    side of travel on screen: outer rings have positive shoelace area in
    ``(col_f, row_f)``, holes negative.
    """
    pad = np.pad(occ, 1, constant_values=False)
    core = pad[1:-1, 1:-1]
    rows, cols = np.nonzero(core)
    # (start_col, start_row, end_col, end_row) per side, in unpadded corner coordinates.
    sides = (
        (~pad[:-2, 1:-1], (0, 0, 1, 0)),  # top: neighbour above free
        (~pad[1:-1, 2:], (1, 0, 1, 1)),  # right
        (~pad[2:, 1:-1], (1, 1, 0, 1)),  # bottom
        (~pad[1:-1, :-2], (0, 1, 0, 0)),  # left
    )
    starts: list[NDArray[np.int64]] = []
    ends: list[NDArray[np.int64]] = []
    for free_neighbour, (sc, sr, ec, er) in sides:
        sel = free_neighbour[rows, cols]
        r, c = rows[sel].astype(np.int64), cols[sel].astype(np.int64)
        starts.append(np.stack([c + sc, r + sr], axis=1))
        ends.append(np.stack([c + ec, r + er], axis=1))
    if not starts or sum(len(s) for s in starts) == 0:
        return []
    start = np.concatenate(starts)
    end = np.concatenate(ends)
    # Order edges by start vertex (row, then column) for a deterministic walk.
    order = np.lexsort((start[:, 0], start[:, 1]))
    start, end = start[order], end[order]
    outgoing: dict[tuple[int, int], list[int]] = {}
    for i, (x, y) in enumerate(start.tolist()):
        outgoing.setdefault((x, y), []).append(i)
    direction = end - start
    used = np.zeros(len(start), dtype=bool)
    rings: list[NDArray[np.float64]] = []
    for first in range(len(start)):
        if used[first]:
            continue
        ring: list[list[int]] = []
        edge = first
        while True:
            used[edge] = True
            ring.append(start[edge].tolist())
            candidates = outgoing[(int(end[edge, 0]), int(end[edge, 1]))]
            edge = _next_edge(direction, edge, candidates)
            if edge == first:
                break
        rings.append(np.asarray(ring, dtype=np.float64))
    return rings


def _next_edge(direction: NDArray[np.int64], edge: int, candidates: list[int]) -> int:
    """The edge leaving a vertex after ``edge``: at a corner-touch, the one turning with travel.

    Turning with the walk's own rotation (cross product > 0) keeps obstacle
    cells that touch only at a corner in separate rings.
    """
    if len(candidates) == 1:
        return candidates[0]
    dx, dy = direction[edge]
    for cand in candidates:
        ox, oy = direction[cand]
        if dx * oy - dy * ox > 0:
            return cand
    return candidates[0]  # pragma: no cover - a traced mask always has a turning candidate


def _simplify(ring: NDArray[np.float64]) -> NDArray[np.float64]:
    """Drop vertices where the ring goes straight on."""
    prev = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    d_in = ring - prev
    d_out = nxt - ring
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    kept: NDArray[np.float64] = ring[cross != 0]
    return kept


def _signed_area(ring: NDArray[np.float64]) -> float:
    """Shoelace area of a ring (positive = counter-clockwise in the ring's own axes)."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _obstacle_cell(ring: NDArray[np.float64]) -> tuple[int, int]:
    """``(col, row)`` of the obstacle cell beside the first edge of a ring.

    Obstacles lie on the right-hand side of travel on screen (row axis down).
    """
    a, b = ring[0], ring[1]
    d = np.sign(b - a)
    point = a + 0.5 * d - 0.5 * np.array([d[1], -d[0]])
    return int(np.floor(point[0])), int(np.floor(point[1]))
