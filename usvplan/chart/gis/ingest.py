"""Ingest GIS sources: water/land polygons, geo-referenced rasters, and a depth survey on top.

The stages per source kind (DESIGN.md, Ingestion):

- vector (``.gpkg``, ``.shp``, ``.geojson``, ``.fgb``): read the layer's polygons
  (:mod:`usvplan.chart.gis.vector`), lay out square cells in metres in a local projected
  CRS over the layer's bounds or ``--bounds`` (:mod:`usvplan.chart.gis.cellframe`),
  reproject the polygons into it, and take each cell's exact land share by
  polygon overlay (:mod:`usvplan.chart.gis.overlay`). The clearance buffers the land
  polygons (erodes water polygons) by ``clearance_m`` before a second overlay, so
  it is exact too. Then the expansion rate, T^h, the sidecar's default points;
- raster (a GeoTIFF with ``--water-values``, or a depth survey with ``--draft-m``):
  the raster's pixels are the fine mask, tiled into cells in its own CRS exactly
  as an image with a world file (:func:`usvplan.chart.grid.build_cells`: exact
  fractional pixel overlaps, clearance at pixel resolution). Nodata is land;
- depth (``--depth SURVEY --draft-m D``) on top of any geo-referenced chart:
  :mod:`usvplan.chart.gis.depth`.

Every source is recorded in the grid (name, SHA-256, its CRS, the layer) with
the depth rule; a default start or goal left in shallow water is refused.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.gis import cellframe, depth
from usvplan.chart.gis.overlay import area_share
from usvplan.chart.gis.raster import MaskRule, present_values, read_band, read_masks
from usvplan.chart.gis.sources import CellOptions, GisOptions, file_sha256
from usvplan.chart.gis.vector import gis_module, read_polygons
from usvplan.chart.grid import (
    CellLayout,
    apply_rate,
    build_cells,
    coordination_cells,
    water_regions,
)
from usvplan.chart.result import (
    AUTO_MAX_CELLS,
    IngestResult,
    check_corners,
    check_free,
    layout_cells,
    with_defaults,
)
from usvplan.errors import ChartError, InputFileError, ParameterError
from usvplan.frames import WGS84, affine_scale, pixel_size_m
from usvplan.types import ChartSource, GeoRef, Grid

# --- vector charts ------------------------------------------------------------------------------


def ingest_vector(path: Path, options: GisOptions, cells: CellOptions) -> IngestResult:
    """A vector chart of water or land polygons as a grid in a local projected CRS.

    Raises
    ------
    InputFileError
        Unreadable or empty layer, no CRS, irreparable polygon.
    ParameterError
        Bad extent or CRS, too many cells, unknown polygon kind.
    ChartError
        No polygons in the extent, no navigable water.
    """
    bounds, crs, cell_m = cells.bounds, cells.crs, cells.cell_m
    expansion_rate, clearance_m = cells.expansion_rate, cells.clearance_m
    layer = read_polygons(path, layer=options.layer, kind=options.polygons)
    layer_crs = cellframe.checked_crs(layer.crs, f"{path}: layer CRS")
    if bounds is not None:
        extent_crs: Any = cellframe.checked_crs(crs or WGS84, "--crs")
        extent = cellframe.option_bounds(bounds, crs)
    else:
        west, south, east, north = (float(v) for v in layer.geometry.bounds)
        extent_crs, extent = layer_crs, (west, south, east, north)
    wgs = cellframe.wgs84_extent(extent, extent_crs)
    target = cellframe.grid_crs(crs, wgs)
    box = cellframe.transform_bounds(extent, extent_crs, target)
    if cell_m is None:
        cell_m = auto_cell_m(box, target)
    frame = cellframe.cell_frame(
        target, box, cell_m, max_megapixels=cells.max_megapixels, what=str(path)
    )
    clear_units = clearance_m * frame.cell_units / frame.cell_size_m  # metres to CRS units
    geometry = _to_frame(layer.geometry, layer_crs, frame, pad=frame.cell_units + clear_units)
    if _within(geometry, box).is_empty:
        raise ChartError(
            f"{path}: no polygons of layer {layer.layer!r} in the extent "
            f"{tuple(round(v, 6) for v in extent)}; check --bounds"
        )
    land = _land_share(geometry, layer.kind, frame, box)
    grown = land
    if clearance_m > 0:
        shifted = geometry.buffer(-clear_units if layer.kind == "water" else clear_units)
        grown = _land_share(shifted, layer.kind, frame, box)
    occupancy = apply_rate(grown, expansion_rate)
    check_free(path, occupancy, expansion_rate, clearance_m)
    source = ChartSource("chart", "vector", path.name, file_sha256(path), layer.crs, layer.layer)
    grid = Grid(
        occupancy=occupancy,
        land_fraction=land.astype(np.float32),
        coordination=coordination_cells(occupancy),
        cell_size_m=frame.cell_size_m,
        cell_px=None,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        georef=GeoRef(frame.crs, frame.transform),
        source_name=path.name,
        source_sha256=source.sha256,
        sources=(source,),
    )
    grid = with_defaults(grid, path, CellLayout(1.0, 1.0, frame.rows, frame.cols))
    repaired = f", {layer.repaired} repaired" if layer.repaired else ""
    what = (
        f"{layer.kind} polygons, layer {layer.layer!r} in {_short(layer.crs)}, "
        f"{layer.features} feature(s){repaired}; grid in {frame.crs}"
    )
    return _result(grid, what, "vector", water_share=float(1.0 - land.mean()))


def auto_cell_m(box: cellframe.Bounds, crs: str) -> float:
    """A round cell size (1, 2 or 5 times a power of ten metres) keeping <= 200 cells a side."""
    west, south, east, north = box
    w_m, h_m = pixel_size_m(crs, (west, east - west, 0.0, north, 0.0, south - north), 0.5, 0.5)
    target = max(w_m, h_m) / AUTO_MAX_CELLS
    power = 10.0 ** math.floor(math.log10(target))
    for step in (1.0, 2.0, 5.0, 10.0):
        if step * power >= target * (1 - 1e-9):
            return step * power
    return 10.0 * power  # pragma: no cover - the loop always returns


def _land_share(
    geometry: Any, kind: str, frame: cellframe.CellFrame, box: cellframe.Bounds
) -> NDArray[np.float64]:
    """Land share of each cell's part inside the extent ``box`` (as images: in-chart area)."""
    shapely = gis_module("shapely")
    inside = area_share(shapely.box(*box), frame)
    covered = area_share(_within(geometry, box), frame)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(inside > 0, covered / np.maximum(inside, 1e-300), 0.0)
    share = np.clip(share, 0.0, 1.0)
    land: NDArray[np.float64] = 1.0 - share if kind == "water" else share
    land[inside <= 0] = 0.0  # cells wholly past the extent (none by construction)
    return land


def _to_frame(geometry: Any, layer_crs: Any, frame: cellframe.CellFrame, *, pad: float) -> Any:
    """``geometry`` reprojected into the frame's CRS and clipped to ``pad`` around it."""
    shapely = gis_module("shapely")
    pyproj = gis_module("pyproj")
    target = cellframe.checked_crs(frame.crs, "grid CRS")
    if not layer_crs.equals(target):
        transformer = pyproj.Transformer.from_crs(layer_crs, target, always_xy=True)

        def project(xy: NDArray[np.float64]) -> NDArray[np.float64]:
            x, y = transformer.transform(xy[:, 0], xy[:, 1])
            return np.column_stack([x, y])

        geometry = shapely.make_valid(shapely.transform(geometry, project))
    west, south, east, north = frame.bounds
    return _within(geometry, (west - pad, south - pad, east + pad, north + pad))


def _within(geometry: Any, box: cellframe.Bounds) -> Any:
    """The polygonal part of ``geometry`` inside ``box`` (west, south, east, north)."""
    shapely = gis_module("shapely")
    west, south, east, north = box
    clipped = shapely.intersection(
        geometry, shapely.box(west, south, east, north)
    )
    if clipped.geom_type == "GeometryCollection":
        polys = [g for g in clipped.geoms if g.geom_type in ("Polygon", "MultiPolygon")]
        clipped = shapely.union_all(polys) if polys else shapely.Polygon()
    return clipped


# --- raster charts ------------------------------------------------------------------------------


def ingest_raster(path: Path, options: GisOptions, cells: CellOptions) -> IngestResult:
    """A geo-referenced class raster (``--water-values``) or depth survey (``--draft-m``).

    Raises
    ------
    InputFileError
        Unreadable, not geo-referenced, too large, no water value present.
    ParameterError
        Neither ``--water-values`` nor ``--draft-m``; a bad cell size.
    ChartError
        No navigable water.
    """
    rule = options.rule()
    if not options.water_values and rule is None:
        raise ParameterError(
            f"{path}: a raster chart is either classes (give --water-values V1,V2) or a depth "
            "survey (give --draft-m D)"
        )
    expansion_rate, clearance_m = cells.expansion_rate, cells.clearance_m
    survey = bool(not options.water_values)
    if survey:
        assert rule is not None
        depth_rule = rule
        rules: list[MaskRule] = [lambda v: ~np.isfinite(v), lambda v: depth.bad_mask(v, depth_rule)]
    else:
        wanted = np.asarray(options.water_values, dtype=np.float64)
        rules = [lambda v: ~np.isin(v, wanted)]
    header, masks = read_masks(path, rules, max_megapixels=cells.max_megapixels, what="chart")
    assert header.crs is not None
    crs = cellframe.crs_name(cellframe.checked_crs(header.crs, f"{path}: raster CRS"))
    width, height = header.width_px, header.height_px
    check_corners(path, "GeoTIFF tags", crs, header.transform, width, height)
    pixel_w_m, pixel_h_m = pixel_size_m(crs, header.transform, width / 2.0, height / 2.0)
    layout, size_m = layout_cells(
        path, width, height, pixel_w_m, pixel_h_m, cells.cell_px, cells.cell_m
    )
    land = masks[0]
    if not survey and land.all():
        shown = ", ".join(f"{v:g}" for v in present_values(path)) or "none"
        values = ",".join(f"{v:g}" for v in options.water_values)
        raise InputFileError(
            path, f"no pixel has a --water-values value ({values}); values present: {shown}"
        )
    if land.all():
        raise ChartError(f"{path}: no water: every pixel is nodata or land")
    arrays = build_cells(
        land,
        layout,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        pixel_w_m=pixel_w_m,
        pixel_h_m=pixel_h_m,
    )
    sha = file_sha256(path)
    source = ChartSource("depth" if survey else "chart", "raster", path.name, sha, header.crs)
    grid = Grid(
        occupancy=arrays.occupancy,
        land_fraction=arrays.land_fraction,
        coordination=arrays.coordination,
        cell_size_m=size_m,
        cell_px=layout.cell_px_x,
        expansion_rate=expansion_rate,
        clearance_m=clearance_m,
        georef=GeoRef(crs, affine_scale(header.transform, layout.cell_px_x, layout.cell_px_y)),
        source_name=path.name,
        source_sha256=sha,
        sources=() if survey else (source,),
    )
    check_free(path, grid.occupancy, expansion_rate, clearance_m)
    grid = with_defaults(grid, path, layout)  # before the depth rule: shallow defaults are refused
    if survey:
        assert rule is not None
        bad = build_cells(
            masks[1],
            layout,
            expansion_rate=expansion_rate,
            clearance_m=clearance_m,
            pixel_w_m=pixel_w_m,
            pixel_h_m=pixel_h_m,
        )
        grid = depth.with_depth(grid, bad.occupancy, rule, source)
    kind = "depth survey" if survey else "class raster"
    what = f"{kind}, {width}x{height} px in {_short(crs)}"
    result = _result(grid, what, "raster", water_share=float((~land).mean()))
    cells_px = (layout.cell_px_x, layout.cell_px_y)
    return dataclasses.replace(result, image_size_px=(width, height), cell_px_x=cells_px[0],
                               cell_px_y=cells_px[1])


# --- depth on top -------------------------------------------------------------------------------


def add_depth(
    result: IngestResult, options: GisOptions, *, max_megapixels: float
) -> IngestResult:
    """``result`` with the depth survey ``options.depth`` laid over its grid.

    Raises
    ------
    InputFileError
        Unreadable or non-geo-referenced survey; no overlap with the chart.
    ChartError
        The chart has no geo-reference, or the draft leaves no water.
    """
    rule = options.rule()
    if options.depth is None or rule is None:
        return result
    path = options.depth
    band = read_band(path, max_megapixels=max_megapixels, what="--depth")
    obstacles = depth.survey_on_grid(band, result.grid, rule, path=path,
                                     max_megapixels=max_megapixels)
    source = ChartSource("depth", "raster", path.name, file_sha256(path), band.header.crs)
    grid = depth.with_depth(result.grid, obstacles, rule, source)
    return dataclasses.replace(result, grid=grid, **_region_fields(grid))


def _region_fields(grid: Grid) -> dict[str, Any]:
    regions = water_regions(grid.occupancy)
    return {
        "water_fraction": float((~grid.occupancy).mean()),
        "water_regions": regions.count,
        "largest_region_share": regions.largest_share,
    }


def _result(grid: Grid, what: str, kind: str, *, water_share: float) -> IngestResult:
    return IngestResult(
        grid=grid,
        rows=grid.rows,
        cols=grid.cols,
        cell_px_x=None,
        cell_px_y=None,
        cell_size_m=grid.cell_size_m,
        pixel_water_fraction=water_share,
        palette=kind,
        georef_source="the source's own CRS",
        image_size_px=None,
        thumbnail=None,
        description=what,
        **_region_fields(grid),
    )


def _short(crs: str) -> str:
    """A CRS for a one-line summary: its EPSG code, else its name."""
    if crs.upper().startswith("EPSG:"):
        return crs
    try:
        return cellframe.crs_name(cellframe.checked_crs(crs, "CRS"))[:60]
    except ParameterError:
        return crs[:60]

