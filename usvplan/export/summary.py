"""``summary.json``: the run's plan, parameters and metrics (DESIGN.md, File contracts).

Strict JSON (no ``NaN``/``Infinity`` tokens: a value that is not finite is an
error, except in ``parameters`` where it is written as null), UTF-8, written
atomically. :func:`read_summary` validates a file against the same contract.

Layout (``format_version`` :data:`FORMAT_VERSION`)::

    {"format": "usvplan.summary", "format_version": 1,
     "grid": {... the .grid.npz meta ...},
     "parameters": {..., "seed": N},
     "vessels": [{"name", "role", "cells": [[row, col], ...], "times_s": [...],
                  "track_xy_m": [[x, y], ...],
                  "waypoints": [{"x_m", "y_m", "lat", "lon", "t_s", "speed_mps"}, ...],
                  "length_raw_m", "length_m", "turns_raw", "turns", "max_speed_mps",
                  "arrival_s", "legs"}, ...],
     "metrics": {"runtime_s", "iterations", "best_iteration", "arrival_rate",
                 "min_separation_m", "min_clearance_m", "formation_error_mean_m",
                 "formation_error_max_m", "out_of_formation_share", "arrival_s"},
     "convergence": [{"iteration", "best_index", "mean_index", "arrived", "dead"}, ...],
     "depth_limit": null or {"min_depth_m", "draft_m", "under_keel_m", "survey",
                             "shallow_cells"},
     "current": {"source": {"kind", "name", "sha256"} or null, "max_speed_mps",
                 "mean_speed_mps"}  (only when the grid has a current),
     "fence": {"written": bool, ...}}

``fence`` (geo-referenced runs): ``written`` true with ``inclusion_polygons``,
``exclusion_polygons``, ``items``, ``max_items``, ``outline_vertices``,
``margin_m``, ``needs_inclusion_union``; or ``written`` false with the
``reason`` the missions carry no geofence (:class:`usvplan.export.missions.fence.FenceOutcome`).

Plane coordinates are metres east/north of the grid's bottom-left corner (for
text grids the paper's cell-unit frame, cell size 1 m); ``lat``/``lon`` are
WGS84 degrees, null on text grids; times are seconds on the fleet's common clock.
``arrival_s`` (added in version 1 without changing other fields, so files
without it still read) is a vessel's last waypoint time, and for the fleet the
latest of them. ``legs`` (added likewise, only when the grid carries a current) gives
each leg between consecutive waypoints as ``{"ground_speed_mps", "water_speed_mps",
"current_mps": [u, v]}``: its speed over the ground (the clock's, what the missions set),
the most it needs through the water anywhere along it (at most ``max_speed_mps``), and
the mean current along it (:func:`usvplan.plan.fleet.ground_speed.leg_water_speeds`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from usvplan.chart.store import grid_meta
from usvplan.errors import InputFileError
from usvplan.fileio import write_text_atomic
from usvplan.json_text import dumps_indented
from usvplan.plan.fleet.ground_speed import Flow, leg_water_speeds
from usvplan.types import FleetPlan, Grid, IterationRecord, Track, Waypoint

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "SUMMARY_FILE", "read_summary", "summary_document",
           "write_summary"]

FORMAT_NAME = "usvplan.summary"
FORMAT_VERSION = 1
SUMMARY_FILE = "summary.json"

_METRIC_KEYS = (
    "runtime_s", "iterations", "best_iteration", "arrival_rate", "min_separation_m",
    "min_clearance_m", "formation_error_mean_m", "formation_error_max_m",
    "out_of_formation_share",
)
_VESSEL_KEYS = (
    "name", "role", "cells", "times_s", "track_xy_m", "waypoints", "length_raw_m", "length_m",
    "turns_raw", "turns", "max_speed_mps",
)
_WAYPOINT_KEYS = ("x_m", "y_m", "lat", "lon", "t_s", "speed_mps")
_CONVERGENCE_KEYS = ("iteration", "best_index", "mean_index", "arrived", "dead")
_GRID_KEYS = (
    "format_version", "source_name", "source_sha256", "rows", "cols", "cell_px", "cell_size_m",
    "expansion_rate", "clearance_m", "crs", "transform", "default_start", "default_goal",
)


def _finite(value: float, what: str) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"summary: {what} is {number}, not a finite number")
    return number


def _plain(value: Any) -> Any:
    """``value`` as plain JSON types; non-finite floats become None (parameters only)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if hasattr(value, "__dataclass_fields__"):
        return _plain(asdict(value))
    return str(value)


def _waypoint_json(wp: Waypoint, vessel: str, k: int) -> dict[str, Any]:
    what = f"vessel {vessel!r} waypoint {k}"
    return {
        "x_m": _finite(wp.xy.x_m, what),
        "y_m": _finite(wp.xy.y_m, what),
        "lat": None if wp.latlon is None else _finite(wp.latlon.lat_deg, what),
        "lon": None if wp.latlon is None else _finite(wp.latlon.lon_deg, what),
        "t_s": _finite(wp.t_s, what),
        "speed_mps": _finite(wp.speed_mps, what),
    }


def _legs_json(track: Track, flow: Flow) -> list[dict[str, Any]]:
    """Per leg: ground speed, the most it needs through the water, the mean current."""
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in track.waypoints], dtype=np.float64)
    t = np.array([w.t_s for w in track.waypoints], dtype=np.float64)
    legs = leg_water_speeds(xy, t, flow)
    what = f"vessel {track.name!r} leg"
    return [
        {"ground_speed_mps": _finite(g, what), "water_speed_mps": _finite(w, what),
         "current_mps": [_finite(c[0], what), _finite(c[1], what)]}
        for g, w, c in zip(legs.ground_mps, legs.water_mps, legs.current_mps, strict=True)
    ]  # fmt: skip


def _vessel_json(track: Track, flow: Flow | None = None) -> dict[str, Any]:
    what = f"vessel {track.name!r}"
    out = {
        "name": track.name,
        "role": track.role,
        "cells": track.cells.cells_rc.astype(int).tolist(),
        "times_s": [float(t) for t in track.times_s],
        "track_xy_m": track.track_xy_m.astype(float).tolist(),
        "waypoints": [_waypoint_json(w, track.name, k) for k, w in enumerate(track.waypoints)],
        "length_raw_m": _finite(track.length_raw_m, f"{what} length_raw_m"),
        "length_m": _finite(track.length_m, f"{what} length_m"),
        "turns_raw": int(track.turns_raw),
        "turns": int(track.turns),
        "max_speed_mps": _finite(track.max_speed_mps, f"{what} max_speed_mps"),
        "arrival_s": _finite(_arrival_s(track), f"{what} arrival_s"),
    }
    if flow is not None:
        out["legs"] = _legs_json(track, flow)
    return out


def _arrival_s(track: Track) -> float:
    """When the vessel reaches its last waypoint, seconds on the common clock."""
    return float(track.waypoints[-1].t_s) if track.waypoints else 0.0


def _convergence_json(record: IterationRecord) -> dict[str, Any]:
    def optional(value: float | None) -> float | None:
        return None if value is None else _finite(value, f"iteration {record.iteration} index")

    return {
        "iteration": int(record.iteration),
        "best_index": optional(record.best_index),
        "mean_index": optional(record.mean_index),
        "arrived": int(record.arrived),
        "dead": int(record.dead),
    }


def summary_document(grid: Grid, plan: FleetPlan) -> dict[str, Any]:
    """The ``summary.json`` document of a planned fleet on ``grid`` (plain JSON types).

    Raises
    ------
    ValueError
        When a track, metric or convergence value is not finite.
    """
    metrics = asdict(plan.metrics)
    metrics_json: dict[str, Any] = {}
    for key in _METRIC_KEYS:
        value = metrics[key]
        if value is None and key == "min_separation_m":
            metrics_json[key] = None  # a single vessel has no separation
        elif key in ("iterations", "best_iteration"):
            metrics_json[key] = int(value)
        else:
            metrics_json[key] = _finite(value, f"metric {key}")
    metrics_json["arrival_s"] = _finite(max(_arrival_s(t) for t in plan.tracks), "arrival_s")
    parameters = _plain(plan.parameters)
    parameters["seed"] = int(plan.seed)
    doc = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "grid": _plain(grid_meta(grid)),
        "parameters": parameters,
        "vessels": [_vessel_json(t, Flow.of_grid(grid)) for t in plan.tracks],
        "metrics": metrics_json,
        "convergence": [_convergence_json(r) for r in plan.convergence],
        "depth_limit": _depth_limit_json(grid),
    }
    if grid.current_mps is not None:  # still-water summaries stay as they were
        doc["current"] = _current_json(grid)
    return doc


def _current_json(grid: Grid) -> dict[str, Any]:
    """The grid's current: its source and its speeds over the water (m/s)."""
    from usvplan.chart.current.field import current_source, current_stats

    source, stats = current_source(grid), current_stats(grid)
    assert stats is not None
    return {
        "source": None if source is None else {"kind": source.kind, "name": source.name,
                                               "sha256": source.sha256},
        "max_speed_mps": round(stats.max_mps, 4),
        "mean_speed_mps": round(stats.mean_mps, 4),
    }


def _depth_limit_json(grid: Grid) -> dict[str, Any] | None:
    """The depth the plan keeps to (draft + under-keel, metres below datum), or None."""
    rule = grid.depth_rule
    if rule is None:
        return None
    survey = [s.name for s in grid.sources if s.role == "depth"]
    return {
        "min_depth_m": rule.min_depth_m,
        "draft_m": rule.draft_m,
        "under_keel_m": rule.under_keel_m,
        "survey": survey[0] if survey else None,
        "shallow_cells": 0 if grid.shallow is None else int(grid.shallow.sum()),
    }


def write_summary(run_dir: str | os.PathLike[str], grid: Grid, plan: FleetPlan, *,
                  fence: Mapping[str, Any] | None = None) -> Path:
    """Write ``run_dir/summary.json`` atomically and return its path.

    ``fence``, when given, is the run's ``fence`` entry (see the module).

    Raises
    ------
    ValueError
        When a value is not finite (nothing is written).
    OutputError
        When the folder cannot be written.
    """
    doc = summary_document(grid, plan)
    if fence is not None:
        doc["fence"] = dict(fence)
    text = dumps_indented(doc, indent=1, ensure_ascii=False)
    path = Path(run_dir) / SUMMARY_FILE
    write_text_atomic(path, text + "\n")
    return path


# --- reading -----------------------------------------------------------------------------------


class _Invalid(Exception):
    """A contract violation found while validating (turned into InputFileError)."""


def _reject_constant(token: str) -> Any:
    raise _Invalid(f"holds {token}, which strict JSON does not allow")


def _need(obj: Mapping[str, Any], keys: tuple[str, ...], where: str) -> None:
    missing = [k for k in keys if k not in obj]
    if missing:
        raise _Invalid(f"{where} lacks {', '.join(missing)}")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_number(value: Any, where: str, *, optional: bool = False) -> None:
    if optional and value is None:
        return
    if not _is_number(value):
        raise _Invalid(f"{where} is {value!r}, not a finite number")


def _check_pairs(value: Any, where: str, *, integer: bool) -> None:
    if not isinstance(value, list):
        raise _Invalid(f"{where} is not a list")
    for k, pair in enumerate(value):
        ok = isinstance(pair, list) and len(pair) == 2 and all(_is_number(v) for v in pair)
        if ok and integer:
            ok = all(isinstance(v, int) for v in pair)
        if not ok:
            raise _Invalid(f"{where}[{k}] is {pair!r}, not a pair of numbers")


def _check_vessel(vessel: Any, index: int) -> None:
    if not isinstance(vessel, dict):
        raise _Invalid(f"vessels[{index}] is not an object")
    where = f"vessels[{index}]"
    _need(vessel, _VESSEL_KEYS, where)
    if not isinstance(vessel["name"], str) or not vessel["name"]:
        raise _Invalid(f"{where}.name is not a non-empty string")
    where = f"vessel {vessel['name']!r}"
    if vessel["role"] not in ("leader", "follower"):
        raise _Invalid(f"{where} role is {vessel['role']!r}, not leader or follower")
    _check_pairs(vessel["cells"], f"{where} cells", integer=True)
    _check_pairs(vessel["track_xy_m"], f"{where} track_xy_m", integer=False)
    times = vessel["times_s"]
    if not isinstance(times, list) or len(times) != len(vessel["cells"]):
        raise _Invalid(f"{where} needs one times_s entry per cell")
    for k, t in enumerate(times):
        _check_number(t, f"{where} times_s[{k}]")
    waypoints = vessel["waypoints"]
    if not isinstance(waypoints, list) or not waypoints:
        raise _Invalid(f"{where} has no waypoints")
    previous_t = -math.inf
    for k, wp in enumerate(waypoints):
        if not isinstance(wp, dict):
            raise _Invalid(f"{where} waypoint {k} is not an object")
        _need(wp, _WAYPOINT_KEYS, f"{where} waypoint {k}")
        for key in ("x_m", "y_m", "t_s", "speed_mps"):
            _check_number(wp[key], f"{where} waypoint {k} {key}")
        if (wp["lat"] is None) != (wp["lon"] is None):
            raise _Invalid(f"{where} waypoint {k} has only one of lat/lon")
        _check_number(wp["lat"], f"{where} waypoint {k} lat", optional=True)
        _check_number(wp["lon"], f"{where} waypoint {k} lon", optional=True)
        if wp["t_s"] < previous_t:
            raise _Invalid(f"{where} waypoint {k} is earlier than the one before it")
        previous_t = wp["t_s"]
    for key in ("length_raw_m", "length_m", "max_speed_mps"):
        _check_number(vessel[key], f"{where} {key}")
    legs = vessel.get("legs")
    if legs is not None:
        if not isinstance(legs, list) or len(legs) != len(waypoints) - 1:
            raise _Invalid(f"{where} legs is not a list of one entry per leg")
        for k, leg in enumerate(legs):
            if not isinstance(leg, dict):
                raise _Invalid(f"{where} leg {k} is not an object")
            _need(leg, ("ground_speed_mps", "water_speed_mps", "current_mps"), f"{where} leg {k}")
            for key in ("ground_speed_mps", "water_speed_mps"):
                _check_number(leg[key], f"{where} leg {k} {key}")
            _check_pairs([leg["current_mps"]], f"{where} leg {k} current_mps", integer=False)
    for key in ("turns_raw", "turns"):
        if not isinstance(vessel[key], int) or isinstance(vessel[key], bool):
            raise _Invalid(f"{where} {key} is not an integer")


def _validate(doc: Any) -> None:
    if not isinstance(doc, dict):
        raise _Invalid("is not a JSON object")
    _need(doc, ("format_version", "grid", "parameters", "vessels", "metrics", "convergence"),
          "the summary")
    if doc.get("format", FORMAT_NAME) != FORMAT_NAME or doc["format_version"] != FORMAT_VERSION:
        raise _Invalid(
            f"summary format {doc.get('format')!r} version {doc['format_version']!r} is not "
            f"{FORMAT_NAME} version {FORMAT_VERSION}; re-run usvplan plan"
        )
    grid = doc["grid"]
    if not isinstance(grid, dict):
        raise _Invalid("grid is not an object")
    _need(grid, _GRID_KEYS, "grid")
    if not isinstance(doc["parameters"], dict):
        raise _Invalid("parameters is not an object")
    if not isinstance(doc["parameters"].get("seed"), int):
        raise _Invalid("parameters lacks an integer seed")
    vessels = doc["vessels"]
    if not isinstance(vessels, list) or not vessels:
        raise _Invalid("has no vessels")
    for k, vessel in enumerate(vessels):
        _check_vessel(vessel, k)
    names = [v["name"] for v in vessels]
    if len(set(names)) != len(names):
        raise _Invalid(f"vessel names repeat: {names}")
    metrics = doc["metrics"]
    if not isinstance(metrics, dict):
        raise _Invalid("metrics is not an object")
    _need(metrics, _METRIC_KEYS, "metrics")
    for key in _METRIC_KEYS:
        _check_number(metrics[key], f"metrics {key}", optional=key == "min_separation_m")
    if "arrival_s" in metrics:
        _check_number(metrics["arrival_s"], "metrics arrival_s")
    convergence = doc["convergence"]
    if not isinstance(convergence, list):
        raise _Invalid("convergence is not a list")
    for k, entry in enumerate(convergence):
        if not isinstance(entry, dict):
            raise _Invalid(f"convergence[{k}] is not an object")
        _need(entry, _CONVERGENCE_KEYS, f"convergence[{k}]")
    fence = doc.get("fence")
    if fence is not None and not (isinstance(fence, dict)
                                  and isinstance(fence.get("written"), bool)):
        raise _Invalid("fence is not an object with a boolean 'written'")


def read_summary(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and validate a ``summary.json``.

    Parameters
    ----------
    path : path-like
        The file, or a run folder holding ``summary.json``.

    Returns
    -------
    dict
        The document, as written by :func:`write_summary`.

    Raises
    ------
    InputFileError
        When the file is missing, unreadable, not strict JSON or breaks the
        contract; the message names the file and the first problem.
    """
    p = Path(path)
    if p.is_dir():
        p = p / SUMMARY_FILE
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputFileError(p, "not found (is this a usvplan run folder?)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(p, f"cannot be read ({exc})") from None
    try:
        doc = json.loads(text, parse_constant=_reject_constant)
        _validate(doc)
    except json.JSONDecodeError as exc:
        raise InputFileError(p, f"is not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except _Invalid as exc:
        raise InputFileError(p, f"is not a valid usvplan summary: {exc}") from None
    return doc  # type: ignore[no-any-return]
