"""Frame changes: grid cell <-> plane metres <-> geographic degrees.

Three frames (DESIGN.md, Coordinates), each with named converters:

- grid ``(row, col)``, row 0 at the top; fractional grid coordinates
  ``(col_f, row_f)`` put cell ``(r, c)``'s top-left corner at ``(c, r)`` and its
  centre at ``(c + 0.5, r + 0.5)``;
- plane ``(x_m, y_m)``, metres east and north of the grid's bottom-left corner;
- geo ``(lat_deg, lon_deg)`` WGS84, through an affine ``transform`` (GDAL order)
  into the chart's CRS and pyproj from there.

The plane frame is the grid frame scaled by ``cell_size_m``; on a geo-referenced
chart it is the local metric frame at the chart's scale (the cell size in metres
is measured at the chart centre, so distances are true to the local scale error
of the chart's projection, well under 0.1 % over a river reach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.types import Affine6, Cell, GeoRef, Grid, LatLon, PlaneXY

if TYPE_CHECKING:  # pyproj loads where a CRS is used (0.05 s): a text grid needs none
    from pyproj import CRS, Transformer

WGS84 = "EPSG:4326"


# --- grid <-> plane ---------------------------------------------------------------------------


def cells_to_xy_m(cells_rc: ArrayLike, rows: int, cell_size_m: float) -> NDArray[np.float64]:
    """Plane coordinates (metres) of cell centres.

    Parameters
    ----------
    cells_rc : (n, 2) int
        Cells as (row, col).
    rows : int
        Number of rows of the grid.
    cell_size_m : float
        Cell edge in metres.

    Returns
    -------
    (n, 2) float
        ``x = (col + 0.5) * s``, ``y = (rows - row - 0.5) * s`` (paper eq. 1 for s = 1).

    Examples
    --------
    >>> cells_to_xy_m([[0, 0], [19, 19]], rows=20, cell_size_m=1.0).tolist()
    [[0.5, 19.5], [19.5, 0.5]]
    """
    rc = np.asarray(cells_rc, dtype=np.float64).reshape(-1, 2)
    x = (rc[:, 1] + 0.5) * cell_size_m
    y = (rows - rc[:, 0] - 0.5) * cell_size_m
    return np.stack([x, y], axis=1)


def xy_m_to_cells(xy_m: ArrayLike, rows: int, cell_size_m: float) -> NDArray[np.int64]:
    """Cells (row, col) that contain the plane points ``xy_m`` (metres).

    A point on a shared edge goes to the cell to its east / south.
    """
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    col = np.floor(xy[:, 0] / cell_size_m)
    row = np.floor(rows - xy[:, 1] / cell_size_m)
    return np.stack([row, col], axis=1).astype(np.int64)


def xy_m_to_grid_f(xy_m: ArrayLike, rows: int, cell_size_m: float) -> NDArray[np.float64]:
    """Fractional grid coordinates ``(col_f, row_f)`` of plane points (metres)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    return np.stack([xy[:, 0] / cell_size_m, rows - xy[:, 1] / cell_size_m], axis=1)


def grid_f_to_xy_m(colrow_f: ArrayLike, rows: int, cell_size_m: float) -> NDArray[np.float64]:
    """Plane points (metres) of fractional grid coordinates ``(col_f, row_f)``."""
    cr = np.asarray(colrow_f, dtype=np.float64).reshape(-1, 2)
    return np.stack([cr[:, 0] * cell_size_m, (rows - cr[:, 1]) * cell_size_m], axis=1)


def cell_to_xy(cell: Cell, grid: Grid) -> PlaneXY:
    """Plane point (metres) at the centre of ``cell``."""
    x, y = cells_to_xy_m([[cell.row, cell.col]], grid.rows, grid.cell_size_m)[0]
    return PlaneXY(float(x), float(y))


def xy_to_cell(xy: PlaneXY, grid: Grid) -> Cell:
    """The cell containing plane point ``xy`` (may lie off the grid)."""
    row, col = xy_m_to_cells([[xy.x_m, xy.y_m]], grid.rows, grid.cell_size_m)[0]
    return Cell(int(row), int(col))


# --- affine transforms (GDAL order) -----------------------------------------------------------


def affine_apply(transform: Affine6, col_f: ArrayLike, row_f: ArrayLike) -> tuple[Any, Any]:
    """CRS coordinates ``(x, y)`` of fractional pixel/cell coordinates (corner at 0)."""
    x0, a, b, y0, d, e = transform
    c = np.asarray(col_f, dtype=np.float64)
    r = np.asarray(row_f, dtype=np.float64)
    return x0 + a * c + b * r, y0 + d * c + e * r


def affine_invert(transform: Affine6, x: ArrayLike, y: ArrayLike) -> tuple[Any, Any]:
    """Fractional ``(col_f, row_f)`` of CRS coordinates: the inverse of :func:`affine_apply`."""
    x0, a, b, y0, d, e = transform
    det = a * e - b * d
    dx = np.asarray(x, dtype=np.float64) - x0
    dy = np.asarray(y, dtype=np.float64) - y0
    return (e * dx - b * dy) / det, (-d * dx + a * dy) / det


def affine_scale(transform: Affine6, cols_per_cell: float, rows_per_cell: float) -> Affine6:
    """The transform of cells that span ``cols_per_cell`` x ``rows_per_cell`` pixels."""
    x0, a, b, y0, d, e = transform
    return (x0, a * cols_per_cell, b * rows_per_cell, y0, d * cols_per_cell, e * rows_per_cell)


def world_file_to_affine(a: float, d: float, b: float, e: float, c: float, f: float) -> Affine6:
    """GDAL transform from the six lines of a world file (in file order A D B E C F).

    A world file's C, F name the *centre* of the top-left pixel; GDAL's origin is
    its corner, half a pixel up and left.
    """
    return (c - 0.5 * a - 0.5 * b, a, b, f - 0.5 * d - 0.5 * e, d, e)


# --- CRS <-> WGS84 ----------------------------------------------------------------------------


def parse_crs(crs: str) -> CRS:
    """The pyproj CRS for a string such as ``"EPSG:3857"``.

    Raises
    ------
    ValueError
        When pyproj does not know the CRS.
    """
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(crs)
    except CRSError as exc:
        raise ValueError(f"unknown CRS {crs!r}: {exc}") from None


@dataclass(frozen=True, slots=True)
class GeoFrame:
    """Converts between a grid's plane frame and WGS84 through its :class:`GeoRef`.

    Build it once per grid with :meth:`for_grid` and reuse it: it holds the pyproj
    transformers.
    """

    georef: GeoRef
    rows: int
    cell_size_m: float
    _to_wgs84: Transformer = field(repr=False)
    _from_wgs84: Transformer = field(repr=False)

    @classmethod
    def for_grid(cls, grid: Grid) -> GeoFrame:
        """The frame of a geo-referenced grid.

        Raises
        ------
        ValueError
            When the grid has no geo-reference.
        """
        if grid.georef is None:
            raise ValueError(f"grid from {grid.source_name} has no geo-reference")
        return cls.from_georef(grid.georef, grid.rows, grid.cell_size_m)

    @classmethod
    def from_georef(cls, georef: GeoRef, rows: int, cell_size_m: float) -> GeoFrame:
        """The frame of a grid of ``rows`` rows of ``cell_size_m`` cells under ``georef``."""
        crs = parse_crs(georef.crs)
        from pyproj import Transformer

        to_wgs = Transformer.from_crs(crs, WGS84, always_xy=True)
        from_wgs = Transformer.from_crs(WGS84, crs, always_xy=True)
        return cls(georef, rows, cell_size_m, to_wgs, from_wgs)

    def grid_f_to_latlon(self, col_f: ArrayLike, row_f: ArrayLike) -> tuple[Any, Any]:
        """``(lat_deg, lon_deg)`` of fractional grid coordinates."""
        x, y = affine_apply(self.georef.transform, col_f, row_f)
        lon, lat = self._to_wgs84.transform(x, y)
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)

    def latlon_to_grid_f(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[Any, Any]:
        """Fractional grid coordinates ``(col_f, row_f)`` of WGS84 positions."""
        x, y = self._from_wgs84.transform(
            np.asarray(lon_deg, dtype=np.float64), np.asarray(lat_deg, dtype=np.float64)
        )
        return affine_invert(self.georef.transform, x, y)

    def xy_m_to_latlon(self, xy_m: ArrayLike) -> NDArray[np.float64]:
        """``(n, 2)`` array of (lat_deg, lon_deg) for plane points ``(n, 2)`` metres."""
        cr = xy_m_to_grid_f(xy_m, self.rows, self.cell_size_m)
        lat, lon = self.grid_f_to_latlon(cr[:, 0], cr[:, 1])
        return np.stack([lat, lon], axis=1)

    def latlon_to_xy_m(self, latlon_deg: ArrayLike) -> NDArray[np.float64]:
        """``(n, 2)`` plane points (metres) for WGS84 positions ``(n, 2)`` (lat, lon)."""
        ll = np.asarray(latlon_deg, dtype=np.float64).reshape(-1, 2)
        col_f, row_f = self.latlon_to_grid_f(ll[:, 0], ll[:, 1])
        return grid_f_to_xy_m(np.stack([col_f, row_f], axis=1), self.rows, self.cell_size_m)

    def xy_to_latlon(self, xy: PlaneXY) -> LatLon:
        """WGS84 position of one plane point."""
        lat, lon = self.xy_m_to_latlon([[xy.x_m, xy.y_m]])[0]
        return LatLon(float(lat), float(lon))

    def latlon_to_xy(self, pos: LatLon) -> PlaneXY:
        """Plane point of one WGS84 position."""
        x, y = self.latlon_to_xy_m([[pos.lat_deg, pos.lon_deg]])[0]
        return PlaneXY(float(x), float(y))

    def latlon_to_cell(self, pos: LatLon) -> Cell:
        """The grid cell containing a WGS84 position (may lie off the grid)."""
        col_f, row_f = self.latlon_to_grid_f([pos.lat_deg], [pos.lon_deg])
        return Cell(int(math.floor(row_f[0])), int(math.floor(col_f[0])))


def pixel_size_m(crs: str, transform: Affine6, col_f: float, row_f: float) -> tuple[float, float]:
    """Ground size in metres of one pixel step along columns and along rows at a place.

    Measured with the WGS84 ellipsoid between the pixel's corners, so it holds for
    geographic (EPSG:4326) and projected (Web Mercator, UTM) CRSs alike.

    Returns
    -------
    (width_m, height_m) : tuple of float
        Metres per pixel step along x (columns) and along y (rows).
    """
    from pyproj import Geod, Transformer

    to_wgs = Transformer.from_crs(parse_crs(crs), WGS84, always_xy=True)
    cols = np.array([col_f, col_f + 1.0, col_f])
    rows = np.array([row_f, row_f, row_f + 1.0])
    x, y = affine_apply(transform, cols, rows)
    lon, lat = to_wgs.transform(x, y)
    if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
        raise ValueError("the chart's corners do not map to valid WGS84 positions")
    geod = Geod(ellps="WGS84")
    _, _, width_m = geod.inv(lon[0], lat[0], lon[1], lat[1])
    _, _, height_m = geod.inv(lon[0], lat[0], lon[2], lat[2])
    return float(width_m), float(height_m)
