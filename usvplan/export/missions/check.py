"""``usvplan check``: re-verify a run folder's missions against the chart and each other.

What is checked is what the vessels will do: for a geo-referenced run, every
``VESSEL.waypoints`` is re-read with pymavlink's ``mavwp`` and its legs rebuilt
as the autopilot drives them (straight lines at the speed of the last
DO_CHANGE_SPEED); the clock starts at the vessel's first waypoint time in
``summary.json``. For a text grid (no mission files) the legs are the summary's
timed waypoints. Then:

0. each vessel's ``.plan`` carries the same mission as its ``.waypoints``, and
   its geofence holds every vessel's waypoints and legs (each leg inside one of
   its inclusion polygons, all within the boats' fence items); a run whose
   summary records no fence (``fence.written`` false) must carry none;
1. every leg touches no obstacle cell of the grid's ``occupancy`` (which holds
   land grown by the clearance), corners included: the exact closed-square test
   of :func:`usvplan.plan.moves.segment_clear_f`;
2. no leg asks for more than the vessel's top speed (with a current in the grid: its
   speed through the water, ground speed against the current along the leg);
3. every mission waypoint that is one of the summary's waypoints is reached at
   the summary's time (the common clock), within :data:`CLOCK_TOLERANCE_S`;
4. every pair of vessels stays at least the run's ``min_separation_m`` apart at
   all times (exact minimum over the piecewise-linear motions).

The grid is ``--grid`` or the run's copy ``grid.npz`` (the ``plan`` command
writes it), and must have the summary's geometry.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.store import load_grid
from usvplan.errors import InputFileError, SafetyError
from usvplan.export.missions.fence import MAX_FENCE_ITEMS, fence_problem
from usvplan.export.missions.items import (
    MAV_CMD_NAV_WAYPOINT,
    MissionItem,
    mission_legs,
    mission_timing,
    switch_stations,
)
from usvplan.export.missions.qgc_plan import fence_from_document, items_from_document, read_plan
from usvplan.export.missions.waypoints import item_mismatch, read_waypoints
from usvplan.export.missions.write import PLAN_SUFFIX, WAYPOINTS_SUFFIX, vessel_stems
from usvplan.export.summary import SUMMARY_FILE, read_summary
from usvplan.fileio import existing_run_folder
from usvplan.frames import GeoFrame, xy_m_to_grid_f
from usvplan.plan.fleet.ground_speed import Flow, leg_water_speeds
from usvplan.plan.moves import segment_clear_f
from usvplan.plan.safety.checks import separation_along
from usvplan.types import Grid, LatLon, PlaneXY, Waypoint

__all__ = ["CLOCK_TOLERANCE_S", "GRID_COPY", "CheckReport", "VesselCheck", "check_run"]

GRID_COPY = "grid.npz"
#: Largest allowed difference (s) between a mission waypoint's arrival and the summary's time.
CLOCK_TOLERANCE_S = 0.05
#: Relative slack on the top speed (rounding of the written speeds).
SPEED_SLACK = 1e-6
_MATCH_DEG = 1e-6


@dataclass(frozen=True, slots=True)
class VesselCheck:
    """One vessel that passed: legs checked, length (m), duration (s), top leg speed (m/s)."""

    name: str
    legs: int
    length_m: float
    duration_s: float
    max_leg_speed_mps: float
    source: str


@dataclass(frozen=True, slots=True)
class CheckReport:
    """What :func:`check_run` verified on a run that passed.

    Attributes
    ----------
    run_dir : Path
        The run folder.
    grid_source : str
        The chart the grid came from.
    vessels : tuple of VesselCheck
        Per vessel, in summary order.
    min_separation_m : float or None
        Smallest distance between two vessels at any time (None for one vessel).
    closest_pair : tuple of str or None
        The two vessels at that distance, and ``closest_t_s`` when.
    required_separation_m : float or None
        The run's rule (None when the summary records none: not checked).
    fence : str or None
        What the missions' geofence is, or why there is none (None: no mission files).
    """

    run_dir: Path
    grid_source: str
    vessels: tuple[VesselCheck, ...]
    min_separation_m: float | None
    closest_pair: tuple[str, str] | None
    closest_t_s: float | None
    required_separation_m: float | None
    fence: str | None = None

    def lines(self) -> list[str]:
        """Human-readable lines, one per vessel then the fleet."""
        out = [
            f"{v.name}: {v.legs} legs, {v.length_m:.1f} m in {v.duration_s:.1f} s, top speed "
            f"{v.max_leg_speed_mps:.2f} m/s, clear of land ({v.source})"
            for v in self.vessels
        ]
        if self.min_separation_m is not None and self.closest_pair is not None:
            rule = ("not checked: no min_separation_m in the summary"
                    if self.required_separation_m is None
                    else f">= {self.required_separation_m:g} m required")
            out.append(
                f"closest approach {self.min_separation_m:.2f} m between {self.closest_pair[0]} "
                f"and {self.closest_pair[1]} at t = {self.closest_t_s:.1f} s ({rule})"
            )
        if self.fence is not None:
            out.append(self.fence)
        return out


@dataclass(frozen=True, slots=True)
class _Timed:
    """A vessel's motion as the check sees it (satisfies plan.safety.TimedPath)."""

    name: str
    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]
    leg_labels: tuple[str, ...]


def _find_value(parameters: dict[str, Any], key: str) -> float | None:
    """The first finite number under ``key``: at the top, in ``resolved``, then one level down.

    The planner records the option as given (``fleet_params``, maybe null) and
    the value it used (``resolved``); the used one wins.
    """
    nested = [v for k, v in parameters.items() if isinstance(v, dict) and k != "resolved"]
    resolved = parameters.get("resolved")
    places = [parameters, *([resolved] if isinstance(resolved, dict) else []), *nested]
    for place in places:
        value = place.get(key)
        if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(
                value):
            return float(value)
    return None


def _required_separation(summary: dict[str, Any], cell_size_m: float) -> float | None:
    params = summary["parameters"]
    metres = _find_value(params, "min_separation_m")
    if metres is not None:
        return metres
    cells = _find_value(params, "min_separation_cells")
    return None if cells is None else cells * cell_size_m


def _load_grid(run_dir: Path, grid: Grid | None, summary: dict[str, Any]) -> Grid:
    if grid is None:
        grid = load_grid(run_dir / GRID_COPY)
        label: object = run_dir / GRID_COPY
    else:
        label = grid.source_name
    meta = summary["grid"]
    transform = None if grid.georef is None else list(grid.georef.transform)
    crs = None if grid.georef is None else grid.georef.crs
    same = (
        meta["rows"] == grid.rows
        and meta["cols"] == grid.cols
        and math.isclose(float(meta["cell_size_m"]), grid.cell_size_m, rel_tol=1e-9)
        and meta["crs"] == crs
        and (transform is None) == (meta["transform"] is None)
        and (transform is None or np.allclose(transform, meta["transform"], rtol=1e-12, atol=0))
    )
    if not same:
        raise InputFileError(
            label,
            f"grid ({grid.rows}x{grid.cols}, {grid.cell_size_m} m cells, CRS {crs}) is not the "
            f"chart this run was planned on ({meta['rows']}x{meta['cols']}, "
            f"{meta['cell_size_m']} m cells, CRS {meta['crs']}); pass the run's grid",
        )
    return grid


def _summary_times(vessel: dict[str, Any]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    wps = vessel["waypoints"]
    return (np.array([w["t_s"] for w in wps], dtype=np.float64),
            np.array([[w["x_m"], w["y_m"]] for w in wps], dtype=np.float64))


def _timed_from_summary(vessel: dict[str, Any]) -> _Timed:
    t, xy = _summary_times(vessel)
    labels = tuple(f"leg {k} (summary waypoints {k - 1}-{k})" for k in range(1, len(t)))
    return _Timed(vessel["name"], t, xy, labels)


@dataclass(frozen=True, slots=True)
class _Stop:
    """A mission waypoint as driven: position (deg), arrival and departure (s), its label."""

    lat_deg: float
    lon_deg: float
    arrive_s: float
    leave_s: float
    label: str


def _check_water(name: str, timed: _Timed, top: float, flow: Flow) -> None:
    """No leg (or hold) needs more than ``top`` through the water in the grid's current."""
    legs = leg_water_speeds(timed.xy_m, timed.t_s, flow)
    for k, label in enumerate(timed.leg_labels):
        if legs.water_mps[k] > top * (1 + SPEED_SLACK):
            raise SafetyError(
                f"vessel {name!r}: {label} at {legs.ground_mps[k]:.3f} m/s over the ground needs "
                f"{legs.water_mps[k]:.3f} m/s through the water in the current, more than its "
                f"top speed {top:g} m/s"
            )


def _point_at(xy: NDArray[np.float64], stations: NDArray[np.float64], at_m: float
              ) -> NDArray[np.float64]:
    """The point ``at_m`` metres along the polyline ``xy`` (``stations``: its vertices')."""
    return np.array([np.interp(at_m, stations, xy[:, 0]), np.interp(at_m, stations, xy[:, 1])])


def _timed_from_mission(path: Path, items: list[MissionItem], vessel: dict[str, Any],
                        frame: GeoFrame
                        ) -> tuple[_Timed, list[tuple[str, float]], list[_Stop], float]:
    """The motion the autopilot will drive, with each leg's label and speed and each stop.

    As a Rover sails it (:class:`~usvplan.export.missions.items.MissionTiming`):
    each waypoint but the first and last is reached at its acceptance radius
    (NAV_WAYPOINT param2) before it, held there, and the next leg's speed
    runs from there. Returns the timed breakpoints (holds included),
    ``(label, speed m/s)`` per leg, per NAV_WAYPOINT its arrival and
    departure on the common clock, and the acceptance radius.
    """
    if not items or items[0].seq != 0:
        raise InputFileError(path, "mission has no home item")
    try:
        legs = mission_legs(items)
    except ValueError as exc:
        raise InputFileError(path, str(exc)) from None
    navs = [i for i in items[1:] if i.command == MAV_CMD_NAV_WAYPOINT]
    xy = frame.latlon_to_xy_m(np.array([[n.lat_deg, n.lon_deg] for n in navs]))
    lengths = np.hypot(*np.diff(xy, axis=0).T) if len(navs) > 1 else np.zeros(0)
    stations = np.concatenate([[0.0], np.cumsum(lengths)])
    radius = float(navs[1].params[1]) if len(navs) > 1 else 0.0
    ends = switch_stations(lengths.tolist(), radius)
    t_summary, _ = _summary_times(vessel)
    times = [float(t_summary[0])]
    points = [xy[0]]
    labels: list[str] = []
    stops: list[_Stop] = []
    arrive = times[0]
    for k, nav in enumerate(navs):
        leave = arrive + float(nav.params[0])
        here = _point_at(xy, stations, ends[k])
        if leave > arrive:
            times.append(leave)
            points.append(here)
            labels.append(f"the hold at mission item {nav.seq}")
        stops.append(_Stop(nav.lat_deg, nav.lon_deg, arrive, leave,
                           "the start" if k == 0 else f"the end of leg {k}"))
        if k == len(legs):
            break
        leg = legs[k]
        label = f"leg {leg.index} (mission items {leg.start_seq}-{leg.end_seq})"
        if ends[k] < stations[k] < ends[k + 1]:  # the corner at this waypoint, on the way
            times.append(leave + (stations[k] - ends[k]) / leg.speed_mps)
            points.append(xy[k])
            labels.append(label)
        arrive = leave + (ends[k + 1] - ends[k]) / leg.speed_mps
        times.append(arrive)
        points.append(_point_at(xy, stations, ends[k + 1]))
        labels.append(label)
    timed = _Timed(vessel["name"], np.array(times), np.array(points), tuple(labels))
    speeds = [(f"leg {leg.index} (mission items {leg.start_seq}-{leg.end_seq})", leg.speed_mps)
              for leg in legs]
    return timed, speeds, stops, radius


def _summary_waypoints(vessel: dict[str, Any]) -> list[Waypoint]:
    """The summary's timed waypoints of ``vessel`` (plane metres, seconds, degrees)."""
    return [Waypoint(PlaneXY(float(w["x_m"]), float(w["y_m"])), float(w["t_s"]), 0.0,
                     LatLon(float(w["lat"]), float(w["lon"])))
            for w in vessel["waypoints"]]


def _check_clock(name: str, stops: list[_Stop], vessel: dict[str, Any], radius_m: float) -> None:
    """Every mission waypoint must be reached when the plan is at its switch station.

    The plan's times come from the summary's waypoints, timed as the exporter
    times a mission (:func:`~usvplan.export.missions.items.mission_timing`); a
    summary time must lie within the vessel's stay there (arrival to
    departure), give or take CLOCK_TOLERANCE_S. A mission whose waypoints are
    not the plan's (edited by hand) has no plan times to meet.
    """
    wps = _summary_waypoints(vessel)
    try:
        planned = mission_timing(wps, radius_m, name)
    except ValueError:
        return
    if len(planned.kept) != len(stops) or any(
            abs(wps[k].latlon.lat_deg - stop.lat_deg) > _MATCH_DEG  # type: ignore[union-attr]
            or abs(wps[k].latlon.lon_deg - stop.lon_deg) > _MATCH_DEG  # type: ignore[union-attr]
            for k, stop in zip(planned.kept, stops, strict=True)):
        return  # an edited mission: only land, speed and separation can be checked
    for stop, t_plan in zip(stops, planned.switch_t_s, strict=True):
        if not stop.arrive_s - CLOCK_TOLERANCE_S <= t_plan <= stop.leave_s + CLOCK_TOLERANCE_S:
            raise SafetyError(
                f"vessel {name!r}: {stop.label} is reached at {stop.arrive_s:.2f} s"
                + (f" and left at {stop.leave_s:.2f} s" if stop.leave_s > stop.arrive_s else "")
                + f", but the plan is there at {t_plan:.2f} s (off the common clock)"
            )


def _check_plan_matches(name: str, path: Path, doc: dict[str, Any],
                        items: list[MissionItem]) -> None:
    """The ``.plan`` must carry the same mission as the ``.waypoints`` (home aside)."""
    planned = items_from_document(doc)
    if len(planned) != len(items):
        raise SafetyError(f"vessel {name!r}: {path.name} holds {len(planned) - 1} mission items, "
                          f"its .waypoints {len(items) - 1}")
    for a, b in zip(items[1:], planned[1:], strict=True):
        mismatch = item_mismatch(a, b)
        if mismatch is not None:
            raise SafetyError(f"vessel {name!r}: {path.name} item {a.seq} differs from the "
                              f".waypoints: {mismatch}")
    home = items[0]
    if item_mismatch(home, planned[0]) is not None:
        raise SafetyError(f"vessel {name!r}: {path.name} has another home than its .waypoints")


def _check_legs_clear(timed: _Timed, grid: Grid) -> None:
    cr = xy_m_to_grid_f(timed.xy_m, grid.rows, grid.cell_size_m)
    if len(cr) == 1 and not segment_clear_f(grid.occupancy, cr[0, 0], cr[0, 1], cr[0, 0],
                                            cr[0, 1]):
        raise SafetyError(f"vessel {timed.name!r}: its start lies on an obstacle cell")
    for k in range(len(cr) - 1):
        if not segment_clear_f(grid.occupancy, float(cr[k, 0]), float(cr[k, 1]),
                               float(cr[k + 1, 0]), float(cr[k + 1, 1])):
            a, b = timed.xy_m[k], timed.xy_m[k + 1]
            raise SafetyError(
                f"vessel {timed.name!r}: {timed.leg_labels[k]} from ({a[0]:.1f}, {a[1]:.1f}) m "
                f"to ({b[0]:.1f}, {b[1]:.1f}) m touches an obstacle cell of the chart "
                f"{grid.source_name} (land or clearance)"
            )


def _leg_at(timed: _Timed, t: float) -> str:
    """Where a vessel is at time ``t``, by leg."""
    if len(timed.t_s) < 2:
        return "at its start, it does not move"
    if t < timed.t_s[0]:
        return "waiting at its start"
    if t >= timed.t_s[-1]:
        return f"at its end, after {timed.leg_labels[-1]}"
    k = int(np.searchsorted(timed.t_s, t, side="right")) - 1
    return "on " + timed.leg_labels[min(k, len(timed.leg_labels) - 1)]


def _check_fences(summary: dict[str, Any], plans: dict[str, dict[str, Any]],
                  stems: dict[str, str], frame: GeoFrame,
                  routes: dict[str, NDArray[np.float64]]) -> str:
    """Check every ``.plan``'s geofence against the fleet's routes; a line saying what it is.

    Raises
    ------
    SafetyError
        When a fence does not hold the routes, or a run recorded as fenceless carries one.
    """
    record = summary.get("fence") or {}
    max_items = int(record.get("max_items", MAX_FENCE_ITEMS))
    line = ""
    for name, doc in plans.items():
        fence = fence_from_document(doc)
        where = f"vessel {name!r}: the geofence of {stems[name]}{PLAN_SUFFIX}"
        if record.get("written") is False:
            if fence.polygons:
                raise SafetyError(f"{where} has {len(fence.polygons)} polygon(s), but the run's "
                                  "summary records that it has no fence")
            line = f"no geofence: {record.get('reason')}"
            continue
        problem = fence_problem(fence, frame, routes, max_items=max_items)
        if problem is not None:
            raise SafetyError(f"{where} does not hold the fleet's missions: {problem}")
        union = " (needs FENCE_OPTIONS bit 1: union)" if fence.needs_inclusion_union else ""
        line = (f"geofence holds every leg: {len(fence.inclusions)} inclusion and "
                f"{len(fence.polygons) - len(fence.inclusions)} exclusion polygon(s), "
                f"{fence.items} of {max_items} items{union}")
    return line


def check_run(run_dir: str | os.PathLike[str], grid: Grid | None = None) -> CheckReport:
    """Re-verify every vessel's mission in a run folder.

    Parameters
    ----------
    run_dir : path-like
        A ``missions/RUN`` folder written by ``usvplan plan``.
    grid : Grid, optional
        The chart grid to check against; default the run's ``grid.npz``.

    Returns
    -------
    CheckReport
        What was verified, when everything passed.

    Raises
    ------
    InputFileError
        When the folder, its summary, grid or a mission file is missing or corrupt,
        or the grid is not the run's chart (exit 2).
    SafetyError
        When a leg touches an obstacle cell, is faster than the vessel can go,
        is off the common clock, or two vessels come closer than the run's
        minimum separation; the message names the vessel and leg (exit 1).
    """
    folder = existing_run_folder(run_dir)
    summary = read_summary(folder / SUMMARY_FILE)
    grid = _load_grid(folder, grid, summary)
    vessels = summary["vessels"]
    stems = vessel_stems([v["name"] for v in vessels])
    frame = GeoFrame.for_grid(grid) if grid.georef is not None else None
    flow = Flow.of_grid(grid)
    timed_all: list[_Timed] = []
    checks: list[VesselCheck] = []
    plans: dict[str, dict[str, Any]] = {}
    for vessel in vessels:
        name = vessel["name"]
        if frame is not None:
            path = folder / f"{stems[name]}{WAYPOINTS_SUFFIX}"
            items = read_waypoints(path)
            if any(w["lat"] is None for w in vessel["waypoints"]):
                raise InputFileError(folder / SUMMARY_FILE,
                                     f"vessel {name!r} has no lat/lon on a geo-referenced grid")
            timed, speeds, stops, radius = _timed_from_mission(path, items, vessel, frame)
            source = path.name
            _check_clock(name, stops, vessel, radius)
        else:
            timed = _timed_from_summary(vessel)
            spans = np.diff(timed.t_s)
            lengths = np.hypot(*np.diff(timed.xy_m, axis=0).T)
            with np.errstate(divide="ignore", invalid="ignore"):
                leg_speeds = np.where(spans > 0, lengths / spans,
                                      np.where(lengths > 0, np.inf, 0.0))
            speeds = list(zip(timed.leg_labels, (float(v) for v in leg_speeds), strict=True))
            source = SUMMARY_FILE
        _check_legs_clear(timed, grid)
        top = float(vessel["max_speed_mps"])
        if flow is not None:  # in a current the top speed bounds the speed through the water
            _check_water(name, timed, top, flow)
        else:
            for label, speed in speeds:
                if speed > top * (1 + SPEED_SLACK):
                    raise SafetyError(
                        f"vessel {name!r}: {label} needs {speed:.3f} m/s, more than "
                        f"its top speed {top:g} m/s"
                    )
        if frame is not None:
            plan_path = folder / f"{stems[name]}{PLAN_SUFFIX}"
            plans[name] = read_plan(plan_path)
            _check_plan_matches(name, plan_path, plans[name], items)
        length = float(np.sum(np.hypot(*np.diff(timed.xy_m, axis=0).T))) if len(
            timed.xy_m) > 1 else 0.0
        checks.append(VesselCheck(name, len(speeds), length,
                                  float(timed.t_s[-1] - timed.t_s[0]),
                                  max((v for _, v in speeds), default=0.0), source))
        timed_all.append(timed)
    fence_line = None
    if frame is not None:
        routes = {t.name: t.xy_m for t in timed_all}
        fence_line = _check_fences(summary, plans, stems, frame, routes)
    required = _required_separation(summary, grid.cell_size_m)
    best: tuple[float, float, int, int] | None = None
    for i in range(len(timed_all)):
        for j in range(i + 1, len(timed_all)):
            dist, t = separation_along(timed_all[i], timed_all[j])
            if required is not None and dist < required:
                a, b = timed_all[i], timed_all[j]
                raise SafetyError(
                    f"vessels {a.name!r} ({_leg_at(a, t)}) and {b.name!r} ({_leg_at(b, t)}) come "
                    f"{dist:.2f} m apart at t = {t:.1f} s, closer than the minimum separation "
                    f"{required:g} m"
                )
            if best is None or dist < best[0]:
                best = (dist, t, i, j)
    return CheckReport(
        run_dir=folder,
        grid_source=grid.source_name,
        vessels=tuple(checks),
        min_separation_m=None if best is None else best[0],
        closest_pair=None if best is None else (timed_all[best[2]].name,
                                                timed_all[best[3]].name),
        closest_t_s=None if best is None else best[1],
        required_separation_m=required,
        fence=fence_line,
    )
