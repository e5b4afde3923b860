"""The entry: a :class:`~usvplan.chart.current.spec.CurrentSpec` and a grid to a current field."""

from __future__ import annotations

import hashlib

import numpy as np

from usvplan.chart.current.check import checked_field
from usvplan.chart.current.field import ROLE, CurrentField, with_current
from usvplan.chart.current.spec import CurrentSpec
from usvplan.errors import InputFileError, ParameterError
from usvplan.types import Cell, ChartSource, Grid


def current_field(grid: Grid, spec: CurrentSpec) -> CurrentField:
    """The current ``spec`` names, on ``grid``'s cells, checked.

    Raises
    ------
    InputFileError
        A file that cannot be read as a current, or whose current does not cover the chart's
        water, has NaN on water, or runs over 10 m/s (the message names the file and the cell).
    ParameterError
        Options out of range or needing a geo-reference the grid lacks.
    """
    if spec.path is not None:
        return _from_file(grid, spec)
    if spec.uniform_mps is not None and spec.toward_deg is not None:
        from usvplan.chart.current.uniform import uniform_field

        text = f"uniform {spec.uniform_mps:g} m/s toward {spec.toward_deg:g} deg"
        uv = uniform_field(grid, spec.uniform_mps, spec.toward_deg)
        return CurrentField(checked_field(uv, grid, "--current-mps"), _option_source("uniform",
                                                                                     text))
    from usvplan.chart.current.estimate import estimate_field

    assert spec.flow_mps is not None
    toward = _toward_cell(grid, spec)
    text = f"estimate {spec.flow_mps:g} m/s toward cell {toward.row},{toward.col}"
    uv = estimate_field(grid, spec.flow_mps, toward)
    return CurrentField(checked_field(uv, grid, "--flow-mps estimate"),
                        _option_source("estimate", text))


def grid_with_current(grid: Grid, spec: CurrentSpec | None) -> Grid:
    """``grid`` with the current of ``spec`` (replacing its own); ``grid`` itself without one."""
    if spec is None:
        return grid
    return with_current(grid, current_field(grid, spec))


def _from_file(grid: Grid, spec: CurrentSpec) -> CurrentField:
    """A raster or NetCDF file's current."""
    from usvplan.chart.current.netcdf import is_netcdf

    path = spec.path
    assert path is not None
    if not path.is_file():
        raise InputFileError(path, "no such current file")
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise InputFileError(path, f"cannot read the current file ({exc.strerror})") from None
    if is_netcdf(path):
        from usvplan.chart.current.netcdf import read_netcdf

        uv, kind = read_netcdf(path, spec, grid), "netcdf"
    else:
        from usvplan.chart.current.raster import read_raster

        uv, kind = read_raster(path, spec, grid), "raster"
    return CurrentField(checked_field(uv, grid, str(path)),
                        ChartSource(ROLE, kind, path.name, digest))


def _toward_cell(grid: Grid, spec: CurrentSpec) -> Cell:
    """The cell ``--flow-toward`` names."""
    if spec.flow_toward_cell is not None:
        return spec.flow_toward_cell
    pos = spec.flow_toward
    assert pos is not None
    if grid.georef is None:
        raise ParameterError(f"--flow-toward LAT,LON needs a geo-referenced grid; "
                             f"{grid.source_name} has none: give --flow-toward-cell ROW,COL")
    from usvplan.frames import GeoFrame

    col_f, row_f = GeoFrame.for_grid(grid).latlon_to_grid_f([pos.lat_deg], [pos.lon_deg])
    if not (np.isfinite(col_f[0]) and np.isfinite(row_f[0])):
        raise ParameterError(f"--flow-toward {pos.lat_deg},{pos.lon_deg}: not on this chart")
    return Cell(int(np.floor(row_f[0])), int(np.floor(col_f[0])))


def _option_source(kind: str, text: str) -> ChartSource:
    """The source entry of a current given by options (its text and that text's hash)."""
    return ChartSource(ROLE, kind, text, hashlib.sha256(text.encode()).hexdigest())
