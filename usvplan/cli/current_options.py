"""The current options of ``usvplan ingest`` and ``usvplan plan``, defined once.

``--current FLOW`` (a two-band raster or a CF NetCDF file), ``--current-mps S --current-toward
DEG`` (uniform), or ``--flow-mps V --flow-toward LAT,LON`` (an ESTIMATE); see docs/current.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from usvplan.cli.options import cell_arg, finite_float, latlon_arg, non_negative_float

if TYPE_CHECKING:  # the chart stage loads only when a current is asked for
    from usvplan.chart.current.spec import CurrentSpec
    from usvplan.types import Grid


def add_current_options(parser: argparse.ArgumentParser, *, replaces: bool) -> None:
    """Add the current options as one group; ``replaces``: they replace the grid's own current."""
    what = ("replaces the grid's own current for this plan" if replaces
            else "kept in the grid (a plan's --current replaces it)")
    group = parser.add_argument_group(
        "current (the water's flow over the ground)",
        f"One source; {what}. Without one, the water is still (or the grid's current).",
    )
    group.add_argument(
        "--current", metavar="FLOW", type=Path, default=None,
        help="a georeferenced raster with two bands, u east and v north in m/s (GeoTIFF or "
        "anything GDAL reads; any CRS and pixel size, averaged onto the cells by area, nodata "
        "on land), or a CF NetCDF file (eastward/northward_sea_water_velocity, or u/v with "
        "units) on a regular lat/lon or x/y grid, as TELEMAC, Delft3D FM, HEC-RAS 2D export",
    )
    group.add_argument(
        "--current-bands", metavar="U,V", type=_bands_arg, default=None,
        help="the u and v bands of the raster (numbers from 1 or band descriptions), or the u "
        "and v variables of the NetCDF file (default: from descriptions / standard names)",
    )
    group.add_argument(
        "--current-time", metavar="T", default=None,
        help="NetCDF time step: an index from 0, or an ISO time for the nearest step "
        "(default: the first)",
    )
    group.add_argument(
        "--current-crs", metavar="EPSG:NNNN", default=None,
        help="CRS of a current file that names none",
    )
    group.add_argument(
        "--current-mps", metavar="S", type=non_negative_float, default=None,
        help="a uniform current of S m/s over all the water (with --current-toward)",
    )
    group.add_argument(
        "--current-toward", metavar="DEG", type=finite_float, default=None,
        help="the bearing the uniform current flows TOWARD, degrees clockwise from north",
    )
    group.add_argument(
        "--flow-mps", metavar="V", type=non_negative_float, default=None,
        help="ESTIMATE a steady river flow when there is no model: mid-channel speed V m/s, "
        "slower near the banks and in wide parts, faster in narrows (continuity with a "
        "parabolic cross-section, Manning's law); an estimate from the chart's shape, not a "
        "measured or modelled current",
    )
    toward = group.add_mutually_exclusive_group()
    toward.add_argument(
        "--flow-toward", metavar="LAT,LON", type=latlon_arg, default=None,
        help="where the estimated flow goes: a point at or past the downstream end of the reach, "
        "degrees WGS84 (the water leaves by the chart edge nearest it)",
    )
    toward.add_argument(
        "--flow-toward-cell", metavar="ROW,COL", type=cell_arg, default=None,
        help="where the estimated flow goes, as a cell (as --flow-toward)",
    )


def current_spec(args: argparse.Namespace) -> CurrentSpec | None:
    """The current the options name, None without any (checked: one source, pairs complete).

    Raises
    ------
    ParameterError
        Two sources, or an option without its partner.
    InputFileError
        When ``--current FLOW`` names no file.
    """
    names = ("current", "current_bands", "current_time", "current_crs", "current_mps",
             "current_toward", "flow_mps", "flow_toward", "flow_toward_cell")
    values = {name: getattr(args, name, None) for name in names}
    if all(v is None for v in values.values()):
        return None
    from usvplan.chart.current.spec import CurrentSpec
    from usvplan.errors import InputFileError

    if values["current"] is not None and not values["current"].is_file():
        raise InputFileError(values["current"], "no such current file")  # before any chart loads
    return CurrentSpec(
        path=values["current"], bands=values["current_bands"], time=values["current_time"],
        crs=values["current_crs"], uniform_mps=values["current_mps"],
        toward_deg=values["current_toward"], flow_mps=values["flow_mps"],
        flow_toward=values["flow_toward"], flow_toward_cell=values["flow_toward_cell"],
    )


def apply_current(grid: Grid, args: argparse.Namespace) -> Grid:
    """``grid`` with the options' current (replacing its own), or ``grid`` without options."""
    spec = current_spec(args)
    if spec is None:
        return grid
    from usvplan.chart.current.load import grid_with_current

    return grid_with_current(grid, spec)


def current_line(grid: Grid) -> str | None:
    """``"current  SOURCE: max X m/s, mean Y m/s over the water"``, None for still water."""
    if grid.current_mps is None:
        return None
    from usvplan.chart.current.field import current_source, current_stats

    stats = current_stats(grid)
    source = current_source(grid)
    if source is None:
        name = "from the grid"
    elif source.kind in ("uniform", "estimate"):
        name = source.name + (" (an ESTIMATE from the chart's shape)"
                              if source.kind == "estimate" else "")
    else:
        name = f"{source.kind} {source.name}"
    assert stats is not None
    return (f"current {name}: max {stats.max_mps:.2f} m/s, mean {stats.mean_mps:.2f} m/s over "
            "the water")


def _bands_arg(text: str) -> tuple[str, str]:
    """Parse ``U,V`` (two band numbers, descriptions or variable names)."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise argparse.ArgumentTypeError(f"--current-bands needs U,V (two names or numbers), "
                                         f"got {text!r}")
    return parts[0], parts[1]
