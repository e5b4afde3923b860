"""The vehicle side of the MAVLink mission protocol, for the sim-boat (mission, fence, rally).

What ArduPilot's ``MissionItemProtocol`` does, for mission_type 0 (mission),
1 (fence) and 2 (rally), as MISSION_FORMATS.md section 4 describes it:

- upload: MISSION_COUNT(n, type) → the vehicle asks MISSION_REQUEST_INT(seq)
  for 0..n-1 → MISSION_ITEM_INT (or the legacy float MISSION_ITEM) → after the
  last, MISSION_ACK(ACCEPTED), and only then the stored items are replaced (a
  failed upload leaves the old ones). n = 0 clears. A request the ground
  station does not answer is repeated every ``request_interval_s``; after
  ``upload_timeout_s`` of silence the upload is cancelled
  (MAV_MISSION_OPERATION_CANCELLED);
- download: MISSION_REQUEST_LIST(type) → MISSION_COUNT; MISSION_REQUEST_INT or
  MISSION_REQUEST(seq) → MISSION_ITEM_INT or MISSION_ITEM; an unknown seq gets
  MISSION_ACK(INVALID_SEQUENCE); the station's closing MISSION_ACK is taken;
- MISSION_CLEAR_ALL(type, 255 for all) → MISSION_ACK(ACCEPTED).

Checks on each uploaded item, as AP_Mission's: a frame ArduPilot takes
(global 0/3/5/6/10/11; 2 "mission" for items without a position), no Inf in
any param and no NaN in params 1-4 (param4 of NAV_WAYPOINT may be NaN), a
lat/lon in range for items with a position, fence items 5000-5004 only in a
fence and rally items 5100 only in a rally list.

What is stored is what Rover keeps: a NAV_WAYPOINT keeps param1 (whole
seconds of hold) and nothing else; altitudes keep centimetres; item 0 of a
mission reads back as the vehicle's own home.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.export.missions.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_RALLY_POINT,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MissionItem,
)

__all__ = ["MAX_ITEMS", "MissionServer"]

MISSION_TYPES = (0, 1, 2)
MISSION_TYPE_ALL = 255
MAX_ITEMS = 10000
_FRAMES_WITH_POSITION = (0, 3, 5, 6, 10, 11)
_FRAME_MISSION = 2
_FENCE_COMMANDS = range(5000, 5005)
# DO_JUMP, DO_CHANGE_SPEED, CONDITION_DELAY/DISTANCE, DO_SET_SERVO, DO_REPEAT_SERVO,
# DO_SET_REVERSE, DO_GUIDED_LIMITS: their x/y are no position.
_NO_POSITION_COMMANDS = (177, MAV_CMD_DO_CHANGE_SPEED, 112, 114, 183, 184, 194, 222)


@dataclass(slots=True)
class _Upload:
    """An upload in progress (mutable)."""

    mission_type: int
    count: int
    peer: tuple[int, int]
    items: list[MissionItem] = field(default_factory=list)
    last_heard_s: float = 0.0
    last_request_s: float = 0.0


def _result_of(msg: Any, mission_type: int) -> tuple[int, MissionItem | None]:
    """(MAV_MISSION_RESULT, the item as stored) of one uploaded MISSION_ITEM(_INT)."""
    command, frame = int(msg.command), int(msg.frame)
    params = [float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4)]
    for k, value in enumerate(params):
        nan_ok = k == 3 and command == MAV_CMD_NAV_WAYPOINT
        if math.isinf(value) or (math.isnan(value) and not nan_ok):
            return mavlink2.MAV_MISSION_INVALID_PARAM1 + k, None
    if math.isnan(params[3]):
        params[3] = 0.0
    if msg.get_type() == "MISSION_ITEM_INT":
        lat, lon = int(msg.x) / 1e7, int(msg.y) / 1e7
    else:
        lat, lon = float(msg.x), float(msg.y)
    alt = float(msg.z)
    if not math.isfinite(alt):
        return mavlink2.MAV_MISSION_INVALID_PARAM7, None
    if mission_type == 1 and command not in _FENCE_COMMANDS:
        return mavlink2.MAV_MISSION_UNSUPPORTED, None
    if mission_type == 2 and command != MAV_CMD_NAV_RALLY_POINT:
        return mavlink2.MAV_MISSION_UNSUPPORTED, None
    has_position = command not in _NO_POSITION_COMMANDS
    if frame not in _FRAMES_WITH_POSITION and not (frame == _FRAME_MISSION and not has_position):
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME, None
    if has_position and not (math.isfinite(lat) and -90 <= lat <= 90):
        return mavlink2.MAV_MISSION_INVALID_PARAM5_X, None
    if has_position and not (math.isfinite(lon) and -180 <= lon <= 180):
        return mavlink2.MAV_MISSION_INVALID_PARAM6_Y, None
    if not has_position and not (math.isfinite(lat) and math.isfinite(lon)):
        lat = lon = 0.0
    if command == MAV_CMD_NAV_WAYPOINT and mission_type == 0:
        params = [float(min(max(int(params[0]), 0), 65535)), 0.0, 0.0, 0.0]
    elif command == MAV_CMD_DO_CHANGE_SPEED:
        params[3] = 0.0
    item = MissionItem(int(msg.seq), 0, frame, command, (params[0], params[1], params[2],
                                                        params[3]),
                       lat, lon, round(alt * 100.0) / 100.0)
    return mavlink2.MAV_MISSION_ACCEPTED, item


@dataclass(slots=True)
class MissionServer:
    """The mission store of one vehicle and its side of the protocol.

    ``on_change(mission_type, items)`` is called after a completed upload or a
    clear; ``home`` returns the (lat, lon) degrees item 0 reads back as.
    """

    mav: Any
    on_change: Callable[[int, tuple[MissionItem, ...]], None]
    home: Callable[[], tuple[float, float] | None]
    request_interval_s: float = 0.5
    upload_timeout_s: float = 8.0
    stored: dict[int, tuple[MissionItem, ...]] = field(
        default_factory=lambda: {t: () for t in MISSION_TYPES})
    _upload: _Upload | None = None

    def handle(self, msg: Any, now_s: float) -> bool:
        """Act on one message if it belongs to the mission protocol; whether it did."""
        kind = msg.get_type()
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = int(getattr(msg, "mission_type", 0))
        if kind == "MISSION_CLEAR_ALL":
            self._clear(mission_type, peer)
        elif kind == "MISSION_COUNT":
            self._begin_upload(int(msg.count), mission_type, peer, now_s)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(msg, mission_type, peer, now_s)
        elif kind == "MISSION_REQUEST_LIST":
            if mission_type not in MISSION_TYPES:
                self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)
            else:
                self.mav.mission_count_send(*peer, len(self.stored[mission_type]), mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._send_item(int(msg.seq), mission_type, peer, legacy=kind == "MISSION_REQUEST")
        elif kind == "MISSION_ACK":
            pass  # the station's closing ACK of a download
        else:
            return False
        return True

    def tick(self, now_s: float) -> None:
        """Repeat an unanswered item request; cancel an upload gone silent."""
        up = self._upload
        if up is None:
            return
        if now_s - up.last_heard_s > self.upload_timeout_s:
            self.mav.mission_ack_send(*up.peer, mavlink2.MAV_MISSION_OPERATION_CANCELLED,
                                      up.mission_type)
            self._upload = None
        elif now_s - up.last_request_s >= self.request_interval_s:
            self._request(up, now_s)

    def _clear(self, mission_type: int, peer: tuple[int, int]) -> None:
        types = MISSION_TYPES if mission_type == MISSION_TYPE_ALL else (mission_type,)
        if not set(types) <= set(MISSION_TYPES):
            self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)
            return
        for t in types:
            self.stored[t] = ()
            self.on_change(t, ())
        self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_ACCEPTED, mission_type)

    def _begin_upload(self, count: int, mission_type: int, peer: tuple[int, int],
                      now_s: float) -> None:
        if mission_type not in MISSION_TYPES:
            self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)
            return
        if count > MAX_ITEMS:
            self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_NO_SPACE, mission_type)
            return
        if count == 0:
            self._upload = None
            self.stored[mission_type] = ()
            self.on_change(mission_type, ())
            self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_ACCEPTED, mission_type)
            return
        self._upload = _Upload(mission_type, count, peer, last_heard_s=now_s)
        self._request(self._upload, now_s)

    def _request(self, up: _Upload, now_s: float) -> None:
        self.mav.mission_request_int_send(*up.peer, len(up.items), up.mission_type)
        up.last_request_s = now_s

    def _item(self, msg: Any, mission_type: int, peer: tuple[int, int], now_s: float) -> None:
        up = self._upload
        if up is None or up.mission_type != mission_type or up.peer != peer:
            return
        up.last_heard_s = now_s
        if int(msg.seq) != len(up.items):
            self._request(up, now_s)  # a repeat or an item out of order: ask again
            return
        result, item = _result_of(msg, mission_type)
        if item is None:
            self.mav.mission_ack_send(*peer, result, mission_type)
            self._upload = None
            return
        up.items.append(item)
        if len(up.items) < up.count:
            self._request(up, now_s)
            return
        self._upload = None
        self.stored[mission_type] = tuple(up.items)
        self.on_change(mission_type, self.stored[mission_type])
        self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_ACCEPTED, mission_type)

    def _send_item(self, seq: int, mission_type: int, peer: tuple[int, int], *,
                   legacy: bool) -> None:
        items = self.stored.get(mission_type, ())
        if not 0 <= seq < len(items):
            self.mav.mission_ack_send(*peer, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        item = items[seq]
        lat, lon, frame, command = item.lat_deg, item.lon_deg, item.frame, item.command
        if mission_type == 0 and seq == 0:
            home = self.home()
            if home is not None:
                lat, lon = home
            frame, command = MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT
        p = item.params
        if legacy:
            self.mav.mission_item_send(*peer, seq, frame, command, 0, 1, *p, lat, lon,
                                       item.alt_m, mission_type)
        else:
            self.mav.mission_item_int_send(*peer, seq, frame, command, 0, 1, *p,
                                           round(lat * 1e7), round(lon * 1e7), item.alt_m,
                                           mission_type)
