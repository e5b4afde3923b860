"""``ingest_chart``: a chart file in, a geo-referenced occupancy :class:`Grid` out.

The stages (DESIGN.md, Ingestion; paper 2.1 and 6.4): read and check the file,
find the geo-reference, binarise water and land, tile cells (square in metres),
grow land by the clearance, apply the expansion rate, mark T^h and count the
water regions.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.chart import read
from usvplan.chart.binarise import RGB
from usvplan.chart.current.spec import CurrentSpec
from usvplan.chart.gis.depth import check_defaults_deep
from usvplan.chart.gis.sources import (
    CellOptions,
    GisOptions,
    SourceKind,
    check_gis_options,
    check_kind_options,
    source_kind,
)
from usvplan.chart.grid import CellLayout, build_cells, water_regions
from usvplan.chart.pngrows import PngRows
from usvplan.chart.result import (
    IngestResult,
    check_corners,
    check_free,
    layout_cells,
    with_defaults,
)
from usvplan.chart.strips import Progress, image_cells
from usvplan.errors import ChartError, ParameterError
from usvplan.frames import WGS84, affine_scale, parse_crs, pixel_size_m
from usvplan.types import Affine6, ChartSource, GeoRef, Grid

log = logging.getLogger(__name__)

#: Longest side of the chart thumbnail kept for the preview, in pixels.
PREVIEW_MAX_PX = 1600


def ingest_chart(
    path: str | Path,
    *,
    cell_px: float | None = None,
    cell_m: float | None = None,
    expansion_rate: float = 0.05,
    clearance_m: float = 0.0,
    world_file: str | Path | None = None,
    bounds: tuple[float, float, float, float] | None = None,
    crs: str | None = None,
    water_colours: Sequence[RGB] | None = None,
    land_colours: Sequence[RGB] | None = None,
    max_megapixels: float = 200.0,
    gis: GisOptions | None = None,
    current: CurrentSpec | None = None,
    progress: Progress | None = None,
) -> IngestResult:
    """Turn a chart image or text grid into an occupancy grid.

    Parameters
    ----------
    path : path
        PNG, JPEG or TIFF image, a ``.map``/``.txt`` text grid, a vector file of
        water or land polygons (``.gpkg .shp .geojson .fgb``) or a geo-referenced
        raster (classes or depth); see :mod:`usvplan.chart.gis.sources`.
    cell_px : float, optional
        Cell edge as a number of pixels along x; along y the cell spans the same
        metre length (so N x N pixels on square-pixel charts).
    cell_m : float, optional
        Cell edge in metres (exclusive with ``cell_px``). Without either, the
        fewest whole pixels that keep the grid within 200 cells a side.
    expansion_rate : float
        R in (0, 1] (paper 2.1): a cell is an obstacle iff at least R of its
        in-chart area is land (after clearance).
    clearance_m : float
        Land grows by this many metres at pixel resolution before aggregation.
    world_file : path, optional
        World file to use instead of the one found beside the image (without
        either, a GeoTIFF's own tags are used, with their EPSG code).
    bounds : (S, W, N, E), optional
        North-up extent in ``crs`` coordinates (degrees for EPSG:4326); for vector
        charts, the extent to grid instead of the layer's bounds.
    crs : str, optional
        CRS of the world file or bounds, e.g. ``"EPSG:4326"`` (the default),
        ``"EPSG:3857"``, UTM; for GIS sources also the grid's CRS when projected
        (default: the UTM zone of the centre).
    water_colours, land_colours : sequence of RGB, optional
        Name the chart's water / land colours instead of reading them automatically.
    max_megapixels : float
        Refuse images and rasters whose header claims more pixels than this, and
        vector charts of more cells (millions), before allocating.
    gis : GisOptions, optional
        Layer, polygon kind, raster water values, and the depth survey with the
        fleet's draft (:mod:`usvplan.chart.gis.depth`).
    current : CurrentSpec, optional
        A current to keep in the grid (a file, uniform, or an estimate;
        :mod:`usvplan.chart.current`), laid on the finished cells.
    progress : callable, optional
        Called with (rows done, rows in all) as a chart image's rows are counted and its
        strips binarised (:mod:`usvplan.chart.strips`: every row twice).

    Returns
    -------
    IngestResult

    Raises
    ------
    InputFileError
        Missing, unreadable, corrupt, zero-size or too large file; bad world file or sidecar.
    ParameterError
        An option out of range or inconsistent with the chart.
    ChartError
        No navigable water.
    PlanningError
        The draft leaves the chart's default start or goal in shallow water.
    """
    gis = gis or GisOptions()
    chart_path = Path(path)
    kind = source_kind(chart_path, gis)
    check_kind_options(chart_path, kind, gis)
    check_gis_options(gis, chart_is_depth=kind == "raster" and not gis.water_values)
    _check_options(cell_px, cell_m, expansion_rate, clearance_m, world_file, bounds, max_megapixels)
    if kind == "image":
        result = _ingest_image(
            chart_path,
            cell_px=cell_px,
            cell_m=cell_m,
            expansion_rate=expansion_rate,
            clearance_m=clearance_m,
            world_file=world_file,
            bounds=bounds,
            crs=crs or WGS84,
            water_colours=water_colours,
            land_colours=land_colours,
            max_megapixels=max_megapixels,
            progress=progress,
        )
    else:
        if world_file is not None:
            raise ParameterError(f"{chart_path}: a GIS source has its own CRS; drop --world-file")
        cells = CellOptions(cell_px, cell_m, expansion_rate, clearance_m, bounds, crs,
                            max_megapixels)
        result = _ingest_gis(chart_path, kind, gis, cells)
    if gis.depth is not None:
        from usvplan.chart.gis.ingest import add_depth

        result = add_depth(result, gis, max_megapixels=max_megapixels)
    check_defaults_deep(result.grid)
    if current is not None:
        from usvplan.chart.current.load import grid_with_current

        result = dataclasses.replace(result, grid=grid_with_current(result.grid, current))
    return result


def _ingest_gis(
    path: Path,
    kind: SourceKind,
    gis: GisOptions,
    cells: CellOptions,
) -> IngestResult:
    """A vector or raster source (GIS libraries load only here)."""
    from usvplan.chart.gis import ingest as gis_ingest
    if kind == "raster":
        if cells.bounds is not None:
            raise ParameterError(f"{path}: a raster chart keeps its own extent; drop --bounds")
        return gis_ingest.ingest_raster(path, gis, cells)
    if cells.cell_px is not None:
        raise ParameterError(f"{path}: a vector chart has no pixels; give --cell-m M")
    return gis_ingest.ingest_vector(path, gis, cells)


def _ingest_image(
    path: Path,
    *,
    cell_px: float | None,
    cell_m: float | None,
    expansion_rate: float,
    clearance_m: float,
    world_file: str | Path | None,
    bounds: tuple[float, float, float, float] | None,
    crs: str,
    water_colours: Sequence[RGB] | None,
    land_colours: Sequence[RGB] | None,
    max_megapixels: float,
    progress: Progress | None = None,
) -> IngestResult:
    """A chart image or text grid (the parameters of :func:`ingest_chart`)."""
    chart = read.read_chart_file(path)
    if read.is_text_grid(chart.path):
        if cell_px not in (None, 1) or cell_m is not None:
            raise ParameterError(
                f"{chart.path}: text grids have unit cells; drop --cell-px/--cell-m"
            )
        return _ingest_text(chart, expansion_rate, clearance_m)
    parse = crs_checked(crs)
    image, header = read.open_image(chart, max_megapixels=max_megapixels)
    height, width = image.shape[:2]
    transform, source = _pixel_transform(chart.path, world_file, bounds, crs, width, height)
    if transform is None and header.format == "tiff":
        geotiff = read.read_geotiff(chart.path, chart.data)
        if geotiff is not None:
            transform, source = geotiff.transform, "GeoTIFF tags"
            if geotiff.epsg is not None:
                parse = crs_checked(f"EPSG:{geotiff.epsg}")
    chart = dataclasses.replace(chart, data=b"")  # decoded: the file's bytes may go
    if transform is not None:
        check_corners(chart.path, source, parse, transform, width, height)
        pixel_w_m, pixel_h_m = pixel_size_m(parse, transform, width / 2.0, height / 2.0)
        if not (pixel_w_m > 0 and pixel_h_m > 0):
            raise ParameterError(
                f"{chart.path}: the geo-reference ({source}) gives zero-size pixels; check it"
            )
    else:
        log.info("%s: no world file or --bounds; taking 1 pixel as 1 m", chart.path)
        pixel_w_m = pixel_h_m = 1.0
    layout, cell_size_m = layout_cells(
        chart.path, width, height, pixel_w_m, pixel_h_m, cell_px, cell_m
    )
    pixels = image_cells(
        image,
        layout,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        pixel_w_m=pixel_w_m,
        pixel_h_m=pixel_h_m,
        water_colours=water_colours,
        land_colours=land_colours,
        progress=progress,
    )
    if pixels.water_px == 0:
        raise ChartError(
            f"{chart.path}: no water found (every pixel reads as land); name the water colour "
            "with --water-colour"
        )
    cells = pixels.cells
    check_free(chart.path, cells.occupancy, expansion_rate, clearance_m)
    georef = None
    if transform is not None:
        georef = GeoRef(parse, affine_scale(transform, layout.cell_px_x, layout.cell_px_y))
    grid = Grid(
        occupancy=cells.occupancy,
        land_fraction=cells.land_fraction,
        coordination=cells.coordination,
        cell_size_m=cell_size_m,
        cell_px=layout.cell_px_x,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        georef=georef,
        source_name=chart.path.name,
        source_sha256=chart.sha256,
        sources=(ChartSource("chart", "image", chart.path.name, chart.sha256,
                             parse if transform is not None else None),),
    )
    grid = with_defaults(grid, chart.path, layout)
    regions = water_regions(grid.occupancy)
    return IngestResult(
        grid=grid,
        rows=grid.rows,
        cols=grid.cols,
        cell_px_x=layout.cell_px_x,
        cell_px_y=layout.cell_px_y,
        cell_size_m=cell_size_m,
        water_fraction=float((~grid.occupancy).mean()),
        pixel_water_fraction=pixels.water_px / pixels.total_px,
        water_regions=regions.count,
        largest_region_share=regions.largest_share,
        palette=pixels.palette,
        georef_source=source,
        image_size_px=(width, height),
        thumbnail=(image.thumbnail(PREVIEW_MAX_PX) if isinstance(image, PngRows)
                   else _thumbnail(image)),
    )


# --- option checks ------------------------------------------------------------------------------


def _check_options(
    cell_px: float | None,
    cell_m: float | None,
    expansion_rate: float,
    clearance_m: float,
    world_file: str | Path | None,
    bounds: tuple[float, float, float, float] | None,
    max_megapixels: float,
) -> None:
    """Refuse out-of-range options before any file is read."""
    if cell_px is not None and cell_m is not None:
        raise ParameterError("give --cell-px or --cell-m, not both")
    if cell_px is not None and not (math.isfinite(cell_px) and cell_px > 0):
        raise ParameterError(f"--cell-px {cell_px}: a cell must be a positive number of pixels")
    if cell_m is not None and not (math.isfinite(cell_m) and cell_m > 0):
        raise ParameterError(f"--cell-m {cell_m}: a cell must be a positive number of metres")
    if not (math.isfinite(expansion_rate) and 0.0 < expansion_rate <= 1.0):
        raise ParameterError(
            f"--expansion-rate {expansion_rate}: the rate must be in (0, 1], e.g. 0.05"
        )
    if not (math.isfinite(clearance_m) and clearance_m >= 0):
        raise ParameterError(f"--clearance-m {clearance_m}: clearance must be >= 0 metres")
    if world_file is not None and bounds is not None:
        raise ParameterError("give --world-file or --bounds, not both")
    if not (math.isfinite(max_megapixels) and max_megapixels > 0):
        raise ParameterError(f"--max-megapixels {max_megapixels}: must be positive")


def crs_checked(crs: str) -> str:
    """``crs`` normalised (upper case), or a ParameterError when pyproj does not know it."""
    try:
        parse_crs(crs)
    except ValueError as exc:
        raise ParameterError(f"--crs {crs}: {exc}; give e.g. EPSG:4326, EPSG:3857") from None
    return crs.strip().upper() if crs.strip().upper().startswith("EPSG:") else crs


def _pixel_transform(
    chart_path: Path,
    world_file: str | Path | None,
    bounds: tuple[float, float, float, float] | None,
    crs: str,
    width: int,
    height: int,
) -> tuple[Affine6 | None, str]:
    """The pixel transform (GDAL order) and where it came from."""
    if world_file is not None:
        return read.read_world_file(world_file), str(world_file)
    if bounds is not None:
        return read.bounds_to_affine(bounds, width, height, crs), "bounds"
    found = read.find_world_file(chart_path)
    if found is not None:
        return read.read_world_file(found), str(found)
    return None, "none"


# --- text grids ---------------------------------------------------------------------------------


def _ingest_text(chart: read.ChartFile, expansion_rate: float, clearance_m: float) -> IngestResult:
    """A text grid: unit cells (1 m), no geo-reference, clearance in cells."""
    blocked = read.parse_text_grid(chart)
    if blocked.all():
        raise ChartError(f"{chart.path}: no water: every cell of the text grid is blocked")
    rows, cols = blocked.shape
    layout = CellLayout(1.0, 1.0, rows, cols)
    cells = build_cells(
        blocked,
        layout,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        pixel_w_m=1.0,
        pixel_h_m=1.0,
    )
    check_free(chart.path, cells.occupancy, expansion_rate, clearance_m)
    grid = Grid(
        occupancy=cells.occupancy,
        land_fraction=cells.land_fraction,
        coordination=cells.coordination,
        cell_size_m=1.0,
        cell_px=None,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        georef=None,
        source_name=chart.path.name,
        source_sha256=chart.sha256,
        sources=(ChartSource("chart", "text grid", chart.path.name, chart.sha256),),
    )
    grid = with_defaults(grid, chart.path, layout)
    regions = water_regions(grid.occupancy)
    return IngestResult(
        grid=grid,
        rows=rows,
        cols=cols,
        cell_px_x=None,
        cell_px_y=None,
        cell_size_m=1.0,
        water_fraction=float((~grid.occupancy).mean()),
        pixel_water_fraction=float((~blocked).mean()),
        water_regions=regions.count,
        largest_region_share=regions.largest_share,
        palette="text grid",
        georef_source="none",
        image_size_px=None,
        thumbnail=None,
    )


def _thumbnail(image: NDArray[np.uint8] | NDArray[np.uint16]) -> NDArray[np.uint8]:
    """The chart as 8-bit RGB, at most PREVIEW_MAX_PX a side."""
    img: NDArray[Any] = (image >> 8).astype(np.uint8) if image.dtype == np.uint16 else image
    height, width = img.shape[:2]
    scale = min(1.0, PREVIEW_MAX_PX / max(height, width))
    if scale < 1.0:  # shrink first: each channel is averaged alone, so grey and alpha wait
        size = (max(1, round(width * scale)), max(1, round(height * scale)))
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    elif img.shape[2] == 4:
        img = np.ascontiguousarray(img[:, :, :3])
    return np.ascontiguousarray(img, dtype=np.uint8)

