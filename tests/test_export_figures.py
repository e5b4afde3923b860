"""Run figures: written atomically as valid PNGs of sane size, nothing left on failure."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from log_fakes import make_grid, make_history, make_plan, make_simulation
from matplotlib.backends.backend_agg import FigureCanvasAgg

from usvplan.errors import OutputError
from usvplan.export import figures
from usvplan.types import SimulationResult, VesselTrace


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR" and data[-8:-4] == b"IEND"
    return struct.unpack(">II", data[16:24])


def test_route_figure_with_and_without_simulation(tmp_path: Path) -> None:
    grid = make_grid()
    plan = make_plan(grid)
    out = figures.route_figure(tmp_path / "route.png", grid, plan, sim=make_simulation(plan))
    assert out == tmp_path / "route.png"
    w, h = png_size(out)
    assert 800 <= w <= 3000 and 400 <= h <= 2000
    assert w > h  # the chart is 300 m x 200 m and drawn at true scale
    plain = figures.route_figure(tmp_path / "route_plain.png", grid, plan)
    assert png_size(plain)[0] > 800
    assert plain.read_bytes() != out.read_bytes()  # snapshots come from the simulation
    assert sorted(p.name for p in tmp_path.iterdir()) == ["route.png", "route_plain.png"]


@pytest.mark.parametrize(("rows", "cols"), [(16, 70), (40, 26), (20, 30)])
def test_route_figure_draws_the_chart_at_true_scale(rows: int, cols: int) -> None:
    grid = make_grid(rows=rows, cols=cols, cell_m=7.5)
    from log_fakes import make_track, straight_cells

    plan = make_plan(make_grid())
    plan = type(plan)(
        plan.formation,
        (make_track("leader", "leader", straight_cells(5, 1, 20), grid),),
        plan.metrics,
        plan.convergence,
        {},
        1,
    )
    fig = figures.route_canvas(grid, plan)
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_xlim() == (0.0, cols * 7.5) and ax.get_ylim() == (0.0, rows * 7.5)
    box = ax.get_window_extent()
    # Equal metres per pixel along x and y: the drawn box has the chart's proportions.
    assert box.width / box.height == pytest.approx(cols / rows, rel=0.02)
    assert box.width >= 300 and box.height >= 150


def test_route_figure_is_reproducible(tmp_path: Path) -> None:
    grid = make_grid()
    plan = make_plan(grid)
    a = figures.route_figure(tmp_path / "a.png", grid, plan).read_bytes()
    b = figures.route_figure(tmp_path / "b.png", grid, plan).read_bytes()
    assert a == b


def test_convergence_figure(tmp_path: Path) -> None:
    out = figures.convergence_figure(tmp_path / "convergence.png", make_history(), title="run")
    w, h = png_size(out)
    assert 700 <= w <= 2000 and 400 <= h <= 1500


def test_convergence_figure_of_a_run_stopped_before_its_first_iteration(tmp_path: Path) -> None:
    png_size(figures.convergence_figure(tmp_path / "c.png", [], title="run"))


def test_formation_figure(tmp_path: Path) -> None:
    grid = make_grid()
    out = figures.formation_figure(tmp_path / "formation.png", make_simulation(make_plan(grid)))
    w, h = png_size(out)
    assert 700 <= w <= 2000 and 400 <= h <= 1500


def test_formation_figure_of_a_single_vessel(tmp_path: Path) -> None:
    t = np.linspace(0.0, 10.0, 11)
    trace = VesselTrace("solo", t, np.zeros((11, 2)), np.zeros(11), np.ones(11))
    sim = SimulationResult((trace,), t, np.zeros(11), np.full(11, np.nan), None, 3.0, ())
    png_size(figures.formation_figure(tmp_path / "formation.png", sim))


def test_failed_render_leaves_nothing_and_keeps_the_old_file(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "route.png"
    target.write_bytes(b"old")

    def broken(*_args, **_kwargs):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(FigureCanvasAgg, "draw", broken)
    grid = make_grid()
    with pytest.raises(RuntimeError, match="renderer failed"):
        figures.route_figure(target, grid, make_plan(grid))
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["route.png"]


def test_unwritable_folder_is_an_output_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError, match="cannot write"):
        figures.convergence_figure(blocker / "c.png", make_history(), title="run")


def test_no_pyplot_global_state() -> None:
    code = (
        "import sys; import usvplan.export.figures as f; print('matplotlib.pyplot' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
