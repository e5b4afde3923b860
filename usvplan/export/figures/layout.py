"""Fixed layouts of the run figures: axes placed in inches from measured labels, drawn once.

matplotlib's constrained layout measures every artist and iterates, and a
figure saved with it (or cropped with ``bbox_inches="tight"``) is drawn twice;
together about half of a run figure's drawing time. The run figures have few
and known labels, so their axes are placed here instead, once, before the only
draw: the left margin from the widest y tick label (measured with the
renderer's font metrics, which the draw then reuses), the other margins from
the label font sizes, the route figure's close-up below its measured legend.
The margins match what constrained layout gave these figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.legend import Legend
from numpy.typing import NDArray

#: Blank border (inches) around the drawn artists, as constrained layout's pad.
EDGE_IN = 0.05
#: Above an axes: a one-line title at 10 pt and its pad (inches).
TITLE_IN = 0.24
#: Each further title line at 10 pt (inches).
TITLE_LINE_IN = 0.17
#: Below the lowest axes: 8 pt tick labels and a 10 pt axis label (inches).
XLABEL_IN = 0.45
#: Left of the widest y tick label: a 10 pt axis label, its pad, tick pad and length (inches).
YLABEL_IN = 0.30
#: Between axes stacked on a shared x axis (their tick labels hidden) (inches).
STACK_GAP_IN = 0.17


def agg_figure(size_in: tuple[float, float], dpi: float) -> tuple[Figure, RendererAgg]:
    """A figure of ``size_in`` inches at ``dpi`` on an Agg canvas, and that canvas' renderer."""
    fig = Figure(figsize=size_in, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    return fig, canvas.get_renderer()  # type: ignore[no-untyped-call]


def render_rgba(fig: Figure) -> NDArray[np.uint8]:
    """Draw ``fig`` once on its Agg canvas: ``(rows, cols, 4)`` RGBA pixels."""
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg), "a run figure is drawn on the Agg canvas"
    canvas.draw()  # type: ignore[no-untyped-call]
    return np.asarray(canvas.buffer_rgba())  # type: ignore[no-untyped-call]


@dataclass(frozen=True, slots=True)
class Box:
    """An axes rectangle in inches from the figure's bottom-left corner."""

    x_in: float
    y_in: float
    w_in: float
    h_in: float

    def rect(self, fig_w_in: float, fig_h_in: float) -> tuple[float, float, float, float]:
        """``(left, bottom, width, height)``: fractions of a ``fig_w_in`` × ``fig_h_in`` figure."""
        return (self.x_in / fig_w_in, self.y_in / fig_h_in, self.w_in / fig_w_in,
                self.h_in / fig_h_in)  # fmt: skip

    def place(self, ax: Axes, fig_w_in: float, fig_h_in: float) -> None:
        """Set ``ax`` to this rectangle of a ``fig_w_in`` × ``fig_h_in`` figure."""
        ax.set_position(self.rect(fig_w_in, fig_h_in))


def tick_label_width_in(axis: Axis, renderer: RendererAgg, size_pt: float) -> float:
    """Width (inches) of the widest major tick label ``axis`` shows at ``size_pt``.

    The labels are the locator's ticks inside the view limits, formatted by the
    axis formatter, as the draw makes them (the axes must be placed first: the
    locator's tick count follows the axis length).
    """
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * max(abs(lo), abs(hi), 1.0)
    locs = [v for v in axis.get_majorticklocs() if lo - slack <= v <= hi + slack]
    if not locs:
        return 0.0
    prop = FontProperties(size=size_pt)
    labels = axis.get_major_formatter().format_ticks(locs)
    measure = renderer.get_text_width_height_descent
    widths = [measure(s, prop, ismath=False)[0] for s in labels]  # type: ignore[no-untyped-call]
    return float(max(widths)) / float(renderer.dpi)


def stack(fig: Figure, axes: Sequence[Axes], ratios: Sequence[float], renderer: RendererAgg,
          *, label_pt: float = 8.0) -> None:  # fmt: skip
    """Place ``axes`` top to bottom on a shared x axis, heights as ``ratios``, one title above.

    Every axes gets the same left edge: room for the widest y tick label
    (:func:`tick_label_width_in`, ``label_pt``) and its axis label.
    """
    fig_w, fig_h = (float(v) for v in fig.get_size_inches())
    top = fig_h - EDGE_IN - TITLE_IN
    bottom = EDGE_IN + XLABEL_IN
    unit = (top - bottom - STACK_GAP_IN * (len(axes) - 1)) / sum(ratios)
    heights = [unit * r for r in ratios]
    y = top
    for ax, h in zip(axes, heights, strict=True):  # the tick count follows each axes' height
        y -= h
        Box(0.0, y, fig_w, h).place(ax, fig_w, fig_h)
        y -= STACK_GAP_IN
    left = EDGE_IN + YLABEL_IN + max(tick_label_width_in(a.yaxis, renderer, label_pt) for a in axes)
    y = top
    for ax, h in zip(axes, heights, strict=True):
        y -= h
        Box(left, y, fig_w - left - EDGE_IN, h).place(ax, fig_w, fig_h)
        y -= STACK_GAP_IN


@dataclass(frozen=True, slots=True)
class RouteBoxes:
    """The route figure's size and axes (inches): the chart, the legend column, the close-up."""

    fig_w_in: float
    fig_h_in: float
    chart: Box
    legend: Box
    zoom: Box


#: The route figure's legend column and the gap before it (inches).
LEGEND_COL_IN = 2.56
LEGEND_GAP_IN = 0.12
#: A legend row at 8 pt (inches), to size the figure before the legend is measured.
LEGEND_ROW_IN = 0.19
#: Between the legend and the close-up's title, and that title (8 pt) (inches).
ZOOM_TITLE_IN = 0.38
#: The smallest close-up drawn (inches); the figure grows to fit it under a long legend.
ZOOM_MIN_IN = 1.5


def route_boxes(chart_w_in: float, chart_h_in: float, *, ytick_w_in: float, xtick_w_in: float,
                title_lines: int, legend_h_in: float, min_h_in: float) -> RouteBoxes:  # fmt: skip
    """Place the route figure: the chart at true scale on the left, legend and close-up right.

    Parameters
    ----------
    chart_w_in, chart_h_in : float
        The chart axes' size (inches), in the chart's proportions.
    ytick_w_in, xtick_w_in : float
        The widest y and x tick labels (inches); half the last x label juts out
        to the right of the chart.
    title_lines : int
        Lines of the chart's title.
    legend_h_in : float
        The legend's height (inches), measured.
    min_h_in : float
        The figure's least height (inches); the chart is centred in it.
    """
    top_in = EDGE_IN + TITLE_IN + TITLE_LINE_IN * (title_lines - 1)
    bottom_in = EDGE_IN + XLABEL_IN
    left_in = EDGE_IN + YLABEL_IN + ytick_w_in
    need_zoom = EDGE_IN + legend_h_in + ZOOM_TITLE_IN + ZOOM_MIN_IN + bottom_in
    fig_h = max(min_h_in, chart_h_in + top_in + bottom_in, need_zoom)
    gap_in = max(LEGEND_GAP_IN, xtick_w_in / 2.0 + EDGE_IN)
    fig_w = left_in + chart_w_in + gap_in + LEGEND_COL_IN + EDGE_IN
    spare = fig_h - top_in - bottom_in - chart_h_in
    chart = Box(left_in, bottom_in + spare / 2.0, chart_w_in, chart_h_in)
    col_x = chart.x_in + chart_w_in + gap_in
    legend = Box(col_x, bottom_in, LEGEND_COL_IN, fig_h - EDGE_IN - bottom_in)
    room = fig_h - EDGE_IN - legend_h_in - ZOOM_TITLE_IN - bottom_in
    side = min(LEGEND_COL_IN, room)
    zoom = Box(col_x + (LEGEND_COL_IN - side) / 2.0, bottom_in, side, side)
    return RouteBoxes(fig_w, fig_h, chart, legend, zoom)


def legend_height_in(legend: Legend, fig: Figure) -> float:
    """The drawn height (inches) of ``legend``, measured by the renderer ``fig`` draws with.

    That renderer (of the figure's current size) keeps the text metrics and the
    parsed mathtext for the draw: set the figure's size first.
    """
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg), "a run figure is drawn on the Agg canvas"
    renderer = canvas.get_renderer()  # type: ignore[no-untyped-call]
    return float(legend.get_window_extent(renderer).height) / float(renderer.dpi)
