"""Read geo-referenced rasters (GeoTIFF or anything GDAL reads): classes or depth.

A raster source is one band with its own affine transform and CRS. Two readings:

- classes: ``--water-values 1,2`` names the band values that are water; every
  other value, and nodata, is land (unknown ground is not navigable);
- depth: metres below the chart datum, positive down (a bathymetric survey);
  nodata and non-finite values are "without data".

The header (size, transform, CRS) is read first and checked against
``--max-megapixels`` before the band is read, so a file claiming a huge size is
refused cheaply. A raster without a geo-reference (no CRS, or GDAL's identity
transform) is refused: its pixels have no place on the globe.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.gis.cellframe import crs_name
from usvplan.chart.gis.vector import gis_module
from usvplan.errors import InputFileError, ParameterError
from usvplan.types import Affine6

_IDENTITY: Affine6 = (0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True, slots=True)
class RasterHeader:
    """What a raster's header says, read without its pixels.

    Attributes
    ----------
    width_px, height_px : int
        Raster size.
    transform : Affine6
        GDAL-order pixel transform (pixel corners).
    crs : str or None
        ``"EPSG:NNNN"`` or WKT, None when the file has none.
    bands : int
        Number of bands.
    dtype : str
        Band data type (numpy name).
    """

    width_px: int
    height_px: int
    transform: Affine6
    crs: str | None
    bands: int
    dtype: str

    @property
    def georeferenced(self) -> bool:
        """Whether the raster has a CRS and a transform other than GDAL's identity."""
        return self.crs is not None and self.transform != _IDENTITY


@dataclass(frozen=True, slots=True)
class RasterBand:
    """Band 1 of a geo-referenced raster as float64, NaN where there is no data.

    Attributes
    ----------
    header : RasterHeader
        The raster's header.
    values : (height, width) float64
        Band values, NaN at nodata (and at non-finite values).
    """

    header: RasterHeader
    values: NDArray[np.float64] = field(repr=False)


def read_header(path: Path) -> RasterHeader:
    """The header of a raster file.

    Raises
    ------
    InputFileError
        When GDAL cannot open the file as a raster.
    """
    rasterio = gis_module("rasterio")
    try:
        with warnings.catch_warnings(), rasterio.Env(CPL_LOG="/dev/null"):
            warnings.simplefilter("ignore")  # NotGeoreferencedWarning: refused below, by name
            with rasterio.open(path) as src:
                return RasterHeader(
                    width_px=int(src.width),
                    height_px=int(src.height),
                    transform=tuple(float(v) for v in src.transform.to_gdal()),  # type: ignore[arg-type]
                    crs=None if src.crs is None else crs_name(src.crs),
                    bands=int(src.count),
                    dtype=str(src.dtypes[0]),
                )
    except rasterio.errors.RasterioIOError as exc:
        raise InputFileError(path, f"not a raster GDAL can read ({exc})") from None


def is_georeferenced_raster(path: Path) -> bool:
    """Whether ``path`` opens as a raster with a CRS and a transform (False on any failure)."""
    try:
        return read_header(path).georeferenced
    except (InputFileError, ParameterError):
        return False


def read_band(path: Path, *, max_megapixels: float, what: str) -> RasterBand:
    """Band 1 of a geo-referenced raster, after the size check.

    Parameters
    ----------
    path : Path
        The raster.
    max_megapixels : float
        Refuse rasters whose header claims more pixels (millions).
    what : str
        How the error messages name the file (``"chart"``, ``"--depth"``).

    Raises
    ------
    InputFileError
        Unreadable, not geo-referenced, empty, or too large.
    """
    rasterio = gis_module("rasterio")
    header = read_header(path)
    if not header.georeferenced:
        raise InputFileError(
            path, f"{what}: the raster has no geo-reference (no CRS or transform); give a "
            "GeoTIFF with its CRS, or a world file and --crs for an image chart",
        )
    megapixels = header.width_px * header.height_px / 1e6
    if megapixels > max_megapixels:
        raise InputFileError(
            path, f"{what}: {header.width_px}x{header.height_px} px is {megapixels:.1f} million "
            f"pixels, over --max-megapixels {max_megapixels:g}",
        )
    try:
        with rasterio.open(path) as src:
            band = src.read(1, masked=True)
    except rasterio.errors.RasterioIOError as exc:
        raise InputFileError(path, f"{what}: cannot read band 1 ({exc})") from None
    values = np.ma.filled(band.astype(np.float64), np.nan)
    values[~np.isfinite(values)] = np.nan
    return RasterBand(header, values)


def water_from_classes(
    band: RasterBand, water_values: Sequence[float], path: Path
) -> NDArray[np.bool_]:
    """Water pixels of a class raster: band values in ``water_values`` (nodata is land).

    Raises
    ------
    InputFileError
        When no pixel holds one of the water values.
    """
    water: NDArray[np.bool_] = np.isin(band.values, np.asarray(water_values, dtype=np.float64))
    if not water.any():
        present = np.unique(band.values[np.isfinite(band.values)])[:10]
        shown = ", ".join(f"{v:g}" for v in present) or "none"
        wanted = ",".join(f"{v:g}" for v in water_values)
        raise InputFileError(
            path, f"no pixel has a --water-values value ({wanted}); values present: {shown}"
        )
    return water

