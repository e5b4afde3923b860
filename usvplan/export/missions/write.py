"""Every vessel's ground-station mission files for one run: the call ``plan`` makes.

For each vessel ``V`` (file stem from :func:`usvplan.export.names.safe_vessel_filename`):
``V.waypoints`` (QGC WPL 110) and ``V.plan`` (QGroundControl JSON with the
fleet's water geofence, or none when no fence within ArduPilot's limits holds
the route, and rally points at the vessel's start and end). Each
file is written atomically and verified by re-reading; if any vessel's files
fail, the ones already written are removed. A text grid has no
geo-reference, so it gets no mission files (the summary still holds the tracks).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from usvplan.errors import ParameterError
from usvplan.export.missions.fence import FenceOutcome
from usvplan.export.missions.fence_build import fit_fence
from usvplan.export.missions.qgc_plan import write_plan
from usvplan.export.missions.waypoints import write_waypoints
from usvplan.export.names import safe_vessel_filename
from usvplan.types import FleetPlan, Grid, LatLon

LOG = logging.getLogger(__name__)

__all__ = ["PLAN_SUFFIX", "WAYPOINTS_SUFFIX", "vessel_stems", "write_missions"]

WAYPOINTS_SUFFIX = ".waypoints"
PLAN_SUFFIX = ".plan"


def vessel_stems(names: list[str]) -> dict[str, str]:
    """File stem of every vessel name, refusing stems that clash on case-blind file systems.

    Raises
    ------
    ParameterError
        When two names give stems that differ only in letter case.
    """
    stems = {name: safe_vessel_filename(name) for name in names}
    seen: dict[str, str] = {}
    for name, stem in stems.items():
        other = seen.get(stem.lower())
        if other is not None:
            raise ParameterError(
                f"vessel names {other!r} and {name!r} would share a mission file on "
                "case-insensitive file systems; rename one of them"
            )
        seen[stem.lower()] = name
    return stems


def write_missions(
    run_dir: str | os.PathLike[str],
    grid: Grid,
    plan: FleetPlan,
    *,
    acceptance_radius_m: float = 2.0,
    fence_margin_m: float = 1.0,
    fence: FenceOutcome | None = None,
) -> list[Path]:
    """Write and verify ``VESSEL.waypoints`` and ``VESSEL.plan`` for every vessel.

    Parameters
    ----------
    run_dir : path-like
        The run folder (``missions/RUN`` or the staging folder that becomes it).
    grid : Grid
        The chart grid the fleet was planned on.
    plan : FleetPlan
        The fleet, leader first.
    acceptance_radius_m : float, optional
        Waypoints closer than this (metres) are thinned; NAV_WAYPOINT param2.
    fence_margin_m : float, optional
        Least distance (metres) from any waypoint to the geofence's edge.
    fence : FenceOutcome, optional
        The fence already fitted to the plan (:func:`fit_fence`); by default
        fitted here with ``fence_margin_m``.

    Returns
    -------
    list of Path
        The files written, per vessel ``.waypoints`` then ``.plan``; empty for a
        grid without geo-reference.

    Raises
    ------
    ParameterError
        When vessel names clash as file names.
    SafetyError
        When the route does not lie in one connected water region (no fence
        fitting is not an error: the missions then carry none).
    OutputError
        When a file cannot be written or fails verification.
    """
    if grid.georef is None:
        LOG.info("grid from %s has no geo-reference: no mission files written",
                 grid.source_name)
        return []
    stems = vessel_stems([t.name for t in plan.tracks])
    if fence is None:
        fence = fit_fence(grid, plan.tracks, margin_m=fence_margin_m)
    folder = Path(run_dir)
    written: list[Path] = []
    try:
        for track in plan.tracks:
            stem = stems[track.name]
            written.append(write_waypoints(folder / f"{stem}{WAYPOINTS_SUFFIX}", track,
                                           acceptance_radius_m=acceptance_radius_m))
            ends = [track.waypoints[0].latlon, track.waypoints[-1].latlon]
            rally = [p for p in ends if isinstance(p, LatLon)]
            written.append(write_plan(folder / f"{stem}{PLAN_SUFFIX}", track, fence.fence, rally,
                                      acceptance_radius_m=acceptance_radius_m))
    except BaseException:
        for path in written:  # no fleet with only some of its missions
            path.unlink(missing_ok=True)
        raise
    return written
