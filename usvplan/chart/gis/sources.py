"""What kind of source a chart file is, and the options GIS sources add.

:func:`source_kind` decides how ``usvplan ingest CHART`` reads a file:

- ``.gpkg .shp .geojson .fgb`` (and ``.json`` holding GeoJSON, not a sidecar): vector;
- ``.png .jpg .jpeg``, text grids: image (today's path);
- a TIFF: raster when named as classes (``--water-values``), when it has one band
  and is named as the survey itself (``--draft-m`` without ``--depth``), or when
  GDAL finds a geo-referenced single-band raster of non-8-bit data (a depth grid);
  else image (colour or grey GeoTIFF charts keep the image path and its tags);
- any other file that is not an image by its bytes: raster (GDAL reads many formats).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from usvplan.chart import read
from usvplan.chart.gis.vector import PolygonKind, is_vector_path
from usvplan.errors import InputFileError, ParameterError
from usvplan.types import DepthRule

SourceKind = Literal["image", "vector", "raster"]

_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
_TIFF_SUFFIXES = (".tif", ".tiff")


@dataclass(frozen=True, slots=True)
class GisOptions:
    """The ingest options GIS sources add (see ``usvplan ingest --help``).

    Attributes
    ----------
    layer : str or None
        Vector layer to read.
    polygons : {"water", "land"} or None
        What the polygons are (None: from the layer/file name).
    water_values : tuple of float
        Class raster values that are water (empty: not a class raster).
    depth : Path or None
        Depth survey raster laid on top of the chart.
    draft_m : float or None
        The fleet's draft in metres; needs a depth survey (``depth`` or a depth CHART).
    under_keel_m : float
        Under-keel clearance in metres.
    """

    layer: str | None = None
    polygons: PolygonKind | None = None
    water_values: tuple[float, ...] = ()
    depth: Path | None = None
    draft_m: float | None = None
    under_keel_m: float = 0.0

    def rule(self) -> DepthRule | None:
        """The depth rule, or None without a draft."""
        return None if self.draft_m is None else DepthRule(self.draft_m, self.under_keel_m)


@dataclass(frozen=True, slots=True)
class CellOptions:
    """The tiling options every chart kind shares (see :func:`usvplan.chart.ingest.ingest_chart`).

    Attributes
    ----------
    cell_px, cell_m : float or None
        Cell edge in source pixels, or in metres.
    expansion_rate : float
        R in (0, 1] (paper 2.1).
    clearance_m : float
        Land (and water too shallow) grows by this many metres.
    bounds : (S, W, N, E) or None
        Extent in ``crs`` coordinates.
    crs : str or None
        CRS of the bounds; for vector charts also the grid CRS when projected.
    max_megapixels : float
        Limit on pixels read and cells allocated (millions).
    """

    cell_px: float | None
    cell_m: float | None
    expansion_rate: float
    clearance_m: float
    bounds: tuple[float, float, float, float] | None
    crs: str | None
    max_megapixels: float


def check_gis_options(options: GisOptions, *, chart_is_depth: bool) -> None:
    """Refuse inconsistent depth options before any file is read.

    Raises
    ------
    ParameterError
        ``--draft-m`` without a survey, a survey without ``--draft-m``, a bad value.
    """
    has_survey = options.depth is not None or chart_is_depth
    if options.draft_m is not None and not has_survey:
        raise ParameterError(
            f"--draft-m {options.draft_m:g} needs a depth survey: add --depth SURVEY.tif"
        )
    if options.depth is not None and options.draft_m is None:
        raise ParameterError(f"--depth {options.depth} needs the fleet's draft: add --draft-m D")
    if options.draft_m is not None and not (math.isfinite(options.draft_m) and options.draft_m > 0):
        raise ParameterError(f"--draft-m {options.draft_m}: the draft must be > 0 metres")
    if not (math.isfinite(options.under_keel_m) and options.under_keel_m >= 0):
        raise ParameterError(f"--under-keel-m {options.under_keel_m}: must be >= 0 metres")
    if options.under_keel_m > 0 and options.draft_m is None:
        raise ParameterError("--under-keel-m needs --draft-m and a depth survey")
    if options.water_values and not all(math.isfinite(v) for v in options.water_values):
        raise ParameterError(f"--water-values {options.water_values}: need finite numbers")


def check_kind_options(path: Path, kind: SourceKind, options: GisOptions) -> None:
    """Refuse options that do not apply to this kind of source (rather than ignore them).

    Raises
    ------
    ParameterError
        ``--water-values`` on a non-raster, ``--layer``/``--polygons`` on a non-vector.
    """
    if options.water_values and kind != "raster":
        raise ParameterError(f"{path}: --water-values applies to raster charts (GeoTIFF classes)")
    if kind != "vector" and (options.layer is not None or options.polygons is not None):
        raise ParameterError(f"{path}: --layer and --polygons apply to vector charts")


def source_kind(path: Path, options: GisOptions) -> SourceKind:
    """How to read ``path`` (see the module docstring)."""
    suffix = path.suffix.lower()
    if read.is_text_grid(path) or suffix in _IMAGE_SUFFIXES or not path.is_file():
        return "image"
    if is_vector_path(path):
        return "vector"
    if suffix == ".json":
        raise InputFileError(
            path, "a .json that is not GeoJSON (a chart's sidecar?); give the chart itself, or "
            "GeoJSON polygons"
        )
    survey_chart = options.draft_m is not None and options.depth is None
    if suffix in _TIFF_SUFFIXES:
        from usvplan.chart.gis.raster import read_header

        try:
            header = read_header(path)
        except InputFileError:
            return "image"
        if options.water_values:
            return "raster"
        one_band = header.bands == 1
        depth_like = one_band and header.dtype not in ("uint8", "int8", "bool")
        if (one_band and survey_chart) or (header.georeferenced and depth_like):
            return "raster"
        return "image"
    with path.open("rb") as handle:
        head = handle.read(16)
    return "image" if read.sniff_image_format(head) is not None or not head else "raster"


def file_sha256(path: Path) -> str:
    """SHA-256 (hex) of a file, read in blocks."""
    digest = hashlib.sha256()
    try:
        with path.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise InputFileError(path, f"cannot read ({exc.strerror or exc})") from None
    return digest.hexdigest()
