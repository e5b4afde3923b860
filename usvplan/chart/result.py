"""What every chart reader returns, and the checks its grid passes before it is returned.

:class:`IngestResult` (the grid and the figures ``usvplan ingest`` prints), the automatic cell
size, the geo-reference's corner check, the cell layout square in metres, the refusal of a chart
without water, and the sidecar's default start and goal. Image, text and GIS readers
(:mod:`usvplan.chart.ingest`, :mod:`usvplan.chart.gis.ingest`) share them.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.chart import read
from usvplan.chart.grid import CellLayout, cell_layout
from usvplan.errors import ChartError, ParameterError
from usvplan.frames import WGS84, GeoFrame, affine_apply
from usvplan.types import Affine6, Cell, Grid, LatLon

log = logging.getLogger(__name__)

#: Without --cell-px/--cell-m, cells are the fewest whole pixels that keep the grid
#: within this many cells a side (3 px on the bundled 483 px chart: the paper's 161x161).
AUTO_MAX_CELLS = 200


@dataclass(frozen=True, slots=True)
class IngestResult:
    """A grid and the figures the ``ingest`` summary prints.

    Attributes
    ----------
    grid : Grid
        The occupancy grid.
    rows, cols : int
        Grid size in cells.
    cell_px_x, cell_px_y : float or None
        Source pixels per cell along x and y (None for text grids).
    cell_size_m : float
        Cell edge in metres (1 for text grids; pixels taken as 1 m without a
        geo-reference).
    water_fraction : float
        Share of cells that are free (navigable).
    pixel_water_fraction : float
        Share of source pixels (or text cells) classified water.
    water_regions : int
        Number of 4-connected free-cell regions.
    largest_region_share : float
        Free cells in the largest region over all free cells.
    palette : str
        ``"colour"``, ``"greyscale"`` or ``"text grid"``.
    georef_source : str
        Where the geo-reference came from (world file path, ``"bounds"``, ``"none"``).
    image_size_px : (int, int) or None
        Chart width and height in pixels (None for text grids).
    thumbnail : (h, w, 3) uint8 or None
        The chart in RGB, at most :data:`usvplan.chart.ingest.PREVIEW_MAX_PX` a side (preview).
    description : str
        What a GIS source held, for the summary (empty for images and text grids).
    """

    grid: Grid
    rows: int
    cols: int
    cell_px_x: float | None
    cell_px_y: float | None
    cell_size_m: float
    water_fraction: float
    pixel_water_fraction: float
    water_regions: int
    largest_region_share: float
    palette: str
    georef_source: str
    image_size_px: tuple[int, int] | None
    thumbnail: NDArray[np.uint8] | None = field(default=None, repr=False, compare=False)
    description: str = ""


def check_corners(
    chart_path: Path, source: str, crs: str, transform: Affine6, width: int, height: int
) -> None:
    """Refuse a geo-reference whose chart corners do not land on the globe."""
    cols = np.array([0.0, width, 0.0, width, width / 2.0])
    rows = np.array([0.0, 0.0, height, height, height / 2.0])
    x, y = affine_apply(transform, cols, rows)
    from pyproj import Transformer

    lon, lat = Transformer.from_crs(crs, WGS84, always_xy=True).transform(x, y)
    lat, lon = np.asarray(lat), np.asarray(lon)
    ok = bool(np.isfinite(lat).all() and np.isfinite(lon).all())
    ok = ok and bool((np.abs(lat) <= 90).all() and (np.abs(lon) <= 180).all())
    if ok:  # a projected CRS clamps points beyond its range: they do not come back
        x2, y2 = Transformer.from_crs(WGS84, crs, always_xy=True).transform(lon, lat)
        scale = max(float(np.max(np.abs(np.concatenate([x, y])))), 1.0)
        ok = bool(np.allclose(x2, x, atol=1e-6 * scale) and np.allclose(y2, y, atol=1e-6 * scale))
    if not ok:
        what = "--bounds" if source == "bounds" else f"world file {source}"
        raise ParameterError(
            f"{chart_path}: {what} puts the chart off the globe in {crs} (out of range); "
            "check the numbers and --crs"
        )


def layout_cells(
    chart_path: Path,
    width: int,
    height: int,
    pixel_w_m: float,
    pixel_h_m: float,
    cell_px: float | None,
    cell_m: float | None,
) -> tuple[CellLayout, float]:
    """Cells square in metres: the tiling and the cell edge in metres."""
    if cell_m is None:
        if cell_px is None:
            cell_px = float(max(1, math.ceil(max(width, height) / AUTO_MAX_CELLS)))
        cell_m = cell_px * pixel_w_m
        cell_px_x = float(cell_px)
    else:
        cell_px_x = cell_m / pixel_w_m
    cell_px_y = cell_m / pixel_h_m
    try:
        layout = cell_layout(width, height, cell_px_x, cell_px_y)
    except ParameterError as exc:
        raise ParameterError(f"{chart_path}: {exc} ({cell_m:.4g} m a cell)") from None
    return layout, float(cell_m)


def check_free(chart_path: Path, occupancy: NDArray[np.bool_], rate: float, clear: float) -> None:
    """Refuse a grid whose every cell is an obstacle (no navigable water)."""
    if occupancy.all():
        raise ChartError(
            f"{chart_path}: no navigable water: every cell is an obstacle at expansion rate "
            f"{rate:g} and clearance {clear:g} m; raise --expansion-rate, lower --clearance-m "
            "or use smaller cells"
        )


# --- default start and goal ---------------------------------------------------------------------


def with_defaults(grid: Grid, chart_path: Path, layout: CellLayout) -> Grid:
    """``grid`` with the sidecar's default start and goal, moved onto free water if needed."""
    start, goal = read.read_sidecar(chart_path)
    cells = [_point_to_cell(grid, p, layout, chart_path) for p in (start, goal)]
    if cells == [None, None]:
        return grid
    fixed = [None if c is None else _nearest_free(grid, c, chart_path) for c in cells]
    return dataclasses.replace(grid, default_start=fixed[0], default_goal=fixed[1])


def _point_to_cell(
    grid: Grid, point: read.SidecarPoint | None, layout: CellLayout, chart_path: Path
) -> Cell | None:
    if point is None:
        return None
    if point.cell is not None:
        cell = Cell(*point.cell)
    elif point.pixel is not None:
        cell = Cell(
            int(math.floor(point.pixel[1] / layout.cell_px_y)),
            int(math.floor(point.pixel[0] / layout.cell_px_x)),
        )
    elif point.latlon is not None and grid.georef is not None:
        cell = GeoFrame.for_grid(grid).latlon_to_cell(LatLon(*point.latlon))
    else:
        return None
    if not grid.contains(cell):
        log.warning("%s: sidecar point %s lies off the grid; ignored", chart_path, cell)
        return None
    return cell


def _nearest_free(grid: Grid, cell: Cell, chart_path: Path) -> Cell:
    """``cell`` itself when free, else the nearest free cell (a warning says so)."""
    if grid.is_free(cell):
        return cell
    free = np.argwhere(~grid.occupancy)
    d2 = (free[:, 0] - cell.row) ** 2 + (free[:, 1] - cell.col) ** 2
    row, col = free[int(np.argmin(d2))]
    moved = Cell(int(row), int(col))
    log.warning("%s: default point %s is an obstacle here; moved to %s", chart_path, cell, moved)
    return moved
