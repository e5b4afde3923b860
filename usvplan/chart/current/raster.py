"""Two-band current rasters (GeoTIFF or anything GDAL reads): u east and v north in m/s.

The bands are ``--current-bands U,V`` (1-based numbers or band descriptions), else the bands
whose descriptions say east/north (``u``, ``east...``, ``eastward_sea_water_velocity``;
``v``, ``north...``), else bands 1 and 2 of a two-band raster. A band's GDAL unit type, when
set, must be a speed (m/s, cm/s, ...) and is converted; without one the values are m/s.
Nodata (land) and non-finite pixels count as no data. The raster is resampled onto the grid's
cells by area in :mod:`usvplan.chart.current.resample`.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.current import resample, units
from usvplan.chart.current.spec import CurrentSpec
from usvplan.chart.gis.cellframe import checked_crs, crs_name
from usvplan.chart.gis.vector import gis_module
from usvplan.errors import InputFileError
from usvplan.types import Affine6, Grid

_IDENTITY: Affine6 = (0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
#: Refuse current rasters of more pixels than this (millions) before reading them.
MAX_MEGAPIXELS = 200.0
_EAST = ("u", "east", "eastward", "x")
_NORTH = ("v", "north", "northward", "y")


def read_raster(path: Path, spec: CurrentSpec, grid: Grid) -> NDArray[np.float64]:
    """The raster's current on ``grid``'s cells, ``(rows, cols, 2)`` m/s, NaN without data.

    Raises
    ------
    InputFileError
        Not a raster, no geo-reference (and no ``--current-crs``), bands not found, units not
        a speed, too large.
    """
    rasterio = gis_module("rasterio")
    try:
        with warnings.catch_warnings(), rasterio.Env(CPL_LOG="/dev/null"):
            warnings.simplefilter("ignore")  # NotGeoreferencedWarning: refused below, by name
            with rasterio.open(path) as src:
                transform: Affine6 = tuple(float(v) for v in src.transform.to_gdal())  # type: ignore[assignment]
                crs = _raster_crs(path, src.crs, spec, transform)
                megapixels = src.width * src.height / 1e6
                if megapixels > MAX_MEGAPIXELS:
                    raise InputFileError(path, f"{src.width}x{src.height} px is {megapixels:.0f} "
                                               f"million pixels, over {MAX_MEGAPIXELS:g}")
                iu, iv = _bands(path, list(src.descriptions), spec.bands)
                planes = []
                for index in (iu, iv):
                    scale = _band_scale(path, index, src.units[index - 1])
                    band = np.ma.filled(src.read(index, masked=True).astype(np.float64), np.nan)
                    planes.append(band * scale)
    except rasterio.errors.RasterioIOError as exc:
        raise InputFileError(path, f"not a raster GDAL can read ({exc})") from None
    uv = np.stack(planes)
    return resample.to_cells(uv, transform, crs, grid, what=str(path))


def _raster_crs(path: Path, crs: object, spec: CurrentSpec, transform: Affine6) -> str:
    """The raster's CRS name (``--current-crs`` when it has none)."""
    if transform == _IDENTITY:
        raise InputFileError(path, "the current raster has no geo-reference (no transform); "
                                   "give a GeoTIFF with its CRS and transform")
    if crs is not None:
        return crs_name(crs)  # type: ignore[arg-type]
    if spec.crs is not None:
        return crs_name(checked_crs(spec.crs, "--current-crs"))
    raise InputFileError(path, "the current raster names no CRS; give --current-crs EPSG:NNNN")


def _bands(path: Path, descriptions: list[str | None], chosen: tuple[str, str] | None
           ) -> tuple[int, int]:
    """1-based (u, v) band numbers."""
    count = len(descriptions)
    names = [(d or "").strip().lower() for d in descriptions]
    if chosen is not None:
        return _band(path, chosen[0], names), _band(path, chosen[1], names)
    east = [i + 1 for i, n in enumerate(names) if _says(n, _EAST)]
    north = [i + 1 for i, n in enumerate(names) if _says(n, _NORTH)]
    if len(east) == 1 and len(north) == 1:
        return east[0], north[0]
    if count == 2:
        return 1, 2
    shown = ", ".join(f"{i + 1}={d or '?'}" for i, d in enumerate(descriptions))
    raise InputFileError(path, f"{count} bands ({shown}) and none says which is u east and v "
                               "north; give --current-bands U,V")


def _says(name: str, words: tuple[str, ...]) -> bool:
    """Whether a band description names that component (``u``, ``eastward_...``, ``velocity u``)."""
    return any(token in words for token in re.split(r"[^a-z0-9]+", name) if token)


def _band(path: Path, token: str, names: list[str]) -> int:
    """A ``--current-bands`` entry as a 1-based band number."""
    text = token.strip()
    if text.isdigit():
        number = int(text)
        if 1 <= number <= len(names):
            return number
        raise InputFileError(path, f"--current-bands {text}: the raster has {len(names)} band(s)")
    if text.lower() in names:
        return names.index(text.lower()) + 1
    shown = ", ".join(n or "?" for n in names)
    raise InputFileError(path, f"--current-bands {text}: no band described so (bands: {shown})")


def _band_scale(path: Path, index: int, unit: str | None) -> float:
    """m/s per band value from the band's unit type (1 when it has none)."""
    if not unit:
        return 1.0
    scale = units.mps_per_unit(unit)
    if scale is None:
        raise InputFileError(path, f"band {index} is in {unit!r}, not a speed; give u and v in "
                                   f"{units.KNOWN}")
    return scale
