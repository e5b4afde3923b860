"""Currents on an unstructured model mesh (UGRID: Delft3D FM map files) onto a grid's cells.

``tests/data/dflowfm_simplebox_hex7_map.nc`` is real model output: D-Flow FM 1.1's
``simplebox_hex7_map.nc`` (a 1.6 x 1.8 km box of 810 hexagonal and triangular faces in
EPSG:28992, written by Deltares' D-Flow FM in 2017), from MDAL's test data
(github.com/lutraconsulting/MDAL, ``tests/data/ugrid/D-Flow1.1/``, MIT licence), cut down here
to the mesh, its CRS and the depth-averaged velocity at the first and last of its 13 steps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib.path import Path as Polygon

from usvplan.chart.current.load import current_field
from usvplan.chart.current.spec import CurrentSpec
from usvplan.chart.grid import coordination_cells
from usvplan.chart.store import save_grid
from usvplan.errors import InputFileError
from usvplan.types import Cell, GeoRef, Grid

MAP = Path(__file__).parent / "data" / "dflowfm_simplebox_hex7_map.nc"
CELL_M = 20.0
X0, Y_TOP = 100.0, 1700.0  # the grid's top-left corner in EPSG:28992, inside the mesh


def rd_grid(rows: int = 80, cols: int = 70, *, x0: float = X0) -> Grid:
    """Open water in Dutch RD New cells of 20 m, its top-left corner at (x0, Y_TOP)."""
    occ = np.zeros((rows, cols), dtype=bool)
    ref = GeoRef("EPSG:28992", (x0, CELL_M, 0.0, Y_TOP, 0.0, -CELL_M))
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), CELL_M, None, 0.05, 0.0,
                ref, "box", "0" * 64, default_start=Cell(rows // 2, 2),
                default_goal=Cell(rows // 2, cols - 3))


def faces_of(path: Path) -> tuple[list[Polygon], np.ndarray]:
    """Each face as a polygon, and u, v of the last step per face."""
    ds = xr.open_dataset(path)
    x, y = ds.mesh2d_node_x.values, ds.mesh2d_node_y.values
    table = ds.mesh2d_face_nodes.values
    polygons = [Polygon(np.stack([x[n], y[n]], axis=1))
                for n in (row[np.isfinite(row)].astype(int) - 1 for row in table)]
    uv = np.stack([ds.mesh2d_ucx.values[-1], ds.mesh2d_ucy.values[-1]], axis=1)
    return polygons, uv


def test_a_delft3d_fm_map_file_reads_each_cell_as_the_faces_it_covers():
    grid = rd_grid()
    field = current_field(grid, CurrentSpec(path=MAP, time="1"))
    assert field.source.kind == "netcdf"
    uv = field.uv_mps
    assert np.isfinite(uv).all() and float(np.hypot(uv[..., 0], uv[..., 1]).max()) > 0.5
    # a cell whose corners and centre lie in one face has that face's velocity
    polygons, face_uv = faces_of(MAP)
    checked = 0
    for r in range(0, grid.rows, 3):
        for c in range(0, grid.cols, 3):
            x, y = X0 + c * CELL_M, Y_TOP - r * CELL_M
            pts = np.array([[x, y], [x + CELL_M, y], [x, y - CELL_M], [x + CELL_M, y - CELL_M],
                            [x + CELL_M / 2, y - CELL_M / 2]])
            inside = [k for k, p in enumerate(polygons) if p.contains_points(pts).all()]
            if inside:
                np.testing.assert_allclose(uv[r, c], face_uv[inside[0]], rtol=0, atol=1e-6)
                checked += 1
    assert checked > 20
    first = current_field(grid, CurrentSpec(path=MAP)).uv_mps  # step 0: the model at rest
    assert np.abs(first).max() < 1e-6


def _two_faces(path: Path, *, location: str = "face", epsg: int = 28992) -> Path:
    """Two unit squares of 100 m side by side (x 100-300, y 1600-1700), u 1.0 and 0.2 m/s."""
    nodes_x = np.array([100.0, 200.0, 300.0, 100.0, 200.0, 300.0])
    nodes_y = np.array([1600.0, 1600.0, 1600.0, 1700.0, 1700.0, 1700.0])
    faces = np.array([[1, 2, 5, 4], [2, 3, 6, 5]], dtype=np.int32)
    where = "nFaces" if location == "face" else "nNodes"
    n = 2 if location == "face" else 6
    attrs = {"mesh": "mesh2d", "location": location, "units": "m s-1",
             "grid_mapping": "projected_coordinate_system"}
    u = np.array([1.0, 0.2]) if location == "face" else np.ones(n)
    ds = xr.Dataset(
        {"mesh2d": ((), 0, {"cf_role": "mesh_topology", "topology_dimension": 2,
                            "node_coordinates": "mesh2d_node_x mesh2d_node_y",
                            "face_node_connectivity": "mesh2d_face_nodes"}),
         "projected_coordinate_system": ((), 0, {"epsg": epsg}),
         "mesh2d_node_x": (("nNodes",), nodes_x), "mesh2d_node_y": (("nNodes",), nodes_y),
         "mesh2d_face_nodes": (("nFaces", "nMax"), faces,
                               {"cf_role": "face_node_connectivity", "start_index": 1}),
         "mesh2d_ucx": (("time", where), u[None, :], {**attrs, "standard_name":
                                                      "sea_water_x_velocity"}),
         "mesh2d_ucy": (("time", where), np.zeros((1, n)), {**attrs, "standard_name":
                                                           "sea_water_y_velocity"})},
    )
    ds.to_netcdf(path)
    return path


def test_a_cell_across_two_faces_is_their_area_average(tmp_path):
    path = _two_faces(tmp_path / "two.nc")
    grid = rd_grid(5, 9, x0=110.0)  # columns 110-290 m: cell 4 spans 190-210, half in each face
    u = current_field(grid, CurrentSpec(path=path)).uv_mps[..., 0]
    np.testing.assert_allclose(u[:, :4], 1.0)
    np.testing.assert_allclose(u[:, 4], 0.6)
    np.testing.assert_allclose(u[:, 5:], 0.2)


def test_mesh_files_the_reader_cannot_take_are_refused_by_name(tmp_path):
    grid = rd_grid(5, 9, x0=110.0)
    nodes = _two_faces(tmp_path / "nodes.nc", location="node")
    with pytest.raises(InputFileError, match=r"nodes\.nc: variable mesh2d_ucx lies on the "
                                             r"mesh's nodes; give u and v on its faces"):
        current_field(grid, CurrentSpec(path=nodes))
    no_crs = _two_faces(tmp_path / "nocrs.nc", epsg=0)  # D-Flow FM's "no CRS"
    with pytest.raises(InputFileError, match="name no CRS"):
        current_field(grid, CurrentSpec(path=no_crs))
    given = current_field(grid, CurrentSpec(path=no_crs, crs="EPSG:28992")).uv_mps
    assert given[0, 0, 0] == pytest.approx(1.0)
    beyond = rd_grid(5, 12, x0=110.0)  # its last columns lie past the mesh: no data on water
    with pytest.raises(InputFileError, match=r"no data \(or NaN\) at cell"):
        current_field(beyond, CurrentSpec(path=_two_faces(tmp_path / "small.nc")))


def test_plan_takes_a_model_mesh_current(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    save_grid(rd_grid(), tmp_path / "box.grid.npz")
    done = run_cli("plan", "box.grid.npz", "--current", str(MAP), "--current-time", "1",
                   "--ants", "6", "--iterations", "3", "--seed", "1", "--no-log",
                   "--no-simulate", "--no-figures", "-q", "--out", "run")
    assert done.code == 0, done.err
    import json

    current = json.loads((tmp_path / "run" / "summary.json").read_text())["current"]
    assert current["source"]["kind"] == "netcdf"
    assert current["source"]["name"] == MAP.name
    assert 0.5 < current["max_speed_mps"] < 2.0
