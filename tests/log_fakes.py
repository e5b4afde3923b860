"""Hand-made inputs for the exporter tests: a geo-referenced grid, a fleet plan, a simulation.

The planner is written elsewhere; these values are built directly from the shared types.
"""

from __future__ import annotations

import math

import numpy as np

from usvplan.frames import cells_to_xy_m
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
    PlaneXY,
    SimulationResult,
    Track,
    VesselTrace,
    Waypoint,
)

LAT0, LON0 = 30.5, 114.3


def make_grid(rows: int = 20, cols: int = 30, cell_m: float = 10.0, *, geo: bool = True) -> Grid:
    """A river: land along the top and bottom edges, an island with a pond, a speck."""
    occ = np.zeros((rows, cols), dtype=bool)
    occ[:3, :] = True
    occ[-3:, :] = True
    occ[8:13, 10:16] = True  # island ...
    occ[10, 12] = False  # ... with a pond
    occ[6, 24] = True  # a speck
    land = occ.astype(np.float32)
    free = ~occ
    near = np.zeros_like(occ)
    near[1:, :] |= occ[:-1, :]
    near[:-1, :] |= occ[1:, :]
    near[:, 1:] |= occ[:, :-1]
    near[:, :-1] |= occ[:, 1:]
    georef = None
    if geo:
        dlon = cell_m / (111_320.0 * math.cos(math.radians(LAT0)))
        dlat = cell_m / 110_860.0
        georef = GeoRef("EPSG:4326", (LON0, dlon, 0.0, LAT0 + rows * dlat, 0.0, -dlat))
    return Grid(
        occupancy=occ,
        land_fraction=land,
        coordination=near & free,
        cell_size_m=cell_m,
        cell_px=4.0 if geo else None,
        expansion_rate=0.5,
        clearance_m=0.0,
        georef=georef,
        source_name="river.png" if geo else "river.txt",
        source_sha256="0" * 64,
        default_start=Cell(5, 1),
        default_goal=Cell(rows - 5, cols - 2),
    )


def straight_cells(row: int, col0: int, col1: int) -> np.ndarray:
    """Cells of a straight eastward run along ``row``."""
    cols = np.arange(col0, col1 + 1)
    return np.stack([np.full_like(cols, row), cols], axis=1)


def make_track(name: str, role: str, cells: np.ndarray, grid: Grid, speed: float = 1.0) -> Track:
    """A track through the cell centres, one tick per cell at ``speed`` m/s."""
    xy = cells_to_xy_m(cells, grid.rows, grid.cell_size_m)
    times = np.arange(len(cells)) * grid.cell_size_m / speed
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    waypoints = tuple(
        Waypoint(xy=PlaneXY(*p), t_s=float(t), speed_mps=0.0 if k == 0 else speed)
        for k, (p, t) in enumerate(zip(xy[[0, -1]].tolist(), times[[0, -1]], strict=True))
    )
    return Track(
        name=name,
        role=role,  # type: ignore[arg-type]
        cells=CellPath(cells),
        times_s=times,
        track_xy_m=xy,
        waypoints=waypoints,
        length_raw_m=length,
        length_m=length,
        turns_raw=0,
        turns=0,
    )


def make_history(n: int = 5) -> tuple[IterationRecord, ...]:
    """A convergence history; iteration 2 has no arrivals (no best path)."""
    records = []
    for k in range(n):
        none = k == 2
        cells = np.concatenate([straight_cells(5, 1, 12), straight_cells(6, 13, 14)])
        records.append(
            IterationRecord(
                iteration=k + 1,
                best_index=None if none else 40.0 - k,
                mean_index=None if none else 55.0 - 2 * k,
                best_length=None if none else 30.0 - k,
                best_turns=None if none else 3,
                arrived=0 if none else 30 + k,
                dead=5,
                ants=50,
                best_cells_rc=None if none else cells,
            )
        )
    return tuple(records)


def make_plan(grid: Grid) -> FleetPlan:
    """Three vessels on straight parallel tracks (leader first)."""
    formation = Formation(
        name="line",
        followers=(
            FollowerSlot("usv1", math.pi / 2, 1.0),
            FollowerSlot("usv 2", -math.pi / 2, 1.0),
        ),
    )
    tracks = (
        make_track("leader", "leader", straight_cells(5, 1, 28), grid),
        make_track("usv1", "follower", straight_cells(4, 1, 28), grid),
        make_track("usv 2", "follower", straight_cells(6, 1, 28), grid),
    )
    metrics = FleetMetrics(
        runtime_s=1.0,
        iterations=5,
        best_iteration=4,
        arrival_rate=0.7,
        min_separation_m=10.0,
        min_clearance_m=5.0,
        formation_error_mean_m=0.5,
        formation_error_max_m=1.0,
        out_of_formation_share=0.0,
    )
    return FleetPlan(
        formation=formation,
        tracks=tracks,
        metrics=metrics,
        convergence=make_history(),
        parameters={"ants": 50, "alpha": 1.0, "tau_max": math.inf},
        seed=7,
    )


def make_simulation(plan: FleetPlan, dt_s: float = 0.1) -> SimulationResult:
    """Every vessel moves east along its track at 1 m/s, sampled every ``dt_s`` seconds."""
    traces = []
    t_end = float(plan.tracks[0].times_s[-1])
    t = np.arange(0.0, t_end + 1e-9, dt_s)
    for track in plan.tracks:
        x0, y0 = track.track_xy_m[0]
        xy = np.stack([x0 + t * 1.0, np.full_like(t, y0)], axis=1)
        traces.append(
            VesselTrace(
                name=track.name,
                t_s=t,
                xy_m=xy,
                heading_rad=np.zeros_like(t),
                speed_mps=np.ones_like(t),
            )
        )
    err = 0.2 + 0.1 * np.sin(t / 10.0)
    return SimulationResult(
        traces=tuple(traces),
        t_s=t,
        formation_error_m=err,
        separation_m=np.full_like(t, 10.0),
        min_separation_m=10.0,
        min_clearance_m=5.0,
        violations=(),
    )
