"""Geofence values, and the check that a fence holds a fleet's routes within ArduPilot's limits.

What ArduPilot accepts (``AC_PolyFence_loader``, ``MissionItemProtocol_Fence``;
MISSION_FORMATS.md 3): a polygon's vertex count travels as the uint8 param1 of
each MAV_CMD_NAV_FENCE_POLYGON_VERTEX_* item, so at most 255 vertices a polygon,
and the whole fence (every vertex of every polygon) is at most
``min(255, fence storage / 8)`` items (``AC_PolyFence_loader::max_items``), so at
most :data:`MAX_FENCE_ITEMS` = 255 in all. A vehicle is in breach inside any
exclusion polygon; with several inclusion polygons it is in breach outside *any*
of them unless ``FENCE_OPTIONS`` bit 1 ("union of inclusion areas") is set, when
it need only be inside one (``AC_PolyFence_loader::breached``). The fences
usvplan writes are built by :mod:`usvplan.export.missions.fence_build`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.frames import GeoFrame
from usvplan.types import Grid, LatLon, Track

__all__ = [
    "MAX_FENCE_ITEMS",
    "MAX_VERTICES",
    "Fence",
    "FenceOutcome",
    "FencePolygon",
    "check_fence",
    "fence_problem",
    "polygon_problem",
    "polygon_self_intersects",
    "signed_distance_m",
    "too_many_vertices",
    "track_polylines_xy",
]

#: Most vertices one fence polygon may have (ArduPilot stores the count in a uint8 param).
MAX_VERTICES = 255
#: Most fence items (all polygons' vertices) ArduPilot stores: ``min(255, storage / 8)``.
MAX_FENCE_ITEMS = 255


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

    @property
    def items(self) -> int:
        """Fence items on the vehicle: one per vertex of every polygon."""
        return sum(len(p.vertices) for p in self.polygons)

    @property
    def needs_inclusion_union(self) -> bool:
        """Whether the boat must treat its inclusion polygons as a union (FENCE_OPTIONS bit 1)."""
        return len(self.inclusions) > 1


@dataclass(frozen=True, slots=True)
class FenceOutcome:
    """The fence a run's missions carry, or why they carry none.

    Attributes
    ----------
    fence : Fence or None
        None when no fence within ArduPilot's limits holds the route.
    reason : str or None
        Why there is no fence (None when there is one).
    outline_vertices : int
        Vertices of the unsimplified outline of the route's water (0 if unknown).
    max_items : int
        The fence items the boats store, that the fence was fitted to.
    traced_cells : int
        Chart cells upsampled to trace every outline, together: the work, which grows
        with the route's length, not the chart's area (a debug stat, not in ``summary.json``).
    """

    fence: Fence | None
    reason: str | None = None
    outline_vertices: int = 0
    max_items: int = MAX_FENCE_ITEMS
    traced_cells: int = 0

    def record(self) -> dict[str, object]:
        """The ``fence`` entry of ``summary.json`` (plain JSON types)."""
        if self.fence is None:
            return {"written": False, "reason": self.reason,
                    "outline_vertices": self.outline_vertices, "max_items": self.max_items}
        return {
            "written": True,
            "inclusion_polygons": len(self.fence.inclusions),
            "exclusion_polygons": len(self.fence.polygons) - len(self.fence.inclusions),
            "items": self.fence.items,
            "max_items": self.max_items,
            "outline_vertices": self.outline_vertices,
            "margin_m": self.fence.margin_m,
            "needs_inclusion_union": self.fence.needs_inclusion_union,
        }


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




def too_many_vertices(poly: NDArray[np.float64], max_vertices: int) -> str | None:
    """Why a polygon's vertex count is outside ``3..max_vertices``, or None."""
    if len(poly) < 3 or len(poly) > max_vertices:
        return f"it has {len(poly)} vertices (allowed 3-{max_vertices})"
    return None


def polygon_problem(poly: NDArray[np.float64], names: Sequence[str],
             lines: Sequence[NDArray[np.float64]], margin_m: float, inclusion: bool = True
             ) -> str | None:
    """Why ``poly`` is not an acceptable fence polygon for the tracks, or None.

    An inclusion polygon must hold every waypoint ``margin_m`` inside; an
    exclusion polygon must keep every waypoint ``margin_m`` outside.
    """
    too_many = too_many_vertices(poly, MAX_VERTICES)
    if too_many:
        return too_many
    if polygon_self_intersects(poly):
        return "it intersects itself"
    for name, line in zip(names, lines, strict=True):
        if len(line) == 0:
            continue
        depth = signed_distance_m(poly, line) * (1.0 if inclusion else -1.0)
        worst = int(np.argmin(depth))
        if depth[worst] < margin_m:
            side = "inside" if inclusion else "outside"
            return (f"vessel {name!r} waypoint {worst} lies {depth[worst]:.2f} m {side} "
                    f"the polygon's edge, less than the margin {margin_m} m")
    if _legs_leave(poly, lines):
        return "a leg crosses its boundary"
    return None



def track_polylines_xy(tracks: Sequence[Track]) -> list[NDArray[np.float64]]:
    """Every track's waypoints as an (n, 2) array of plane metres, in driving order."""
    return [np.array([[w.xy.x_m, w.xy.y_m] for w in t.waypoints], dtype=np.float64)
            for t in tracks]



# --- checking ----------------------------------------------------------------------------------


def check_fence(fence: Fence, grid: Grid, tracks: Sequence[Track], *,
                max_items: int = MAX_FENCE_ITEMS) -> str | None:
    """Re-check a fence in lat/lon against the tracks; a sentence naming the problem, or None.

    See :func:`fence_problem`; measured in the grid's plane frame after
    converting the fence's WGS84 vertices back.
    """
    routes = dict(zip((t.name for t in tracks), track_polylines_xy(tracks), strict=True))
    return fence_problem(fence, GeoFrame.for_grid(grid), routes, max_items=max_items)


def _legs_held(poly: NDArray[np.float64], line: NDArray[np.float64], margin_m: float
               ) -> NDArray[np.bool_]:
    """Per leg of ``line``: both ends ``margin_m`` inside ``poly`` and no boundary crossing."""
    if len(line) < 2:
        line = np.vstack([line, line])
    deep = signed_distance_m(poly, line) >= margin_m
    a, b = _edges(poly)
    crosses = np.any(_segments_cross(line[:-1], line[1:], a, b), axis=1)
    held: NDArray[np.bool_] = deep[:-1] & deep[1:] & ~crosses
    return held


def fence_problem(fence: Fence, frame: GeoFrame, routes: Mapping[str, NDArray[np.float64]],
                  *, max_items: int = MAX_FENCE_ITEMS) -> str | None:
    """Why ``fence`` does not hold the routes, or None.

    Every polygon must be valid (3-255 vertices, not self-intersecting) and the
    fence at most ``max_items`` vertices in all; every leg of every
    route must lie inside one inclusion polygon (both ends ``fence.margin_m``
    inside it, never crossing its edge; with one inclusion polygon, every leg
    inside that one); every waypoint stays ``fence.margin_m`` outside every
    exclusion polygon and no leg crosses one.

    Parameters
    ----------
    fence : Fence
        Polygons in WGS84 degrees.
    frame : GeoFrame
        The grid's frame, to measure in plane metres.
    routes : mapping of str to (n, 2) float
        Vessel name -> its waypoints in plane metres, in driving order.
    max_items : int, optional
        Most fence items the vehicle stores (:data:`MAX_FENCE_ITEMS`).
    """
    if not fence.inclusions:
        return "the fence has no inclusion polygon"
    if fence.items > max_items:
        return f"it has {fence.items} vertices in all (the boats store {max_items})"
    names, lines = list(routes), [np.asarray(v, dtype=np.float64) for v in routes.values()]
    inclusions = []
    for k, polygon in enumerate(fence.polygons):
        poly = frame.latlon_to_xy_m([[v.lat_deg, v.lon_deg] for v in polygon.vertices])
        kind = "inclusion" if polygon.inclusion else "exclusion"
        problem = too_many_vertices(poly, MAX_VERTICES) or (
            "it intersects itself" if polygon_self_intersects(poly) else None)
        if problem is None and not polygon.inclusion:
            problem = polygon_problem(poly, names, lines, fence.margin_m, inclusion=False)
        if problem:
            return f"{kind} polygon {k}: {problem}"
        if polygon.inclusion:
            inclusions.append((k, poly))
    for name, line in zip(names, lines, strict=True):
        if len(line) == 0:
            continue
        held = np.any([_legs_held(poly, line, fence.margin_m) for _, poly in inclusions], axis=0)
        if not np.all(held):
            leg = int(np.argmin(held))
            if len(inclusions) == 1:
                return (f"inclusion polygon {inclusions[0][0]}: vessel {name!r} leg {leg} is not "
                        f"inside it with the margin {fence.margin_m} m")
            return (f"vessel {name!r} leg {leg} lies inside none of the {len(inclusions)} "
                    f"inclusion polygons with the margin {fence.margin_m} m")
    return None
