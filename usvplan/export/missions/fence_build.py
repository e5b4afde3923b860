"""Build the geofence of the navigable water around a fleet's route from the chart grid.

ArduPilot's limits (:mod:`usvplan.export.missions.fence`): at most 255 vertices a polygon
and ``max_items`` (255 on released firmware) in the whole fence; several
inclusion polygons need ``FENCE_OPTIONS`` bit 1 (union) on the boat.

The fence is built in this order, the first that fits winning:

1. One inclusion polygon: the water region the route lies in, cut to a corridor
   around every vessel's legs, traced with ``cv2.findContours`` on the grid
   upsampled ``s`` times (so the outline runs ``0.5 / s`` cell inside the
   water's cell edges) and simplified with ``cv2.approxPolyDP``. The tolerance
   is the first of 1, 1/2, 1/4, 1/8 cell, none, then 2, 4, 8, 16, 32 cells for
   which the polygon is valid (3 to 255 vertices, first vertex not repeated, no
   self-intersection), holds every waypoint of every vessel at least
   ``margin_m`` inside and every leg inside. The coarse tolerances exist for
   winding channels whose faithful outline needs more than 255 vertices: the
   route's clearance from the water's edge is room the outline may be
   straightened into.
2. Several inclusion polygons along the route (when one needs too many
   vertices): every vessel's legs are cut into ``k`` runs of equal share of its
   own length (k = 2, 3, 4, 6, 8, 12, 16, 24, 32); run ``j`` of every vessel
   gets one polygon built as in 1 around those legs only, within
   ``max_items // k`` vertices (and 255). This pays when the boats store more
   than 255 items, or when one polygon's coarse outline cuts across a meander
   that a run's shorter outline does not reach. Neighbouring runs share a
   waypoint, which lies the margin inside both polygons, so each leg lies
   inside one polygon and the union holds the route; the boat needs
   ``FENCE_OPTIONS`` bit 1 (:attr:`Fence.needs_inclusion_union`).
3. Islands (holes of the route's water region that are land) become exclusion
   polygons, nearest the route first, each kept ``margin_m`` away from every
   waypoint the same way, as long as the fence items last; the others are left
   out (the inclusion polygons alone still hold the route).

Each polygon keeps within ``max_items`` together with the others; the default
:data:`~usvplan.export.missions.fence.MAX_FENCE_ITEMS` is what every released ArduPilot
4.x stores (``min(255, storage / 8)``).

When none fits, :func:`fit_fence` gives no fence and the reason, and the
missions are written without one (:class:`FenceOutcome`). A route that does not
lie in one connected water region is a :class:`SafetyError`, not a fence that
does not fit.

Every outline is traced in a window of the chart round the legs it holds (the legs'
bounding box grown by the corridor), upsampled there only: the region is cut to the
corridor, so it lies in the window whole and the outline is the whole chart's, at a
cost that grows with the route's length, not the chart's area (issue 23).

"Water" is the chart's water before the clearance was added (``land_fraction``
below the expansion rate, or a free cell), so the fence lets a vessel use the
clearance band but not cross land.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ChartError, SafetyError
from usvplan.export.missions.fence import (
    MAX_FENCE_ITEMS,
    MAX_VERTICES,
    Fence,
    FenceOutcome,
    FencePolygon,
    check_fence,
    polygon_problem,
    signed_distance_m,
    too_many_vertices,
    track_polylines_xy,
)
from usvplan.frames import GeoFrame, grid_f_to_xy_m, xy_m_to_grid_f
from usvplan.types import Grid, LatLon, Track

LOG = logging.getLogger(__name__)

__all__ = ["fit_fence", "water_fence"]

_TOLERANCES_CELLS = (1.0, 0.5, 0.25, 0.125, 0.0, 2.0, 4.0, 8.0, 16.0, 32.0)
_SPLITS = (2, 3, 4, 6, 8, 12, 16, 24, 32)


class _NoFit(Exception):
    """No polygon within the limits holds the legs; ``vertices`` when only the count failed."""

    def __init__(self, problem: str, *, vertices: bool) -> None:
        super().__init__(problem)
        self.problem = problem
        self.vertices = vertices
        self.outline_vertices = 0


def _upsample_factor(grid: Grid) -> int:
    return int(min(8, max(2, 1200 // max(grid.rows, grid.cols))))


def _water(grid: Grid) -> NDArray[np.bool_]:
    water: NDArray[np.bool_] = (grid.land_fraction < grid.expansion_rate) | ~grid.occupancy
    return water


@dataclass(frozen=True, slots=True)
class _Canvas:
    """What every outline of one fence is traced on: the grid, its upsampling and frame."""

    grid: Grid
    s: int
    corridor_m: float
    margin_m: float
    water: NDArray[np.bool_]
    frame: GeoFrame
    traced: list[int]  # chart cells upsampled so far (one counter, shared)


@dataclass(frozen=True, slots=True)
class _Mask:
    """An upsampled mask of a window of the chart; ``(x0, y0)`` its top-left, upsampled pixels."""

    mask: NDArray[np.uint8]
    x0: int
    y0: int


def _window(canvas: _Canvas, cr: NDArray[np.float64]) -> tuple[slice, slice]:
    """Chart cells (rows, cols) within the corridor (and two cells) of points ``(col_f, row_f)``."""
    grid = canvas.grid
    reach = canvas.corridor_m / grid.cell_size_m + 2.0
    lo = np.floor(cr.min(axis=0) - reach).astype(np.int64)
    hi = np.ceil(cr.max(axis=0) + reach).astype(np.int64) + 1
    c0, r0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
    c1, r1 = min(int(hi[0]), grid.cols), min(int(hi[1]), grid.rows)
    return slice(r0, max(r1, r0 + 1)), slice(c0, max(c1, c0 + 1))


def _route_mask(canvas: _Canvas, lines: Sequence[NDArray[np.float64]]) -> _Mask:
    """Upsampled mask of the water component the lines lie in, cut to the corridor.

    Only the window of :func:`_window` round the lines is upsampled: every pixel within
    the corridor of a line lies in it, and so does the component (it is cut to the corridor).

    Raises
    ------
    _NoFit
        When the lines' points lie in more than one such component.
    """
    grid, s = canvas.grid, canvas.s
    height, width = grid.rows * s, grid.cols * s
    grid_f = [xy_m_to_grid_f(line, grid.rows, grid.cell_size_m) for line in lines]
    rows, cols = _window(canvas, np.vstack(grid_f))
    x0, y0 = cols.start * s, rows.start * s
    water_up = np.kron(canvas.water[rows, cols].astype(np.uint8), np.ones((s, s), np.uint8))
    canvas.traced[0] += water_up.size // (s * s)
    route = np.zeros(water_up.shape, dtype=np.uint8)
    seeds: list[tuple[int, int]] = []
    for line_f in grid_f:
        cr = line_f * s - 0.5
        fixed = np.round(cr * 16).astype(np.int32).reshape(-1, 1, 2) - [16 * x0, 16 * y0]
        cv2.polylines(route, [fixed.astype(np.int32)], False, 1, thickness=1,
                      lineType=cv2.LINE_8, shift=4)  # fmt: skip
        for x, y in np.round(cr).astype(int):
            seeds.append((int(np.clip(y, 0, height - 1)) - y0, int(np.clip(x, 0, width - 1)) - x0))
    corridor_px = canvas.corridor_m / grid.cell_size_m * s
    dist = cv2.distanceTransform((1 - route).astype(np.uint8), cv2.DIST_L2, 5)
    region = (water_up.astype(bool) & (dist <= corridor_px)).astype(np.uint8)
    _, labels = cv2.connectedComponents(region, connectivity=4)
    seed_labels = {int(labels[r, c]) for r, c in seeds} - {0}
    if len(seed_labels) != 1:
        raise _NoFit(
            "the route's waypoints do not lie in one connected water region of the chart "
            f"({len(seed_labels)} regions); no fence can hold them", vertices=False)
    mask: NDArray[np.uint8] = np.asarray(labels == seed_labels.pop(), dtype=np.uint8)
    return _Mask(mask, x0, y0)


def _outline(found: _Mask) -> tuple[NDArray[np.int32], list[NDArray[np.int32]]]:
    """The outer contour of a mask's largest region and the contours of its holes.

    The contours are in the whole chart's upsampled pixels.
    """
    contours, hierarchy = cv2.findContours(found.mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    shift = np.array([found.x0, found.y0], dtype=np.int32)
    outlines = [np.asarray(c, dtype=np.int32) + shift for c in contours]
    outer = [i for i in range(len(outlines)) if hierarchy[0][i][3] == -1]
    top = max(outer, key=lambda i: cv2.contourArea(outlines[i]))
    holes = [outlines[i] for i in range(len(outlines)) if hierarchy[0][i][3] == top]
    return outlines[top], holes


def _candidate(contour: NDArray[np.int32], s: int, tol_cells: float, grid: Grid
               ) -> NDArray[np.float64] | None:
    if tol_cells > 0:
        approx = cv2.approxPolyDP(contour, tol_cells * s, True)
    else:
        approx = contour
    px = approx.reshape(-1, 2).astype(np.float64)
    keep = np.ones(len(px), dtype=bool)
    keep[1:] = np.any(px[1:] != px[:-1], axis=1)
    px = px[keep]
    if len(px) > 1 and np.all(px[0] == px[-1]):
        px = px[:-1]
    if len(px) < 3:
        return None
    colrow = (px + 0.5) / s
    return grid_f_to_xy_m(colrow, grid.rows, grid.cell_size_m)


def _simplified(canvas: _Canvas, contour: NDArray[np.int32], names: Sequence[str],
                lines: Sequence[NDArray[np.float64]], *, inclusion: bool, max_vertices: int
                ) -> FencePolygon:
    """The first acceptable simplification of ``contour`` (see the module), in WGS84.

    Raises
    ------
    _NoFit
        When no tolerance gives one; ``vertices`` is set when some failed on the count.
    """
    problem = "no outline found"
    counted = False
    for tol in _TOLERANCES_CELLS:
        poly = _candidate(contour, canvas.s, tol, canvas.grid)
        if poly is None:
            continue
        over = too_many_vertices(poly, max_vertices)
        counted = counted or over is not None
        problem = over or polygon_problem(poly, names, lines, canvas.margin_m, inclusion) or ""
        if not problem:
            latlon = canvas.frame.xy_m_to_latlon(poly)
            return FencePolygon(tuple(LatLon(float(a), float(b)) for a, b in latlon), inclusion)
    raise _NoFit(problem, vertices=counted)


def _runs(line: NDArray[np.float64], k: int) -> list[NDArray[np.float64]]:
    """A polyline cut into ``k`` runs of whole legs, by equal shares of its length.

    Run ``j`` holds the legs starting in the share ``[j/k, (j+1)/k)``; a run may be
    empty (a long leg fills its neighbours' shares); neighbours share a waypoint.
    """
    empty = np.empty((0, 2), dtype=np.float64)
    if len(line) < 2:
        return [line] + [empty] * (k - 1)
    ends = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    total = float(ends[-1])
    share = np.zeros(len(line) - 1, dtype=np.int64) if total <= 0 else np.minimum(
        k - 1, np.floor(k * ends[:-1] / total).astype(np.int64))
    runs = []
    for j in range(k):
        legs = np.flatnonzero(share == j)
        runs.append(line[legs[0]:legs[-1] + 2] if len(legs) else empty)
    return runs


def _split_inclusions(canvas: _Canvas, names: Sequence[str],
                      lines: Sequence[NDArray[np.float64]], k: int, max_items: int
                      ) -> list[FencePolygon]:
    """One inclusion polygon per run of every vessel's legs (see the module, step 2)."""
    per_run = [_runs(line, k) for line in lines]
    polygons = []
    for j in range(k):
        run_names = [n for n, runs in zip(names, per_run, strict=True) if len(runs[j])]
        run_lines = [runs[j] for runs in per_run if len(runs[j])]
        if not run_lines:
            continue
        outer, _ = _outline(_route_mask(canvas, run_lines))
        polygons.append(_simplified(canvas, outer, run_names, run_lines, inclusion=True,
                                    max_vertices=min(MAX_VERTICES, max_items // k)))
    return polygons


def _inclusions(canvas: _Canvas, outer: NDArray[np.int32], names: Sequence[str],
                lines: Sequence[NDArray[np.float64]], max_items: int) -> list[FencePolygon]:
    """One inclusion polygon if it fits, else the fewest runs that do (module steps 1-2)."""
    try:
        return [_simplified(canvas, outer, names, lines, inclusion=True,
                            max_vertices=min(MAX_VERTICES, max_items))]
    except _NoFit as exc:
        if not exc.vertices:
            raise
        first = exc
    for k in _SPLITS:
        if max_items // k < 3:
            break
        try:
            return _split_inclusions(canvas, names, lines, k, max_items)
        except _NoFit as exc:
            LOG.debug("fence in %d polygons does not fit: %s", k, exc.problem)
    LOG.debug("one polygon does not fit: %s", first.problem)
    raise _NoFit(f"the outline of the route's water needs more than "
                 f"{min(MAX_VERTICES, max_items)} vertices to hold every leg "
                 f"{canvas.margin_m:g} m inside, in one polygon or split in up to {_SPLITS[-1]} "
                 f"(the boats store {max_items} fence items)", vertices=True)


def _islands(canvas: _Canvas, holes: Sequence[NDArray[np.int32]], names: Sequence[str],
             lines: Sequence[NDArray[np.float64]], budget: int) -> list[FencePolygon]:
    """Exclusion polygons of the islands, nearest the route first, within ``budget`` items."""
    water = canvas.water
    points = np.vstack([line for line in lines if len(line)])
    found = []
    for k, hole in enumerate(holes):
        if not _is_island(hole, canvas.s, water):
            continue
        ring = _candidate(hole, canvas.s, 0.0, canvas.grid)
        if ring is None:
            continue
        found.append((float(np.min(np.abs(signed_distance_m(ring, points)))), k, hole))
    polygons: list[FencePolygon] = []
    for _, _, hole in sorted(found, key=lambda item: (item[0], item[1])):
        room = budget - sum(len(p.vertices) for p in polygons)
        if room < 3:
            LOG.info("island left out of the fence: no fence items left (%d in all)",
                     MAX_FENCE_ITEMS)
            continue
        try:
            polygons.append(_simplified(canvas, hole, names, lines, inclusion=False,
                                        max_vertices=min(MAX_VERTICES, room)))
        except _NoFit as exc:
            LOG.info("island outline left out of the fence: %s", exc.problem)
    return polygons


def _build(grid: Grid, tracks: Sequence[Track], margin_m: float, corridor_m: float | None,
           max_items: int, traced: list[int] | None = None) -> tuple[Fence, int]:
    """The fence (module steps 1-3) and the raw outline's vertex count; raises _NoFit.

    ``traced[0]`` is raised by the chart cells upsampled to trace outlines.
    """
    if grid.georef is None:
        raise ChartError(f"grid from {grid.source_name} has no geo-reference: no fence")
    if not tracks:
        raise ValueError("a fence needs at least one track")
    if not (math.isfinite(margin_m) and margin_m >= 0):
        raise ValueError(f"fence margin must be >= 0 m, got {margin_m}")
    corridor = corridor_m if corridor_m is not None else max(
        50.0, 4 * grid.cell_size_m, 4 * margin_m)
    s = _upsample_factor(grid)
    canvas = _Canvas(grid, s, corridor, margin_m, _water(grid), GeoFrame.for_grid(grid),
                     [0] if traced is None else traced)
    names = [t.name for t in tracks]
    lines = track_polylines_xy(tracks)
    try:
        outer, holes = _outline(_route_mask(canvas, lines))
    except _NoFit as exc:
        raise SafetyError(exc.problem) from None
    raw = len(outer)
    try:
        polygons = _inclusions(canvas, outer, names, lines, max_items)
        used = sum(len(p.vertices) for p in polygons)
        polygons += _islands(canvas, holes, names, lines, max_items - used)
        fence = Fence(tuple(polygons), margin_m)
        final = check_fence(fence, grid, tracks, max_items=max_items)
        if final is not None:
            raise _NoFit(f"the water fence fails its final check: {final}", vertices=False)
    except _NoFit as exc:
        exc.outline_vertices = raw
        raise
    return fence, raw


def water_fence(
    grid: Grid,
    tracks: Sequence[Track],
    *,
    margin_m: float = 1.0,
    corridor_m: float | None = None,
    max_items: int = MAX_FENCE_ITEMS,
) -> Fence:
    """The fence of the navigable water around every vessel's route (see the module).

    Parameters
    ----------
    grid : Grid
        The chart grid; must be geo-referenced.
    tracks : sequence of Track
        Every vessel's plan; each waypoint must lie ``margin_m`` inside the fence.
    margin_m : float, optional
        Least distance, metres, from any waypoint to the fence's edge.
    corridor_m : float, optional
        The fence keeps the water within this distance (metres) of any leg;
        default ``max(50 m, 4 cells, 4 * margin_m)``.
    max_items : int, optional
        Most vertices of all polygons together (the vehicle's fence storage).

    Returns
    -------
    Fence
        Inclusion polygon(s) then island exclusions, in WGS84 degrees, checked
        with :func:`check_fence`.

    Raises
    ------
    ChartError
        When the grid has no geo-reference.
    SafetyError
        When no fence within the limits holds every waypoint with the margin,
        or the route does not lie in one connected water region.
    """
    try:
        return _build(grid, tracks, margin_m, corridor_m, max_items)[0]
    except _NoFit as exc:
        raise SafetyError(
            f"no valid inclusion fence polygon holds the route: {exc.problem} (re-ingest the "
            "chart with a larger --clearance-m so routes keep off the water's edge)") from None


def fit_fence(
    grid: Grid,
    tracks: Sequence[Track],
    *,
    margin_m: float = 1.0,
    max_items: int = MAX_FENCE_ITEMS,
) -> FenceOutcome:
    """The fence for a run's missions, or no fence and why (a fence never sinks a plan).

    As :func:`water_fence`, except that when no fence within ArduPilot's limits
    holds the route the outcome has no fence and the reason, logged as one
    warning.

    Raises
    ------
    ChartError
        When the grid has no geo-reference.
    SafetyError
        When the route does not lie in one connected water region (it crosses land).
    """
    traced = [0]
    try:
        fence, raw = _build(grid, tracks, margin_m, None, max_items, traced)
    except _NoFit as exc:
        reason = f"no geofence within the boats' limits holds the route: {exc.problem}"
        LOG.warning("missions written without a geofence: %s", reason)
        return FenceOutcome(None, reason, exc.outline_vertices, max_items, traced[0])
    LOG.info("fence: %d inclusion and %d exclusion polygon(s), %d items (outline %d vertices)",
             len(fence.inclusions), len(fence.polygons) - len(fence.inclusions), fence.items,
             raw)
    if fence.needs_inclusion_union:
        LOG.warning("the geofence has %d inclusion polygons along the route: set FENCE_OPTIONS "
                    "bit 1 (union of inclusion areas) on the boats", len(fence.inclusions))
    return FenceOutcome(fence, None, raw, max_items, traced[0])


def _is_island(contour: NDArray[np.int32], s: int, water: NDArray[np.bool_]) -> bool:
    """Whether a hole of the water region is land (not just water beyond the corridor)."""
    area_cells = cv2.contourArea(contour) / (s * s)
    if area_cells < 1.0:
        return False
    # only the cells of the contour's bounding box (upsampled pixels x, y, width, height)
    x, y, w, h = cv2.boundingRect(contour)
    c0, r0 = x // s, y // s
    c1, r1 = min(-(-(x + w) // s), water.shape[1]), min(-(-(y + h) // s), water.shape[0])
    land_up = np.kron((~water[r0:r1, c0:c1]).astype(np.uint8), np.ones((s, s), dtype=np.uint8))
    hole = np.zeros(land_up.shape, dtype=np.uint8)
    cv2.fillPoly(hole, [contour - np.array([c0 * s, r0 * s], dtype=np.int32)], 1)
    inside = hole.astype(bool)
    return bool(land_up[inside].mean() >= 0.5) if inside.any() else False


