"""From a pixel land mask to grid cells (paper 2.1): clearance, area shares, the rate rule.

Order of work, all in the image frame (row 0 at the top):

1. clearance: land grows by ``clearance_m`` metres at *pixel* resolution (a
   water pixel whose centre lies within that distance of a land pixel's centre
   becomes land), so the margin does not depend on the cell size;
2. aggregation: every cell's land share is the land area inside the cell over
   the cell's *in-chart* area, with exact pixel/cell overlaps, so cells that
   span a non-whole number of pixels and partial edge cells are counted right;
3. the expansion rate R (paper 2.1): a cell is an obstacle iff its land share
   is at least R; below R its land is discarded;
4. T^h, the formation-coordination cells (paper 2.1, Fig. 2): free cells that
   share an edge with an obstacle. Cells beyond the chart edge are not obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError

_SNAP = 1e-6  # pixel counts this close to a whole number are taken as whole


@dataclass(frozen=True, slots=True)
class CellLayout:
    """How cells tile a ``width_px`` x ``height_px`` chart.

    Attributes
    ----------
    cell_px_x, cell_px_y : float
        Pixels per cell along x (columns) and y (rows); may be fractional.
    rows, cols : int
        Grid size; the last row/column may reach past the chart edge.
    """

    cell_px_x: float
    cell_px_y: float
    rows: int
    cols: int


@dataclass(frozen=True, slots=True)
class CellArrays:
    """The per-cell arrays of a grid (see :class:`usvplan.types.Grid`)."""

    occupancy: NDArray[np.bool_] = field(repr=False)
    land_fraction: NDArray[np.float32] = field(repr=False)
    coordination: NDArray[np.bool_] = field(repr=False)


@dataclass(frozen=True, slots=True)
class WaterRegions:
    """Connected free-cell regions (4-connected: a diagonal move may not cut a corner).

    Attributes
    ----------
    count : int
        Number of regions.
    largest_share : float
        Cells of the largest region over all free cells (0 when there are none).
    labels : (rows, cols) int32
        Region label per cell, 0 for obstacles, 1..count for regions.
    """

    count: int
    largest_share: float
    labels: NDArray[np.int32] = field(repr=False)


def snap(value: float) -> float:
    """``value`` rounded to a whole number when within 1e-6 of one."""
    nearest = round(value)
    return float(nearest) if abs(value - nearest) < _SNAP else float(value)


def cell_layout(width_px: int, height_px: int, cell_px_x: float, cell_px_y: float) -> CellLayout:
    """Tile the chart with cells of ``cell_px_x`` x ``cell_px_y`` pixels, keeping partial edges.

    Raises
    ------
    ParameterError
        When a cell is smaller than a pixel or bigger than the chart.
    """
    sx, sy = snap(cell_px_x), snap(cell_px_y)
    if not (math.isfinite(sx) and math.isfinite(sy)) or min(sx, sy) < 1.0:
        raise ParameterError(
            f"a cell of {sx:.3g} x {sy:.3g} px is smaller than a pixel; use larger cells"
        )
    if sx > width_px or sy > height_px:
        raise ParameterError(
            f"a cell of {sx:.4g} x {sy:.4g} px is bigger than the {width_px}x{height_px} px "
            "chart; use smaller cells"
        )
    cols = math.ceil(snap(width_px / sx))
    rows = math.ceil(snap(height_px / sy))
    return CellLayout(sx, sy, rows, cols)


def grow_land(
    land: NDArray[np.bool_], clearance_m: float, pixel_w_m: float, pixel_h_m: float
) -> NDArray[np.bool_]:
    """Land grown by ``clearance_m`` metres at pixel resolution.

    Parameters
    ----------
    land : (H, W) bool
        True on land pixels.
    clearance_m : float
        Safety margin in metres (>= 0).
    pixel_w_m, pixel_h_m : float
        Ground size of a pixel along x and y in metres (they may differ).

    Returns
    -------
    (H, W) bool
        True on pixels whose centre lies within ``clearance_m`` of a land pixel's centre.
    """
    if clearance_m <= 0 or not land.any() or land.all():
        return land.copy()
    if abs(pixel_w_m / pixel_h_m - 1.0) < 1e-3:
        dist_px = cv2.distanceTransform((~land).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        dist_m = dist_px * (0.5 * (pixel_w_m + pixel_h_m))
    else:
        # exact anisotropic Euclidean distance; scipy is imported only on this rare path
        from scipy import ndimage

        dist_m = ndimage.distance_transform_edt(~land, sampling=(pixel_h_m, pixel_w_m))
    # a tiny tolerance so a margin of exactly k pixels reaches the k-th pixel
    return land | (dist_m <= clearance_m * (1 + 1e-9) + 1e-9)


def area_fractions(mask: NDArray[np.bool_], layout: CellLayout) -> NDArray[np.float64]:
    """Share of each cell's in-chart area covered by ``mask`` (exact overlaps).

    Uses the summed-area table of the mask: over a pixel square the covered
    area ``S(x, y)`` of ``[0, x) x [0, y)`` is bilinear, so bilinear reads of the
    table at fractional cell edges give exact areas for any cell size.

    Returns
    -------
    (rows, cols) float64
        Values in [0, 1]; cells reaching past the chart edge are measured over
        their in-chart part only.
    """
    height, width = mask.shape
    sums = AreaSums(layout, width, height)
    sums.add(mask, 0)
    return sums.fractions()


class AreaSums:
    """:func:`area_fractions` fed a run of mask rows at a time, top to bottom.

    Only the summed-area table's entries at the rows and columns that the cell
    edges' bilinear reads touch are kept, in int64, so the memory is that of the
    cells and the result is the same for any split of the rows.
    """

    def __init__(self, layout: CellLayout, width: int, height: int) -> None:
        xs = np.minimum(np.arange(layout.cols + 1) * layout.cell_px_x, width)
        ys = np.minimum(np.arange(layout.rows + 1) * layout.cell_px_y, height)
        xs[-1], ys[-1] = width, height
        self._xs, self._ys, self._height = xs, ys, height
        iy = np.minimum(np.floor(ys).astype(np.int64), height - 1)
        ix = np.minimum(np.floor(xs).astype(np.int64), width - 1)
        self._iy, self._ix = iy, ix
        # table rows and columns read; the far one only where its weight is not 0 (whole
        # pixel edges), since 0 times any count adds exactly nothing
        self._rows = np.unique(np.concatenate([iy, iy[ys > iy] + 1]))
        self._cols = np.unique(np.concatenate([ix, ix[xs > ix] + 1]))
        self._table = np.zeros((self._rows.size, self._cols.size), dtype=np.int64)  # cells x 8 B
        self._carry = np.zeros(self._cols.size, dtype=np.int64)  # table row at self._next
        self._next = 0

    def add(self, rows: NDArray[np.bool_], top: int) -> None:
        """Count mask ``rows``, which start at chart row ``top`` (the next unseen row)."""
        if top != self._next:
            raise ValueError(f"rows must come in order: got row {top}, expected {self._next}")
        local: NDArray[Any] = cv2.integral(
            np.ascontiguousarray(rows, dtype=np.uint8), sdepth=cv2.CV_32S
        )
        bottom = top + rows.shape[0]
        at_cols = local[:, self._cols].astype(np.int64)
        lo, hi = np.searchsorted(self._rows, [top, bottom + 1])
        wanted = self._rows[lo:hi]
        self._table[lo:hi] = self._carry + at_cols[wanted - top]
        self._carry = self._carry + at_cols[-1]
        self._next = bottom

    def fractions(self) -> NDArray[np.float64]:
        """The share of each cell covered, once every row has been added."""
        if self._next != self._height:
            raise ValueError(f"only {self._next} of {self._height} rows were added")
        ys, xs, iy, ix = self._ys, self._xs, self._iy, self._ix
        ry = np.searchsorted(self._rows, iy)[:, None]
        ry1 = np.searchsorted(self._rows, iy + 1)[:, None]
        cx = np.searchsorted(self._cols, ix)[None, :]
        cx1 = np.searchsorted(self._cols, ix + 1)[None, :]
        fy, fx = (ys - iy)[:, None], (xs - ix)[None, :]
        # a zero row and column stand in for the entries not kept (weight 0)
        table = np.zeros((self._rows.size + 1, self._cols.size + 1), dtype=np.int64)
        table[:-1, :-1] = self._table
        ry1 = np.where(fy > 0, ry1, self._rows.size)
        cx1 = np.where(fx > 0, cx1, self._cols.size)
        t00 = table[ry, cx].astype(np.float64)
        t01 = table[ry, cx1].astype(np.float64)
        t10 = table[ry1, cx].astype(np.float64)
        t11 = table[ry1, cx1].astype(np.float64)
        covered_to: NDArray[np.float64] = (
            t00 * (1 - fy) * (1 - fx) + t01 * (1 - fy) * fx + t10 * fy * (1 - fx) + t11 * fy * fx
        )  # (rows+1, cols+1) areas of [0, x) x [0, y)
        covered = (
            covered_to[1:, 1:] - covered_to[:-1, 1:] - covered_to[1:, :-1] + covered_to[:-1, :-1]
        )
        area = np.outer(np.diff(ys), np.diff(xs))
        fractions: NDArray[np.float64] = np.clip(covered / area, 0.0, 1.0)
        return fractions


def apply_rate(land_share: NDArray[np.float64], expansion_rate: float) -> NDArray[np.bool_]:
    """Obstacle cells by the expansion rate R (paper 2.1): land share >= R.

    Examples
    --------
    >>> apply_rate(np.array([[0.04, 0.05, 0.06]]), 0.05).tolist()
    [[False, True, True]]
    """
    if not 0.0 < expansion_rate <= 1.0:
        raise ParameterError(f"expansion rate {expansion_rate} is outside (0, 1]")
    return land_share >= expansion_rate - 1e-9


def coordination_cells(occupancy: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """T^h: free cells with an obstacle among their four edge neighbours (paper 2.1)."""
    occ = np.asarray(occupancy, dtype=bool)
    near = np.zeros_like(occ)
    near[1:, :] |= occ[:-1, :]
    near[:-1, :] |= occ[1:, :]
    near[:, 1:] |= occ[:, :-1]
    near[:, :-1] |= occ[:, 1:]
    coordination: NDArray[np.bool_] = near & ~occ
    return coordination


def water_regions(occupancy: NDArray[np.bool_]) -> WaterRegions:
    """4-connected regions of free cells and the largest one's share of free cells."""
    free = (~np.asarray(occupancy, dtype=bool)).view(np.uint8)
    count, labels = cv2.connectedComponents(free, connectivity=4)
    total = int(free.sum())
    if count <= 1 or total == 0:
        return WaterRegions(0, 0.0, labels.astype(np.int32))
    sizes = np.bincount(labels.ravel(), minlength=count)[1:]
    return WaterRegions(int(count - 1), float(sizes.max() / total), labels.astype(np.int32))


#: Pixels of a strip's rows when cells are formed strip by strip (the clearance's reach adds).
STRIP_PIXELS = 1 << 23


def clearance_reach_px(clearance_m: float, pixel_w_m: float, pixel_h_m: float) -> int:
    """Rows beyond which land cannot grow into a pixel by ``clearance_m`` metres."""
    if clearance_m <= 0:
        return 0
    return math.ceil(clearance_m / min(pixel_w_m, pixel_h_m, 0.5 * (pixel_w_m + pixel_h_m))) + 2


def build_cells(
    land: NDArray[np.bool_],
    layout: CellLayout,
    *,
    expansion_rate: float,
    clearance_m: float,
    pixel_w_m: float,
    pixel_h_m: float,
    strip_rows: int | None = None,
) -> CellArrays:
    """All per-cell arrays of a chart: land share, occupancy and T^h.

    Parameters
    ----------
    land : (H, W) bool
        Land pixels (image frame).
    layout : CellLayout
        The cell tiling.
    expansion_rate : float
        R in (0, 1] (paper 2.1).
    clearance_m : float
        Land grows by this many metres before aggregation.
    pixel_w_m, pixel_h_m : float
        Pixel ground size along x and y in metres.
    strip_rows : int, optional
        Rows grown and counted at a time (default: :data:`STRIP_PIXELS` over the width);
        each strip grows in a window reaching past it by the clearance, so the cells are
        the same for any strip size while the distance transform's memory is a strip's.

    Returns
    -------
    CellArrays
        ``land_fraction`` before clearance and the rate; ``occupancy`` after both.
    """
    if not (math.isfinite(clearance_m) and clearance_m >= 0):
        raise ParameterError(f"clearance {clearance_m} m is negative; give --clearance-m >= 0")
    height, width = land.shape
    rows = strip_rows or max(64, STRIP_PIXELS // max(1, width))
    reach = clearance_reach_px(clearance_m, pixel_w_m, pixel_h_m)
    land_sums = AreaSums(layout, width, height)
    grown_sums = AreaSums(layout, width, height)
    for top in range(0, height, rows):
        bottom = min(height, top + rows)
        land_sums.add(land[top:bottom], top)
        if clearance_m > 0:
            w0, w1 = max(0, top - reach), min(height, bottom + reach)
            grown = grow_land(land[w0:w1], clearance_m, pixel_w_m, pixel_h_m)
            grown_sums.add(grown[top - w0 : bottom - w0], top)
    land_share = land_sums.fractions()
    grown_share = grown_sums.fractions() if clearance_m > 0 else land_share
    occupancy = apply_rate(grown_share, expansion_rate)
    return CellArrays(occupancy, land_share.astype(np.float32), coordination_cells(occupancy))
