"""``usvplan ingest/plan --current ...``: the field kept in the grid, replaced for a plan, refused
as one line with exit 2 when it cannot be right.

The chart is the GIS fixtures' river reach (UTM 33N) in 40 m cells: 11 x 30 cells, the channel
along the top rows with an island; the currents are written here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import assert_one_line_error
from gis_fixtures import river_geometry, write_vector
from test_chart_current import utm_tiff

from usvplan.chart.store import load_grid

START, GOAL = "3,1", "3,28"
FAST = ("--ants", "6", "--iterations", "3", "--seed", "1", "--no-log", "--no-simulate",
        "--no-figures", "-q")


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_vector(tmp_path / "river.gpkg", [river_geometry()])
    grid = _still_grid(tmp_path)
    utm_tiff(tmp_path / "uv.tif", grid, lambda x, y: np.full_like(x, 0.3),
             lambda x, y: np.zeros_like(x))
    return tmp_path


def _still_grid(path):
    from usvplan.chart.gis.sources import GisOptions
    from usvplan.chart.ingest import ingest_chart

    return ingest_chart(path / "river.gpkg", cell_m=40, gis=GisOptions()).grid


def _summary(run_dir):
    return json.loads((run_dir / "summary.json").read_text())


def test_ingest_keeps_the_current_and_plan_uses_or_replaces_it(workdir, run_cli):
    ingest = run_cli("ingest", "river.gpkg", "--cell-m", "40", "--current", "uv.tif",
                     "-o", "river.grid.npz")
    assert ingest.code == 0, ingest.err
    assert "current raster uv.tif: max 0.30 m/s, mean 0.30 m/s over the water" in ingest.out
    grid = load_grid(workdir / "river.grid.npz")
    assert grid.current_mps is not None
    water = ~grid.occupancy
    np.testing.assert_allclose(grid.current_mps[water], [[0.3, 0.0]] * int(water.sum()), atol=1e-6)
    assert [s.role for s in grid.sources] == ["chart", "current"]

    kept = run_cli("plan", "river.grid.npz", "--start-cell", START, "--goal-cell", GOAL,
                   "--out", "kept", *FAST)
    assert kept.code == 0, kept.err
    assert "current raster uv.tif" in kept.out
    current = _summary(workdir / "kept")["current"]
    assert current["source"]["kind"] == "raster" and current["source"]["name"] == "uv.tif"
    assert current["max_speed_mps"] == pytest.approx(0.3, abs=1e-4)

    replaced = run_cli("plan", "river.grid.npz", "--start-cell", START, "--goal-cell", GOAL,
                       "--current-mps", "0.2", "--current-toward", "180", "--out", "replaced",
                       *FAST)
    assert replaced.code == 0, replaced.err
    current = _summary(workdir / "replaced")["current"]
    assert current["source"]["kind"] == "uniform"
    assert current["max_speed_mps"] == pytest.approx(0.2, abs=1e-4)
    run_grid = load_grid(workdir / "replaced" / "grid.npz")  # the grid the run planned on
    np.testing.assert_allclose(run_grid.current_mps[water], [[0.0, -0.2]] * int(water.sum()),
                               atol=1e-6)
    assert [s.kind for s in run_grid.sources if s.role == "current"] == ["uniform"]


def test_without_a_current_option_nothing_changes(workdir, run_cli):
    assert run_cli("ingest", "river.gpkg", "--cell-m", "40", "-o", "still.grid.npz").code == 0
    grid = load_grid(workdir / "still.grid.npz")
    assert grid.current_mps is None and [s.role for s in grid.sources] == ["chart"]
    still = run_cli("plan", "still.grid.npz", "--start-cell", START, "--goal-cell", GOAL,
                    "--out", "still", *FAST)
    assert still.code == 0, still.err
    assert "current" not in _summary(workdir / "still") and "current" not in still.out


def _bad_files(workdir):
    import xarray as xr

    grid = _still_grid(workdir)
    utm_tiff(workdir / "west.tif", grid, lambda x, y: np.where(x < 500_600, 0.3, np.nan),
             lambda x, y: np.zeros_like(x))
    utm_tiff(workdir / "fast.tif", grid, lambda x, y: np.full_like(x, 25.0),
             lambda x, y: np.zeros_like(x))
    lon = np.linspace(14.9, 15.1, 40)
    lat = np.linspace(45.0, 45.2, 40)
    xr.Dataset({"u": (("lat", "lon"), np.zeros((40, 40))),
                "v": (("lat", "lon"), np.zeros((40, 40)), {"units": "m/s"})},
               coords={"lat": lat, "lon": lon}).to_netcdf(workdir / "nounits.nc")


@pytest.mark.parametrize("argv, needles", [
    (("ingest", "river.gpkg", "--cell-m", "40", "--current", "missing.tif"),
     ("missing.tif: no such current file",)),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current", "nounits.nc"),
     ("nounits.nc: variable u has no units",)),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current", "west.tif"),
     ("west.tif: the current does not cover the chart's water", "at cell (", " at 45.")),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current", "fast.tif"),
     ("fast.tif: implausible current 25 m/s at cell (", "check the units")),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current-mps", "0.5"),
     ("--current-mps S and --current-toward DEG go together",)),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current-mps", "12", "--current-toward", "0"),
     ("--current-mps 12: a current speed must be in [0, 10] m/s",)),
    (("ingest", "river.gpkg", "--cell-m", "40", "--flow-toward-cell", "3,0"),
     ("--flow-toward needs --flow-mps V",)),
    (("ingest", "river.gpkg", "--cell-m", "40", "--current", "uv.tif", "--flow-mps", "1",
      "--flow-toward-cell", "3,0"), ("give one current",)),
])
def test_bad_current_at_ingest_is_one_line_exit_2_and_writes_nothing(workdir, run_cli, argv,
                                                                     needles):
    _bad_files(workdir)
    result = run_cli(*argv, "-o", "out.grid.npz")
    assert_one_line_error(result, *needles)
    assert not (workdir / "out.grid.npz").exists()


def test_bad_current_at_plan_is_one_line_exit_2(workdir, run_cli, tmp_path):
    assert run_cli("ingest", "river.gpkg", "--cell-m", "40", "-o", "still.grid.npz").code == 0
    text_grid = tmp_path / "tiny.txt"
    text_grid.write_text("....\n....\n....\n")
    cases = [
        (("plan", str(text_grid), "--start-cell", "0,0", "--goal-cell", "2,3", "--current",
          "uv.tif"), ("uv.tif: a current file needs a geo-referenced grid",)),
        (("plan", "still.grid.npz", "--start-cell", START, "--goal-cell", GOAL,
          "--current-mps", "2", "--current-toward", "270"),
         ("the current cannot be stemmed", "against vessel 'leader' making 1.20 m/s",
          " at 45.")),
        (("plan", "still.grid.npz", "--fleet", "triangle", "--start-cell", START, "--goal-cell",
          GOAL, "--flow-mps", "2.5", "--flow-toward-cell", "3,0"),
         ("the current cannot be stemmed", "(the fleet's slowest)")),
    ]
    for argv, needles in cases:
        result = run_cli(*argv, "--out", "bad", *FAST)
        assert_one_line_error(result, *needles)
        assert not (workdir / "bad").exists()
    # downstream the same current is sailed
    ok = run_cli("plan", "still.grid.npz", "--start-cell", GOAL, "--goal-cell", START,
                 "--current-mps", "0.5", "--current-toward", "270", "--out", "down", *FAST)
    assert ok.code == 0, ok.err
