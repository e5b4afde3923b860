"""What ``usvplan run`` needs from a run folder, read and checked before any packet is sent.

From ``missions/RUN/``: ``summary.json`` (vessels, roles, top speeds, the
formation and its heading over time, the minimum separation, the plan's
clearance and formation error), ``grid.npz`` (the plane frame and its
geo-reference), and per vessel ``VESSEL.waypoints`` (the mission it must hold:
its legs, speeds and holds become the vessel's :class:`PlannedTrack`) and
``VESSEL.plan`` (its geofence).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from usvplan.chart.store import load_grid
from usvplan.errors import InputFileError, ParameterError
from usvplan.export.missions.items import mission_legs
from usvplan.export.missions.qgc_plan import fence_from_document, read_plan
from usvplan.export.missions.upload import VesselFiles, load_vessel_files
from usvplan.export.missions.write import PLAN_SUFFIX, vessel_stems
from usvplan.export.summary import read_summary
from usvplan.frames import GeoFrame
from usvplan.plan.formation import formation_from_json
from usvplan.sail.plan_clock import FormationRef, PlannedTrack
from usvplan.sail.rules import FencePolygonXY, off_track_limit_m

__all__ = ["VoyagePlan", "load_voyage_plan"]


@dataclass(frozen=True, slots=True)
class VoyagePlan:
    """A run folder as the supervisor uses it (vessels in the summary's order, leader first).

    Attributes
    ----------
    run_dir : Path
    tracks : tuple of PlannedTrack
        Each vessel's mission as a timed track, plane metres.
    formation : FormationRef or None
        The formation (None for a lone vessel).
    geo : GeoFrame
        Plane metres <-> WGS84.
    min_separation_m, off_track_m : float
        The limits of the separation and track rules.
    fences : dict of str to tuple of FencePolygonXY
    plan_formation_error_max_m : float
        The plan's own largest formation error (summary metrics).
    files : dict of str to VesselFiles
        The mission, fence and rally items each vessel must hold.
    """

    run_dir: Path
    tracks: tuple[PlannedTrack, ...]
    formation: FormationRef | None
    geo: GeoFrame
    min_separation_m: float
    off_track_m: float
    fences: dict[str, tuple[FencePolygonXY, ...]]
    plan_formation_error_max_m: float
    files: dict[str, VesselFiles]

    @property
    def names(self) -> tuple[str, ...]:
        """Vessel names, leader first."""
        return tuple(t.name for t in self.tracks)

    def track(self, name: str) -> PlannedTrack:
        """The planned track of ``name``."""
        return next(t for t in self.tracks if t.name == name)


def _track(geo: GeoFrame, vessel: dict[str, object], files: VesselFiles) -> PlannedTrack:
    name = str(vessel["name"])
    try:
        legs = mission_legs(files.mission)
    except ValueError as exc:
        raise InputFileError(f"{name}.waypoints", f"not a usable mission: {exc}") from None
    if legs:
        latlon = [legs[0].start_deg] + [leg.end_deg for leg in legs]
        seqs = [legs[0].start_seq] + [leg.end_seq for leg in legs]
    else:
        first = next(i for i in files.mission[1:] if i.command == 16)
        latlon, seqs = [(first.lat_deg, first.lon_deg)], [first.seq]
    xy = geo.latlon_to_xy_m(np.asarray(latlon, dtype=np.float64))
    return PlannedTrack.from_legs(
        name, str(vessel["role"]), points_xy_m=xy, nav_seq=seqs,
        leg_speed_mps=[leg.speed_mps for leg in legs], hold_s=[leg.hold_s for leg in legs],
        top_speed_mps=float(vessel["max_speed_mps"]),  # type: ignore[arg-type]
    )


def _formation(doc: dict[str, object], followers: Sequence[str]) -> FormationRef | None:
    if not followers:
        return None
    params = doc["parameters"]
    assert isinstance(params, dict)
    resolved = params.get("resolved", {})
    if "formation" not in params or not isinstance(resolved, dict):
        raise InputFileError("summary.json", "has no formation parameters; re-run usvplan plan")
    formation = formation_from_json(json.dumps(params["formation"]), "summary.json formation")
    leader = doc["vessels"][0]  # type: ignore[index]
    heads = np.asarray(resolved.get("heading_rad") or [], dtype=np.float64)
    times = np.asarray(leader["times_s"], dtype=np.float64)
    if len(heads) != len(times):
        heads, times = np.zeros(0), np.zeros(0)
    return FormationRef(formation, tuple(followers), float(resolved.get("spacing_m", 1.0)),
                        times, heads)


def load_voyage_plan(run_dir: str | Path, names: Sequence[str]) -> VoyagePlan:
    """Read a run folder for a voyage of the vessels ``names`` (which must be all of them).

    Raises
    ------
    InputFileError
        The folder, its summary, grid or a vessel's mission files are missing or corrupt,
        or the run has no missions (a text-grid run).
    ParameterError
        A name is not a vessel of the run, or a vessel of the run is not named.
    """
    folder = Path(run_dir)
    if not folder.is_dir():
        raise InputFileError(folder, "run folder not found")
    doc = read_summary(folder)
    in_run = [str(v["name"]) for v in doc["vessels"]]
    unknown = [n for n in names if n not in in_run]
    if unknown:
        raise ParameterError(f"vessel {unknown[0]!r} is not in the run {folder} "
                             f"(vessels: {', '.join(in_run)})")
    missing = [n for n in in_run if n not in names]
    if missing:
        raise ParameterError(f"vessel {missing[0]!r} of the run {folder} has no --connect; "
                             f"a voyage needs every vessel ({', '.join(in_run)})")
    if doc["grid"].get("crs") is None:
        raise InputFileError(folder, "has no missions (a text-grid run); plan on a "
                                     "geo-referenced chart to sail it")
    files = load_vessel_files(folder, in_run)
    grid = load_grid(folder / "grid.npz")
    geo = GeoFrame.for_grid(grid)
    tracks = tuple(_track(geo, v, files[str(v["name"])]) for v in doc["vessels"])
    stems = vessel_stems(in_run)
    fences: dict[str, tuple[FencePolygonXY, ...]] = {}
    for name in in_run:
        fence = fence_from_document(read_plan(folder / f"{stems[name]}{PLAN_SUFFIX}"))
        fences[name] = tuple(
            FencePolygonXY(geo.latlon_to_xy_m(np.asarray(
                [(p.lat_deg, p.lon_deg) for p in poly.vertices], dtype=np.float64)),
                poly.inclusion)
            for poly in fence.polygons)
    resolved = doc["parameters"].get("resolved", {})
    min_sep = resolved.get("min_separation_m") if isinstance(resolved, dict) else None
    metrics = doc["metrics"]
    return VoyagePlan(
        run_dir=folder, tracks=tracks,
        formation=_formation(doc, [t.name for t in tracks if t.role == "follower"]),
        geo=geo, min_separation_m=float(min_sep or 0.0),
        off_track_m=off_track_limit_m(float(grid.clearance_m), float(metrics["min_clearance_m"])),
        fences=fences, plan_formation_error_max_m=float(metrics["formation_error_max_m"]),
        files=files,
    )
