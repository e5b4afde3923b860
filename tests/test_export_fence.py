from __future__ import annotations

import math

import numpy as np
import pytest
from export_fixtures import (
    DEG_LAT_PER_M,
    DEG_LON_PER_M,
    channel_tracks,
    make_grid,
    make_track,
)
from matplotlib.path import Path as MplPath

from usvplan.errors import ChartError, SafetyError
from usvplan.export.missions.fence import (
    check_fence,
    polygon_self_intersects,
    signed_distance_m,
)
from usvplan.export.missions.fence_build import water_fence
from usvplan.frames import cells_to_xy_m


def _local_m(latlon: np.ndarray) -> np.ndarray:
    """Independent equirectangular metres around the fixture's origin (no usvplan code)."""
    return np.stack([(latlon[:, 1] - 114.3) / DEG_LON_PER_M,
                     (latlon[:, 0] - 30.5) / DEG_LAT_PER_M], axis=1)


def _brute_self_intersects(poly: np.ndarray) -> bool:
    n = len(poly)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            p, q = poly[i], poly[(i + 1) % n]
            r, s = poly[j], poly[(j + 1) % n]
            if cross(p, q, r) * cross(p, q, s) < 0 and cross(r, s, p) * cross(r, s, q) < 0:
                return True
    return False


def _assert_fence_holds(fence, tracks, margin_m):
    inclusion = [p for p in fence.polygons if p.inclusion]
    assert len(inclusion) == 1
    for polygon in fence.polygons:
        ll = np.array([[v.lat_deg, v.lon_deg] for v in polygon.vertices])
        assert len(ll) >= 3 and not np.array_equal(ll[0], ll[-1])
        assert len(np.unique(ll, axis=0)) == len(ll)
        xy = _local_m(ll)
        assert not _brute_self_intersects(xy)
        path = MplPath(xy)
        for t in tracks:
            pts = _local_m(np.array([[w.latlon.lat_deg, w.latlon.lon_deg] for w in t.waypoints]))
            inside = path.contains_points(pts)
            edges = np.roll(xy, -1, axis=0) - xy
            for p, is_in in zip(pts, inside, strict=True):
                assert is_in == polygon.inclusion, (t.name, p)
                tt = np.clip(np.einsum("ij,ij->i", p - xy, edges)
                             / np.einsum("ij,ij->i", edges, edges), 0, 1)
                d = np.min(np.hypot(*(xy + tt[:, None] * edges - p).T))
                assert d >= margin_m * 0.99, (t.name, p, d)


def test_fence_holds_every_waypoint_with_margin():
    grid = make_grid()
    tracks = channel_tracks(grid)
    fence = water_fence(grid, tracks, margin_m=2.0)
    _assert_fence_holds(fence, tracks, 2.0)
    assert check_fence(fence, grid, tracks) is None
    # the island in the middle is an exclusion polygon
    assert [p.inclusion for p in fence.polygons] == [True, False]


def test_fence_follows_the_water():
    grid = make_grid()
    tracks = channel_tracks(grid)
    fence = water_fence(grid, tracks, margin_m=1.0)
    inc = np.array([[v.lat_deg, v.lon_deg] for v in fence.polygons[0].vertices])
    # land rows 0-2 and 17-19: the fence stays within the channel, rows 3..16
    lat_top = 30.5 - 3 * 10 * DEG_LAT_PER_M
    lat_bottom = 30.5 - 17 * 10 * DEG_LAT_PER_M
    assert inc[:, 0].max() <= lat_top + 1e-9
    assert inc[:, 0].min() >= lat_bottom - 1e-9


def _meander_grid():
    rows, cols = 60, 80
    occ = np.ones((rows, cols), dtype=bool)
    centre = []
    for c in range(cols):
        r = 30 + 15 * math.sin(c / 9.0)
        centre.append(r)
        occ[int(r) - 4:int(r) + 5, c] = False
    return make_grid(occupancy=occ), centre


def test_fence_on_a_meandering_river():
    grid, centre = _meander_grid()
    pts = cells_to_xy_m([[int(centre[c]), c] for c in range(2, 78, 3)], grid.rows, 10.0)
    track = make_track(grid, "leader", "leader", [tuple(p) for p in pts], 1.0)
    fence = water_fence(grid, [track], margin_m=3.0)
    _assert_fence_holds(fence, [track], 3.0)
    assert 3 <= len(fence.polygons[0].vertices) <= 255


def test_impossible_margin_is_a_safety_error():
    grid = make_grid()
    tracks = channel_tracks(grid)
    with pytest.raises(SafetyError, match="margin"):
        water_fence(grid, tracks, margin_m=40.0, corridor_m=80.0)


def test_route_over_land_has_no_fence():
    grid = make_grid()
    x0, y0 = cells_to_xy_m([[5, 2]], grid.rows, 10.0)[0]
    x1, y1 = cells_to_xy_m([[14, 2]], grid.rows, 10.0)[0]
    # a wall across rows 8-11 splits the two channels: no single water region holds both
    occ = grid.occupancy.copy()
    occ[8:12, :] = True
    walled = make_grid(occupancy=occ)
    t = make_track(walled, "x", "leader", [(x0, y0), (x1, y1)], 1.0)
    with pytest.raises(SafetyError, match="connected water region"):
        water_fence(walled, [t])


def test_text_grid_has_no_fence():
    grid = make_grid(geo=False)
    t = make_track(grid, "x", "leader", [(2.5, 14.5), (20.5, 14.5)], 1.0)
    with pytest.raises(ChartError):
        water_fence(grid, [t])


def test_geometry_helpers():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    d = signed_distance_m(square, np.array([[5.0, 5.0], [1.0, 5.0], [-2.0, 5.0]]))
    assert d.tolist() == pytest.approx([5.0, 1.0, -2.0])
    assert not polygon_self_intersects(square)
    bowtie = np.array([[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]])
    assert polygon_self_intersects(bowtie)
    assert polygon_self_intersects(np.array([[0, 0], [1, 0], [1, 1], [1, 0.0]]))
