"""Velocity arrays in their own CRS and pixel size onto a grid's cells, averaged by area.

Each component is resampled with GDAL's area average (``rasterio.warp.reproject``,
``Resampling.average``) onto the grid's own geo-reference (the *cell* transform of
:class:`~usvplan.types.GeoRef`), so a cell's value is the mean over the source pixels it covers,
weighted by their overlap; pixels without data (nodata, NaN) do not count, and a cell no data
pixel reaches stays NaN (refused on water by :mod:`usvplan.chart.current.check`).

The components are taken as given, east and north: no rotation for the source CRS's grid
convergence (under 2-3 degrees over a river reach in UTM or a national grid).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.gis.vector import gis_module
from usvplan.errors import ParameterError
from usvplan.types import Affine6, GeoRef, Grid

#: The value that marks "no data" for GDAL (a NaN nodata is averaged in, spoiling a cell).
_NODATA = -3.0e38


def require_georef(grid: Grid, what: str) -> GeoRef:
    """The grid's geo-reference; a current file (``what``) needs one.

    Raises
    ------
    ParameterError
        When the grid has none (a text grid or a chart without a world file).
    """
    if grid.georef is None:
        raise ParameterError(
            f"{what}: a current file needs a geo-referenced grid; {grid.source_name} has none "
            "(use --current-mps S --current-toward DEG or --flow-mps V)"
        )
    return grid.georef


def to_cells(
    uv: NDArray[np.floating],
    transform: Affine6,
    crs: str,
    grid: Grid,
    *,
    what: str,
) -> NDArray[np.float64]:
    """``(rows, cols, 2)`` area means of ``uv`` ``(2, height, width)`` on ``grid``'s cells.

    Parameters
    ----------
    uv : (2, height, width) float
        u (east) and v (north) in m/s, NaN where there is no data.
    transform : Affine6
        GDAL-order pixel transform of ``uv``.
    crs : str
        CRS of ``transform``.
    grid : Grid
        The grid (geo-referenced).
    what : str
        The source, for messages.

    Raises
    ------
    ParameterError
        When the grid has no geo-reference (a text grid or a chart without a world file).
    """
    georef = require_georef(grid, what)
    rasterio = gis_module("rasterio")
    affine = gis_module("rasterio.transform").Affine
    warp = gis_module("rasterio.warp")

    source = np.array(uv, dtype=np.float64)
    source[~np.isfinite(source)] = _NODATA  # GDAL's average skips a finite nodata value
    out = np.full((2, grid.rows, grid.cols), _NODATA, dtype=np.float64)
    with rasterio.Env(CPL_LOG="/dev/null"):
        warp.reproject(
            source=source,
            destination=out,
            src_transform=affine.from_gdal(*transform),
            src_crs=crs,
            src_nodata=_NODATA,
            dst_transform=affine.from_gdal(*georef.transform),
            dst_crs=georef.crs,
            dst_nodata=_NODATA,
            resampling=warp.Resampling.average,
        )
    out[out == _NODATA] = np.nan
    return np.moveaxis(out, 0, 2)
