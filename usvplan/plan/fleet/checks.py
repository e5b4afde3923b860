"""The fleet's last stage: the exact safety gate, then the tracks and metrics of the plan.

:func:`gate` runs the final checks on the timed tracks of either follower
strategy (:mod:`usvplan.plan.fleet.stage`): no track touches an obstacle
cell, no two vessels come closer than the minimum separation at any time
(:func:`usvplan.plan.safety.checks.check_fleet`, exact between breakpoints), and no leg
is faster than its vessel's top speed (:func:`usvplan.plan.fleet.timing.check_leg_speeds`).
Any failure raises :class:`~usvplan.errors.SafetyError`, so nothing is
exported. :func:`plan_tracks` and :func:`plan_metrics` then assemble the
:class:`~usvplan.types.Track` per vessel and the run's
:class:`~usvplan.types.FleetMetrics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from usvplan.frames import GeoFrame
from usvplan.plan.fleet.ground_speed import Flow, check_water_speeds
from usvplan.plan.fleet.setup import FleetSetup
from usvplan.plan.fleet.stage import FleetMotion
from usvplan.plan.fleet.timing import TimedTrack, check_leg_speeds
from usvplan.plan.safety.checks import FleetSafety, check_fleet
from usvplan.types import CellPath, Grid, LatLon, PlaneXY, Track, Waypoint


def gate(grid: Grid, motion: FleetMotion, setup: FleetSetup) -> FleetSafety:
    """The exact safety checks of the timed tracks (land, separation, leg speeds).

    Raises
    ------
    SafetyError
        A track touches an obstacle cell, two vessels come closer than the
        minimum separation, or a leg is faster than its vessel's top speed.
    """
    safety = check_fleet(grid, motion.timed, setup.sep_cells * setup.cell_m)
    flow = Flow.of_grid(grid)
    if flow is None:
        check_leg_speeds(motion.timed)
    else:  # ground speeds: the top speed bounds the speed through the water
        check_water_speeds(motion.timed, flow)
    return safety


def _waypoints(timed: TimedTrack, geo: GeoFrame | None) -> tuple[Waypoint, ...]:
    """The timed vertices as waypoints, with lat/lon where the chart is geo-referenced."""
    xy, ts, speed = timed.xy_m, timed.t_s, timed.speed_mps
    lat = geo.xy_m_to_latlon(xy) if geo is not None else None
    out = []
    for k in range(xy.shape[0]):
        ll = None if lat is None else LatLon(float(lat[k, 0]), float(lat[k, 1]))
        out.append(
            Waypoint(PlaneXY(float(xy[k, 0]), float(xy[k, 1])), float(ts[k]), float(speed[k]), ll)
        )
    return tuple(out)


def plan_tracks(grid: Grid, motion: FleetMotion, names: Sequence[str],
                speeds_mps: Sequence[float]) -> tuple[Track, ...]:  # fmt: skip
    """One :class:`~usvplan.types.Track` per vessel (leader first) from the checked motion."""
    geo = GeoFrame.for_grid(grid) if grid.georef is not None else None
    tracks = []
    for v, name in enumerate(names):
        track = motion.timed[v]
        steps = np.diff(track.xy_m, axis=0)
        tracks.append(
            Track(
                name=name,
                role="leader" if v == 0 else "follower",
                cells=CellPath(motion.cells_rc[:, v, :]),
                times_s=motion.tick_times_s,
                track_xy_m=track.xy_m,
                waypoints=_waypoints(track, geo),
                length_raw_m=motion.length_raw_m[v],
                length_m=float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
                turns_raw=motion.turns_raw[v],
                turns=motion.turns[v],
                max_speed_mps=speeds_mps[v],
            )
        )
    return tuple(tracks)


def clearance_m(grid: Grid, land_m: float, timed: Sequence[TimedTrack]) -> float:
    """Clearance to land, or (no land on the chart) to the grid's edge, metres."""
    if math.isfinite(land_m):
        return float(land_m)
    w = grid.cols * grid.cell_size_m
    h = grid.rows * grid.cell_size_m
    best = math.inf
    for tr in timed:
        x, y = tr.xy_m[:, 0], tr.xy_m[:, 1]
        best = min(best, float(np.min(np.minimum.reduce([x, y, w - x, h - y]))))
    return best


def tick_weights_s(t_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """The stretch of the voyage each tick stands for: half the gap to each neighbour, seconds.

    The ends stand for a whole gap (as if the ticks went on at the same step),
    so evenly spaced ticks weigh the same and a time-weighted mean is the plain
    mean; where the ticks crowd (the union of several vessels' own clocks, a
    time gap apart) each counts for the time it covers, not once.

    Examples
    --------
    >>> tick_weights_s(np.array([0.0, 1.0, 2.0])).tolist()
    [1.0, 1.0, 1.0]
    >>> tick_weights_s(np.array([0.0, 1.0, 1.1, 2.1])).tolist()
    [1.0, 0.55, 0.55, 1.0]
    """
    t = np.asarray(t_s, dtype=np.float64)
    if t.shape[0] < 2:
        return np.ones(t.shape[0])
    gaps = np.diff(t)
    ext = np.concatenate([gaps[:1], gaps, gaps[-1:]])
    return np.asarray(0.5 * (ext[:-1] + ext[1:]), dtype=np.float64)


def time_mean(values: NDArray[np.generic], t_s: NDArray[np.float64]) -> float:
    """Mean over the voyage's time and its followers of ``values`` (ticks x followers).

    Of a boolean mask: the share of the time it holds.
    """
    m = np.asarray(values, dtype=np.float64).reshape(np.shape(t_s)[0], -1)
    w = tick_weights_s(t_s)
    return float((w @ m).sum() / (w.sum() * m.shape[1]))


def formation_figures(motion: FleetMotion, tolerance_m: float) -> tuple[float, float, float]:
    """Formation error mean (over time) and max, metres, and the share of time out of formation.

    Each tick counts for the time it covers (:func:`tick_weights_s`).
    """
    err = motion.formation_error_m
    if err.size == 0:
        return 0.0, 0.0, 0.0
    t = motion.tick_times_s
    return time_mean(err, t), float(err.max()), time_mean(err > tolerance_m, t)
