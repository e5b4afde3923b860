"""What the sim-boat says about itself: HEARTBEAT, position streams, STATUSTEXT, versions.

Each function encodes one MAVLink message from a :class:`BoatView` (the boat
at one instant), the way ArduPilot Rover fills it (``GCS_MAVLink_Rover.cpp``):

- HEARTBEAT: type MAV_TYPE_SURFACE_BOAT (11), autopilot ARDUPILOTMEGA (3),
  base_mode CUSTOM_MODE_ENABLED, + SAFETY_ARMED when armed, + GUIDED_ENABLED
  in the autopilot modes, + MANUAL_INPUT_ENABLED in MANUAL; custom_mode the
  Rover mode number; system_status STANDBY in HOLD, ACTIVE otherwise;
- GLOBAL_POSITION_INT: time_boot_ms on the SIM clock, lat/lon degE7, vx/vy
  the ground velocity north/east in cm/s, hdg the heading in cdeg;
- GPS_RAW_INT: fix_type 3 once the fix delay is over (1 before, 0 while the
  boat has no position at all), vel/cog the ground speed and course;
- MISSION_CURRENT with total (items after home) and mission_state;
- VFR_HUD, SYS_STATUS, HOME_POSITION, AUTOPILOT_VERSION;
- STATUSTEXT split in 50-byte chunks with an id, as MAVLink 2 allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan import __version__
from usvplan.simboat.pilot import MODE_AUTO, MODE_GUIDED, MODE_HOLD, MODE_LOITER, MODE_MANUAL
from usvplan.simboat.pilot import MODE_RTL as _MODE_RTL

__all__ = [
    "BoatView",
    "MSG_GLOBAL_POSITION_INT",
    "MSG_GPS_RAW_INT",
    "MSG_MISSION_CURRENT",
    "MSG_SYS_STATUS",
    "MSG_VFR_HUD",
    "STREAMS",
    "send_autopilot_version",
    "send_heartbeat",
    "send_home_position",
    "send_statustext",
    "send_stream",
]

MAV_TYPE_SURFACE_BOAT = 11
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MSG_SYS_STATUS = 1
MSG_GPS_RAW_INT = 24
MSG_GLOBAL_POSITION_INT = 33
MSG_MISSION_CURRENT = 42
MSG_VFR_HUD = 74
MSG_HOME_POSITION = 242
MSG_AUTOPILOT_VERSION = 148
#: Messages the boat streams, and which can be (re)timed with SET_MESSAGE_INTERVAL.
STREAMS = (MSG_GLOBAL_POSITION_INT, MSG_GPS_RAW_INT, MSG_MISSION_CURRENT, MSG_VFR_HUD,
           MSG_SYS_STATUS)
_STATUSTEXT_LEN = 50
_AUTOPILOT_MODES = (MODE_AUTO, MODE_GUIDED, MODE_LOITER, _MODE_RTL)


@dataclass(frozen=True, slots=True)
class BoatView:
    """The sim-boat at one instant, as the link reports it.

    ``lat_deg``/``lon_deg`` None while it has no position; ``speed_mps``
    through the water, ``north_mps``/``east_mps`` over the ground; ``heading_deg``
    compass; ``t_s`` the simulated clock; ``mission_state`` a MISSION_STATE.
    """

    t_s: float
    lat_deg: float | None
    lon_deg: float | None
    heading_deg: float
    speed_mps: float
    north_mps: float
    east_mps: float
    mode: int
    armed: bool
    has_fix: bool
    current_seq: int
    mission_items: int
    mission_state: int
    home: tuple[float, float] | None
    throttle_pct: int = 0

    @property
    def ground_speed_mps(self) -> float:
        """Speed over the ground, m/s."""
        return math.hypot(self.north_mps, self.east_mps)

    @property
    def course_deg(self) -> float:
        """Course over the ground, compass degrees (the heading when still)."""
        if self.ground_speed_mps < 1e-3:
            return self.heading_deg
        return math.degrees(math.atan2(self.east_mps, self.north_mps)) % 360.0


def _e7(deg: float | None) -> int:
    return 0 if deg is None else round(deg * 1e7)


def _cdeg(deg: float) -> int:
    return round(deg * 100.0) % 36000


def send_heartbeat(mav: Any, view: BoatView) -> None:
    """HEARTBEAT as ArduPilot Rover fills it for a boat."""
    base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if view.armed:
        base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
    if view.mode in _AUTOPILOT_MODES:
        base |= mavlink2.MAV_MODE_FLAG_GUIDED_ENABLED
    if view.mode == MODE_MANUAL:
        base |= mavlink2.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    status = mavlink2.MAV_STATE_STANDBY if view.mode == MODE_HOLD else mavlink2.MAV_STATE_ACTIVE
    mav.heartbeat_send(MAV_TYPE_SURFACE_BOAT, MAV_AUTOPILOT_ARDUPILOTMEGA, base, view.mode,
                       status)


def send_stream(mav: Any, msg_id: int, view: BoatView) -> None:
    """One message of the stream ``msg_id`` (one of :data:`STREAMS`)."""
    t_ms = int(round(view.t_s * 1000.0)) & 0xFFFFFFFF
    if msg_id == MSG_GLOBAL_POSITION_INT:
        if view.lat_deg is None:
            return
        mav.global_position_int_send(t_ms, _e7(view.lat_deg), _e7(view.lon_deg), 0, 0,
                                     round(view.north_mps * 100.0),
                                     round(view.east_mps * 100.0), 0, _cdeg(view.heading_deg))
    elif msg_id == MSG_GPS_RAW_INT:
        fix = 3 if view.has_fix else (0 if view.lat_deg is None else 1)
        mav.gps_raw_int_send(int(round(view.t_s * 1e6)), fix, _e7(view.lat_deg),
                             _e7(view.lon_deg), 0, 100 if view.has_fix else 9999,
                             100 if view.has_fix else 9999,
                             round(view.ground_speed_mps * 100.0), _cdeg(view.course_deg),
                             12 if view.has_fix else 0)
    elif msg_id == MSG_MISSION_CURRENT:
        mode = 1 if view.mode == MODE_AUTO else 2
        mav.mission_current_send(view.current_seq, max(view.mission_items - 1, 0),
                                 view.mission_state, mode)
    elif msg_id == MSG_VFR_HUD:
        mav.vfr_hud_send(view.speed_mps, view.ground_speed_mps, round(view.heading_deg) % 360,
                         min(max(view.throttle_pct, 0), 100), 0.0, 0.0)
    elif msg_id == MSG_SYS_STATUS:
        gps = 32  # MAV_SYS_STATUS_SENSOR_GPS
        mav.sys_status_send(gps, gps, gps if view.has_fix else 0, 0, 12600, -1, -1, 0, 0, 0, 0,
                            0, 0)


def send_home_position(mav: Any, view: BoatView) -> bool:
    """HOME_POSITION, when the boat has a home; whether it was sent."""
    if view.home is None:
        return False
    mav.home_position_send(_e7(view.home[0]), _e7(view.home[1]), 0, 0.0, 0.0, 0.0,
                           [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(round(view.t_s * 1e6)))
    return True


def _version_number() -> int:
    parts = [int(p) if p.isdigit() else 0 for p in __version__.split(".")[:3]]
    parts += [0] * (3 - len(parts))
    return (parts[0] << 24) | (parts[1] << 16) | (parts[2] << 8)  # release type 0: dev


def send_autopilot_version(mav: Any, sysid: int) -> None:
    """AUTOPILOT_VERSION: mission int/fence/rally, COMMAND_INT, MAVLink 2; usvplan's version."""
    caps = (mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
            | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | mavlink2.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
    custom = list(b"usvplan\0")
    mav.autopilot_version_send(caps, _version_number(), 0, 0, 0, custom, [0] * 8, [0] * 8, 0, 0,
                               sysid)


def send_statustext(mav: Any, text: str, severity: int, chunk_id: int) -> None:
    """STATUSTEXT; a text over 50 bytes goes in chunks sharing ``chunk_id`` (1-65535)."""
    data = text.encode("ascii", "replace")
    if len(data) <= _STATUSTEXT_LEN:
        mav.statustext_send(severity, data)
        return
    chunks = [data[k:k + _STATUSTEXT_LEN] for k in range(0, len(data), _STATUSTEXT_LEN)]
    for seq, chunk in enumerate(chunks):
        mav.statustext_send(severity, chunk, chunk_id, seq)
    if len(chunks[-1]) == _STATUSTEXT_LEN:
        mav.statustext_send(severity, b"", chunk_id, len(chunks))  # the terminating chunk
