"""Exact per-cell area shares of a polygon on a :class:`~usvplan.chart.gis.cellframe.CellFrame`.

A cell's share is ``area(cell ∩ polygon) / area(cell)``, computed exactly where
it is not 0 or 1 and by a point test elsewhere:

1. the polygon's boundary is burnt into a cell mask with GDAL's all-touched line
   rule (rasterio) and grown by one cell, so every cell the boundary crosses is
   marked (a superset: the extra cells are still measured exactly);
2. a cell the boundary does not cross lies wholly inside or outside the polygon,
   so its centre decides: the polygon is burnt by GDAL's centre rule;
3. the boundary cells are measured in tiles of :data:`TILE_CELLS` cells a side:
   the polygon is first cut to the tile (a true intersection, not GEOS's fast
   clip that may leave invalid rings), so each cell meets only the few vertices
   near it; then shapely intersects all the tile's cell boxes with it at once
   (vectorised) and takes their areas.

Work grows with the boundary's length, not the grid's area: a river chart of
many cells has a shore of only a few cells per row.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.gis.cellframe import CellFrame
from usvplan.chart.gis.vector import gis_module

#: Tile edge in cells for the boundary-cell intersections.
TILE_CELLS = 32


def area_share(geometry: Any, frame: CellFrame) -> NDArray[np.float64]:
    """Share of each cell's area covered by ``geometry`` (grid CRS), exact.

    Parameters
    ----------
    geometry : shapely Polygon or MultiPolygon
        Valid polygons in the frame's CRS.
    frame : CellFrame
        The cell grid.

    Returns
    -------
    (rows, cols) float64
        Values in [0, 1].
    """
    shapely = gis_module("shapely")
    features = gis_module("rasterio.features")
    affine = gis_module("affine")
    transform = affine.Affine.from_gdal(*frame.transform)
    shape = (frame.rows, frame.cols)
    share = np.zeros(shape, dtype=np.float64)
    if geometry.is_empty:
        return share
    inside = features.rasterize(
        [(geometry, 1)], out_shape=shape, transform=transform, fill=0, dtype="uint8"
    )
    share[inside.astype(bool)] = 1.0
    edge = features.rasterize(
        [(geometry.boundary, 1)],
        out_shape=shape,
        transform=transform,
        fill=0,
        all_touched=True,
        dtype="uint8",
    ).astype(bool)
    edge = _grow_one(edge)
    rows, cols = np.nonzero(edge)
    if rows.size:
        share[rows, cols] = _exact_shares(geometry, frame, rows, cols, shapely)
    return share


def _grow_one(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``mask`` grown by one cell in the 8 directions."""
    out = mask.copy()
    out[1:, :] |= mask[:-1, :]
    out[:-1, :] |= mask[1:, :]
    grown = out.copy()
    grown[:, 1:] |= out[:, :-1]
    grown[:, :-1] |= out[:, 1:]
    return grown


def _exact_shares(
    geometry: Any,
    frame: CellFrame,
    rows: NDArray[np.intp],
    cols: NDArray[np.intp],
    shapely: Any,
) -> NDArray[np.float64]:
    """Exact covered shares of the listed cells, tile by tile."""
    size = frame.cell_units
    out = np.empty(rows.size, dtype=np.float64)
    tile_key = (rows // TILE_CELLS) * (frame.cols // TILE_CELLS + 1) + cols // TILE_CELLS
    order = np.argsort(tile_key, kind="stable")
    keys = tile_key[order]
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    ends = np.r_[starts[1:], keys.size]
    for start, end in zip(starts, ends, strict=True):
        idx = order[start:end]
        r, c = rows[idx], cols[idx]
        west = frame.west + c * size
        north = frame.north - r * size
        x0, x1 = frame.west + c.min() * size, frame.west + (c.max() + 1) * size
        y1, y0 = frame.north - r.min() * size, frame.north - (r.max() + 1) * size
        piece = shapely.intersection(geometry, shapely.box(x0, y0, x1, y1))
        if piece.is_empty:
            out[idx] = 0.0
            continue
        boxes = shapely.box(west, north - size, west + size, north)
        areas = shapely.area(shapely.intersection(boxes, piece))
        out[idx] = np.clip(areas / (size * size), 0.0, 1.0)
    return out
