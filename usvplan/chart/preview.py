"""The ``STEM.grid.png`` preview: the chart, its cells, obstacles and T^h at a glance.

Drawn with OpenCV (no matplotlib in the chart layer): the chart image (or, for
text grids, white water and grey land) with obstacle cells tinted red, the
formation-coordination cells T^h (paper 2.1) tinted amber, and cell lines where
cells are at least :data:`MIN_LINE_CELL_PX` preview pixels wide. The part of the
last row/column of cells that reaches past the chart edge is hatched grey.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import OutputError
from usvplan.types import Grid

#: Longest preview side in pixels.
MAX_SIDE_PX = 1600
#: Text grids are drawn at least this many preview pixels a cell (within MAX_SIDE_PX).
TEXT_CELL_PX = 16
#: Cell lines are drawn only when a cell spans at least this many preview pixels.
MIN_LINE_CELL_PX = 6

_OBSTACLE_RGB = np.array([200, 30, 30], np.float32)
_COORDINATION_RGB = np.array([255, 170, 0], np.float32)
_WATER_RGB = np.array([235, 242, 250], np.float32)
_LAND_RGB = np.array([120, 120, 120], np.float32)


def render_preview(
    grid: Grid,
    chart_rgb: NDArray[np.uint8] | None,
    *,
    chart_size_px: tuple[int, int] | None = None,
    cell_px: tuple[float, float] | None = None,
) -> NDArray[np.uint8]:
    """The preview image as RGB.

    Parameters
    ----------
    grid : Grid
        The ingested grid.
    chart_rgb : (h, w, 3) uint8 or None
        The chart (any scale) or None for a text grid.
    chart_size_px : (width, height), optional
        The chart's full size in source pixels (needed with ``chart_rgb``).
    cell_px : (x, y), optional
        Source pixels per cell along x and y (needed with ``chart_rgb``).

    Returns
    -------
    (H, W, 3) uint8
    """
    base: NDArray[np.uint8]
    if chart_rgb is None or chart_size_px is None or cell_px is None:
        scale = max(1, min(TEXT_CELL_PX, MAX_SIDE_PX // max(grid.rows, grid.cols)))
        width, height = grid.cols * scale, grid.rows * scale
        cell_w = cell_h = float(scale)
        land = np.asarray(grid.land_fraction, np.float32)[:, :, None]
        base_cells = np.round(_WATER_RGB * (1 - land) + _LAND_RGB * land).astype(np.uint8)
        base = np.asarray(
            cv2.resize(base_cells, (width, height), interpolation=cv2.INTER_NEAREST), np.uint8
        )
    else:
        src_w, src_h = chart_size_px
        extent_w, extent_h = grid.cols * cell_px[0], grid.rows * cell_px[1]
        k = min(MAX_SIDE_PX / max(extent_w, extent_h), max(1.0, TEXT_CELL_PX / min(cell_px)))
        width, height = max(1, math.ceil(extent_w * k)), max(1, math.ceil(extent_h * k))
        inside_w, inside_h = min(width, round(src_w * k)), min(height, round(src_h * k))
        cell_w, cell_h = cell_px[0] * k, cell_px[1] * k
        base = np.full((height, width, 3), 200, np.uint8)
        if inside_w < width or inside_h < height:  # hatch the part of the grid past the chart
            yy, xx = np.mgrid[0:height, 0:width]
            base[((xx + yy) // 4) % 2 == 0] = 170
        interp = cv2.INTER_AREA if inside_w < chart_rgb.shape[1] else cv2.INTER_NEAREST
        chart = cv2.resize(chart_rgb, (inside_w, inside_h), interpolation=interp)
        base[:inside_h, :inside_w] = chart
    rows_idx = np.minimum((np.arange(height) / cell_h).astype(np.int64), grid.rows - 1)
    cols_idx = np.minimum((np.arange(width) / cell_w).astype(np.int64), grid.cols - 1)
    for cells, colour in ((grid.occupancy, _OBSTACLE_RGB), (grid.coordination, _COORDINATION_RGB)):
        mask = cells.view(np.uint8).take(rows_idx, axis=0).take(cols_idx, axis=1)
        tint = np.empty_like(base)
        tint[:] = np.round(colour).astype(np.uint8)
        tinted = cv2.addWeighted(base, 0.55, tint, 0.45, 0.0)
        cv2.copyTo(tinted, np.ascontiguousarray(mask), base)
    if min(cell_w, cell_h) >= MIN_LINE_CELL_PX:
        xs = np.unique(np.round(np.arange(grid.cols + 1) * cell_w).astype(np.int64))
        ys = np.unique(np.round(np.arange(grid.rows + 1) * cell_h).astype(np.int64))
        xs, ys = xs[xs < width], ys[ys < height]
        base[:, xs] = base[:, xs] // 2 + 45
        base[ys, :] = base[ys, :] // 2 + 45
    return base


def preview_png(rgb: NDArray[np.uint8]) -> bytes:
    """PNG bytes of an RGB preview.

    Raises
    ------
    OutputError
        When OpenCV cannot encode the image.
    """
    # zlib level 3: the same pixels in a sixteenth of OpenCV's default size (the bundled
    # chart's 1530x1530 preview: 1.1 MB -> 69 KB) in the same 50 ms
    ok, encoded = cv2.imencode(
        ".png", np.ascontiguousarray(rgb[:, :, ::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 3]
    )
    if not ok:
        raise OutputError("the preview image could not be encoded as PNG")
    return bytes(encoded.tobytes())
