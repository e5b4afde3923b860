"""QGroundControl ``.plan`` files (JSON): mission, water geofence and rally points.

Keys and types follow MISSION_FORMATS.md section 2 (what QGC's loaders check):
``fileType`` "Plan", ``version`` 1, ``groundStation``; ``mission`` version 2 with
``firmwareType`` 3 (ArduPilot), ``vehicleType`` 11 (surface boat),
``cruiseSpeed``/``hoverSpeed``, ``plannedHomePosition`` ``[lat, lon, 0]`` and
SimpleItems (7 params, boolean ``autoContinue``, unique ``doJumpId``) from seq 1
(home is not an item); ``geoFence`` version 2 with ``circles`` and ``polygons``;
``rallyPoints`` version 2 with ``[lat, lon, alt]`` points. Strict JSON.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from usvplan.errors import InputFileError, OutputError
from usvplan.export.missions.fence import Fence, FencePolygon
from usvplan.export.missions.items import MissionItem, mission_items, mission_legs
from usvplan.fileio import write_text_atomic
from usvplan.json_text import dumps_indented
from usvplan.types import LatLon, Track

__all__ = [
    "fence_from_document",
    "items_from_document",
    "plan_document",
    "read_plan",
    "validate_plan_document",
    "write_plan",
]

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_SURFACE_BOAT = 11
#: QGC's default polygon fenceAction, written for forks that require the key.
DEFAULT_FENCE_ACTION = 2
#: QGC requires all three of these on an item, or none.
_ALTITUDE_KEYS = ("AltitudeMode", "Altitude", "AMSLAltAboveTerrain")


def _speed_of(items: Sequence[MissionItem]) -> float:
    """Mean leg speed (m/s) of the mission, for QGC's cruiseSpeed (its time estimates)."""
    legs = mission_legs(items)
    if not legs:
        return 1.0
    speeds = [leg.speed_mps for leg in legs]
    return float(sum(speeds) / len(speeds))


def _simple_item(item: MissionItem) -> dict[str, Any]:
    return {
        "type": "SimpleItem",
        "command": item.command,
        "frame": item.frame,
        "params": [*item.params, item.lat_deg, item.lon_deg, item.alt_m],
        "autoContinue": bool(item.autocontinue),
        "doJumpId": item.seq,
    }


def plan_document(
    track: Track,
    fence: Fence | None,
    rally_points: Sequence[LatLon],
    *,
    acceptance_radius_m: float = 2.0,
) -> dict[str, Any]:
    """The QGC ``.plan`` document of one vessel.

    Parameters
    ----------
    track : Track
        The vessel's plan (waypoints with lat/lon).
    fence : Fence or None
        The water geofence; each polygon becomes a ``geoFence`` polygon. None
        writes an empty ``geoFence`` (no polygons: the run has no fence).
    rally_points : sequence of LatLon
        Safe points (WGS84) written at altitude 0.
    acceptance_radius_m : float, optional
        As for :func:`usvplan.export.missions.items.mission_items`.

    Returns
    -------
    dict
        Plain JSON types, finite numbers only.
    """
    items = mission_items(track, acceptance_radius_m=acceptance_radius_m)
    home = items[0]
    speed = _speed_of(items)
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "usvplan",
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "vehicleType": MAV_TYPE_SURFACE_BOAT,
            "cruiseSpeed": speed,
            "hoverSpeed": speed,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, 0.0],
            "items": [_simple_item(item) for item in items[1:]],
        },
        "geoFence": {
            "version": 2,
            "circles": [],
            "polygons": [
                {
                    "version": 1,
                    "inclusion": polygon.inclusion,
                    "fenceAction": DEFAULT_FENCE_ACTION,
                    "polygon": [[v.lat_deg, v.lon_deg] for v in polygon.vertices],
                }
                for polygon in (fence.polygons if fence is not None else ())
            ],
        },
        "rallyPoints": {
            "version": 2,
            "points": [[p.lat_deg, p.lon_deg, 0.0] for p in rally_points],
        },
    }


def fence_from_document(doc: Mapping[str, Any], *, margin_m: float = 0.0) -> Fence:
    """The geofence polygons of a validated ``.plan`` document (margin as given)."""
    return Fence(
        tuple(
            FencePolygon(tuple(LatLon(float(a), float(b)) for a, b in p["polygon"]),
                         bool(p["inclusion"]))
            for p in doc["geoFence"]["polygons"]
        ),
        margin_m,
    )


def items_from_document(doc: Mapping[str, Any]) -> list[MissionItem]:
    """The mission of a validated ``.plan`` document as items, home (planned) at seq 0."""
    lat, lon, _ = doc["mission"]["plannedHomePosition"]
    items = [MissionItem(0, 1, 0, 16, (0.0, 0.0, 0.0, 0.0), float(lat), float(lon), 0.0)]
    for item in doc["mission"]["items"]:
        p = [float(v) for v in item["params"]]
        items.append(MissionItem(len(items), 0, int(item["frame"]), int(item["command"]),
                                 (p[0], p[1], p[2], p[3]), p[4], p[5], p[6],
                                 1 if item["autoContinue"] else 0))
    return items


class _Invalid(Exception):
    pass


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _Invalid(f"{where} is {value!r}, not a finite number")
    return float(value)


def _latlon(pair: Any, where: str, size: int) -> None:
    if not isinstance(pair, list) or len(pair) != size:
        raise _Invalid(f"{where} is not a list of {size} numbers")
    for k, v in enumerate(pair):
        _number(v, f"{where}[{k}]")
    if not (-90 <= pair[0] <= 90 and -180 <= pair[1] <= 180):
        raise _Invalid(f"{where} is not a WGS84 position")


def _check_mission(mission: Any) -> None:
    if not isinstance(mission, dict):
        raise _Invalid("mission is not an object")
    if mission.get("version") != 2:
        raise _Invalid("mission version is not 2")
    for key in ("firmwareType", "vehicleType", "cruiseSpeed", "hoverSpeed"):
        _number(mission.get(key), f"mission {key}")
    _latlon(mission.get("plannedHomePosition"), "plannedHomePosition", 3)
    items = mission.get("items")
    if not isinstance(items, list) or not items:
        raise _Invalid("mission has no items")
    jump_ids = set()
    for k, item in enumerate(items):
        where = f"mission item {k + 1}"
        if not isinstance(item, dict) or item.get("type") != "SimpleItem":
            raise _Invalid(f"{where} is not a SimpleItem")
        for key in ("command", "frame"):
            if not isinstance(item.get(key), int) or isinstance(item.get(key), bool):
                raise _Invalid(f"{where} {key} is not an integer")
        params = item.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise _Invalid(f"{where} needs exactly 7 params")
        for j, p in enumerate(params):
            _number(p, f"{where} param{j + 1}")
        if item.get("autoContinue") is not True:
            raise _Invalid(f"{where} autoContinue is not true")
        jump = item.get("doJumpId")
        if not isinstance(jump, int) or jump in jump_ids:
            raise _Invalid(f"{where} doJumpId is missing or repeated")
        jump_ids.add(jump)
        present = [key in item for key in _ALTITUDE_KEYS]
        if any(present) and not all(present):
            raise _Invalid(f"{where} has only some of AltitudeMode/Altitude/AMSLAltAboveTerrain")


def _check_fence(fence: Any) -> None:
    if not isinstance(fence, dict) or fence.get("version") != 2:
        raise _Invalid("geoFence is not an object of version 2")
    if not isinstance(fence.get("circles"), list) or not isinstance(fence.get("polygons"), list):
        raise _Invalid("geoFence needs circles and polygons lists")
    for k, polygon in enumerate(fence["polygons"]):
        where = f"geoFence polygon {k}"
        if not isinstance(polygon, dict) or polygon.get("version") != 1:
            raise _Invalid(f"{where} is not an object of version 1")
        if not isinstance(polygon.get("inclusion"), bool):
            raise _Invalid(f"{where} inclusion is not a boolean")
        vertices = polygon.get("polygon")
        if not isinstance(vertices, list) or len(vertices) < 3:
            raise _Invalid(f"{where} needs at least 3 vertices")
        for j, v in enumerate(vertices):
            _latlon(v, f"{where} vertex {j}", 2)
        if vertices[0] == vertices[-1]:
            raise _Invalid(f"{where} repeats its first vertex")


def validate_plan_document(doc: Any) -> None:
    """Check a ``.plan`` document has the keys and types QGC requires.

    Raises
    ------
    ValueError
        Naming the first problem.
    """
    try:
        if not isinstance(doc, dict):
            raise _Invalid("is not a JSON object")
        if doc.get("fileType") != "Plan" or doc.get("version") != 1:
            raise _Invalid("fileType is not 'Plan' version 1")
        if not isinstance(doc.get("groundStation"), str):
            raise _Invalid("groundStation is not a string")
        _check_mission(doc.get("mission"))
        _check_fence(doc.get("geoFence"))
        rally = doc.get("rallyPoints")
        if not isinstance(rally, dict) or rally.get("version") != 2:
            raise _Invalid("rallyPoints is not an object of version 2")
        points = rally.get("points")
        if not isinstance(points, list):
            raise _Invalid("rallyPoints has no points list")
        for k, p in enumerate(points):
            _latlon(p, f"rally point {k}", 3)
    except _Invalid as exc:
        raise ValueError(str(exc)) from None


def _reject_constant(token: str) -> Any:
    raise ValueError(f"holds {token}, which strict JSON does not allow")


def read_plan(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and validate a ``.plan`` file.

    Raises
    ------
    InputFileError
        When the file is missing, not strict JSON, or not a valid plan.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"), parse_constant=_reject_constant)
        validate_plan_document(doc)
    except FileNotFoundError:
        raise InputFileError(p, "plan file not found") from None
    except json.JSONDecodeError as exc:
        raise InputFileError(p, f"is not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputFileError(p, f"is not a valid QGroundControl plan: {exc}") from None
    return doc  # type: ignore[no-any-return]


def write_plan(
    path: str | os.PathLike[str],
    track: Track,
    fence: Fence | None,
    rally_points: Sequence[LatLon],
    *,
    acceptance_radius_m: float = 2.0,
) -> Path:
    """Write one vessel's ``.plan`` atomically, re-read it and check it.

    The re-read document must validate and equal the one written (JSON floats
    round-trip exactly, so positions agree far better than 1e-7 degree).

    Raises
    ------
    OutputError
        When the file cannot be written or fails the check (it is removed).
    """
    doc = plan_document(track, fence, rally_points, acceptance_radius_m=acceptance_radius_m)
    validate_plan_document(doc)
    target = Path(path)
    write_text_atomic(target, dumps_indented(doc, indent=2) + "\n")
    try:
        back = read_plan(target)
    except InputFileError as exc:
        target.unlink(missing_ok=True)
        raise OutputError(f"{target}: written plan fails verification: {exc.problem}") from None
    if back != doc:
        target.unlink(missing_ok=True)
        raise OutputError(f"{target}: written plan re-reads differently")
    return target
