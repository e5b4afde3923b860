"""Depth with a draft: water too shallow for the fleet's hulls becomes an obstacle.

The rule (issue 13, with the expansion rate R of paper 2.1): with draft D and
under-keel clearance U, a survey pixel is *bad* when its depth below datum is
less than D + U or it has no data (nodata, or outside the survey); a cell is an
obstacle when the share of its area that is bad is at least R. So one rate
governs land and shallows alike: R = 0.05 keeps the fleet out of any cell with
5 % of its area too shallow.

Bad area grows by the clearance (``--clearance-m``) like land does, at the
resolution it is measured on, so the safety margin keeps off shoals too.

Two ways onto a grid:

- the survey *is* the chart (a depth GeoTIFF as CHART): its pixels are the fine
  mask and cells are whole or fractional pixel blocks, measured exactly with the
  summed-area table of :func:`usvplan.chart.grid.area_fractions`;
- the survey lies *on top* of another chart (image, vector or class raster): it
  is warped (nearest) onto ``k x k`` sub-cells of the chart's cells, with ``k``
  the sub-cells that keep a sub-cell at most half a survey pixel (4 to 16, fewer
  when the grid would pass ``--max-megapixels`` sub-cells), and a cell's bad share
  is the mean over its sub-cells. When the survey's pixels nest in the sub-cells
  (same CRS, aligned), the shares are exact; otherwise they are within one
  sub-cell row of the true area share along a depth contour.

The grid records :class:`~usvplan.types.DepthRule` and marks ``shallow``: the
cells that are obstacles by the depth rule only (land would not block them).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.gis.cellframe import transform_bounds
from usvplan.chart.gis.raster import RasterBand
from usvplan.chart.gis.vector import gis_module
from usvplan.chart.grid import apply_rate, coordination_cells, grow_land
from usvplan.errors import ChartError, InputFileError, PlanningError
from usvplan.frames import GeoFrame, affine_apply, affine_scale, pixel_size_m
from usvplan.types import Cell, ChartSource, DepthRule, Grid

#: Fewest and most sub-cells a cell side when a survey is warped onto a chart.
MIN_SUBCELLS = 4
MAX_SUBCELLS = 16
#: Most sub-cells (millions) a warp allocates, whatever --max-megapixels allows.
SUBCELL_BUDGET_MEGA = 16.0


def bad_mask(depth_m: NDArray[np.float64], rule: DepthRule) -> NDArray[np.bool_]:
    """Pixels too shallow for ``rule`` or without data (NaN).

    Examples
    --------
    >>> bad_mask(np.array([[0.5, 2.0, np.nan, 3.0]]), DepthRule(1.5, 0.5)).tolist()
    [[True, False, True, False]]
    """
    with np.errstate(invalid="ignore"):
        ok = depth_m >= rule.min_depth_m
    bad: NDArray[np.bool_] = ~ok
    return bad


def with_depth(
    grid: Grid,
    depth_obstacle: NDArray[np.bool_],
    rule: DepthRule,
    source: ChartSource,
) -> Grid:
    """``grid`` with the depth obstacles added, ``shallow`` marked and the rule recorded.

    Raises
    ------
    ChartError
        When the draft leaves no navigable water.
    """
    shallow = depth_obstacle & ~grid.occupancy
    occupancy = grid.occupancy | depth_obstacle
    if occupancy.all():
        raise ChartError(
            f"{source.name}: a draft of {rule.draft_m:g} m with {rule.under_keel_m:g} m under "
            f"the keel (water under {rule.min_depth_m:g} m deep blocked) leaves no navigable "
            "water; check --draft-m and the survey's datum"
        )
    return dataclasses.replace(
        grid,
        occupancy=occupancy,
        coordination=coordination_cells(occupancy),
        shallow=shallow,
        sources=(*grid.sources, source),
        depth_rule=rule,
    )


def survey_on_grid(
    band: RasterBand,
    grid: Grid,
    rule: DepthRule,
    *,
    path: Path,
    max_megapixels: float,
) -> NDArray[np.bool_]:
    """Depth obstacles of a survey warped onto a geo-referenced chart's cells.

    Parameters
    ----------
    band : RasterBand
        The survey (depth below datum, metres; NaN without data).
    grid : Grid
        The chart's grid; must be geo-referenced.
    rule : DepthRule
        Draft and under-keel clearance.
    path : Path
        The survey file (for messages).
    max_megapixels : float
        Limit on the sub-cells allocated (millions).

    Returns
    -------
    (rows, cols) bool
        Cells whose bad share (shallow or no data, grown by the clearance) is at
        least the grid's expansion rate.

    Raises
    ------
    ChartError
        When the chart has no geo-reference.
    InputFileError
        When the survey does not overlap the chart.
    """
    if grid.georef is None:
        raise ChartError(
            f"{grid.source_name}: --depth needs a geo-referenced chart (a world file, --bounds, "
            "or a GIS source); this one has none"
        )
    header = band.header
    assert header.crs is not None  # read_band refuses rasters without one
    _check_overlap(path, band, grid)
    k = subcells(band, grid, max_megapixels)
    fine = _warp(band, grid, k)
    if not np.isfinite(fine).any():
        raise InputFileError(path, f"--depth does not overlap the chart {grid.source_name}")
    bad = bad_mask(fine.astype(np.float64), rule)
    sub_m = grid.cell_size_m / k
    bad = grow_land(bad, grid.clearance_m, sub_m, sub_m)
    share = bad.reshape(grid.rows, k, grid.cols, k).mean(axis=(1, 3))
    return apply_rate(share, grid.expansion_rate)


def subcells(band: RasterBand, grid: Grid, max_megapixels: float) -> int:
    """Sub-cells a cell side: a sub-cell at most half a survey pixel, within the limits."""
    header = band.header
    assert header.crs is not None
    w_m, h_m = pixel_size_m(
        header.crs, header.transform, header.width_px / 2.0, header.height_px / 2.0
    )
    pixel_m = max(min(w_m, h_m), 1e-9)
    k = min(MAX_SUBCELLS, max(MIN_SUBCELLS, math.ceil(2.0 * grid.cell_size_m / pixel_m)))
    while k > 1 and grid.rows * grid.cols * k * k > min(max_megapixels, SUBCELL_BUDGET_MEGA) * 1e6:
        k -= 1
    return k


def _warp(band: RasterBand, grid: Grid, k: int) -> NDArray[np.float32]:
    """The survey resampled (nearest) onto ``k x k`` sub-cells of every grid cell."""
    warp = gis_module("rasterio.warp")
    affine = gis_module("affine")
    assert grid.georef is not None and band.header.crs is not None
    fine = np.full((grid.rows * k, grid.cols * k), np.nan, dtype=np.float32)
    warp.reproject(
        source=band.values.astype(np.float32),
        destination=fine,
        src_transform=affine.Affine.from_gdal(*band.header.transform),
        src_crs=band.header.crs,
        src_nodata=np.nan,
        dst_transform=affine.Affine.from_gdal(*affine_scale(grid.georef.transform, 1 / k, 1 / k)),
        dst_crs=grid.georef.crs,
        dst_nodata=np.nan,
        resampling=warp.Resampling.nearest,
    )
    return fine


def _check_overlap(path: Path, band: RasterBand, grid: Grid) -> None:
    """Refuse a survey whose footprint misses the chart (before any warp)."""
    assert grid.georef is not None and band.header.crs is not None
    h = band.header
    assert h.crs is not None
    xs, ys = affine_apply(
        h.transform, [0, h.width_px, 0, h.width_px], [0, 0, h.height_px, h.height_px]
    )
    survey = (float(np.min(xs)), float(np.min(ys)), float(np.max(xs)), float(np.max(ys)))
    gx, gy = affine_apply(grid.georef.transform, [0, grid.cols, 0, grid.cols],
                          [0, 0, grid.rows, grid.rows])
    chart = (float(np.min(gx)), float(np.min(gy)), float(np.max(gx)), float(np.max(gy)))
    try:
        west, south, east, north = transform_bounds(survey, h.crs, grid.georef.crs)
    except Exception:  # noqa: BLE001 - off the chart CRS's range: no overlap either
        west = south = math.inf
        east = north = -math.inf
    if west >= chart[2] or east <= chart[0] or south >= chart[3] or north <= chart[1]:
        raise InputFileError(
            path, f"--depth does not overlap the chart {grid.source_name} (survey in {h.crs}, "
            f"chart in {grid.georef.crs}); check the files and their CRSs",
        )


def check_not_shallow(grid: Grid, cell: Cell, which: str) -> None:
    """Refuse an endpoint in water too shallow for the grid's depth rule, naming a way out.

    Parameters
    ----------
    grid : Grid
        The grid (with ``shallow`` and ``depth_rule`` when made with a survey).
    cell : Cell
        The start or goal.
    which : str
        How the message names the point (``"start"``, ``"default goal"``).

    Raises
    ------
    PlanningError
        When ``cell`` is a shallow cell; the message names the nearest free
        (deep-enough) cell, with its lat/lon where the grid is geo-referenced.
    """
    if not grid.is_shallow(cell) or grid.depth_rule is None:
        return
    rule = grid.depth_rule
    free = np.argwhere(~grid.occupancy)
    d2 = (free[:, 0] - cell.row) ** 2 + (free[:, 1] - cell.col) ** 2
    near = Cell(*(int(v) for v in free[int(np.argmin(d2))]))
    where = f"{near.row},{near.col}"
    if grid.georef is not None:
        lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon(near.col + 0.5, near.row + 0.5)
        where += f" (lat,lon {float(lat):.6f},{float(lon):.6f})"
    raise PlanningError(
        f"{which} {cell.row},{cell.col} of {grid.source_name} is in water too shallow for a "
        f"draft of {rule.draft_m:g} m + {rule.under_keel_m:g} m under the keel (under "
        f"{rule.min_depth_m:g} m deep); the nearest deep-enough cell is {where}"
    )


def check_defaults_deep(grid: Grid) -> None:
    """Refuse a chart whose default start or goal the draft leaves in shallow water.

    Raises
    ------
    PlanningError
        Naming the point and the nearest deep-enough cell.
    """
    for which, cell in (("default start", grid.default_start), ("default goal", grid.default_goal)):
        if cell is not None:
            check_not_shallow(grid, cell, which)
