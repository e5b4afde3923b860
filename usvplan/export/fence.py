"""A geofence of the navigable water around a fleet's route, made from the chart grid.

The fence is one inclusion polygon (MISSION_FORMATS.md 2 and 3), the water
region the route lies in, cut to a corridor around every vessel's legs, traced
with ``cv2.findContours`` on the grid upsampled ``s`` times (so the outline runs
``0.5 / s`` cell inside the water's cell edges) and simplified with
``cv2.approxPolyDP``. The simplification tolerance is the largest of 1, 1/2,
1/4, 1/8 cell (then none) for which the polygon is valid (>= 3 distinct
vertices, first vertex not repeated, no self-intersection), holds every
waypoint of every vessel at least ``margin_m`` inside, and every leg inside.
Islands (holes of the region that are land) become exclusion polygons, kept
``margin_m`` away from every waypoint the same way; one that cannot be is left
out (the inclusion polygon alone still holds the route).
"Water" is the chart's water before the clearance was added (``land_fraction``
below the expansion rate, or a free cell), so the fence lets a vessel use the
clearance band but not cross land.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ChartError, SafetyError
from usvplan.frames import GeoFrame, grid_f_to_xy_m, xy_m_to_grid_f
from usvplan.types import Grid, LatLon, Track

LOG = logging.getLogger(__name__)

__all__ = [
    "Fence",
    "FencePolygon",
    "check_fence",
    "fence_problem",
    "polygon_self_intersects",
    "signed_distance_m",
    "water_fence",
]

#: Most vertices one fence polygon may have (ArduPilot stores the count in a uint8 param).
MAX_VERTICES = 255
_TOLERANCES_CELLS = (1.0, 0.5, 0.25, 0.125, 0.0)


@dataclass(frozen=True, slots=True)
class FencePolygon:
    """A fence polygon: WGS84 vertices (closed implicitly, first vertex not repeated)."""

    vertices: tuple[LatLon, ...]
    inclusion: bool = True

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise ValueError(f"a fence polygon needs >= 3 vertices, got {len(self.vertices)}")
        if self.vertices[0] == self.vertices[-1]:
            raise ValueError("a fence polygon must not repeat its first vertex")


@dataclass(frozen=True, slots=True)
class Fence:
    """A geofence: polygons in WGS84 degrees, and the margin (metres) it was built to keep."""

    polygons: tuple[FencePolygon, ...]
    margin_m: float

    @property
    def inclusions(self) -> tuple[FencePolygon, ...]:
        """The inclusion polygons."""
        return tuple(p for p in self.polygons if p.inclusion)


# --- plane geometry (metres) -------------------------------------------------------------------


def _edges(poly: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return poly, np.roll(poly, -1, axis=0)


def signed_distance_m(poly_xy_m: NDArray[np.float64], points_xy_m: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
    """Signed distance of points to a polygon's boundary: positive inside, negative outside.

    Parameters
    ----------
    poly_xy_m : (n, 2) float
        Polygon vertices (closed implicitly), plane metres.
    points_xy_m : (m, 2) float
        Points, plane metres.

    Returns
    -------
    (m,) float
        Metres; inside by the even-odd rule.
    """
    a, b = _edges(np.asarray(poly_xy_m, dtype=np.float64))
    p = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 1, 2)
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("mij,ij->mi", p - a, ab) / denom, 0.0, 1.0)
    nearest = a + t[..., None] * ab
    dist = np.sqrt(((p - nearest) ** 2).sum(axis=2)).min(axis=1)
    px, py = p[:, :, 0], p[:, :, 1]
    ay, by = a[:, 1], b[:, 1]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (py - ay) * (b[:, 0] - a[:, 0]) / (by - ay)
    inside = (np.count_nonzero(straddles & (px < x_cross), axis=1) % 2) == 1
    return np.asarray(np.where(inside, dist, -dist), dtype=np.float64)


def _segments_cross(a0: NDArray[np.float64], a1: NDArray[np.float64],
                    b0: NDArray[np.float64], b1: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Pairwise (len(a), len(b)) whether segments a0-a1 and b0-b1 meet (touching counts)."""
    def orient(p: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]
               ) -> NDArray[np.float64]:
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (
            q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    p0, p1 = a0[:, None, :], a1[:, None, :]
    q0, q1 = b0[None, :, :], b1[None, :, :]
    d1 = orient(q0, q1, p0)
    d2 = orient(q0, q1, p1)
    d3 = orient(p0, p1, q0)
    d4 = orient(p0, p1, q1)
    proper = (d1 * d2 <= 0) & (d3 * d4 <= 0)
    # collinear segments: require overlapping bounding boxes as well
    overlap_x = (np.minimum(p0[..., 0], p1[..., 0]) <= np.maximum(q0[..., 0], q1[..., 0])) & (
        np.minimum(q0[..., 0], q1[..., 0]) <= np.maximum(p0[..., 0], p1[..., 0]))
    overlap_y = (np.minimum(p0[..., 1], p1[..., 1]) <= np.maximum(q0[..., 1], q1[..., 1])) & (
        np.minimum(q0[..., 1], q1[..., 1]) <= np.maximum(p0[..., 1], p1[..., 1]))
    return proper & overlap_x & overlap_y


def polygon_self_intersects(poly: NDArray[np.float64]) -> bool:
    """Whether a closed polygon's edges meet anywhere except shared ends of neighbours.

    Also true when two vertices coincide.
    """
    pts = np.asarray(poly, dtype=np.float64)
    n = len(pts)
    if len(np.unique(pts, axis=0)) != n:
        return True
    a, b = _edges(pts)
    meets = _segments_cross(a, b, a, b)
    idx = np.arange(n)
    gap = np.abs(idx[:, None] - idx[None, :])
    neighbours = (gap <= 1) | (gap == n - 1)
    return bool(np.any(meets & ~neighbours))


def _legs_leave(poly: NDArray[np.float64], legs: Sequence[NDArray[np.float64]]) -> bool:
    """Whether any leg of any polyline crosses the polygon's boundary."""
    a, b = _edges(poly)
    for line in legs:
        if len(line) < 2:
            continue
        if np.any(_segments_cross(line[:-1], line[1:], a, b)):
            return True
    return False


# --- building ----------------------------------------------------------------------------------


def _upsample_factor(grid: Grid) -> int:
    return int(min(8, max(2, 1200 // max(grid.rows, grid.cols))))


def _track_polylines_xy(tracks: Sequence[Track]) -> list[NDArray[np.float64]]:
    return [np.array([[w.xy.x_m, w.xy.y_m] for w in t.waypoints], dtype=np.float64)
            for t in tracks]


def _region_mask(grid: Grid, lines_xy: list[NDArray[np.float64]], s: int, corridor_m: float
                 ) -> NDArray[np.uint8]:
    """Upsampled mask of the water component the route lies in, cut to the corridor."""
    water = (grid.land_fraction < grid.expansion_rate) | ~grid.occupancy
    water_up = np.kron(water.astype(np.uint8), np.ones((s, s), dtype=np.uint8))
    height, width = grid.rows * s, grid.cols * s
    route = np.zeros((height, width), dtype=np.uint8)
    seeds: list[tuple[int, int]] = []
    for line in lines_xy:
        cr = xy_m_to_grid_f(line, grid.rows, grid.cell_size_m) * s - 0.5
        fixed = np.round(cr * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(route, [fixed], False, 1, thickness=1, lineType=cv2.LINE_8, shift=4)
        for x, y in np.round(cr).astype(int):
            seeds.append((int(np.clip(y, 0, height - 1)), int(np.clip(x, 0, width - 1))))
    corridor_px = corridor_m / grid.cell_size_m * s
    dist = cv2.distanceTransform((1 - route).astype(np.uint8), cv2.DIST_L2, 5)
    region = (water_up.astype(bool) & (dist <= corridor_px)).astype(np.uint8)
    _, labels = cv2.connectedComponents(region, connectivity=4)
    seed_labels = {int(labels[r, c]) for r, c in seeds} - {0}
    if len(seed_labels) != 1:
        raise SafetyError(
            "the route's waypoints do not lie in one connected water region of the chart "
            f"({len(seed_labels)} regions); no fence can hold them"
        )
    mask: NDArray[np.uint8] = np.asarray(labels == seed_labels.pop(), dtype=np.uint8)
    return mask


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


def _problem(poly: NDArray[np.float64], names: Sequence[str],
             lines: Sequence[NDArray[np.float64]], margin_m: float, inclusion: bool = True
             ) -> str | None:
    """Why ``poly`` is not an acceptable fence polygon for the tracks, or None.

    An inclusion polygon must hold every waypoint ``margin_m`` inside; an
    exclusion polygon must keep every waypoint ``margin_m`` outside.
    """
    if len(poly) < 3 or len(poly) > MAX_VERTICES:
        return f"it has {len(poly)} vertices (allowed 3-{MAX_VERTICES})"
    if polygon_self_intersects(poly):
        return "it intersects itself"
    for name, line in zip(names, lines, strict=True):
        depth = signed_distance_m(poly, line) * (1.0 if inclusion else -1.0)
        worst = int(np.argmin(depth))
        if depth[worst] < margin_m:
            side = "inside" if inclusion else "outside"
            return (f"vessel {name!r} waypoint {worst} lies {depth[worst]:.2f} m {side} "
                    f"the polygon's edge, less than the margin {margin_m} m")
    if _legs_leave(poly, lines):
        return "a leg crosses its boundary"
    return None


def water_fence(
    grid: Grid,
    tracks: Sequence[Track],
    *,
    margin_m: float = 1.0,
    corridor_m: float | None = None,
) -> Fence:
    """The inclusion fence of the navigable water around every vessel's route.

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

    Returns
    -------
    Fence
        One inclusion polygon in WGS84 degrees, checked with :func:`check_fence`.

    Raises
    ------
    ChartError
        When the grid has no geo-reference.
    SafetyError
        When no valid polygon holds every waypoint with the margin (a waypoint
        lies closer than ``margin_m`` to land, or the route leaves the water).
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
    lines = _track_polylines_xy(tracks)
    mask = _region_mask(grid, lines, s, corridor)
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    outlines = [np.asarray(c, dtype=np.int32) for c in contours]
    outer = [i for i in range(len(outlines)) if hierarchy[0][i][3] == -1]
    top = max(outer, key=lambda i: cv2.contourArea(outlines[i]))
    frame = GeoFrame.for_grid(grid)
    inclusion = _simplified(outlines[top], s, grid, frame, tracks, lines, margin_m, True)
    polygons = [inclusion]
    water = (grid.land_fraction < grid.expansion_rate) | ~grid.occupancy
    for i in range(len(outlines)):
        if hierarchy[0][i][3] == top and _is_island(outlines[i], s, water):
            try:
                polygons.append(
                    _simplified(outlines[i], s, grid, frame, tracks, lines, margin_m, False))
            except SafetyError as exc:
                LOG.info("island outline left out of the fence: %s", exc)
    fence = Fence(tuple(polygons), margin_m)
    final = check_fence(fence, grid, tracks)
    if final is not None:
        raise SafetyError(f"the water fence fails its final check: {final}")
    return fence


def _is_island(contour: NDArray[np.int32], s: int, water: NDArray[np.bool_]) -> bool:
    """Whether a hole of the water region is land (not just water beyond the corridor)."""
    area_cells = cv2.contourArea(contour) / (s * s)
    if area_cells < 1.0:
        return False
    hole = np.zeros((water.shape[0] * s, water.shape[1] * s), dtype=np.uint8)
    cv2.fillPoly(hole, [contour], 1)
    land_up = np.kron((~water).astype(np.uint8), np.ones((s, s), dtype=np.uint8))
    inside = hole.astype(bool)
    return bool(land_up[inside].mean() >= 0.5) if inside.any() else False


def _simplified(contour: NDArray[np.int32], s: int, grid: Grid, frame: GeoFrame,
                tracks: Sequence[Track], lines: list[NDArray[np.float64]], margin_m: float,
                inclusion: bool) -> FencePolygon:
    """The most simplified acceptable polygon of ``contour``, in WGS84."""
    problem = "no outline found"
    for tol in _TOLERANCES_CELLS:
        poly = _candidate(contour, s, tol, grid)
        if poly is None:
            continue
        problem = _problem(poly, [t.name for t in tracks], lines, margin_m, inclusion) or ""
        if not problem:
            latlon = frame.xy_m_to_latlon(poly)
            return FencePolygon(tuple(LatLon(float(a), float(b)) for a, b in latlon), inclusion)
    kind = "inclusion" if inclusion else "exclusion"
    raise SafetyError(
        f"no valid {kind} fence polygon holds the route: {problem} (re-ingest the chart with "
        "a larger --clearance-m so routes keep off the water's edge)"
    )


def check_fence(fence: Fence, grid: Grid, tracks: Sequence[Track]) -> str | None:
    """Re-check a fence in lat/lon against the tracks; a sentence naming the problem, or None.

    Every polygon must be valid; inclusion polygons must hold every waypoint of
    every track at least ``fence.margin_m`` inside, exclusion polygons keep them
    that far outside (measured in the grid's plane frame after converting the
    fence's WGS84 vertices back); no leg may cross any polygon's edge.
    """
    routes = dict(zip((t.name for t in tracks), _track_polylines_xy(tracks), strict=True))
    return fence_problem(fence, GeoFrame.for_grid(grid), routes)


def fence_problem(fence: Fence, frame: GeoFrame, routes: Mapping[str, NDArray[np.float64]]
                  ) -> str | None:
    """Why ``fence`` does not hold the routes, or None (see :func:`check_fence`).

    Parameters
    ----------
    fence : Fence
        Polygons in WGS84 degrees.
    frame : GeoFrame
        The grid's frame, to measure in plane metres.
    routes : mapping of str to (n, 2) float
        Vessel name -> its waypoints in plane metres, in driving order.
    """
    if not fence.inclusions:
        return "the fence has no inclusion polygon"
    names, lines = list(routes), [np.asarray(v, dtype=np.float64) for v in routes.values()]
    for k, polygon in enumerate(fence.polygons):
        poly = frame.latlon_to_xy_m([[v.lat_deg, v.lon_deg] for v in polygon.vertices])
        problem = _problem(poly, names, lines, fence.margin_m, polygon.inclusion)
        if problem:
            kind = "inclusion" if polygon.inclusion else "exclusion"
            return f"{kind} polygon {k}: {problem}"
    return None
