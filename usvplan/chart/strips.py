"""A chart image's cells in row strips: memory bounded by the strip, not the chart.

The whole-image path (:func:`usvplan.chart.binarise.binarise`, then
:func:`usvplan.chart.grid.build_cells`) holds several full-size arrays at once
(bin indices, classes, labels, distances, the summed-area table): about 20 bytes a
pixel. Here the image stays as decoded (uint8 or uint16) and everything else lives
for one strip: the colour histogram is counted strip by strip (:func:`pixel_rule`),
then each strip of rows is classified, cleaned and grown in a window that reaches
past it by every step's reach, and its rows go into the cells' summed areas
(:class:`~usvplan.chart.grid.AreaSums`).

The windows make the result the whole image's, bit for bit: the overprint opening,
speck removal and clearance growth look a bounded number of rows away
(:func:`~usvplan.chart.binarise.thin_reach_px`, :func:`speck_reach_px`,
:func:`~usvplan.chart.grid.clearance_reach_px`); the overprint fill looks as far as
the nearest known pixel, so a window whose fill would need to see past its edges is
widened and run again (:func:`~usvplan.chart.binarise.water_window`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.chart import grid
from usvplan.chart.binarise import (
    RGB,
    Palette,
    PixelRule,
    pixel_rule,
    speck_reach_px,
    thin_reach_px,
    water_window,
)
from usvplan.chart.grid import (
    AreaSums,
    CellArrays,
    CellLayout,
    apply_rate,
    clearance_reach_px,
    coordination_cells,
    grow_land,
)
from usvplan.chart.pngrows import PngRows

#: Rows the overprint fill may look past a strip before the window is widened.
_FILL_ROOM_ROWS = 64

Progress = Callable[[int, int], None]


@dataclass(frozen=True, slots=True)
class ImageCells:
    """The cells of a chart image and the pixel counts its summary prints.

    Attributes
    ----------
    cells : CellArrays
        Land share, occupancy and T^h.
    palette : {"colour", "greyscale"}
        Which classifier ran.
    water_colours, land_colours : tuple of RGB
        The colours called water and land.
    water_px, unknown_px, total_px : int
        Water pixels, overprint pixels filled from their surroundings, all pixels.
    """

    cells: CellArrays = field(repr=False)
    palette: Palette
    water_colours: tuple[RGB, ...]
    land_colours: tuple[RGB, ...]
    water_px: int
    unknown_px: int
    total_px: int


def image_cells(
    image: NDArray[np.uint8] | NDArray[np.uint16] | PngRows,
    layout: CellLayout,
    *,
    expansion_rate: float,
    clearance_m: float,
    pixel_w_m: float,
    pixel_h_m: float,
    water_colours: Sequence[RGB] | None = None,
    land_colours: Sequence[RGB] | None = None,
    strip_rows: int | None = None,
    progress: Progress | None = None,
) -> ImageCells:
    """Binarise ``image`` and form its cells strip by strip (same result as the whole image).

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) uint8 or uint16, or PngRows
        The decoded chart (image frame, RGB order), or a large PNG's rows on demand.
    layout : CellLayout
        The cell tiling.
    expansion_rate, clearance_m, pixel_w_m, pixel_h_m : float
        As :func:`usvplan.chart.grid.build_cells`.
    water_colours, land_colours : sequence of RGB, optional
        As :func:`usvplan.chart.binarise.binarise`.
    strip_rows : int, optional
        Core rows a strip (default: :data:`~usvplan.chart.grid.STRIP_PIXELS` over the width,
        at least 64).
    progress : callable, optional
        Called with (rows done, rows in all) after each strip; the rows are counted twice,
        by the histogram pass and by the strips.
    """
    height, width = image.shape[:2]
    rows = strip_rows or max(64, grid.STRIP_PIXELS // max(1, width))
    pixels: Any = image  # an array, or rows that slice like one
    counted = None if progress is None else (lambda done: progress(done, 2 * height))
    rule = pixel_rule(pixels, water_colours=water_colours, land_colours=land_colours,
                      progress=counted)
    before = thin_reach_px(rule)
    grow = clearance_reach_px(clearance_m, pixel_w_m, pixel_h_m)
    after = speck_reach_px() + grow
    land_sums = AreaSums(layout, width, height)
    grown_sums = AreaSums(layout, width, height) if clearance_m > 0 else land_sums
    water_px = unknown_px = 0
    room_rows = _FILL_ROOM_ROWS
    for top in range(0, height, rows):
        bottom = min(height, top + rows)
        while True:
            reach = before + room_rows + after
            w0, w1 = max(0, top - reach), min(height, bottom + reach)
            room = _fill_room(w0, w1, height, top - after, bottom + after, before)
            found = water_window(pixels[w0:w1], rule, room=room)
            if found is not None:
                break
            room_rows *= 2  # an overprint patch wider than the room: widen and run again
        water, unknown = found
        core = slice(top - w0, bottom - w0)
        land = ~water
        land_sums.add(land[core], top)
        if clearance_m > 0:
            grown = grow_land(land, clearance_m, pixel_w_m, pixel_h_m)
            grown_sums.add(grown[core], top)
        water_px += int(np.count_nonzero(water[core]))
        unknown_px += int(np.count_nonzero(unknown[core]))
        if progress is not None:
            progress(height + bottom, 2 * height)
    land_share = land_sums.fractions()
    grown_share = grown_sums.fractions() if clearance_m > 0 else land_share
    occupancy = apply_rate(grown_share, expansion_rate)
    cells = CellArrays(occupancy, land_share.astype(np.float32), coordination_cells(occupancy))
    return ImageCells(cells, rule.palette, rule.water_colours, rule.land_colours,
                      water_px, unknown_px, height * width)


def _fill_room(
    w0: int, w1: int, height: int, check_top: int, check_bottom: int, before: int
) -> NDArray[np.float64] | None:
    """Per window row, how near an overprint pixel's nearest known pixel must be.

    Rows from ``check_top`` to ``check_bottom`` feed the strip's core through the
    later steps; a pixel there must find its known pixel nearer than the rows to the
    window's cut edge, less the rows near the cut whose classes the overprint
    opening got wrong (``before``). None when the window is the whole image.
    """
    if w0 == 0 and w1 == height:
        return None
    index = np.arange(w1 - w0, dtype=np.float64)
    room = np.full(w1 - w0, np.inf)
    if w0 > 0:
        room = np.minimum(room, index - before)
    if w1 < height:
        room = np.minimum(room, (w1 - w0 - 1 - index) - before)
    outside = (index + w0 < check_top) | (index + w0 >= check_bottom)
    room[outside] = np.inf
    return room


__all__ = ["ImageCells", "PixelRule", "image_cells"]
