"""The .grid.npz file contract: round trip, meta per DESIGN.md, version refusal by name."""

import io
import json

import numpy as np
import pytest

from usvplan.chart.store import FORMAT_VERSION, grid_meta, load_grid, save_grid
from usvplan.errors import GridFormatError
from usvplan.types import Cell, GeoRef, Grid


def _grid():
    occ = np.zeros((6, 8), bool)
    occ[2, 3:6] = True
    land = occ.astype(np.float32) * 0.5
    th = np.zeros_like(occ)
    th[1, 3] = True
    georef = GeoRef("EPSG:3857", (12_700_000.0, 30.0, 0.0, 3_570_000.0, 0.0, -30.0))
    return Grid(occ, land, th, 30.0, 3.0, 0.05, 5.0, georef, "chart.png", "ab" * 32,
                Cell(0, 0), Cell(5, 7))


def test_round_trip(tmp_path):
    grid = _grid()
    path = save_grid(grid, tmp_path / "x.grid.npz")
    back = load_grid(path)
    for name in ("occupancy", "land_fraction", "coordination"):
        assert np.array_equal(getattr(back, name), getattr(grid, name))
    assert back.georef == grid.georef
    assert (back.default_start, back.default_goal) == (Cell(0, 0), Cell(5, 7))
    assert (back.cell_size_m, back.cell_px, back.clearance_m) == (30.0, 3.0, 5.0)


def test_meta_has_the_design_fields(tmp_path):
    save_grid(_grid(), tmp_path / "x.grid.npz")
    with np.load(tmp_path / "x.grid.npz") as npz:
        meta = json.loads(str(npz["meta"][()]))
        assert npz["land_fraction"].dtype == np.float32
    for key in ("format_version", "source_name", "source_sha256", "rows", "cols", "cell_px",
                "cell_size_m", "expansion_rate", "clearance_m", "crs", "transform",
                "default_start", "default_goal"):
        assert key in meta
    assert meta["format_version"] == FORMAT_VERSION
    assert meta["transform"] == [12_700_000.0, 30.0, 0.0, 3_570_000.0, 0.0, -30.0]
    assert meta == grid_meta(_grid())


def _rewrite_meta(path, **changes):
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["meta"][()]))
    meta.update(changes)
    arrays["meta"] = np.array(json.dumps(meta))
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())


def test_incompatible_version_is_refused_by_name(tmp_path):
    path = save_grid(_grid(), tmp_path / "x.grid.npz")
    _rewrite_meta(path, format_version=FORMAT_VERSION + 1)
    with pytest.raises(GridFormatError, match=f"version {FORMAT_VERSION + 1}"):
        load_grid(path)


def test_not_a_grid_file(tmp_path):
    bad = tmp_path / "bad.grid.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(GridFormatError, match="bad.grid.npz"):
        load_grid(bad)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(GridFormatError, match="missing"):
        load_grid(other)
    with pytest.raises(GridFormatError, match="no such grid file"):
        load_grid(tmp_path / "missing.grid.npz")


def test_inconsistent_meta_is_refused(tmp_path):
    path = save_grid(_grid(), tmp_path / "x.grid.npz")
    _rewrite_meta(path, rows=99)
    with pytest.raises(GridFormatError, match="inconsistent"):
        load_grid(path)


def test_save_is_atomic_and_leaves_no_temp_files(tmp_path):
    save_grid(_grid(), tmp_path / "x.grid.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.grid.npz"]
