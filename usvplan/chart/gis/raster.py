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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
    header = _checked_header(path, max_megapixels=max_megapixels, what=what)
    try:
        with rasterio.open(path) as src:
            band = src.read(1, masked=True)
    except rasterio.errors.RasterioIOError as exc:
        raise InputFileError(path, f"{what}: cannot read band 1 ({exc})") from None
    return RasterBand(header, _as_values(band))


def _checked_header(path: Path, *, max_megapixels: float, what: str) -> RasterHeader:
    """The header, refused when not geo-referenced or over the size limit."""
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
    return header


#: Pixels of a window read at a time by :func:`read_masks`.
WINDOW_PIXELS = 1 << 22

MaskRule = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


def read_masks(
    path: Path, rules: Sequence[MaskRule], *, max_megapixels: float, what: str
) -> tuple[RasterHeader, list[NDArray[np.bool_]]]:
    """Masks of band 1 by ``rules``, read a window of rows at a time (memory: the masks).

    Each rule sees a window's values as :func:`read_band` gives them (float64, NaN at
    nodata and non-finite values) and returns its pixels' mask.

    Raises
    ------
    InputFileError
        Unreadable, not geo-referenced, empty, or too large.
    """
    rasterio = gis_module("rasterio")
    window_of = gis_module("rasterio.windows").Window
    header = _checked_header(path, max_megapixels=max_megapixels, what=what)
    width, height = header.width_px, header.height_px
    masks = [np.empty((height, width), dtype=bool) for _ in rules]
    step = max(1, WINDOW_PIXELS // max(1, width))
    try:
        with rasterio.open(path) as src:
            for top in range(0, height, step):
                window = window_of(0, top, width, min(step, height - top))
                values = _as_values(src.read(1, masked=True, window=window))
                for mask, rule in zip(masks, rules, strict=True):
                    mask[top : top + values.shape[0]] = rule(values)
    except rasterio.errors.RasterioIOError as exc:
        raise InputFileError(path, f"{what}: cannot read band 1 ({exc})") from None
    return header, masks


def present_values(path: Path, limit: int = 10) -> NDArray[np.float64]:
    """The smallest ``limit`` distinct finite values of band 1, read a window at a time."""
    rasterio = gis_module("rasterio")
    window_of = gis_module("rasterio.windows").Window
    found = np.empty(0, dtype=np.float64)
    with rasterio.open(path) as src:
        step = max(1, WINDOW_PIXELS // max(1, src.width))
        for top in range(0, src.height, step):
            window = window_of(0, top, src.width, min(step, src.height - top))
            values = _as_values(src.read(1, masked=True, window=window))
            found = np.unique(np.concatenate([found, values[np.isfinite(values)]]))[:limit]
    return found


def _as_values(band: Any) -> NDArray[np.float64]:
    """A masked band read as float64, NaN at nodata and non-finite values."""
    values: NDArray[np.float64] = np.ma.filled(band.astype(np.float64), np.nan)
    values[~np.isfinite(values)] = np.nan
    return values
