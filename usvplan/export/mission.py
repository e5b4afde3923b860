"""The MAVLink mission of one vessel, as items, before any file format.

Both ``.waypoints`` and ``.plan`` writers and the uploader take their items from
:func:`mission_items`, so the three always carry the same mission:

- seq 0: home, the vessel's start (ArduPilot reserves slot 0 for home);
- seq 1: MAV_CMD_NAV_WAYPOINT at the start;
- then, for every leg, MAV_CMD_DO_CHANGE_SPEED when its speed differs from the
  previous leg's, followed by the MAV_CMD_NAV_WAYPOINT that ends the leg.

ArduPilot's AP_Mission starts the DO commands that lie between two navigation
commands when it advances to the second one, so a DO_CHANGE_SPEED written just
before a leg's NAV_WAYPOINT sets that leg's speed (MISSION_FORMATS.md 3).

Waypoints closer together than the acceptance radius are thinned (keeping the
first and last): a vessel counts a waypoint as reached within that radius, so
closer ones would be skipped or make it weave. Every leg gets the speed that
keeps its arrival time on the common clock: its straight length over its
planned duration (a leg that spans several planned legs, or a wait, is driven
at their mean speed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from usvplan.errors import ChartError
from usvplan.types import Track, Waypoint

__all__ = [
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION",
    "MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION",
    "MAV_CMD_NAV_RALLY_POINT",
    "MAV_CMD_NAV_WAYPOINT",
    "MAV_FRAME_GLOBAL",
    "MAV_FRAME_GLOBAL_RELATIVE_ALT",
    "MissionItem",
    "MissionLeg",
    "mission_items",
    "mission_legs",
    "thin_waypoints",
]

MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
MAV_CMD_NAV_RALLY_POINT = 5100
SPEED_TYPE_GROUND = 1.0
THROTTLE_NO_CHANGE = -1.0
#: Two leg speeds closer than this (m/s) count as equal: no DO_CHANGE_SPEED between them.
SPEED_TOLERANCE_MPS = 1e-6


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MAVLink mission item (the 12 columns of a ``QGC WPL 110`` line).

    Attributes
    ----------
    seq : int
        Index, 0 = home.
    current, autocontinue : int
        0 or 1.
    frame, command : int
        MAV_FRAME and MAV_CMD ids.
    params : tuple of 4 float
        param1-param4 (meaning depends on ``command``).
    lat_deg, lon_deg : float
        param5/param6 (x/y): WGS84 degrees, 0 for items without a position.
    alt_m : float
        param7 (z): metres in ``frame``'s reference.
    """

    seq: int
    current: int
    frame: int
    command: int
    params: tuple[float, float, float, float]
    lat_deg: float
    lon_deg: float
    alt_m: float
    autocontinue: int = 1

    def __post_init__(self) -> None:
        values = (*self.params, self.lat_deg, self.lon_deg, self.alt_m)
        if len(self.params) != 4 or not all(math.isfinite(v) for v in values):
            raise ValueError(
                f"mission item {self.seq} (command {self.command}) holds a non-finite "
                f"value: {values}"
            )
        if self.current not in (0, 1) or self.autocontinue not in (0, 1):
            raise ValueError(f"mission item {self.seq}: current/autocontinue must be 0 or 1")


@dataclass(frozen=True, slots=True)
class MissionLeg:
    """A straight leg of a mission as the vessel will drive it.

    ``start_deg``/``end_deg`` are (lat, lon) degrees; ``speed_mps`` the ground
    speed set for it; ``end_seq`` the mission index of its NAV_WAYPOINT.
    """

    index: int
    start_deg: tuple[float, float]
    end_deg: tuple[float, float]
    speed_mps: float
    end_seq: int


def thin_waypoints(waypoints: Sequence[Waypoint], radius_m: float) -> list[int]:
    """Indices of the waypoints kept when no two consecutive ones may be closer than ``radius_m``.

    The first and the last waypoint are always kept. A waypoint is kept when it
    lies at least ``radius_m`` (plane metres) from the last kept one; the last
    waypoint replaces the last kept one when it lies closer than that to it
    (unless that one is the first).

    Parameters
    ----------
    waypoints : sequence of Waypoint
        The smoothed, timed waypoints (plane frame metres).
    radius_m : float
        The acceptance radius, metres, >= 0.

    Returns
    -------
    list of int
        Increasing indices into ``waypoints``, starting with 0 and ending with
        ``len(waypoints) - 1`` (just ``[0]`` for a vessel that never moves).
    """
    if not waypoints:
        raise ValueError("a track needs at least one waypoint")
    if not (math.isfinite(radius_m) and radius_m >= 0):
        raise ValueError(f"acceptance radius must be >= 0 m, got {radius_m}")
    def gap(i: int, j: int) -> float:
        a, b = waypoints[i].xy, waypoints[j].xy
        return math.hypot(b.x_m - a.x_m, b.y_m - a.y_m)

    kept = [0]
    for i in range(1, len(waypoints)):
        d = gap(kept[-1], i)
        if d >= radius_m and d > 0:
            kept.append(i)
    final = len(waypoints) - 1
    if kept[-1] != final:
        if len(kept) > 1 and (gap(kept[-1], final) < radius_m or gap(kept[-1], final) == 0):
            kept[-1] = final
            if gap(kept[-2], final) == 0:
                kept.pop()
        elif gap(kept[-1], final) > 0:
            kept.append(final)
    return kept


def _leg_speeds(waypoints: Sequence[Waypoint], kept: Sequence[int], name: str) -> list[float]:
    """Ground speed (m/s) of each leg between consecutive kept waypoints.

    The vessel drives each leg straight, so the speed that keeps the common
    clock is the leg's straight length over its planned duration (for a leg that
    is one planned straight leg this is the planner's ``speed_mps``).
    """
    speeds: list[float] = []
    for leg, (a, b) in enumerate(zip(kept[:-1], kept[1:], strict=True), start=1):
        wa, wb = waypoints[a], waypoints[b]
        length = math.hypot(wb.xy.x_m - wa.xy.x_m, wb.xy.y_m - wa.xy.y_m)
        duration = wb.t_s - wa.t_s
        speed = length / duration if duration > 0 else math.inf
        if not math.isfinite(speed) or speed <= 0:
            raise ValueError(
                f"vessel {name!r}, leg {leg}: {length:.3f} m in {duration:.3f} s gives no "
                "usable speed (waypoint times must increase along the track)"
            )
        speeds.append(speed)
    return speeds


def mission_items(track: Track, *, acceptance_radius_m: float = 2.0) -> tuple[MissionItem, ...]:
    """The mission of one vessel: home, then NAV_WAYPOINTs with DO_CHANGE_SPEED where needed.

    Parameters
    ----------
    track : Track
        The vessel's plan; every waypoint must carry ``latlon``.
    acceptance_radius_m : float, optional
        Waypoint acceptance radius in metres, written as NAV_WAYPOINT param2
        (shown by ground stations; Rover's arrival radius is its WP_RADIUS).

    Returns
    -------
    tuple of MissionItem
        seq 0 home (frame 0, command 16, current 1), then items in frame 3 at
        altitude 0 from seq 1.

    Raises
    ------
    ChartError
        When a waypoint has no lat/lon (a text grid has no geo-reference, so no
        mission can be written for it).
    ValueError
        When a leg has no finite, positive speed.
    """
    wps = track.waypoints
    if not wps:
        raise ValueError(f"vessel {track.name!r} has no waypoints")
    missing = [i for i, w in enumerate(wps) if w.latlon is None]
    if missing:
        raise ChartError(
            f"vessel {track.name!r}: waypoint {missing[0]} has no lat/lon; mission files "
            "need a geo-referenced chart (ingest it with a world file or --bounds)"
        )
    kept = thin_waypoints(wps, acceptance_radius_m)
    speeds = _leg_speeds(wps, kept, track.name)
    home = wps[0].latlon
    assert home is not None
    items = [
        MissionItem(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, (0.0, 0.0, 0.0, 0.0),
                    home.lat_deg, home.lon_deg, 0.0)
    ]

    def nav(index: int) -> MissionItem:
        pos = wps[index].latlon
        assert pos is not None
        return MissionItem(len(items), 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT,
                           (0.0, float(acceptance_radius_m), 0.0, 0.0),
                           pos.lat_deg, pos.lon_deg, 0.0)

    items.append(nav(kept[0]))
    previous: float | None = None
    for index, speed in zip(kept[1:], speeds, strict=True):
        if previous is None or abs(speed - previous) > SPEED_TOLERANCE_MPS:
            items.append(MissionItem(len(items), 0, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                     MAV_CMD_DO_CHANGE_SPEED,
                                     (SPEED_TYPE_GROUND, float(speed), THROTTLE_NO_CHANGE, 0.0),
                                     0.0, 0.0, 0.0))
            previous = speed
        items.append(nav(index))
    return tuple(items)


def mission_legs(items: Sequence[MissionItem]) -> list[MissionLeg]:
    """The straight legs a vessel drives through ``items`` (as :func:`mission_items` lays out).

    The first NAV_WAYPOINT after home is the start; every later one ends a leg
    driven at the speed of the last DO_CHANGE_SPEED before it.

    Raises
    ------
    ValueError
        When there is no NAV_WAYPOINT after home, or a leg has no speed set.
    """
    navs_seen = 0
    position: tuple[float, float] | None = None
    speed: float | None = None
    legs: list[MissionLeg] = []
    for item in items[1:]:
        if item.command == MAV_CMD_DO_CHANGE_SPEED:
            speed = item.params[1]
        elif item.command == MAV_CMD_NAV_WAYPOINT:
            here = (item.lat_deg, item.lon_deg)
            if position is not None:
                if speed is None or speed <= 0:
                    raise ValueError(f"mission item {item.seq}: leg has no positive speed set")
                legs.append(MissionLeg(len(legs) + 1, position, here, speed, item.seq))
            position = here
            navs_seen += 1
    if navs_seen == 0:
        raise ValueError("the mission has no NAV_WAYPOINT after home")
    return legs
