"""The MAVLink mission of one vessel, as items, before any file format.

Both ``.waypoints`` and ``.plan`` writers and the uploader take their items from
:func:`mission_items`, so the three always carry the same mission:

- seq 0: home, the vessel's start (ArduPilot reserves slot 0 for home);
- seq 1: MAV_CMD_NAV_WAYPOINT at the start;
- then, for every leg, MAV_CMD_DO_CHANGE_SPEED when its speed differs from the
  previous leg's, followed by the MAV_CMD_NAV_WAYPOINT that ends the leg;
- a NAV_WAYPOINT's param1 is the whole seconds the vessel holds there before
  the next leg (where the planner makes it wait), param2 the acceptance radius.

ArduPilot's AP_Mission starts the DO commands that lie between two navigation
commands when it advances to the second one, so a DO_CHANGE_SPEED written just
before a leg's NAV_WAYPOINT sets that leg's speed (MISSION_FORMATS.md 3).

Waypoints closer together than the acceptance radius are thinned (keeping the
first and last): a vessel counts a waypoint as reached within that radius, so
closer ones would be skipped or make it weave. Every leg gets the speed that
keeps the vessel on the common clock as the autopilot sails it: a Rover takes a
waypoint as reached within the acceptance radius and starts the next leg's
speed there, so each speed holds from one such switch station to the next
(:class:`MissionTiming`); a leg that spans several planned legs is driven at
their mean speed. The waypoints' own ``speed_mps`` is not used: it is the
planner's speed along its track, while the vessel drives straight chords.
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
    "MissionTiming",
    "mission_items",
    "mission_legs",
    "mission_timing",
    "switch_stations",
    "thin_waypoints",
    "waypoint_mission_items",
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

    ``start_deg``/``end_deg`` are (lat, lon) degrees; ``hold_s`` the whole
    seconds the vessel holds at the start before it leaves (param1 of the
    NAV_WAYPOINT there); ``speed_mps`` the ground speed set for the leg;
    ``start_seq``/``end_seq`` the mission indices of its NAV_WAYPOINTs.
    """

    index: int
    start_deg: tuple[float, float]
    end_deg: tuple[float, float]
    speed_mps: float
    start_seq: int
    end_seq: int
    hold_s: float = 0.0


#: A planned sub-leg shorter than this (metres) is a wait, not a move.
WAIT_LENGTH_M = 1e-6


def thin_waypoints(waypoints: Sequence[Waypoint], radius_m: float) -> list[int]:
    """Indices of the waypoints kept when no two consecutive ones may be closer than ``radius_m``.

    The first and the last waypoint are always kept. A waypoint is kept when it
    lies at least ``radius_m`` (plane metres) from the last kept one; the last
    waypoint replaces the last kept one when it lies closer than that to it
    (unless that one is the first). Points within :data:`WAIT_LENGTH_M` of the
    last kept one are the same place (a wait), whatever the radius.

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
        the last waypoint or one at the same place (just ``[0]`` for a vessel
        that never moves).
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
        if d >= radius_m and d > WAIT_LENGTH_M:
            kept.append(i)
    final = len(waypoints) - 1
    if kept[-1] != final and gap(kept[-1], final) > WAIT_LENGTH_M:
        if len(kept) > 1 and gap(kept[-1], final) < radius_m:
            kept[-1] = final
        else:
            kept.append(final)
    return kept


#: Longest hold (s) of a NAV_WAYPOINT: ArduPilot stores param1 as uint16.
MAX_HOLD_S = 65535


def _schedule(waypoints: Sequence[Waypoint], kept: Sequence[int], radius_m: float, name: str
              ) -> tuple[list[float], list[float], list[float]]:
    """Whole-second holds at each kept waypoint and the speed (m/s) of each leg after it.

    The planner makes a vessel wait by repeating a position (a zero-length
    sub-leg with time). A wait becomes a hold (NAV_WAYPOINT param1, whole
    seconds; boats keep station) at the start of the mission leg it falls in,
    which lies within ``radius_m`` of it (thinning dropped only waypoints that
    close to the leg's start), or else at the leg's end (the last leg, whose
    end replaced a close last waypoint). Every leg then gets the speed that
    brings the vessel to its end at the planned time: straight length over the
    planned time left for moving, so never faster than planned. Holds are
    rounded down, so rounding only ever slows the next leg a little and the
    clock never drifts (paper: common clock of the fleet, DESIGN.md Smoothing).

    Returns
    -------
    holds_s : list of float
        Per kept waypoint, whole seconds to hold there after arriving.
    speeds_mps : list of float
        Per leg between consecutive kept waypoints.
    arrive_s : list of float
        Per kept waypoint, its planned arrival (before its hold) on the common clock.
    """
    def gap(i: int, j: int) -> float:
        a, b = waypoints[i].xy, waypoints[j].xy
        return math.hypot(b.x_m - a.x_m, b.y_m - a.y_m)

    count = len(kept)
    wait_after = [0.0] * count  # planned waiting at kept waypoint g after arriving
    early = [0.0] * count  # planned arrival at kept g is its time minus this
    for g in range(count - 1):
        a, b = kept[g], kept[g + 1]
        for k in range(a, b):
            if gap(k, k + 1) <= WAIT_LENGTH_M:
                dt = waypoints[k + 1].t_s - waypoints[k].t_s
                if gap(k, a) <= radius_m:
                    wait_after[g] += dt
                else:
                    wait_after[g + 1] += dt
                    early[g + 1] += dt
    final = len(waypoints) - 1
    if kept[-1] != final:  # the goal repeated at the end: a wait there
        wait_after[-1] += waypoints[final].t_s - waypoints[kept[-1]].t_s
    holds: list[float] = []
    speeds: list[float] = []
    clock = waypoints[kept[0]].t_s
    arrivals = [clock]
    for g in range(count):
        leave_planned = waypoints[kept[g]].t_s - early[g] + wait_after[g]
        hold = float(math.floor(max(0.0, leave_planned - clock) + 1e-9))
        if hold > MAX_HOLD_S:
            raise ValueError(f"vessel {name!r} waits {hold:.0f} s at waypoint {kept[g]}, longer "
                             f"than a NAV_WAYPOINT can hold ({MAX_HOLD_S} s)")
        holds.append(hold)
        if g == count - 1:
            break
        arrive = waypoints[kept[g + 1]].t_s - early[g + 1]
        moving = arrive - (clock + hold)
        length = gap(kept[g], kept[g + 1])
        speed = length / moving if moving > 0 else math.inf
        if not math.isfinite(speed) or speed <= 0:
            raise ValueError(
                f"vessel {name!r}, leg {g + 1}: {length:.3f} m in {moving:.3f} s gives no "
                "usable speed (waypoint times must increase along the track)"
            )
        speeds.append(speed)
        clock = arrive
        arrivals.append(arrive)
    return holds, speeds, arrivals


@dataclass(frozen=True, slots=True)
class MissionTiming:
    """What a vessel's mission asks and when, as the autopilot sails it.

    A Rover counts a waypoint reached within its acceptance radius R (WP_RADIUS)
    and then starts the next leg, running the DO_CHANGE_SPEED before it. So
    the speed of leg ``g`` (kept waypoint ``g`` to ``g + 1``) is sailed from
    R before waypoint ``g`` to R before waypoint ``g + 1``, the switch
    stations (the first leg from the start, the last to the goal, where the
    boat stops). Each leg's speed is the one that brings the vessel from one
    switch station to the next at the plan's times there: the length of the
    stretch over the plan's time for it, less the hold. Speeds written at
    waypoint ``g`` would otherwise take effect R early: after a crawl, a boat
    would gain R over the crawl's speed (2 m at 0.12 m/s is 16 s ahead).
    Every such speed is a time-weighted blend of two planned leg speeds, so
    never above the faster of them.

    Attributes
    ----------
    kept : list of int
        Indices of the waypoints that become NAV_WAYPOINTs.
    holds_s : list of float
        Whole seconds held at each kept waypoint.
    speeds_mps : list of float
        The speed written for each leg.
    switch_m : list of float
        Per kept waypoint, the station (metres along the straight legs from the
        start) where the autopilot takes it as reached.
    switch_t_s : list of float
        The plan's time at each switch station (before the hold there).
    """

    kept: list[int]
    holds_s: list[float]
    speeds_mps: list[float]
    switch_m: list[float]
    switch_t_s: list[float]


def switch_stations(lengths_m: Sequence[float], radius_m: float) -> list[float]:
    """Where the autopilot takes each waypoint as reached, metres along the legs from the start.

    ``lengths_m`` are the straight legs between consecutive waypoints; the start
    and the goal are at 0 and the total, every other waypoint ``radius_m``
    before itself (never before the waypoint ahead of it).
    """
    stations = [0.0]
    for length in lengths_m:
        stations.append(stations[-1] + float(length))
    ends = list(stations)
    for j in range(1, len(stations) - 1):
        ends[j] = max(stations[j] - radius_m, stations[j - 1])
    return ends


def mission_timing(waypoints: Sequence[Waypoint], radius_m: float, name: str) -> MissionTiming:
    """The kept waypoints, holds and leg speeds of a mission (class :class:`MissionTiming`).

    Raises
    ------
    ValueError
        When a leg has no finite, positive speed, or a hold is too long.
    """
    kept = thin_waypoints(waypoints, radius_m)
    holds, speeds, arrive = _schedule(waypoints, kept, radius_m, name)
    xy = [waypoints[k].xy for k in kept]
    lengths = [math.hypot(b.x_m - a.x_m, b.y_m - a.y_m)
               for a, b in zip(xy[:-1], xy[1:], strict=True)]
    ends = switch_stations(lengths, radius_m)
    starts = switch_stations(lengths, 0.0)
    last = len(kept) - 1

    def planned_at(j: int) -> float:
        """The plan's time at switch station ``j`` (on leg ``j - 1``, before waypoint j)."""
        if j in (0, last) or ends[j] >= starts[j]:
            return arrive[j]
        depart = arrive[j - 1] + holds[j - 1]
        return depart + (ends[j] - starts[j - 1]) / speeds[j - 1]

    times = [planned_at(j) for j in range(len(kept))]
    sailed: list[float] = []
    for g, speed in enumerate(speeds):
        stretch = ends[g + 1] - ends[g]
        moving = times[g + 1] - times[g] - holds[g]
        sailed.append(stretch / moving if stretch > 1e-9 and moving > 0 else speed)
    return MissionTiming(kept, holds, sailed, ends, times)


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
    return waypoint_mission_items(track.waypoints, track.name,
                                  acceptance_radius_m=acceptance_radius_m)


def waypoint_mission_items(wps: Sequence[Waypoint], name: str, *,
                           acceptance_radius_m: float = 2.0) -> tuple[MissionItem, ...]:
    """:func:`mission_items` of timed waypoints (every one with ``latlon``) of vessel ``name``."""
    if not wps:
        raise ValueError(f"vessel {name!r} has no waypoints")
    missing = [i for i, w in enumerate(wps) if w.latlon is None]
    if missing:
        raise ChartError(
            f"vessel {name!r}: waypoint {missing[0]} has no lat/lon; mission files "
            "need a geo-referenced chart (ingest it with a world file or --bounds)"
        )
    timing = mission_timing(wps, acceptance_radius_m, name)
    kept, holds, speeds = timing.kept, timing.holds_s, timing.speeds_mps
    home = wps[0].latlon
    assert home is not None
    items = [
        MissionItem(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, (0.0, 0.0, 0.0, 0.0),
                    home.lat_deg, home.lon_deg, 0.0)
    ]

    def nav(g: int) -> MissionItem:
        pos = wps[kept[g]].latlon
        assert pos is not None
        return MissionItem(len(items), 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT,
                           (holds[g], float(acceptance_radius_m), 0.0, 0.0),
                           pos.lat_deg, pos.lon_deg, 0.0)

    items.append(nav(0))
    previous: float | None = None
    for g, speed in enumerate(speeds, start=1):
        if previous is None or abs(speed - previous) > SPEED_TOLERANCE_MPS:
            items.append(MissionItem(len(items), 0, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                     MAV_CMD_DO_CHANGE_SPEED,
                                     (SPEED_TYPE_GROUND, float(speed), THROTTLE_NO_CHANGE, 0.0),
                                     0.0, 0.0, 0.0))
            previous = speed
        items.append(nav(g))
    return tuple(items)


def mission_legs(items: Sequence[MissionItem]) -> list[MissionLeg]:
    """The straight legs a vessel drives through ``items`` (as :func:`mission_items` lays out).

    The first NAV_WAYPOINT after home is the start; every later one ends a leg
    driven at the speed of the last DO_CHANGE_SPEED before it, after holding
    param1 seconds at the NAV_WAYPOINT that starts it.

    Raises
    ------
    ValueError
        When there is no NAV_WAYPOINT after home, or a leg has no speed set.
    """
    navs_seen = 0
    previous: MissionItem | None = None
    speed: float | None = None
    legs: list[MissionLeg] = []
    for item in items[1:]:
        if item.command == MAV_CMD_DO_CHANGE_SPEED:
            speed = item.params[1]
        elif item.command == MAV_CMD_NAV_WAYPOINT:
            if item.params[0] < 0:
                raise ValueError(f"mission item {item.seq}: negative hold time")
            if previous is not None:
                if speed is None or speed <= 0:
                    raise ValueError(f"mission item {item.seq}: leg has no positive speed set")
                legs.append(MissionLeg(len(legs) + 1, (previous.lat_deg, previous.lon_deg),
                                       (item.lat_deg, item.lon_deg), speed, previous.seq,
                                       item.seq, previous.params[0]))
            previous = item
            navs_seen += 1
    if navs_seen == 0:
        raise ValueError("the mission has no NAV_WAYPOINT after home")
    return legs
