"""Currents as input (usvplan.chart.current): rasters and NetCDF onto the cells, uniform, estimate.

Every file is written here with the libraries usvplan reads it with (rasterio, xarray): a reach
in UTM 33N whose cells are 40 m, with banks north and south, and currents in other CRSs and pixel
sizes laid over it.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import rasterio
import xarray as xr
from affine import Affine
from pyproj import CRS as ProjCRS
from pyproj import Transformer

from usvplan.chart.current.estimate import _depth_proxy, estimate_field
from usvplan.chart.current.field import current_stats, with_current
from usvplan.chart.current.load import current_field
from usvplan.chart.current.spec import CurrentSpec
from usvplan.chart.current.stem import check_stemmable, unstemmable_section
from usvplan.chart.grid import coordination_cells
from usvplan.errors import InputFileError, ParameterError, PlanningError
from usvplan.plan.current import ground_speed_mps
from usvplan.types import Cell, GeoRef, Grid

CRS = "EPSG:32633"
X0, Y0 = 500_000.0, 5_000_000.0
CELL_M = 40.0


def reach_grid(rows: int = 12, cols: int = 30, *, bank: int = 2, cell_m: float = CELL_M,
               georef: bool = True) -> Grid:
    """A straight reach flowing east-west: ``bank`` rows of land north and south."""
    occ = np.zeros((rows, cols), dtype=bool)
    occ[:bank, :] = True
    occ[rows - bank:, :] = True
    ref = GeoRef(CRS, (X0, cell_m, 0.0, Y0 + rows * cell_m, 0.0, -cell_m)) if georef else None
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), cell_m, None, 0.05, 0.0,
                ref, "reach", "0" * 64)


def cell_centres(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """UTM x, y of every cell centre, (rows, cols) each."""
    cols, rows = np.meshgrid(np.arange(grid.cols) + 0.5, np.arange(grid.rows) + 0.5)
    return X0 + cols * grid.cell_size_m, Y0 + grid.rows * grid.cell_size_m - rows * grid.cell_size_m


def write_uv_tiff(path: Path, u: np.ndarray, v: np.ndarray, transform: Affine, crs: str | None,
                  *, descriptions=("u", "v"), nodata: float | None = -9999.0,
                  unit: str | None = None, extra_band: bool = False) -> Path:
    """A two-band (or three-band) GeoTIFF of u and v, NaN written as nodata."""
    bands = [u, v] + ([np.zeros_like(u)] if extra_band else [])
    profile = {"driver": "GTiff", "height": u.shape[0], "width": u.shape[1],
               "count": len(bands), "dtype": "float32", "transform": transform}
    if crs is not None:
        profile["crs"] = crs
    if nodata is not None:
        profile["nodata"] = nodata
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(path, "w", **profile) as dst:
            for i, band in enumerate(bands, start=1):
                dst.write(np.where(np.isnan(band), nodata if nodata is not None else np.nan,
                                   band).astype(np.float32), i)
                if descriptions is not None and i <= len(descriptions):
                    dst.set_band_description(i, descriptions[i - 1])
                if unit is not None:
                    dst.set_band_unit(i, unit)
    return path


def utm_tiff(path: Path, grid: Grid, fu, fv, *, pixel_m: float = 7.0, shift_m: float = 3.0,
             **kw) -> Path:
    """A UTM raster of ``fu(x, y)``, ``fv(x, y)`` at pixel centres, covering the grid and more."""
    width_m, height_m = grid.cols * grid.cell_size_m, grid.rows * grid.cell_size_m
    nx, ny = int(width_m / pixel_m) + 4, int(height_m / pixel_m) + 4
    x_left, y_top = X0 - shift_m - pixel_m, Y0 + height_m + shift_m + pixel_m
    xs = x_left + (np.arange(nx) + 0.5) * pixel_m
    ys = y_top - (np.arange(ny) + 0.5) * pixel_m
    xx, yy = np.meshgrid(xs, ys)
    return write_uv_tiff(path, fu(xx, yy), fv(xx, yy),
                         Affine(pixel_m, 0, x_left, 0, -pixel_m, y_top), CRS, **kw)


def water(grid: Grid) -> np.ndarray:
    return ~grid.occupancy


# --- rasters ----------------------------------------------------------------------------------


def test_uniform_raster_in_degrees_stays_uniform_on_utm_cells(tmp_path):
    grid = reach_grid()
    to_wgs = Transformer.from_crs(CRS, "EPSG:4326", always_xy=True)
    west, south, east, north = to_wgs.transform_bounds(
        X0 - 200, Y0 - 200, X0 + grid.cols * CELL_M + 200, Y0 + grid.rows * CELL_M + 200)
    step = 0.00013  # about 10 m north-south, 14 m east-west at 45 N: not the cells' size
    nx, ny = int((east - west) / step) + 1, int((north - south) / step) + 1
    path = write_uv_tiff(tmp_path / "uv.tif", np.full((ny, nx), 0.7), np.full((ny, nx), -0.3),
                         Affine(step, 0, west, 0, -step, north), "EPSG:4326")
    field = current_field(grid, CurrentSpec(path=path))
    uv = field.uv_mps
    assert uv.shape == (grid.rows, grid.cols, 2) and uv.dtype == np.float32
    np.testing.assert_allclose(uv[water(grid)], [[0.7, -0.3]] * int(water(grid).sum()), atol=1e-6)
    assert not uv[grid.occupancy].any()  # zero on land
    assert field.source.role == "current" and field.source.kind == "raster"
    assert field.source.name == "uv.tif" and len(field.source.sha256) == 64


def test_gradient_averages_by_area_over_misaligned_smaller_pixels(tmp_path):
    grid = reach_grid()
    path = utm_tiff(tmp_path / "uv.tif", grid, lambda x, y: 1e-3 * (x - X0),
                    lambda x, y: -2e-3 * (y - Y0), pixel_m=7.0, shift_m=3.0)
    uv = current_field(grid, CurrentSpec(path=path)).uv_mps
    cx, cy = cell_centres(grid)
    w = water(grid)
    # the area mean of a linear field over a cell is its value at the centre
    np.testing.assert_allclose(uv[..., 0][w], 1e-3 * (cx - X0)[w], atol=3e-4)
    np.testing.assert_allclose(uv[..., 1][w], -2e-3 * (cy - Y0)[w], atol=3e-4)


def test_a_step_inside_a_cell_averages_to_its_area_share(tmp_path):
    grid = reach_grid()
    edge = X0 + 5 * CELL_M + 10.0  # a quarter into column 5
    path = utm_tiff(tmp_path / "uv.tif", grid, lambda x, y: (x >= edge).astype(float),
                    lambda x, y: np.zeros_like(x), pixel_m=5.0, shift_m=0.0)
    uv = current_field(grid, CurrentSpec(path=path)).uv_mps
    row = grid.rows // 2
    np.testing.assert_allclose(uv[row, :5, 0], 0.0, atol=1e-6)
    assert uv[row, 5, 0] == pytest.approx(0.75, abs=1e-6)
    np.testing.assert_allclose(uv[row, 6:, 0], 1.0, atol=1e-6)


def test_web_mercator_raster_is_reprojected(tmp_path):
    grid = reach_grid()
    to_merc = Transformer.from_crs(CRS, "EPSG:3857", always_xy=True)
    west, south, east, north = to_merc.transform_bounds(
        X0 - 300, Y0 - 300, X0 + grid.cols * CELL_M + 300, Y0 + grid.rows * CELL_M + 300)
    pixel = 9.0
    nx, ny = int((east - west) / pixel) + 1, int((north - south) / pixel) + 1
    xs = west + (np.arange(nx) + 0.5) * pixel
    ys = north - (np.arange(ny) + 0.5) * pixel
    xx, yy = np.meshgrid(xs, ys)
    path = write_uv_tiff(tmp_path / "uv.tif", 0.2 + 5e-4 * (xx - west), np.full_like(xx, 0.1),
                         Affine(pixel, 0, west, 0, -pixel, north), "EPSG:3857")
    uv = current_field(grid, CurrentSpec(path=path)).uv_mps
    cx, cy = cell_centres(grid)
    mx, _ = to_merc.transform(cx, cy)
    w = water(grid)
    np.testing.assert_allclose(uv[..., 0][w], (0.2 + 5e-4 * (mx - west))[w], rtol=0.01)
    np.testing.assert_allclose(uv[..., 1][w], 0.1, atol=1e-6)


def test_nodata_on_land_is_fine_on_water_is_refused(tmp_path):
    grid = reach_grid()
    w_top = Y0 + (grid.rows - 2) * CELL_M  # the north bank's edge

    def u(x, y):
        return np.where(y > w_top + 5, np.nan, 0.5)  # nodata over the north bank only

    ok = utm_tiff(tmp_path / "ok.tif", grid, u, lambda x, y: np.zeros_like(x))
    field = current_field(grid, CurrentSpec(path=ok))
    assert field.uv_mps[water(grid)][:, 0] == pytest.approx(0.5)

    def hole(x, y):
        return np.where((abs(x - (X0 + 420)) < 50) & (abs(y - (Y0 + 260)) < 50), np.nan, 0.5)

    bad = utm_tiff(tmp_path / "bad.tif", grid, hole, lambda x, y: np.zeros_like(x))
    message = (r"bad\.tif: the current does not cover the chart's water: no data \(or NaN\) "
               r"at cell \(5, 10\) at 45\.\d+,15\.\d+, 1 of 240 water cells without data")
    with pytest.raises(InputFileError, match=message):
        current_field(grid, CurrentSpec(path=bad))


def test_bands_by_description_option_and_units(tmp_path):
    grid = reach_grid()
    ones, zeros = (lambda x, y: np.full_like(x, 30.0)), (lambda x, y: np.zeros_like(x))
    # three bands described "depth", "north", "east": found by their descriptions
    path = utm_tiff(tmp_path / "uv.tif", grid, zeros, ones, descriptions=("northward", "eastward"),
                    extra_band=True, unit="cm/s")
    uv = current_field(grid, CurrentSpec(path=path)).uv_mps
    assert uv[water(grid)][:, 0] == pytest.approx(0.3) and uv[water(grid)][:, 1] == pytest.approx(0)
    chosen = current_field(grid, CurrentSpec(path=path, bands=("1", "eastward"))).uv_mps
    assert chosen[water(grid)][:, 0] == pytest.approx(0.0)
    assert chosen[water(grid)][:, 1] == pytest.approx(0.3)
    plain = utm_tiff(tmp_path / "plain.tif", grid, ones, zeros, descriptions=None, extra_band=True)
    with pytest.raises(InputFileError, match="3 bands .* give --current-bands U,V"):
        current_field(grid, CurrentSpec(path=plain))
    metres = utm_tiff(tmp_path / "m.tif", grid, ones, zeros, unit="metre")
    with pytest.raises(InputFileError, match="band 1 is in 'metre', not a speed"):
        current_field(grid, CurrentSpec(path=metres))
    fast = utm_tiff(tmp_path / "fast.tif", grid, ones, zeros)  # 30 "m/s": cm/s without a unit
    with pytest.raises(InputFileError, match=r"fast\.tif: implausible current 30 m/s at cell "):
        current_field(grid, CurrentSpec(path=fast))


def test_a_file_current_needs_a_georeferenced_grid(tmp_path):
    grid = reach_grid()
    path = utm_tiff(tmp_path / "uv.tif", grid, lambda x, y: np.zeros_like(x),
                    lambda x, y: np.zeros_like(x))
    with pytest.raises(ParameterError, match="needs a geo-referenced grid"):
        current_field(reach_grid(georef=False), CurrentSpec(path=path))


# --- NetCDF -----------------------------------------------------------------------------------


def latlon_dataset(grid: Grid, u_steps, v_steps, *, units="m s-1", standard=True) -> xr.Dataset:
    """A regular lat/lon dataset over the grid with one (u, v) pair a time step."""
    to_wgs = Transformer.from_crs(CRS, "EPSG:4326", always_xy=True)
    west, south, east, north = to_wgs.transform_bounds(
        X0 - 200, Y0 - 200, X0 + grid.cols * CELL_M + 200, Y0 + grid.rows * CELL_M + 200)
    lat = np.arange(south, north, 0.0002)[::-1]  # north first, as many models write it
    lon = np.arange(west, east, 0.0003)
    times = np.array(["2024-05-01T00:00", "2024-05-01T01:00", "2024-05-01T02:00"],
                     dtype="datetime64[ns]")[: len(u_steps)]
    shape = (len(times), lat.size, lon.size)
    u = np.stack([np.full(shape[1:], s) for s in u_steps])
    v = np.stack([np.full(shape[1:], s) for s in v_steps])
    u_attrs = {"units": units}
    v_attrs = {"units": units}
    if standard:
        u_attrs["standard_name"] = "eastward_sea_water_velocity"
        v_attrs["standard_name"] = "northward_sea_water_velocity"
    names = ("uo_surface", "vo_surface") if standard else ("u", "v")
    return xr.Dataset(
        {names[0]: (("time", "lat", "lon"), u, u_attrs),
         names[1]: (("time", "lat", "lon"), v, v_attrs)},
        coords={"time": times,
                "lat": ("lat", lat, {"units": "degrees_north", "standard_name": "latitude"}),
                "lon": ("lon", lon, {"units": "degrees_east", "standard_name": "longitude"})},
    )


def test_netcdf_standard_names_first_step_and_a_chosen_time(tmp_path):
    grid = reach_grid()
    path = tmp_path / "model.nc"
    latlon_dataset(grid, [0.4, 0.8, 1.2], [-0.1, -0.2, -0.3]).to_netcdf(path)
    w = water(grid)
    first = current_field(grid, CurrentSpec(path=path))
    assert first.source.kind == "netcdf" and first.source.name == "model.nc"
    np.testing.assert_allclose(first.uv_mps[w], [[0.4, -0.1]] * int(w.sum()), atol=1e-6)
    third = current_field(grid, CurrentSpec(path=path, time="2")).uv_mps
    np.testing.assert_allclose(third[w], [[1.2, -0.3]] * int(w.sum()), atol=1e-6)
    near = current_field(grid, CurrentSpec(path=path, time="2024-05-01T00:50")).uv_mps
    np.testing.assert_allclose(near[w], [[0.8, -0.2]] * int(w.sum()), atol=1e-6)
    with pytest.raises(InputFileError, match="--current-time 5: the file has 3 time step"):
        current_field(grid, CurrentSpec(path=path, time="5"))
    with pytest.raises(InputFileError, match="outside the file's times"):
        current_field(grid, CurrentSpec(path=path, time="2023-01-01"))


def test_netcdf_u_v_in_cm_per_s_on_projected_x_y(tmp_path):
    grid = reach_grid()
    xs = X0 - 100 + 12.5 * np.arange(120)  # 12.5 m model cells, south-up rows
    ys = Y0 - 100 + 12.5 * np.arange(60)
    xx, yy = np.meshgrid(xs, ys)
    ds = xr.Dataset(
        {"u": (("y", "x"), 0.1 * (xx - X0), {"units": "cm/s", "grid_mapping": "crs"}),
         "v": (("y", "x"), np.full_like(xx, 25.0), {"units": "cm s-1", "grid_mapping": "crs"}),
         "crs": ((), 0, {"crs_wkt": ProjCRS.from_user_input(CRS).to_wkt()})},
        coords={"x": ("x", xs, {"standard_name": "projection_x_coordinate", "units": "m"}),
                "y": ("y", ys, {"standard_name": "projection_y_coordinate", "units": "m"})},
    )
    path = tmp_path / "telemac.nc"
    ds.to_netcdf(path)
    uv = current_field(grid, CurrentSpec(path=path)).uv_mps
    cx, _ = cell_centres(grid)
    w = water(grid)
    np.testing.assert_allclose(uv[..., 0][w], (0.001 * (cx - X0))[w], atol=5e-4)
    np.testing.assert_allclose(uv[..., 1][w], 0.25, atol=1e-6)


def test_netcdf_units_missing_or_wrong_and_no_variables(tmp_path):
    grid = reach_grid()
    no_units = tmp_path / "nounits.nc"
    ds = latlon_dataset(grid, [0.4], [0.1], standard=False)
    del ds["u"].attrs["units"]
    ds.to_netcdf(no_units)
    with pytest.raises(InputFileError, match=r"nounits\.nc: variable u has no units"):
        current_field(grid, CurrentSpec(path=no_units))
    metres = tmp_path / "metres.nc"
    latlon_dataset(grid, [0.4], [0.1], units="m", standard=False).to_netcdf(metres)
    with pytest.raises(InputFileError, match="variable u is in 'm', not a speed"):
        current_field(grid, CurrentSpec(path=metres))
    other = tmp_path / "other.nc"
    latlon_dataset(grid, [0.4], [0.1], standard=False).rename({"u": "a", "v": "b"}).to_netcdf(other)
    with pytest.raises(InputFileError, match=r"no current variables.*variables: a, b"):
        current_field(grid, CurrentSpec(path=other))
    chosen = current_field(grid, CurrentSpec(path=other, bands=("a", "b"))).uv_mps
    assert chosen[water(grid)][:, 0] == pytest.approx(0.4)


def test_netcdf_curvilinear_or_unstructured_grids_are_refused(tmp_path):
    grid = reach_grid()
    lat2, lon2 = np.meshgrid(np.linspace(45.0, 45.2, 20), np.linspace(14.9, 15.1, 30),
                             indexing="ij")
    curvilinear = tmp_path / "roms.nc"
    xr.Dataset({"u": (("eta", "xi"), np.zeros((20, 30)), {"units": "m s-1"}),
                "v": (("eta", "xi"), np.zeros((20, 30)), {"units": "m s-1"})},
               coords={"lat": (("eta", "xi"), lat2), "lon": (("eta", "xi"), lon2)}
               ).to_netcdf(curvilinear)
    with pytest.raises(InputFileError, match=r"roms\.nc: the current is on a curvilinear grid "
                                             r"\(2-D lat, lon\); regrid it"):
        current_field(grid, CurrentSpec(path=curvilinear))
    mesh = tmp_path / "fm_map.nc"
    xr.Dataset({"mesh2d_ucx": (("time", "mesh2d_nFaces"), np.zeros((2, 50)), {"units": "m s-1"}),
                "mesh2d_ucy": (("time", "mesh2d_nFaces"), np.zeros((2, 50)), {"units": "m s-1"})}
               ).to_netcdf(mesh)
    with pytest.raises(InputFileError, match="unstructured mesh or a series; export the current "
                                             "on a regular grid"):
        current_field(grid, CurrentSpec(path=mesh, bands=("mesh2d_ucx", "mesh2d_ucy")))


# --- uniform and the estimate -----------------------------------------------------------------


def test_uniform_current_bearing_and_land():
    grid = reach_grid(georef=False)
    field = current_field(grid, CurrentSpec(uniform_mps=0.5, toward_deg=180.0))
    w = water(grid)
    np.testing.assert_allclose(field.uv_mps[w], [[0.0, -0.5]] * int(w.sum()), atol=1e-7)
    assert not field.uv_mps[grid.occupancy].any()
    assert field.source.kind == "uniform" and "0.5 m/s toward 180" in field.source.name
    east = current_field(grid, CurrentSpec(uniform_mps=0.5, toward_deg=90.0)).uv_mps
    assert east[w][:, 0] == pytest.approx(0.5) and east[w][:, 1] == pytest.approx(0, abs=1e-7)
    stats = current_stats(with_current(grid, field))
    assert stats is not None and stats.max_mps == pytest.approx(0.5)


def widening_reach() -> Grid:
    """40 x 100 cells of 10 m: a 20-cell channel widening to 32 cells in columns 40..64."""
    occ = np.ones((40, 100), dtype=bool)
    occ[10:30, :] = False
    occ[4:36, 40:65] = False
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), 10.0, None, 0.05, 0.0,
                None, "widening", "0" * 64)


def test_estimate_runs_v_mid_channel_slower_at_banks_and_in_the_wide_part():
    grid = widening_reach()
    uv = estimate_field(grid, 1.2, Cell(20, 99))  # toward the east edge
    speed = np.hypot(uv[..., 0], uv[..., 1])
    narrow_mid = speed[19:21, 5:35].mean()
    assert narrow_mid == pytest.approx(1.2, rel=0.1)
    assert speed[19:21, 48:57].mean() < 0.8 * narrow_mid  # wider: slower
    assert speed[10, 5:35].max() < 0.5 * narrow_mid  # the cell at the bank
    assert (uv[10:30, 2:38, 0] > 0).all()  # flows east, toward the given cell
    assert not uv[grid.occupancy].any()
    # mass is conserved: the discharge (speed times the estimate's depth) is the same through
    # every cross-section
    depth = _depth_proxy(grid, ~grid.occupancy)
    discharge = (uv[..., 0] * depth).sum(axis=0)
    np.testing.assert_allclose(discharge[1:-1], discharge[50], rtol=0.01)


def test_estimate_from_the_cli_spec_is_checked_and_named():
    grid = widening_reach()
    field = current_field(grid, CurrentSpec(flow_mps=0.8, flow_toward_cell=Cell(20, 0)))
    assert field.source.kind == "estimate"
    assert (field.uv_mps[15:25, 5:35, 0] < 0).all()  # toward the west edge now
    with pytest.raises(ParameterError, match="--flow-toward LAT,LON needs a geo-referenced grid"):
        from usvplan.types import LatLon

        current_field(grid, CurrentSpec(flow_mps=0.8, flow_toward=LatLon(45.0, 15.0)))


@pytest.mark.parametrize("kwargs, message", [
    ({}, "give one current"),
    ({"uniform_mps": 0.5}, "--current-mps S and --current-toward DEG go together"),
    ({"uniform_mps": 11.0, "toward_deg": 0.0}, r"--current-mps 11: a current speed must be"),
    ({"flow_mps": 1.0}, "--flow-mps V needs --flow-toward"),
    ({"uniform_mps": 0.5, "toward_deg": 0.0, "flow_mps": 1.0}, "give one current"),
    ({"uniform_mps": 0.5, "toward_deg": 0.0, "time": "1"}, "need --current FLOW"),
])
def test_spec_refuses_bad_combinations(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        CurrentSpec(**kwargs)


# --- a section no vessel can stem -------------------------------------------------------------


def test_a_current_faster_than_the_vessel_across_the_channel_is_found():
    grid = reach_grid(georef=True)
    west = with_current(grid, current_field(grid, CurrentSpec(uniform_mps=1.5,
                                                                    toward_deg=270.0)))
    start, goal = Cell(6, 1), Cell(6, 28)
    section = unstemmable_section(west, west.current_mps, start, goal, 1.2, ground_speed_mps)
    assert section is not None
    assert section.min_speed_mps == pytest.approx(1.5)
    assert section.cells_rc[:, 1].max() <= 2 and len(section.cells_rc) >= 4  # beside the start
    message = (r"cannot be stemmed: .* 1\.50-1\.50 m/s against a vessel making 1\.20 m/s .* "
               r"at cell \(\d, [0-2]\) at ")
    with pytest.raises(PlanningError, match=message):
        check_stemmable(west, start, goal, 1.2, ground_speed_mps)
    # downstream, or a faster vessel: nothing to refuse
    assert unstemmable_section(west, west.current_mps, goal, start, 1.2, ground_speed_mps) is None
    assert unstemmable_section(west, west.current_mps, start, goal, 1.6, ground_speed_mps) is None


def test_slow_water_along_the_banks_lets_a_vessel_creep_upstream():
    grid = widening_reach()
    field = current_field(grid, CurrentSpec(flow_mps=1.5, flow_toward_cell=Cell(20, 0)))
    flowing = with_current(grid, field)
    speed = np.hypot(field.uv_mps[..., 0], field.uv_mps[..., 1])
    assert speed[19:21, 5:35].min() > 1.2 > speed[10, 5:35].max()
    # from the bank (in mid-channel it would be swept downstream before reaching the bank)
    assert unstemmable_section(flowing, flowing.current_mps, Cell(10, 3), Cell(10, 96), 1.2,
                               ground_speed_mps) is None
    assert unstemmable_section(flowing, flowing.current_mps, Cell(20, 3), Cell(10, 96), 1.2,
                               ground_speed_mps) is not None


# --- route.png --------------------------------------------------------------------------------


def test_route_figure_draws_the_current_under_the_tracks():
    from log_fakes import make_grid, make_plan
    from matplotlib.quiver import Quiver

    from usvplan.export.figures.run_figures import route_canvas

    grid = make_grid()
    plan = make_plan(grid)
    still = route_canvas(grid, plan)
    assert not [c for c in still.axes[0].collections if isinstance(c, Quiver)]
    flowing = with_current(grid, current_field(grid, CurrentSpec(uniform_mps=0.5,
                                                                 toward_deg=90.0)))
    fig = route_canvas(flowing, plan)
    arrows = [c for c in fig.axes[0].collections if isinstance(c, Quiver)]
    assert len(arrows) == 1
    quiver = arrows[0]
    assert quiver.U.size >= 20 and np.allclose(quiver.U, 0.5) and np.allclose(quiver.V, 0.0)
    assert quiver.get_zorder() < min(line.get_zorder() for line in fig.axes[0].lines)
    cols = (quiver.X / grid.cell_size_m).astype(int)
    rows = (grid.rows - quiver.Y / grid.cell_size_m).astype(int)
    assert not grid.occupancy[rows, cols].any()  # arrows on water only
    labels = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert "current (fastest 0.50 m/s)" in labels


def test_estimate_toward_a_position_on_a_georeferenced_grid():
    from usvplan.frames import GeoFrame
    from usvplan.types import LatLon

    grid = reach_grid(bank=3)
    lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon([-2.0], [6.0])  # past the west edge
    field = current_field(grid, CurrentSpec(flow_mps=0.9,
                                            flow_toward=LatLon(float(lat[0]), float(lon[0]))))
    mid = field.uv_mps[6, 3:27]
    assert (mid[:, 0] < 0).all() and np.hypot(mid[:, 0], mid[:, 1]).mean() == pytest.approx(0.9,
                                                                                             rel=0.1)
    assert "toward cell 6,-2" in field.source.name
