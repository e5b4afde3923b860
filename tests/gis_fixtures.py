"""Small real GIS files for the tests, written with the same libraries usvplan reads them with.

A river reach in UTM 33N (EPSG:32633), 1200 m east-west by 600 m north-south:
a 240 m wide channel along y = 300 m with an island (a hole) and, apart, a
lake (so the layer is a MultiPolygon); a depth survey over it with a dredged
channel, shallows and nodata banks.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pyogrio
import rasterio
import shapely
from affine import Affine

CRS = "EPSG:32633"
X0, Y0 = 500_000.0, 5_000_000.0  # south-west corner of the reach
WIDTH_M, HEIGHT_M = 1200.0, 600.0

DRIVERS = {".gpkg": "GPKG", ".shp": "ESRI Shapefile", ".geojson": "GeoJSON", ".fgb": "FlatGeobuf"}


def river_geometry() -> shapely.MultiPolygon:
    """The river (with an island hole) and a lake, in EPSG:32633 metres."""
    channel = shapely.Polygon(
        [(X0, Y0 + 180), (X0 + 1200, Y0 + 170), (X0 + 1200, Y0 + 420), (X0, Y0 + 430)],
        holes=[[(X0 + 500, Y0 + 270), (X0 + 640, Y0 + 265), (X0 + 660, Y0 + 330),
                (X0 + 520, Y0 + 340)]],
    )
    lake = shapely.Point(X0 + 200, Y0 + 80).buffer(60, 16)
    return shapely.MultiPolygon([channel, lake])


def bow_tie() -> shapely.Polygon:
    """An invalid, self-crossing ring: two triangles meeting at (X0+600, Y0+300)."""
    return shapely.Polygon(
        [(X0 + 400, Y0 + 200), (X0 + 800, Y0 + 400), (X0 + 800, Y0 + 200), (X0 + 400, Y0 + 400)]
    )


def write_vector(path: Path, geometries, *, crs: str | None = CRS, layer: str | None = None):
    """Write polygons to ``path`` (driver from the suffix) with a ``name`` field."""
    wkb = np.array([shapely.to_wkb(g) for g in geometries], dtype=object)
    names = np.array([f"f{i}" for i in range(len(geometries))], dtype=object)
    kind = "MultiPolygon" if path.suffix == ".shp" else "Unknown"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "crs was not provided" when a test wants none
        pyogrio.raw.write(path, wkb, [names], ["name"], geometry_type=kind, crs=crs,
                          driver=DRIVERS[path.suffix], layer=layer)
    return path


def write_raster(path: Path, values: np.ndarray, *, x0: float = X0, y_top: float = Y0 + HEIGHT_M,
                 pixel_m: float = 10.0, crs: str | None = CRS, nodata: float | None = -9999.0):
    """Write a one-band GeoTIFF (``values`` row 0 at the top) with its transform and CRS."""
    profile = {
        "driver": "GTiff", "height": values.shape[0], "width": values.shape[1], "count": 1,
        "dtype": values.dtype.name,
    }
    if crs is not None:
        profile["crs"] = crs
        profile["transform"] = Affine(pixel_m, 0.0, x0, 0.0, -pixel_m, y_top)
    if nodata is not None:
        profile["nodata"] = nodata
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # NotGeoreferencedWarning when a test wants no CRS
        with rasterio.open(path, "w", **profile) as dst:
            dst.write(values, 1)
    return path


def depth_survey() -> np.ndarray:
    """Depth below datum (m), 10 m pixels over the reach: channel 4 m, shallows 1 m, nodata banks.

    Rows 0..59 (north to south), cols 0..119. The river spans rows 17..42; a 60 m
    dredged channel north of the island (rows 19..24, y 360..420 m) is 4 m deep, the
    rest of the river 1.5 m, and a shoal (cols 80..89) cuts the south half of the
    river to 0.5 m. Outside the river (the banks, the lake): nodata.
    """
    depth = np.full((60, 120), -9999.0, dtype=np.float32)
    depth[17:43, :] = 1.5
    depth[19:25, :] = 4.0
    depth[30:43, 80:90] = 0.5
    return depth
