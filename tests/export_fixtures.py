"""Hand-made grids and fleet plans for the exporter tests (no planner involved).

A 20 x 30 river reach of 10 m cells, geo-referenced in EPSG:4326 near 30.5 N
114.3 E: land in rows 0-2 and 17-19, an island at rows 8-11, cols 12-17. Two
vessels run straight down the channels either side of the island.
"""

from __future__ import annotations

import math

import numpy as np

from usvplan.frames import GeoFrame, cells_to_xy_m
from usvplan.types import (
    Cell,
    CellPath,
    FleetMetrics,
    FleetPlan,
    FollowerSlot,
    Formation,
    GeoRef,
    Grid,
    IterationRecord,
    LatLon,
    PlaneXY,
    Track,
    Waypoint,
)

CELL_M = 10.0
ROWS, COLS = 20, 30
LAT0, LON0 = 30.5, 114.3
DEG_LAT_PER_M = 1.0 / 110_850.0
DEG_LON_PER_M = 1.0 / (111_320.0 * math.cos(math.radians(LAT0)))


def make_occupancy() -> np.ndarray:
    occ = np.zeros((ROWS, COLS), dtype=bool)
    occ[:3, :] = True
    occ[17:, :] = True
    occ[8:12, 12:18] = True
    return occ


def make_grid(*, geo: bool = True, occupancy: np.ndarray | None = None) -> Grid:
    occ = make_occupancy() if occupancy is None else occupancy
    georef = None
    if geo:
        georef = GeoRef(
            "EPSG:4326",
            (LON0, CELL_M * DEG_LON_PER_M, 0.0, LAT0, 0.0, -CELL_M * DEG_LAT_PER_M),
        )
    return Grid(
        occupancy=occ,
        land_fraction=occ.astype(np.float32),
        coordination=np.zeros_like(occ),
        cell_size_m=CELL_M if geo else 1.0,
        cell_px=10.0 if geo else None,
        expansion_rate=0.5,
        clearance_m=0.0,
        georef=georef,
        source_name="reach.png" if geo else "reach.txt",
        source_sha256="0" * 64,
        default_start=Cell(5, 2),
        default_goal=Cell(5, 27),
    )


def make_track(
    grid: Grid,
    name: str,
    role: str,
    points_xy_m: list[tuple[float, float]],
    speeds_mps: list[float] | float = 1.0,
    *,
    t0_s: float = 0.0,
    max_speed_mps: float = 1.5,
) -> Track:
    """A track through ``points_xy_m`` (plane metres) at the given leg speeds."""
    pts = np.asarray(points_xy_m, dtype=float)
    n = len(pts)
    speeds = [speeds_mps] * (n - 1) if isinstance(speeds_mps, float | int) else speeds_mps
    frame = GeoFrame.for_grid(grid) if grid.georef is not None else None
    latlon = frame.xy_m_to_latlon(pts) if frame is not None else None
    times = [t0_s]
    for k in range(1, n):
        times.append(times[-1] + float(np.hypot(*(pts[k] - pts[k - 1]))) / speeds[k - 1])
    wps = tuple(
        Waypoint(
            PlaneXY(float(pts[k, 0]), float(pts[k, 1])),
            times[k],
            0.0 if k == 0 else float(speeds[k - 1]),
            None if latlon is None else LatLon(float(latlon[k, 0]), float(latlon[k, 1])),
        )
        for k in range(n)
    )
    rows = np.floor(grid.rows - pts[:, 1] / grid.cell_size_m).astype(int)
    cols = np.floor(pts[:, 0] / grid.cell_size_m).astype(int)
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    return Track(
        name=name,
        role=role,  # type: ignore[arg-type]
        cells=CellPath(np.stack([rows, cols], axis=1)),
        times_s=np.asarray(times),
        track_xy_m=pts,
        waypoints=wps,
        length_raw_m=length * 1.1,
        length_m=length,
        turns_raw=4,
        turns=max(0, n - 2),
        max_speed_mps=max_speed_mps,
    )


def centre(grid: Grid, row: int, col: int) -> tuple[float, float]:
    x, y = cells_to_xy_m([[row, col]], grid.rows, grid.cell_size_m)[0]
    return float(x), float(y)


def channel_tracks(grid: Grid) -> tuple[Track, Track]:
    """Leader north of the island (row 5), follower south (row 14), same clock."""
    n_pts = [centre(grid, 5, c) for c in (2, 8, 20, 27)]
    # an arc-like run of close samples (1 m apart) that the exporter must thin
    x8, y8 = n_pts[1]
    dense = [(x8 + k * 1.0, y8) for k in range(1, 6)]
    leader_pts = [n_pts[0], n_pts[1], *dense, n_pts[2], n_pts[3]]
    leader = make_track(grid, "leader", "leader", leader_pts, 1.0)
    s_pts = [centre(grid, 14, c) for c in (2, 14, 27)]
    follower = make_track(grid, "f1", "follower", s_pts, [1.0, 1.25])
    return leader, follower


def make_plan(tracks: tuple[Track, ...], *, min_separation_m: float = 20.0) -> FleetPlan:
    formation = Formation(
        "pair",
        tuple(FollowerSlot(t.name, math.pi / 2, 1.0) for t in tracks[1:]),
        leader_name=tracks[0].name,
    )
    metrics = FleetMetrics(
        runtime_s=1.5, iterations=3, best_iteration=2, arrival_rate=0.8,
        min_separation_m=90.0 if len(tracks) > 1 else None, min_clearance_m=5.0,
        formation_error_mean_m=1.0, formation_error_max_m=3.0, out_of_formation_share=0.1,
    )
    convergence = tuple(
        IterationRecord(i, 30.0 - i, 35.0 - i, 29.0, 1, 8, 2, 10) for i in range(3)
    )
    params = {"ants": 10, "alpha": 1.0, "tau_max": float("inf"), "min_separation_m":
              min_separation_m, "spacing_m": 40.0}
    return FleetPlan(formation, tracks, metrics, convergence, params, seed=7)


def meander_grid(rows: int, cols: int, amplitude: float, period: float, half_width: float
                 ) -> tuple[Grid, np.ndarray]:
    """A winding channel of 10 m cells: centreline row = rows/2 + A sin(col / period).

    Returns the grid and the centreline as (n, 2) plane metres sampled every 1/8 cell
    along x, away from the chart's left and right edges.
    """
    import cv2

    ss = 8
    xs = np.linspace(0.0, cols - 1.0, (cols - 1) * ss + 1)
    ys = rows / 2 + amplitude * np.sin(xs / period)
    water = np.zeros((rows * ss, cols * ss), dtype=np.uint8)
    line = np.round(np.stack([(xs + 0.5) * ss, (ys + 0.5) * ss], 1) * 16).astype(np.int32)
    cv2.polylines(water, [line.reshape(-1, 1, 2)], False, 1,
                  thickness=int(2 * half_width * ss), lineType=cv2.LINE_8, shift=4)
    share = water.reshape(rows, ss, cols, ss).mean(axis=(1, 3))
    grid = make_grid(occupancy=share < 0.5)
    keep = (xs > 3) & (xs < cols - 4)
    xy = np.stack([(xs[keep] + 0.5) * CELL_M, (rows - ys[keep] - 0.5) * CELL_M], axis=1)
    return grid, xy


def meander_track(grid: Grid, centreline_xy_m: np.ndarray, *, step: int = 16,
                  name: str = "leader") -> Track:
    """A lone vessel down the centreline, a waypoint every ``step`` samples."""
    pts = centreline_xy_m[::step]
    return make_track(grid, name, "leader", [(float(x), float(y)) for x, y in pts], 1.0)
