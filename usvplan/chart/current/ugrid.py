"""Currents on the faces of an unstructured model mesh onto a grid's cells, averaged by area.

River models (Delft3D FM, and others writing the UGRID conventions) give the depth-averaged
velocity per mesh face: a triangle, quad or hexagon of metres to tens of metres. Each face is
burnt into a raster :data:`SAMPLES` times finer than the grid's cells (GDAL's rasterize,
``rasterio.features``, in the grid's CRS after the mesh's nodes are projected with pyproj), and a
cell's value is the mean over its sub-cells that fall in a face with data: the area average to
``1 / SAMPLES²`` of a cell, as :mod:`usvplan.chart.current.resample` does for rasters. A cell no
face reaches stays NaN (refused on water by :mod:`usvplan.chart.current.check`). The grid is
burnt a strip of rows at a time, each strip with the faces that reach it, so the memory is a
strip's.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.current.resample import require_georef
from usvplan.chart.gis.vector import gis_module
from usvplan.types import Grid

SAMPLES = 4
"""Sub-cells along each side of a grid cell."""
STRIP_ROWS = 256
"""Grid rows burnt at once."""


def faces_to_cells(
    uv_faces: NDArray[np.floating],
    node_xy: NDArray[np.floating],
    face_nodes: NDArray[np.integer],
    crs: str,
    grid: Grid,
    *,
    what: str,
) -> NDArray[np.float64]:
    """``(rows, cols, 2)`` area means on ``grid``'s cells of a current given per mesh face.

    Parameters
    ----------
    uv_faces : (2, faces) float
        u (east) and v (north) of each face, m/s; NaN where it has no data (a dry face).
    node_xy : (nodes, 2) float
        The mesh's nodes in ``crs``.
    face_nodes : (faces, k) int
        Each face's nodes (indices into ``node_xy``, 0-based), -1 after its last.
    crs : str
        The CRS of ``node_xy``.
    grid : Grid
        The grid (geo-referenced).
    what : str
        The source, for messages.

    Raises
    ------
    ParameterError
        When the grid has no geo-reference.
    """
    georef = require_georef(grid, what)
    features = gis_module("rasterio.features")
    affine = gis_module("rasterio.transform").Affine
    transformer = gis_module("pyproj").Transformer.from_crs(crs, georef.crs, always_xy=True)
    gx, gy = transformer.transform(node_xy[:, 0], node_xy[:, 1])
    nodes = np.stack([np.asarray(gx, dtype=np.float64), np.asarray(gy, dtype=np.float64)], 1)
    cells = affine.from_gdal(*georef.transform)
    uv = np.asarray(uv_faces, dtype=np.float64)
    faces = np.asarray(face_nodes, dtype=np.int64)
    keep = np.flatnonzero(np.isfinite(uv).all(axis=0) & ((faces >= 0).sum(axis=1) >= 3))
    rings = [nodes[faces[f][faces[f] >= 0]] for f in keep]
    # each face's rows on the grid (fractional), to burn a strip with the faces reaching it
    inverse = ~cells
    node_row = inverse.d * nodes[:, 0] + inverse.e * nodes[:, 1] + inverse.f
    used = faces[keep]
    face_rows = np.where(used >= 0, node_row[np.maximum(used, 0)], np.nan)
    row_lo, row_hi = np.nanmin(face_rows, axis=1), np.nanmax(face_rows, axis=1)
    out = np.full((grid.rows, grid.cols, 2), np.nan)
    for r0 in range(0, grid.rows, STRIP_ROWS):
        r1 = min(r0 + STRIP_ROWS, grid.rows)
        mine = np.flatnonzero((row_hi >= r0) & (row_lo <= r1))
        if mine.size == 0:
            continue
        fine = cells @ affine.translation(0, r0) @ affine.scale(1.0 / SAMPLES)
        shapes = ((_polygon(rings[k]), int(k)) for k in mine)
        burnt = features.rasterize(
            shapes, out_shape=((r1 - r0) * SAMPLES, grid.cols * SAMPLES), transform=fine,
            fill=-1, dtype="int32", all_touched=False,
        )  # fmt: skip
        out[r0:r1] = _cell_means(burnt, uv[:, keep])
    return out


def _polygon(ring: NDArray[np.float64]) -> dict[str, object]:
    """A GeoJSON polygon of a face's ring (closed)."""
    coords = [(float(x), float(y)) for x, y in ring]
    return {"type": "Polygon", "coordinates": [[*coords, coords[0]]]}


def _cell_means(burnt: NDArray[np.int32], uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(rows, cols, 2)`` means of ``uv[:, face]`` over each cell's sub-cells in a face."""
    rows, cols = burnt.shape[0] // SAMPLES, burnt.shape[1] // SAMPLES
    inside = burnt >= 0
    face = np.where(inside, burnt, 0)
    count = inside.reshape(rows, SAMPLES, cols, SAMPLES).sum(axis=(1, 3))
    out = np.empty((rows, cols, 2))
    for k in range(2):
        total = np.where(inside, uv[k][face], 0.0).reshape(rows, SAMPLES, cols, SAMPLES)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[..., k] = np.where(count > 0, total.sum(axis=(1, 3)) / count, np.nan)
    return out
