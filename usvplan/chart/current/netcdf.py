"""CF NetCDF currents (xarray): u east and v north on a regular lat/lon or projected x/y grid.

As hydrodynamic models of rivers export them (TELEMAC, Delft3D FM, HEC-RAS 2D, ROMS/NEMO-style
regridded output):

- the variables: ``--current-bands U,V`` (variable names), else the CF standard names
  ``eastward_sea_water_velocity`` / ``northward_sea_water_velocity`` (or ``sea_water_x_velocity``,
  their barotropic/depth-averaged forms), else variables named ``u``/``v`` (``ucx``/``ucy``,
  ``uo``/``vo``, ``velocity_u``...);
- their ``units`` attribute must be a speed (``m s-1``, ``m/s``, ``cm/s``, ...) and is converted
  to m/s; a missing or other unit is refused;
- a time dimension: the first step, or ``--current-time`` (an index from 0, or an ISO time: the
  nearest step); any other dimension besides the two spatial ones must have one step;
- the spatial axes are 1-D, evenly spaced coordinates: latitude/longitude (``degrees_north``,
  ``degrees_east``: EPSG:4326) or projection x/y whose CRS the ``grid_mapping`` variable gives
  (``crs_wkt``, ``spatial_ref``, ``epsg_code`` or Delft3D FM's ``epsg``), else
  ``--current-crs``;
- or UGRID: u and v on the faces of a 2-D mesh (Delft3D FM's ``mesh2d_ucx`` / ``mesh2d_ucy``),
  the mesh's nodes and face-node table read here and the faces averaged onto the cells by
  :mod:`usvplan.chart.current.ugrid`. Values on a mesh's nodes or edges and curvilinear grids
  are refused: export them onto faces or a regular grid first.

Fill values (``_FillValue``, ``missing_value``) are no data; the values are resampled onto the
grid's cells by area in :mod:`usvplan.chart.current.resample`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.current import resample, ugrid, units
from usvplan.chart.current.spec import CurrentSpec
from usvplan.chart.gis.cellframe import checked_crs, crs_name
from usvplan.errors import InputFileError, ParameterError
from usvplan.types import Affine6, Grid

NETCDF_SUFFIXES = (".nc", ".nc4", ".netcdf", ".cdf")
_EAST_NAMES = ("eastward_sea_water_velocity", "sea_water_x_velocity",
               "barotropic_eastward_sea_water_velocity", "barotropic_sea_water_x_velocity",
               "eastward_water_velocity", "depth_averaged_eastward_sea_water_velocity")
_NORTH_NAMES = ("northward_sea_water_velocity", "sea_water_y_velocity",
                "barotropic_northward_sea_water_velocity", "barotropic_sea_water_y_velocity",
                "northward_water_velocity", "depth_averaged_northward_sea_water_velocity")
_U_VARS = ("u", "ucx", "ucxa", "uo", "velocity_u", "u_velocity", "vel_u", "velocityx", "ubar")
_V_VARS = ("v", "ucy", "ucya", "vo", "velocity_v", "v_velocity", "vel_v", "velocityy", "vbar")
_LAT = ("lat", "latitude", "y_lat", "nav_lat")
_LON = ("lon", "longitude", "x_lon", "nav_lon")


def is_netcdf(path: Path) -> bool:
    """Whether ``path`` is a NetCDF file (by suffix, or the NetCDF/HDF5 signature)."""
    if path.suffix.lower() in NETCDF_SUFFIXES:
        return True
    try:
        with path.open("rb") as handle:
            head = handle.read(8)
    except OSError:
        return False
    return head.startswith((b"CDF\x01", b"CDF\x02", b"CDF\x05", b"\x89HDF\r\n\x1a\n"))


def read_netcdf(path: Path, spec: CurrentSpec, grid: Grid) -> NDArray[np.float64]:
    """The file's current on ``grid``'s cells, ``(rows, cols, 2)`` m/s, NaN without data.

    Raises
    ------
    InputFileError
        Unreadable, no u/v variables, units not a speed, time step out of range, other
        dimensions, irregular or unstructured grid, no CRS.
    """
    try:
        import xarray as xr
    except ImportError:
        raise ParameterError("NetCDF currents need xarray and netCDF4: pip install xarray "
                             "netCDF4") from None
    try:
        ds = xr.open_dataset(path, decode_times=True)
    except Exception as exc:  # noqa: BLE001 - each backend raises its own kinds
        raise InputFileError(path, f"not a NetCDF file xarray can read ({type(exc).__name__}: "
                                   f"{exc})") from None
    with ds:
        u_var, v_var = _variables(path, ds, spec.bands)
        if u_var.attrs.get("mesh") is not None and "location" in u_var.attrs:
            return _read_mesh(path, ds, u_var, v_var, spec, grid)
        u_one, v_one = (_one_step(path, var, spec.time) for var in (u_var, v_var))
        if u_one.dims != v_one.dims:
            raise InputFileError(path, f"{u_var.name} and {v_var.name} lie on different grids")
        planes = [np.asarray(var.values, dtype=np.float64) * _scale(path, var)
                  for var in (u_one, v_one)]
        y_dim, x_dim = (str(d) for d in u_one.dims)
        xs = _axis(path, ds, x_dim)
        ys = _axis(path, ds, y_dim)
        crs = _crs(path, ds, u_var, x_dim, y_dim, spec.crs)
    uv = np.stack(planes)
    if crs == "EPSG:4326" and float(xs.min()) >= 180.0:  # longitudes 0..360 east
        xs = xs - 360.0
    if xs[1] < xs[0]:
        xs, uv = xs[::-1], uv[:, :, ::-1]
    if ys[1] > ys[0]:
        ys, uv = ys[::-1], uv[:, ::-1, :]
    dx, dy = float(xs[1] - xs[0]), float(ys[0] - ys[1])
    transform: Affine6 = (float(xs[0]) - dx / 2, dx, 0.0, float(ys[0]) + dy / 2, 0.0, -dy)
    return resample.to_cells(uv, transform, crs, grid, what=str(path))


def _variables(path: Path, ds: Any, chosen: tuple[str, str] | None) -> tuple[Any, Any]:
    """The u and v variables."""
    names = [str(n) for n in ds.data_vars]
    if chosen is not None:
        found = []
        for name in chosen:
            if name not in ds.variables:
                raise InputFileError(path, f"--current-bands: no variable {name!r} (variables: "
                                           f"{', '.join(names)})")
            found.append(ds[name])
        return found[0], found[1]
    by_standard = {str(ds[n].attrs.get("standard_name", "")).lower(): n for n in names}
    for east, north in zip(_EAST_NAMES, _NORTH_NAMES, strict=True):
        if east in by_standard and north in by_standard:
            return ds[by_standard[east]], ds[by_standard[north]]
    lower = {n.lower(): n for n in names}
    for u, v in zip(_U_VARS, _V_VARS, strict=True):
        if u in lower and v in lower:
            return ds[lower[u]], ds[lower[v]]
    raise InputFileError(
        path, f"no current variables: none has the standard name eastward_sea_water_velocity / "
        f"northward_sea_water_velocity, none is named u / v (variables: {', '.join(names)}); "
        "give --current-bands U,V",
    )


def _scale(path: Path, var: Any) -> float:
    """m/s per value of ``var`` from its ``units``."""
    unit = var.attrs.get("units")
    if unit is None or not str(unit).strip():
        raise InputFileError(path, f"variable {var.name} has no units; give them as m s-1 "
                                   "(or cm/s)")
    scale = units.mps_per_unit(str(unit))
    if scale is None:
        raise InputFileError(path, f"variable {var.name} is in {unit!r}, not a speed; give u and "
                                   f"v in {units.KNOWN}")
    return scale


def _read_mesh(path: Path, ds: Any, u_var: Any, v_var: Any, spec: CurrentSpec,
               grid: Grid) -> NDArray[np.float64]:  # fmt: skip
    """The current on the faces of a UGRID mesh (Delft3D FM map files), on the grid's cells."""
    for var in (u_var, v_var):
        if var.attrs.get("location") != "face" or var.attrs.get("mesh") != u_var.attrs["mesh"]:
            raise InputFileError(path, f"variable {var.name} lies on the mesh's "
                                       f"{var.attrs.get('location')}s; give u and v on its "
                                       "faces (e.g. Delft3D FM's mesh2d_ucx, mesh2d_ucy)")
    name = str(u_var.attrs["mesh"])
    if name not in ds.variables:
        raise InputFileError(path, f"variable {u_var.name} names mesh {name!r}, which the file "
                                   "does not hold")
    topology = ds[name]
    node_names = str(topology.attrs.get("node_coordinates", "")).split()
    connectivity = topology.attrs.get("face_node_connectivity") or next(
        (str(n) for n in ds.variables if ds[n].attrs.get("cf_role") == "face_node_connectivity"
         and ds[n].attrs.get("mesh") == name), None)  # fmt: skip
    if len(node_names) != 2 or connectivity is None or connectivity not in ds.variables or any(
            n not in ds.variables for n in node_names):
        raise InputFileError(path, f"mesh {name!r} has no node coordinates and face-node "
                                   "connectivity (UGRID 2-D mesh topology)")
    planes = []
    for var in (u_var, v_var):
        one = _at_time(path, var, spec.time)
        for dim in one.dims[:-1]:
            if one.sizes[dim] != 1:
                raise InputFileError(path, f"variable {var.name} has {one.sizes[dim]} steps "
                                           f"along {dim!r}; give one layer (depth-averaged)")
            one = one.isel({dim: 0})
        planes.append(np.asarray(one.values, dtype=np.float64) * _scale(path, var))
    conn = ds[connectivity]
    face_dim = str(u_var.dims[-1])
    table = np.asarray(conn.transpose(face_dim, ...).values, dtype=np.float64)
    start = int(conn.attrs.get("start_index", 0))
    faces = np.where(np.isfinite(table) & (table >= start), table - start, -1).astype(np.int64)
    x_name, y_name = node_names
    node_xy = np.stack([np.asarray(ds[x_name].values, dtype=np.float64),
                        np.asarray(ds[y_name].values, dtype=np.float64)], axis=1)  # fmt: skip
    crs = _crs(path, ds, u_var, x_name, y_name, spec.crs)
    return ugrid.faces_to_cells(np.stack(planes), node_xy, faces, crs, grid, what=str(path))


def _at_time(path: Path, var: Any, time: str | None) -> Any:
    """``var`` at the chosen time step (the first without one), if it has a time dimension."""
    time_dim = next((d for d in var.dims if _is_time(var, d)), None)
    if time_dim is not None:
        return var.isel({time_dim: _time_index(path, var[time_dim], time)})
    if time is not None:
        raise InputFileError(path, f"--current-time {time}: variable {var.name} has no time "
                                   "dimension")
    return var


def _one_step(path: Path, var: Any, time: str | None) -> Any:
    """``var`` at one time step, reduced to its two spatial dimensions."""
    var = _at_time(path, var, time)
    if var.ndim < 2:
        raise InputFileError(path, f"variable {var.name} lies on {tuple(var.dims)}: an "
                                   "unstructured mesh or a series; export the current on a "
                                   "regular grid")
    for dim in var.dims[:-2]:
        if var.sizes[dim] != 1:
            raise InputFileError(path, f"variable {var.name} has {var.sizes[dim]} steps along "
                                       f"{dim!r}; give one layer (a depth-averaged current)")
        var = var.isel({dim: 0})
    return var


def _is_time(var: Any, dim: str) -> bool:
    if dim.lower() in ("time", "t", "times", "time_counter"):
        return True
    if dim in var.coords:
        coord = var.coords[dim]
        return bool(coord.attrs.get("axis") == "T" or np.issubdtype(coord.dtype, np.datetime64))
    return False


def _time_index(path: Path, coord: Any, time: str | None) -> int:
    """The index of ``--current-time`` along a time coordinate (0 without it)."""
    count = int(coord.size)
    if time is None:
        return 0
    text = time.strip()
    if text.lstrip("-").isdigit():
        index = int(text)
        if -count <= index < count:
            return index % count
        raise InputFileError(path, f"--current-time {text}: the file has {count} time step(s) "
                                   f"(0 to {count - 1})")
    values = np.asarray(coord.values)
    if not np.issubdtype(values.dtype, np.datetime64):
        raise InputFileError(path, f"--current-time {text}: the time axis is not in dates; "
                                   "give a step index")
    try:
        wanted = np.datetime64(text.rstrip("Z"))
    except ValueError:
        raise InputFileError(path, f"--current-time {text}: not an index or an ISO time "
                                   "(2024-05-01T12:00)") from None
    gaps = np.abs(values - wanted)
    index = int(np.argmin(gaps))
    first, last = values.min(), values.max()
    if wanted < first or wanted > last:
        raise InputFileError(path, f"--current-time {text}: outside the file's times "
                                   f"{str(first)[:19]} to {str(last)[:19]}")
    return index


def _axis(path: Path, ds: Any, dim: str) -> NDArray[np.float64]:
    """Evenly spaced 1-D coordinates of a spatial dimension."""
    if dim not in ds.coords and dim not in ds.variables:
        curvilinear = [str(n) for n in ds.variables if ds[n].ndim == 2 and str(
            ds[n].attrs.get("standard_name", n)).lower() in ("latitude", "longitude", *_LAT, *_LON)]
        if curvilinear:
            raise InputFileError(path, f"the current is on a curvilinear grid (2-D "
                                       f"{', '.join(curvilinear)}); regrid it onto a regular "
                                       "lat/lon or x/y grid first")
        raise InputFileError(path, f"dimension {dim!r} has no coordinate variable; the current "
                                   "needs x/y or lat/lon coordinates")
    values = np.asarray(ds[dim].values, dtype=np.float64)
    if values.ndim != 1 or values.size < 2:
        raise InputFileError(path, f"coordinate {dim!r} needs at least 2 points along one axis")
    steps = np.diff(values)
    if not (np.all(steps > 0) or np.all(steps < 0)) or (
        np.ptp(steps) > 1e-3 * float(np.max(np.abs(steps)))
    ):
        raise InputFileError(path, f"coordinate {dim!r} is not evenly spaced; regrid the current "
                                   "onto a regular grid first")
    return values


def _crs(path: Path, ds: Any, var: Any, x_dim: str, y_dim: str, option: str | None) -> str:
    """The CRS of the spatial axes."""
    if _geographic(ds[x_dim], _LON, "degrees_east", "longitude") and _geographic(
        ds[y_dim], _LAT, "degrees_north", "latitude"
    ):
        return "EPSG:4326"
    mapping = var.attrs.get("grid_mapping") or var.encoding.get("grid_mapping")
    if mapping is not None and str(mapping) in ds.variables:
        attrs = ds[str(mapping)].attrs
        for key in ("crs_wkt", "spatial_ref", "proj4", "proj4text", "epsg_code", "EPSG_code",
                    "epsg"):
            text = str(attrs.get(key) or "").strip()
            if key.lower().startswith("epsg"):  # Delft3D FM writes epsg = 0 when it has none
                text = text.upper().removeprefix("EPSG:")
                text = f"EPSG:{text}" if text.isdigit() and int(text) > 0 else ""
            if text:
                return crs_name(checked_crs(text, f"{path}: grid_mapping {mapping}"))
    if option is not None:
        return crs_name(checked_crs(option, "--current-crs"))
    raise InputFileError(path, f"the x/y axes ({x_dim}, {y_dim}) name no CRS (no grid_mapping "
                               "with crs_wkt); give --current-crs EPSG:NNNN")


def _geographic(coord: Any, names: tuple[str, ...], unit: str, standard: str) -> bool:
    """Whether a coordinate is latitude/longitude (by units, standard name or name)."""
    attrs = coord.attrs
    return (
        str(attrs.get("units", "")).lower() in (unit, unit.replace("degrees", "degree"))
        or str(attrs.get("standard_name", "")).lower() == standard
        or str(coord.name).lower() in names
    )
