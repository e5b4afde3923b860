"""The cell grid of a GIS chart: square cells in metres in a local projected CRS.

GIS sources (polygons, rasters in their own CRS) have no pixels to tile, so the
grid is laid out here:

- the grid CRS is ``--crs`` when it is projected, else the WGS84 UTM zone of the
  extent's centre;
- the extent is the layer's bounds, or ``--bounds S,W,N,E`` in ``--crs``
  coordinates (degrees for EPSG:4326), transformed into the grid CRS with
  densified edges (:meth:`pyproj.Transformer.transform_bounds`);
- cells of ``cell_m`` metres: in a CRS whose unit is the metre and whose scale at
  the centre is within 1 % of true (UTM: within 0.04 %), ``cell_m`` CRS metres, so
  the cells line up with rasters in the same CRS; otherwise (Web Mercator, feet,
  degrees) ``cell_m`` divided by the ground metres per CRS unit at the centre;
- rows and columns cover the extent with whole cells from its north-west corner;
  the count is checked against ``--max-megapixels`` before anything is allocated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from usvplan.errors import ParameterError
from usvplan.frames import WGS84, parse_crs, pixel_size_m
from usvplan.types import Affine6

if TYPE_CHECKING:  # pyproj loads where a CRS is used
    from pyproj import CRS

Bounds = tuple[float, float, float, float]  # (west, south, east, north) in some CRS


@dataclass(frozen=True, slots=True)
class CellFrame:
    """A north-up grid of square cells in a projected CRS.

    Attributes
    ----------
    crs : str
        The grid CRS, e.g. ``"EPSG:32633"``.
    west, north : float
        CRS coordinates of the grid's top-left corner.
    cell_units : float
        Cell edge in CRS units.
    cell_size_m : float
        Cell edge in metres on the ground.
    rows, cols : int
        Grid size.
    """

    crs: str
    west: float
    north: float
    cell_units: float
    cell_size_m: float
    rows: int
    cols: int

    @property
    def transform(self) -> Affine6:
        """GDAL-order transform from a cell's (col, row) corner to CRS coordinates."""
        return (self.west, self.cell_units, 0.0, self.north, 0.0, -self.cell_units)

    @property
    def bounds(self) -> Bounds:
        """(west, south, east, north) of the whole grid in CRS units."""
        east = self.west + self.cols * self.cell_units
        south = self.north - self.rows * self.cell_units
        return self.west, south, east, self.north


def crs_name(crs: CRS) -> str:
    """``"EPSG:NNNN"`` when the CRS has an EPSG code, else its WKT."""
    code = crs.to_epsg()
    return f"EPSG:{code}" if code is not None else crs.to_wkt()


def utm_crs(lon_deg: float, lat_deg: float) -> str:
    """The WGS84 UTM zone (``"EPSG:326NN"`` north, ``"EPSG:327NN"`` south) of a position.

    Zones are 6 degrees of longitude from 180°W (zone 1); the Norway and Svalbard
    exceptions are not applied (their standard zone is a valid, slightly less
    central, projection there).

    Examples
    --------
    >>> utm_crs(114.3, 30.6), utm_crs(-58.4, -34.6)
    ('EPSG:32650', 'EPSG:32721')
    """
    zone = math.floor((lon_deg + 180.0) / 6.0) % 60 + 1
    return f"EPSG:{(32600 if lat_deg >= 0 else 32700) + zone}"


def grid_crs(option_crs: str | None, extent_wgs84: Bounds) -> str:
    """The grid CRS: ``option_crs`` when projected, else UTM of the extent's centre.

    Raises
    ------
    ParameterError
        When ``option_crs`` is not a CRS pyproj knows.
    """
    if option_crs is not None:
        crs = checked_crs(option_crs, "--crs")
        if crs.is_projected:
            return crs_name(crs)
    west, south, east, north = extent_wgs84
    return utm_crs(0.5 * (west + east), 0.5 * (south + north))


def checked_crs(text: str, what: str) -> CRS:
    """The pyproj CRS of ``text``, or a ParameterError naming ``what``."""
    try:
        return parse_crs(text)
    except ValueError as exc:
        raise ParameterError(f"{what} {text}: {exc}; give e.g. EPSG:4326, EPSG:32633") from None


def transform_bounds(bounds: Bounds, src: str | CRS, dst: str | CRS) -> Bounds:
    """``bounds`` (west, south, east, north) of ``src`` as a bounding box in ``dst``.

    Raises
    ------
    ParameterError
        When the box does not map to finite coordinates (off the projection's range).
    """
    from pyproj import Transformer

    transformer = Transformer.from_crs(src, dst, always_xy=True)
    out = transformer.transform_bounds(*bounds, densify_pts=21)
    if not all(math.isfinite(v) for v in out) or out[0] >= out[2] or out[1] >= out[3]:
        raise ParameterError(
            f"the extent {tuple(round(v, 6) for v in bounds)} does not map into {dst}; "
            "check --bounds and --crs"
        )
    return float(out[0]), float(out[1]), float(out[2]), float(out[3])


def option_bounds(bounds_swne: tuple[float, float, float, float], crs: str | None) -> Bounds:
    """``--bounds S,W,N,E`` as (west, south, east, north), checked for order."""
    south, west, north, east = bounds_swne
    if not (south < north and west < east):
        raise ParameterError(
            f"--bounds {south:g},{west:g},{north:g},{east:g}: need S < N and W < E"
        )
    if (crs is None or checked_crs(crs, "--crs").is_geographic) and not (
        -90 <= south and north <= 90 and -180 <= west and east <= 180
    ):
        raise ParameterError(
            f"--bounds {south:g},{west:g},{north:g},{east:g}: out of range for degrees "
            "(give --crs when the bounds are in a projected CRS)"
        )
    return west, south, east, north


def cell_frame(
    crs: str, extent: Bounds, cell_m: float, *, max_megapixels: float, what: str
) -> CellFrame:
    """Whole cells of ``cell_m`` metres covering ``extent`` (grid CRS units).

    Raises
    ------
    ParameterError
        When the grid would have more than ``max_megapixels`` million cells
        (checked before any array exists) or less than one cell a side.
    """
    west, south, east, north = extent
    centre = (0.5 * (west + east), 0.5 * (south + north))
    unit_w_m, unit_h_m = pixel_size_m(crs, (centre[0], 1.0, 0.0, centre[1], 0.0, -1.0), 0.0, 0.0)
    ground_per_unit = math.sqrt(unit_w_m * unit_h_m)
    metre_units = all(
        axis.unit_name in ("metre", "meter") for axis in parse_crs(crs).axis_info
    )
    if metre_units and abs(ground_per_unit - 1.0) < 0.01:
        ground_per_unit = 1.0
    cell_units = cell_m / ground_per_unit
    cols = max(1, math.ceil((east - west) / cell_units - 1e-9))
    rows = max(1, math.ceil((north - south) / cell_units - 1e-9))
    if rows * cols > max_megapixels * 1e6:
        raise ParameterError(
            f"{what}: {rows}x{cols} cells of {cell_m:g} m is {rows * cols / 1e6:.1f} million, over "
            f"--max-megapixels {max_megapixels:g}; use larger --cell-m or a smaller --bounds"
        )
    return CellFrame(crs, west, north, cell_units, float(cell_m), rows, cols)


def wgs84_extent(bounds: Bounds, crs: str | CRS) -> Bounds:
    """``bounds`` of ``crs`` as a (west, south, east, north) box in degrees."""
    return transform_bounds(bounds, crs, WGS84)
