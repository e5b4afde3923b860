"""The leader's route smoothed as a lone vessel's: pulled taut, tangent arcs, the track clearance.

The colony's cell path is pruned to its shortest in-sight subsequence, pulled
taut and its corners rounded by tangent-point arcs (paper section 5: eq. 20-25,
with our shortest pruning and taut string, :func:`usvplan.plan.track.smooth.smooth_cells`),
every leg, taut leg and arc chord keeping the band of ``track_clearance_cells``
(5 % wider, as ``--fleet single`` does). The followers of the ``track``
strategy are then offsets of this track, so the whole fleet is as short and as
straight as a lone vessel.

In a current (issue 19) every stage minimises travel time instead of length at the
planned speed through the water (:class:`usvplan.plan.current.Water`): pruning and the taut
string take no shortcut that is slower in the current, and the smoothing keeps the
fastest candidate, so the colony's time-optimal path is not smoothed back to the shortest.
Two more candidates compete on time there: the colony's path refined for time in a
corridor round it (:func:`usvplan.plan.colony.refine.refine_in_corridor`), and each taut
track moved off the taut string into the slack water by the banks
(:func:`usvplan.plan.track.taut.descend_for_time`); the fastest that keeps the clearance
is taken.

The result is checked exactly (:func:`usvplan.plan.safety.checks.min_clearance_m`
against the obstacle cells): the band test is exact between cell centres but
not at a vertex that slid off one, so when the exact clearance falls short the
route steps back to less smoothing, one level at a time (:data:`LEVELS`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from usvplan.frames import cells_to_xy_m
from usvplan.plan.colony.refine import refine_in_corridor
from usvplan.plan.current import Water, flowing_water, track_time_s
from usvplan.plan.moves import count_turns
from usvplan.plan.params import FleetParams
from usvplan.plan.safety.checks import min_clearance_m
from usvplan.plan.track.clearance import MAX_CLEARANCE_CELLS, prune_with_clearance
from usvplan.plan.track.prune import timing_keep_mask, tpoa_prune
from usvplan.plan.track.smooth import smooth_cells, smooth_track
from usvplan.plan.track.taut import descend_for_time
from usvplan.types import Grid

LOG = logging.getLogger(__name__)

LEVELS = ("taut", "pruned arcs", "pruned", "raw")
"""Smoothing levels, most first: shortest pruning + taut string + arcs; the
clearance-keeping pruning + arcs; that pruning without arcs; the cell centres
(which keep half a cell from every obstacle square)."""


@dataclass(frozen=True, slots=True)
class LeaderRoute:
    """The leader's smoothed route.

    Attributes
    ----------
    xy_m : (m, 2) float
        The track, plane metres (arcs discretised), start to goal.
    turns : int
        Corners of the track before rounding (paper eq. 16 on the pruned path).
    level : str
        The smoothing level that held the clearance (one of :data:`LEVELS`).
    time_s : float or None
        In a current: the time to sail it at the planned speed through the water.
    """

    xy_m: NDArray[np.float64]
    turns: int
    level: str
    time_s: float | None = None

    @property
    def length_m(self) -> float:
        """Track length, metres."""
        return float(np.hypot(*np.diff(self.xy_m, axis=0).T).sum())


def obstacle_grid(grid: Grid) -> Grid:
    """``grid`` with its obstacle cells (land grown by the clearance) as the land to keep off."""
    return replace(
        grid, land_fraction=np.asarray(grid.occupancy, dtype=np.float32), expansion_rate=1.0
    )


def _candidate(grid: Grid, cells: NDArray[np.int64], level: str, fleet: FleetParams,
               water: Water | None) -> tuple[NDArray[np.float64], int]:  # fmt: skip
    """The track at one smoothing level and its corner count."""
    occ = np.asarray(grid.occupancy, dtype=bool)
    cell_m = float(grid.cell_size_m)
    band = min(1.05 * fleet.track_clearance_cells, MAX_CLEARANCE_CELLS)
    if level == "raw":
        return cells_to_xy_m(cells, grid.rows, cell_m), count_turns(cells)
    if level == "taut":
        _, smoothed = smooth_cells(
            occ, cell_m, cells, must_keep=timing_keep_mask(cells), lam=fleet.lam,
            arc_spacing_m=fleet.arc_spacing_m, pruning="shortest", tighten=True,
            clearance_cells=band, water=water,
        )  # fmt: skip
        if water is None:
            return np.asarray(smoothed.track_xy_m, dtype=np.float64), smoothed.turns
        # in a current: off the taut string into the slack water where that is faster
        bent = smooth_track(occ, grid.rows, cell_m,
                            descend_for_time(occ, grid.rows, cell_m, smoothed.input_xy_m,
                                             water, clearance_cells=band),
                            lam=fleet.lam, arc_spacing_m=fleet.arc_spacing_m,
                            clearance_cells=band)  # fmt: skip
        pick = smoothed
        if (track_time_s(water, grid.rows, bent.track_xy_m)
                < track_time_s(water, grid.rows, smoothed.track_xy_m)
                and min_clearance_m(obstacle_grid(grid), bent.track_xy_m)
                >= fleet.track_clearance_cells * cell_m - 1e-9):  # fmt: skip
            pick = bent  # else the taut track, so one grazing bend does not cost the level
        return np.asarray(pick.track_xy_m, dtype=np.float64), pick.turns
    if water is None:
        kept = prune_with_clearance(occ, cells, clearance_cells=band)
    else:  # the same pruning, taking no shortcut that is slower in the current
        kept = tpoa_prune(occ, cells, clearance_cells=band, water=water)
    pts = cells_to_xy_m(cells[kept], grid.rows, cell_m)
    if level == "pruned":
        return pts, count_turns(pts)
    smoothed = smooth_track(occ, grid.rows, cell_m, pts, lam=fleet.lam,
                            arc_spacing_m=fleet.arc_spacing_m)  # fmt: skip
    return np.asarray(smoothed.track_xy_m, dtype=np.float64), smoothed.turns


def leader_route(grid: Grid, leader_rc: NDArray[np.int64], fleet: FleetParams, *,
                 water_speed_mps: float | None = None) -> LeaderRoute:  # fmt: skip
    """Smooth the leader's cell path as a lone vessel's, keeping the track clearance.

    Parameters
    ----------
    grid : Grid
        The chart grid.
    leader_rc : (n, 2) int
        The leader's cell path (row, col), 8-connected.
    fleet : FleetParams
        ``track_clearance_cells``, ``lam``, ``arc_spacing_m`` and ``smooth`` are used.
    water_speed_mps : float, optional
        The leader's planned speed through the water
        (:func:`usvplan.plan.current.planned_water_speed_mps`). With it and a nonzero
        ``grid.current_mps`` the route is smoothed for time, not length.

    Returns
    -------
    LeaderRoute
        The most smoothed track whose exact clearance to the obstacle cells is
        at least ``track_clearance_cells`` (the raw cell centres always are).
    """
    cells = np.asarray(leader_rc, dtype=np.int64)
    need_m = fleet.track_clearance_cells * grid.cell_size_m
    obstacles = obstacle_grid(grid)
    water = flowing_water(grid, water_speed_mps)

    def route(xy: NDArray[np.float64], turns: int, level: str) -> LeaderRoute:
        time_s = None if water is None else track_time_s(water, grid.rows, xy)
        return LeaderRoute(xy, turns, level, time_s)

    paths = [cells]
    if water is not None and fleet.smooth:  # the colony's path refined for time (issue 19)
        refined = refine_in_corridor(np.asarray(grid.occupancy, dtype=bool), cells, water)
        if refined is not None:
            paths.append(refined)
    for level in LEVELS[:-1] if fleet.smooth else ():
        held = []
        for path in paths:
            xy, turns = _candidate(grid, path, level, fleet, water)
            if min_clearance_m(obstacles, xy) >= need_m - 1e-9:
                held.append(route(xy, turns, level))
        if held:  # in still water the one path; in a current the faster
            return min(held, key=lambda r: r.time_s if r.time_s is not None else 0.0)
        LOG.debug("leader route at level %r grazes an obstacle; stepping back", level)
    xy, turns = _candidate(grid, cells, "raw", fleet, water)
    return route(xy, turns, "raw")
