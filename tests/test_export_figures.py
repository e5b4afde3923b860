"""Run figures: written atomically as valid PNGs of sane size, nothing left on failure."""

from __future__ import annotations

import dataclasses
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from log_fakes import make_grid, make_history, make_plan, make_simulation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from usvplan.errors import OutputError
from usvplan.export.figures import run_figures as figures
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
        "import sys; import usvplan.export.figures.run_figures as f; "
        "print('matplotlib.pyplot' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def drawn_box_in(fig: Figure):
    """Draw ``fig`` and return the box (inches) of everything drawn on it."""
    fig.canvas.draw()
    return fig.get_tightbbox(fig.canvas.get_renderer())


def assert_inside(fig: Figure) -> None:
    """Every label, title and legend of ``fig`` lies on its canvas: none is cut off."""
    box = drawn_box_in(fig)
    w, h = fig.get_size_inches()
    assert box.x0 >= -1e-6 and box.y0 >= -1e-6, box
    assert box.x1 <= w + 1e-6 and box.y1 <= h + 1e-6, (box, w, h)


def fleet_plan(grid, names: list[str]):
    from log_fakes import make_track, straight_cells

    plan = make_plan(make_grid())
    tracks = tuple(
        make_track(name, "leader" if k == 0 else "follower", straight_cells(2 + k, 1, 20), grid)
        for k, name in enumerate(names)
    )
    return type(plan)(plan.formation, tracks, plan.metrics, plan.convergence, {}, 1)


@pytest.mark.parametrize(("rows", "cols"), [(16, 70), (20, 30), (40, 26)])
def test_the_legend_lists_every_vessel_and_nothing_overlaps_or_is_cut(rows: int, cols: int) -> None:
    grid = make_grid(rows=rows, cols=cols, cell_m=7.5)
    names = ["leader"] + [f"follower{k}" for k in range(1, 13)]  # a long legend: 21 rows
    fig = figures.route_canvas(grid, fleet_plan(grid, names))
    assert_inside(fig)
    renderer = fig.canvas.get_renderer()
    legend = fig.axes[1].get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels[3 : 3 + len(names)] == ["leader"] + [f"{n} (follower)" for n in names[1:]]
    assert labels[-2:] == ["start", "goal"]
    chart, zoom = fig.axes[0], fig.axes[2]
    legend_box = legend.get_window_extent(renderer)
    zoom_box = zoom.get_tightbbox(renderer)  # the close-up with its title
    assert legend_box.y0 > zoom_box.y1  # the close-up sits below the legend
    chart_right = chart.get_tightbbox(renderer).x1  # with its last x tick label
    assert legend_box.x0 > chart_right and zoom_box.x0 > chart_right  # both beside the chart
    assert zoom.get_window_extent().width >= 1.5 * fig.dpi - 1  # the close-up stays readable


@pytest.mark.parametrize(
    ("rows", "cols", "size"),  # the sizes the constrained, cropped layout gave (within 1-2 %)
    [(30, 30, (1511, 1109)), (16, 70, (1511, 851)), (40, 26, (1275, 1274))],
)
def test_route_figure_keeps_its_size_in_pixels(tmp_path: Path, rows, cols, size) -> None:
    grid = make_grid(rows=rows, cols=cols, cell_m=7.5)
    out = figures.route_figure(tmp_path / "route.png", grid, fleet_plan(grid, ["a", "b", "c"]))
    w, h = png_size(out)
    assert w == pytest.approx(size[0], rel=0.03) and h == pytest.approx(size[1], rel=0.03)


def test_the_chart_title_and_labels_fit_a_large_chart() -> None:
    grid = make_grid(rows=20, cols=30, cell_m=750.0)  # 15 km: y tick labels of five digits
    fig = figures.route_canvas(grid, fleet_plan(grid, ["leader", "follower"]))
    assert_inside(fig)
    chart = fig.axes[0]
    labels = [t for t in chart.get_yticklabels() if t.get_text()]
    assert max(len(t.get_text()) for t in labels) == 5
    left = min(t.get_window_extent().x0 for t in labels)
    assert left > chart.yaxis.label.get_window_extent().x1  # the axis label beside, not over
    right = max(t.get_window_extent().x1 for t in chart.get_xticklabels() if t.get_text())
    assert right < fig.axes[2].get_window_extent().x0  # "22500" clear of the close-up


def test_tick_label_width_is_the_drawn_width() -> None:
    from usvplan.export.figures import layout as figure_layout
    fig, renderer = figure_layout.agg_figure((4.0, 3.0), 150)
    ax = fig.add_axes((0.3, 0.2, 0.6, 0.7))
    ax.set_ylim(0.0, 12345.0)
    ax.tick_params(labelsize=8)
    predicted = figure_layout.tick_label_width_in(ax.yaxis, renderer, 8.0)
    fig.canvas.draw()
    drawn = max(t.get_window_extent().width for t in ax.get_yticklabels() if t.get_text())
    assert predicted == pytest.approx(drawn / 150, rel=0.02)


def big_history(n: int, scale: float):
    """``n`` iterations of :func:`make_history`'s, indices times ``scale``."""
    return tuple(
        dataclasses.replace(
            r,
            iteration=r.iteration + k * 5,
            best_index=None if r.best_index is None else r.best_index * scale,
            mean_index=None if r.mean_index is None else r.mean_index * scale,
        )
        for k in range(n // 5)
        for r in make_history()
    )


@pytest.mark.parametrize("scale", [0.01, 1.0, 5000.0])
def test_convergence_figure_size_bars_and_labels(tmp_path: Path, scale: float) -> None:
    history = big_history(60, scale)
    out = figures.convergence_figure(tmp_path / "c.png", history, title="triangle fleet")
    assert png_size(out) == (1050, 690)  # 7 x 4.6 in at 150 dpi
    fig = figures.convergence_canvas(history, title="triangle fleet")
    assert_inside(fig)
    rate = fig.axes[1]
    (bars,) = rate.collections
    assert len(bars.get_paths()) == len(history)  # one bar an iteration
    tops = [p.vertices[:, 1].max() for p in bars.get_paths()]
    assert tops == pytest.approx([r.arrival_rate for r in history])


def test_formation_figure_labels_fit(tmp_path: Path) -> None:
    grid = make_grid()
    sim = make_simulation(make_plan(grid))
    out = figures.formation_figure(tmp_path / "formation.png", sim)
    assert png_size(out) == (1050, 690)
    assert_inside(figures.formation_canvas(sim))


def test_a_chart_of_millions_of_cells_is_drawn_at_two_cells_a_pixel_over_its_whole_extent():
    # the chart's axes are about 1000 px wide: 4800 columns are drawn every second cell
    grid = make_grid(rows=1000, cols=4800, cell_m=2.0)
    fig = figures.route_canvas(grid, make_plan(grid))  # three vessels: with a close-up
    ax = fig.axes[0]
    step = figures._chart_step(grid, ax)
    assert step == 2
    image = ax.get_images()[0]
    assert image.get_array().shape[:2] == (500, 2400)
    assert image.get_extent() == [0.0, 4800 * 2.0, 0.0, 1000 * 2.0]
    assert figures._chart_step(make_grid(), ax) == 1  # the usual charts: drawn whole
    close_ups = [a.get_images()[0] for a in fig.axes[1:] if a.get_images()]
    assert close_ups and all(im.get_array().shape[0] * im.get_array().shape[1] < 10_000
                             for im in close_ups)  # only the close-up's part of the chart
