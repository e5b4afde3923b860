"""Run figures as PNG: the route on the chart, the convergence history, the formation keeping.

The run's matplotlib code, with :mod:`usvplan.export.figures.layout`, which
places the axes by hand (no layout engine, so each figure is drawn once).
Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no
pyplot, so no global figure state), rendered to PNG bytes and written
atomically. Geometry is in the chart's plane frame: metres, x east, y north,
origin the grid's bottom-left corner (:mod:`usvplan.frames`).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.image import imsave
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from mpl_toolkits.axes_grid1.anchored_artists import (  # type: ignore[import-untyped]
    AnchoredSizeBar,
)
from numpy.typing import NDArray

from usvplan.export.figures import layout as figure_layout
from usvplan.export.figures.layout import RouteBoxes
from usvplan.export.palette import COORDINATION_RGB, LAND_RGB, WATER_RGB, vessel_rgb
from usvplan.fileio import write_bytes_atomic
from usvplan.frames import cells_to_xy_m
from usvplan.types import FleetPlan, Grid, IterationRecord, SimulationResult

DPI = 150
#: zlib level of the PNGs: 1 encodes several times faster than Pillow's default 6.
PNG_LEVEL = 1
SNAPSHOTS = 10  # formation snapshots drawn along the route (paper Figs. 10-13)
#: Water too shallow for the fleet's draft (cells a depth survey blocks): a grey-blue.
SHALLOW_RGB = (0.62, 0.74, 0.80)
#: The current's arrows under the tracks: a muted dark teal, and about this many a side.
CURRENT_RGB = (0.16, 0.36, 0.42)
CURRENT_ARROWS = 28


def route_figure(
    path: str | Path, grid: Grid, plan: FleetPlan, *, sim: SimulationResult | None = None
) -> Path:
    """Draw every vessel's route on the chart at true scale and write it as PNG.

    Shows water, obstacles and the coordination cells T^h; each vessel's raw
    cell path (cell centres, dotted) and smoothed track (solid); the formation
    every few ticks as markers of all vessels at one tick joined by a thin
    polygon (as the paper's Figs. 10-13), taken from the simulation when given,
    else from the planned cells; the leader's start and goal; a scale bar; and the
    grid's current, when it has one, as arrows under the tracks.

    Parameters
    ----------
    path : str or Path
        The PNG to write (e.g. ``missions/RUN/route.png``).
    grid : Grid
        The planning grid.
    plan : FleetPlan
        The planned fleet, leader first.
    sim : SimulationResult, optional
        The kinematic check; its positions place the formation snapshots.

    Returns
    -------
    Path
        ``path``.
    """
    return _save(route_canvas(grid, plan, sim=sim), path)


def route_canvas(grid: Grid, plan: FleetPlan, *, sim: SimulationResult | None = None) -> Figure:
    """The figure :func:`route_figure` writes; its first axes is the chart in plane metres."""
    snapshots = _snapshots(grid, plan, sim)
    fig, ax, boxes = _route_frame(grid, _legend_handles(grid, plan, snapshots, sim))
    chart = _chart_rgb(grid)
    _draw_fleet(ax, grid, chart, plan, [p for _, p in snapshots], marker_size=3.5,
                step=_chart_step(grid, ax))  # fmt: skip
    if grid.current_mps is not None:  # under the tracks (zorder); not in the close-up
        _draw_current(ax, grid)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    title = f"{grid.source_name}: {plan.formation.name} formation, {len(plan.tracks)} vessel(s)"
    ax.set_title(title + _depth_note(grid), fontsize=10, y=1.0)
    _scale_bar(ax, grid.cols * grid.cell_size_m, grid.rows * grid.cell_size_m)
    if snapshots:
        zoom = fig.add_axes(boxes.zoom.rect(boxes.fig_w_in, boxes.fig_h_in))
        _zoom(zoom, ax, grid, chart, plan, snapshots)
    return fig


def _chart_step(grid: Grid, ax: Axes) -> int:
    """Cells a drawn chart pixel may stand for: 1 unless the chart has over 2 cells a pixel.

    A chart of millions of cells is drawn at every ``step``-th cell, at least two a
    pixel of its axes still (matplotlib resamples the whole image at every draw: a
    12 M-cell chart took a second); charts up to twice the axes' pixels are drawn whole.
    """
    width_px, height_px = float(ax.bbox.width), float(ax.bbox.height)
    return max(1, min(int(grid.cols / (2.0 * width_px)), int(grid.rows / (2.0 * height_px))))


def _route_frame(grid: Grid, handles: list[Line2D | Patch]) -> tuple[Figure, Axes, RouteBoxes]:
    """The route figure at its final size, its chart axes and legend placed, nothing drawn yet.

    Laid out once (:func:`usvplan.export.figures.layout.route_boxes`): the chart at
    true scale, 6.65 in wide (a tall chart up to 10.5 in high with its labels),
    the legend beside it and the close-up below the legend. The figure is sized
    before the artists are added (resizing invalidates every artist's transform)
    and from an estimated legend first: the renderer of that size then measures
    the legend (mathtext included) once for the draw too.
    """
    width_m = grid.cols * grid.cell_size_m
    height_m = grid.rows * grid.cell_size_m
    aspect = height_m / width_m
    cell_w = 7.0 if aspect <= 1.2 else max(3.0, 8.5 / aspect)  # the chart's column, labels in
    fig_h = max(5.6, min(10.5, (cell_w - 0.7) * aspect + 1.0))
    chart_w = cell_w - 0.35
    chart_h = min(chart_w * aspect, fig_h - 0.7)
    chart_w = chart_h / aspect
    fig, renderer = figure_layout.agg_figure((chart_w + 3.5, fig_h), DPI)
    ax = fig.add_axes(figure_layout.Box(0.0, 0.0, chart_w, chart_h).rect(chart_w + 3.5, fig_h))
    ax.set_xlim(0.0, width_m)
    ax.set_ylim(0.0, height_m)
    ax.tick_params(labelsize=8)
    place = partial(
        figure_layout.route_boxes,
        chart_w,
        chart_h,
        ytick_w_in=figure_layout.tick_label_width_in(ax.yaxis, renderer, 8.0),
        xtick_w_in=figure_layout.tick_label_width_in(ax.xaxis, renderer, 8.0),
        title_lines=1 + _depth_note(grid).count("\n"),
        min_h_in=fig_h,
    )
    boxes = place(legend_h_in=figure_layout.LEGEND_ROW_IN * len(handles))
    fig.set_size_inches(boxes.fig_w_in, boxes.fig_h_in)
    legend_ax = fig.add_axes(boxes.legend.rect(boxes.fig_w_in, boxes.fig_h_in))
    legend_ax.axis("off")
    legend = legend_ax.legend(
        handles=handles, loc="upper left", fontsize=8, frameon=False, borderaxespad=0.0
    )
    measured = place(legend_h_in=figure_layout.legend_height_in(legend, fig))
    if measured.fig_h_in != boxes.fig_h_in:  # a long legend: a taller figure
        fig.set_size_inches(measured.fig_w_in, measured.fig_h_in)
    boxes = measured
    boxes.chart.place(ax, boxes.fig_w_in, boxes.fig_h_in)
    boxes.legend.place(legend_ax, boxes.fig_w_in, boxes.fig_h_in)
    return fig, ax, boxes


def _draw_fleet(
    ax: Axes,
    grid: Grid,
    chart: NDArray[np.uint8],
    plan: FleetPlan,
    snapshots: list[NDArray[np.float64]],
    *,
    marker_size: float,
    step: int = 1,
    cells: tuple[int, int, int, int] | None = None,
) -> None:
    """Chart, raw and smoothed tracks, formation snapshots, start and goal on ``ax``.

    ``step`` > 1 draws every ``step``-th cell of the chart each way, each standing
    for a block of ``step`` x ``step`` cells (:func:`_chart_step`); ``cells``, rows
    ``r0:r1`` and columns ``c0:c1``, draws only that part of the chart.
    """
    r0, r1, c0, c1 = (0, grid.rows, 0, grid.cols) if cells is None else cells
    s = grid.cell_size_m
    top_m = grid.rows * s - r0 * s
    block_m = step * s
    ax.imshow(
        chart[r0:r1:step, c0:c1:step],
        extent=(c0 * s, c0 * s + -(-(c1 - c0) // step) * block_m,
                top_m - -(-(r1 - r0) // step) * block_m, top_m),
        origin="upper",
        interpolation="nearest",
        zorder=0,
    )
    for i, track in enumerate(plan.tracks):
        rgb = vessel_rgb(i)
        raw = cells_to_xy_m(track.cells.cells_rc, grid.rows, grid.cell_size_m)
        ax.plot(raw[:, 0], raw[:, 1], color=rgb, lw=0.8, ls=":", alpha=0.9, zorder=2)
        xy = track.track_xy_m
        ax.plot(xy[:, 0], xy[:, 1], color=rgb, lw=1.8, zorder=3)
    if snapshots:  # one line of NaN-separated polygons, one marker line a vessel
        gap = np.full((1, 2), np.nan)
        rings = np.vstack([np.vstack([p, p[:1], gap]) for p in snapshots])
        ax.plot(rings[:, 0], rings[:, 1], color="0.25", lw=0.6, zorder=4)
        at = np.stack(snapshots)  # (snapshots, vessels, 2)
        for i in range(at.shape[1]):
            ax.plot(at[:, i, 0], at[:, i, 1], "o", ms=marker_size, color=vessel_rgb(i),
                    mec="0.1", mew=0.4, ls="none", zorder=5)  # fmt: skip
    leader = plan.tracks[0].track_xy_m
    ax.plot(*leader[0], marker="^", ms=10, color="#2ca02c", mec="k", zorder=6, ls="none")
    ax.plot(*leader[-1], marker="*", ms=14, color="#d62728", mec="k", zorder=6, ls="none")


def _draw_current(ax: Axes, grid: Grid) -> None:
    """The grid's current as arrows under the tracks: about :data:`CURRENT_ARROWS` a side.

    Arrows at every k-th water cell's centre, their length in proportion to the speed (the
    fastest about 1.2 arrow spacings), east and north as the plane frame.
    """
    assert grid.current_mps is not None
    step = max(1, math.ceil(max(grid.rows, grid.cols) / CURRENT_ARROWS))
    rows = np.arange(step // 2, grid.rows, step)
    cols = np.arange(step // 2, grid.cols, step)
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    uv = grid.current_mps[rr, cc].astype(np.float64)
    fastest = float(np.hypot(grid.current_mps[..., 0], grid.current_mps[..., 1]).max())
    keep = ~grid.occupancy[rr, cc] & (np.hypot(uv[..., 0], uv[..., 1]) > 0.03 * fastest)
    if not keep.any():  # still water: no arrows (the legend says the fastest is 0)
        return
    s = grid.cell_size_m
    x, y = (cc[keep] + 0.5) * s, (grid.rows - rr[keep] - 0.5) * s
    ax.quiver(x, y, uv[keep][:, 0], uv[keep][:, 1], angles="xy", scale_units="xy",
              scale=fastest / (1.2 * step * s), color=CURRENT_RGB, width=0.0025,
              headwidth=4, headlength=4.5, zorder=1)  # fmt: skip


def _legend_handles(
    grid: Grid,
    plan: FleetPlan,
    snapshots: list[tuple[str, NDArray[np.float64]]],
    sim: SimulationResult | None,
) -> list[Line2D | Patch]:
    """Legend entries of the route figure."""
    handles: list[Line2D | Patch] = [
        Patch(facecolor=WATER_RGB, edgecolor="0.6", label="water"),
        Patch(facecolor=LAND_RGB, edgecolor="0.6", label="obstacle"),
        Patch(facecolor=COORDINATION_RGB, edgecolor="0.6", label="$T^h$ cells"),
    ]
    if grid.shallow is not None and grid.depth_rule is not None:
        handles.append(
            Patch(
                facecolor=SHALLOW_RGB,
                edgecolor="0.6",
                label=f"water under {grid.depth_rule.min_depth_m:g} m deep",
            )
        )
    if grid.current_mps is not None:
        fastest = float(np.hypot(grid.current_mps[..., 0], grid.current_mps[..., 1]).max())
        handles.append(Line2D([], [], color=CURRENT_RGB, marker=r"$\rightarrow$", ms=10,
                              ls="none", label=f"current (fastest {fastest:.2f} m/s)"))
    for i, track in enumerate(plan.tracks):
        label = track.name if track.name == track.role else f"{track.name} ({track.role})"
        handles.append(Line2D([], [], color=vessel_rgb(i), lw=1.8, label=label))
    handles.append(Line2D([], [], color="0.3", lw=0.8, ls=":", label="raw cell paths"))
    if snapshots:
        source = "simulated" if sim is not None else "planned"
        handles.append(
            Line2D(
                [],
                [],
                color="0.25",
                lw=0.6,
                marker="o",
                ms=3.5,
                mfc="0.6",
                mec="0.1",
                label=f"formation ({source})",
            )
        )
    handles += [
        Line2D([], [], marker="^", ms=9, color="#2ca02c", mec="k", ls="none", label="start"),
        Line2D([], [], marker="*", ms=12, color="#d62728", mec="k", ls="none", label="goal"),
    ]
    return handles


def _zoom(
    zoom: Axes,
    main: Axes,
    grid: Grid,
    chart: NDArray[np.uint8],
    plan: FleetPlan,
    snapshots: list[tuple[str, NDArray[np.float64]]],
) -> None:
    """A close-up of the middle formation snapshot, with its cells; framed on ``main``."""
    label, points = snapshots[len(snapshots) // 2]
    centre = points.mean(axis=0)
    s = grid.cell_size_m
    half = max(1.6 * float(np.max(np.abs(points - centre))), 3.0 * s)
    x0, x1 = centre[0] - half, centre[0] + half
    y0, y1 = centre[1] - half, centre[1] + half
    cells = None
    if _chart_step(grid, main) > 1:  # a chart of millions of cells: the close-up's part only
        cells = (max(int((grid.rows * s - y1) / s) - 1, 0), min(int((grid.rows * s - y0) / s) + 2,
                 grid.rows), max(int(x0 / s) - 1, 0), min(int(x1 / s) + 2, grid.cols))
    _draw_fleet(zoom, grid, chart, plan, [p for _, p in snapshots], marker_size=6.0,
                cells=cells)  # fmt: skip
    if 2 * half / s <= 60:  # cell edges, as in the paper's grid figures
        xs = np.arange(math.ceil(x0 / s), math.floor(x1 / s) + 1) * s
        ys = np.arange(math.ceil(y0 / s), math.floor(y1 / s) + 1) * s
        zoom.vlines(xs, y0, y1, colors="0.5", lw=0.3, alpha=0.6, zorder=1)
        zoom.hlines(ys, x0, x1, colors="0.5", lw=0.3, alpha=0.6, zorder=1)
    zoom.set_xlim(x0, x1)
    zoom.set_ylim(y0, y1)
    zoom.set_aspect("equal")
    zoom.set_xticks([])
    zoom.set_yticks([])
    zoom.set_title(f"close-up: formation at {label}", fontsize=8, y=1.0)
    _scale_bar(zoom, 2 * half, 2 * half)
    main.add_patch(Rectangle((x0, y0), 2 * half, 2 * half, fill=False, ec="k", lw=0.9, zorder=7))


def _scale_bar(ax: Axes, width_m: float, height_m: float) -> None:
    """A 1-2-5 scale bar about a fifth of ``width_m`` long in the lower-left corner."""
    length = _nice_length(width_m / 5.0)
    bar = AnchoredSizeBar(
        ax.transData,
        length,
        _format_m(length),
        loc="lower left",
        pad=0.4,
        borderpad=0.6,
        sep=3,
        frameon=True,
        size_vertical=height_m / 150.0,
        fontproperties={"size": 8},
    )
    bar.patch.set_alpha(0.8)
    ax.add_artist(bar)


def convergence_figure(path: str | Path, history: Sequence[IterationRecord], *, title: str) -> Path:
    """Plot the best and mean comprehensive index per iteration (paper Fig. 9) as PNG.

    The index is S = a·L + b·T (eq. 13). Iterations in which no ant arrived
    leave gaps; the share of arrived ants is shown below. An empty history (a
    run stopped before its first iteration) gives empty axes saying so.
    """
    return _save(convergence_canvas(history, title=title), path)


def convergence_canvas(history: Sequence[IterationRecord], *, title: str) -> Figure:
    """The figure :func:`convergence_figure` writes: the index above, the arrival rate below."""
    it = np.array([r.iteration for r in history], dtype=float)
    best = _values([r.best_index for r in history])
    mean = _values([r.mean_index for r in history])
    arrival = np.array([r.arrival_rate for r in history], dtype=float)
    fig, renderer = figure_layout.agg_figure((7.0, 4.6), DPI)
    ax, ax_rate = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    marker = "o" if len(history) <= 60 else None
    ax.plot(it, mean, color="#0072B2", lw=1.4, marker=marker, ms=3, label="mean index")
    ax.plot(it, best, color="#D55E00", lw=1.6, marker=marker, ms=3, label="best index")
    so_far = np.fmin.accumulate(np.where(np.isfinite(best), best, np.inf))
    so_far[~np.isfinite(so_far)] = np.nan
    ax.plot(it, so_far, color="0.2", lw=1.0, ls="--", label="best so far")
    ax.set_ylabel("comprehensive index S")
    ax.set_title(title, fontsize=10, y=1.0)  # y given: not placed above an offset text
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if not np.isfinite(best).any():
        note = "no iterations" if not history else "no ant reached the goal"
        ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center", va="center", color="0.4")
    _bars(ax_rate, it, arrival, width=0.8, color="0.55")
    ax_rate.set_ylim(0.0, 1.0)
    ax_rate.set_ylabel("arrival rate", fontsize=9)
    ax_rate.set_xlabel("iteration")
    ax_rate.grid(alpha=0.3, axis="y")
    for a in (ax, ax_rate):
        a.tick_params(labelsize=8)
    figure_layout.stack(fig, (ax, ax_rate), (3, 1), renderer)
    return fig


def formation_figure(path: str | Path, sim: SimulationResult) -> Path:
    """Plot the formation error and the minimum separation over time as PNG.

    Parameters
    ----------
    path : str or Path
        The PNG to write.
    sim : SimulationResult
        ``formation_error_m`` and ``separation_m`` sampled at ``t_s`` (seconds).
    """
    return _save(formation_canvas(sim), path)


def formation_canvas(sim: SimulationResult) -> Figure:
    """The figure :func:`formation_figure` writes: formation error above, separation below."""
    t = np.asarray(sim.t_s, dtype=float)
    err = np.asarray(sim.formation_error_m, dtype=float)
    sep = np.asarray(sim.separation_m, dtype=float)
    fig, renderer = figure_layout.agg_figure((7.0, 4.6), DPI)
    ax_err, ax_sep = fig.subplots(2, 1, sharex=True)
    n = min(len(t), len(err))
    err_ok = np.isfinite(err[:n])
    label = None
    if err_ok.any():
        label = f"mean {np.mean(err[:n][err_ok]):.2f} m, max {np.max(err[:n][err_ok]):.2f} m"
    ax_err.plot(t[:n], np.where(err_ok, err[:n], np.nan), color="#0072B2", lw=1.2, label=label)
    if label:
        ax_err.legend(fontsize=8, loc="best")
    ax_err.set_ylabel("formation error (m)")
    ax_err.set_title("formation keeping (simulated)", fontsize=10, y=1.0)
    m = min(len(t), len(sep))
    finite = np.isfinite(sep[:m])
    if finite.any():
        ax_sep.plot(t[:m], np.where(finite, sep[:m], np.nan), color="#009E73", lw=1.2)
        k = int(np.nanargmin(np.where(finite, sep[:m], np.nan)))
        ax_sep.plot(
            t[k],
            sep[k],
            "v",
            color="#D55E00",
            ms=7,
            ls="none",
            label=f"minimum {sep[k]:.2f} m at {t[k]:.1f} s",
        )
        ax_sep.legend(fontsize=8, loc="best")
    else:
        ax_sep.text(
            0.5,
            0.5,
            "one vessel: no separation",
            transform=ax_sep.transAxes,
            ha="center",
            va="center",
            fontsize=9,
            color="0.4",
        )
    ax_sep.set_ylabel("min separation (m)")
    ax_sep.set_xlabel("time (s)")
    for a, values in ((ax_err, err[:n]), (ax_sep, sep[:m])):
        a.grid(alpha=0.3)
        a.tick_params(labelsize=8)
        ok = values[np.isfinite(values)]
        top = float(ok.max()) if ok.size else 0.0
        a.set_ylim(0.0, max(top * 1.15, 1e-3) if top > 0 else 1.0)  # room above a flat line
    figure_layout.stack(fig, (ax_err, ax_sep), (1, 1), renderer)
    return fig


# --- helpers ------------------------------------------------------------------------------


def _save(fig: Figure, path: str | Path) -> Path:
    """Render ``fig`` to PNG bytes (:func:`png_bytes`), then write them atomically."""
    target = Path(path)
    write_bytes_atomic(target, png_bytes(fig))
    return target


def png_bytes(fig: Figure) -> bytes:
    """``fig`` as PNG at its own dpi (:data:`DPI`), drawn once, zlib level :data:`PNG_LEVEL`.

    ``savefig`` draws a figure with a layout engine or a tight crop twice (once to
    place, once for the pixels); these figures are laid out by hand
    (:mod:`usvplan.export.figures.layout`) and drawn once.
    """
    buffer = io.BytesIO()
    imsave(
        buffer,
        figure_layout.render_rgba(fig),
        format="png",
        dpi=fig.dpi,
        metadata={"Software": "usvplan"},
        pil_kwargs={"compress_level": PNG_LEVEL},
    )
    return buffer.getvalue()


def _bars(ax: Axes, x: NDArray[np.float64], heights: NDArray[np.float64], *, width: float,
          color: str) -> None:  # fmt: skip
    """Bars from 0 to ``heights`` centred on ``x``, one collection (``Axes.bar``: a patch each)."""
    left, right, base = x - width / 2.0, x + width / 2.0, np.zeros_like(x)
    corners = [(left, base), (left, heights), (right, heights), (right, base)]
    verts = np.stack([np.stack(c, axis=-1) for c in corners], axis=1)  # (bars, 4, 2)
    bars = PolyCollection(list(verts), facecolors=color, edgecolors="none", linewidths=0.0)
    ax.add_collection(bars)
    ax.autoscale_view()


def _depth_note(grid: Grid) -> str:
    """The depth limit the plan honours, as a title line ("" without a depth survey)."""
    rule = grid.depth_rule
    if rule is None:
        return ""
    return (
        f"\nkept in water >= {rule.min_depth_m:g} m deep (draft {rule.draft_m:g} m "
        f"+ {rule.under_keel_m:g} m under the keel)"
    )


def _chart_rgb(grid: Grid) -> NDArray[np.uint8]:
    """``(rows, cols, 4)`` RGBA bytes of the chart: water, T^h cells, obstacles.

    Bytes, as matplotlib turns float colours into (``int(255 * c)``), so the
    image resamples in bytes, without a float copy at the output's size; each
    cell's colour is looked up in a palette of those bytes by its kind.
    """
    kind = np.zeros((grid.rows, grid.cols), dtype=np.uint8)  # 0 water
    kind[grid.coordination & ~grid.occupancy] = 1
    kind[grid.occupancy] = 2
    if grid.shallow is not None:
        kind[grid.shallow] = 3  # water, but too shallow for the fleet's draft
    colours = np.array([WATER_RGB, COORDINATION_RGB, LAND_RGB, SHALLOW_RGB], dtype=float)
    palette = np.full((4, 4), 255, dtype=np.uint8)
    palette[:, :3] = (colours * 255).astype(np.uint8)
    rgba: NDArray[np.uint8] = palette[kind]
    return rgba


def _snapshots(
    grid: Grid, plan: FleetPlan, sim: SimulationResult | None
) -> list[tuple[str, NDArray[np.float64]]]:
    """``(label, (vessels, 2) positions)`` of the whole fleet at about :data:`SNAPSHOTS` ticks."""
    leader = plan.tracks[0]
    ticks = len(leader.cells)
    if len(plan.tracks) < 2 or ticks < 2:
        return []
    step = max(1, math.ceil((ticks - 1) / SNAPSHOTS))
    chosen = list(range(0, ticks, step))
    if chosen[-1] != ticks - 1:
        chosen.append(ticks - 1)
    use_sim = sim is not None and len(sim.traces) == len(plan.tracks)
    out = []
    for k in chosen:
        t = float(leader.times_s[k])
        if use_sim:
            assert sim is not None
            points = [_trace_at(trace.t_s, trace.xy_m, t) for trace in sim.traces]
        else:
            points = [
                cells_to_xy_m(
                    track.cells.cells_rc[min(k, len(track.cells) - 1)], grid.rows, grid.cell_size_m
                )[0]
                for track in plan.tracks
            ]
        arr = np.asarray(points, dtype=float)
        if np.isfinite(arr).all():
            out.append((f"tick {k}, t = {t:.0f} s", arr))
    return out


def _trace_at(t_s: NDArray[np.float64], xy_m: NDArray[np.float64], t: float) -> NDArray[np.float64]:
    """A trace's position at time ``t`` (linear between samples, clamped at the ends)."""
    times = np.asarray(t_s, dtype=float)
    xy = np.asarray(xy_m, dtype=float)
    if len(times) == 0:
        return np.array([np.nan, np.nan])
    return np.array([np.interp(t, times, xy[:, 0]), np.interp(t, times, xy[:, 1])])


def _values(values: Sequence[float | None]) -> NDArray[np.float64]:
    """Floats with None and non-finite values as NaN (gaps in a line plot)."""
    out = np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    out[~np.isfinite(out)] = np.nan
    return out


def _nice_length(target_m: float) -> float:
    """The 1-2-5 × 10^k length (metres) at or just below ``target_m``.

    Examples
    --------
    >>> _nice_length(730.0), _nice_length(0.3), _nice_length(20.0)
    (500.0, 0.2, 20.0)
    """
    exponent = math.floor(math.log10(target_m))
    base = 10.0**exponent
    for factor in (5.0, 2.0, 1.0):
        if factor * base <= target_m * (1 + 1e-9):
            return round(factor * base, 12)
    return base  # pragma: no cover


def _format_m(length_m: float) -> str:
    """``"500 m"``, ``"2 km"``, ``"0.5 m"``."""
    if length_m >= 1000.0:
        return f"{length_m / 1000.0:g} km"
    return f"{length_m:g} m"
