"""A loopback MAVLink vehicle for the upload tests: plays ArduPilot's side of the mission protocol.

It listens with ``udpin:127.0.0.1:PORT`` in a thread, sends heartbeats once a
ground station has spoken, asks for every item of an upload with
MISSION_REQUEST_INT (or the legacy MISSION_REQUEST), ACKs, stores the items per
mission_type and serves them back on MISSION_REQUEST_LIST. Modes make it
misbehave: ``nack`` rejects the first item, ``silent`` ignores mission messages,
``dead`` sends nothing at all, ``drop_once`` ignores the first item it gets
(so the station must re-send), ``mangle`` reads back a moved waypoint,
``mangle_fence`` a moved fence vertex.
"""

from __future__ import annotations

import socket
import threading
import time

from usvplan.export.missions.upload import open_link


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class FakeVehicle(threading.Thread):
    def __init__(self, port: int, *, mode: str = "ok", system: int = 1, legacy: bool = False,
                 nack_code: int = 4) -> None:
        super().__init__(daemon=True)
        self.port = port
        self.mode = mode
        self.system = system
        self.legacy = legacy
        self.nack_code = nack_code  # a MAV_MISSION_RESULT other than 0 (accepted)
        self.stored: dict[int, list] = {}
        self.requests_sent = 0
        self.items_received = 0
        self._incoming: dict[int, list] = {}
        self._dropped = False
        self._stop_event = threading.Event()
        self.ready = threading.Event()

    def stop(self) -> None:
        self._stop_event.set()
        self.join(timeout=5)

    def _request(self, link, seq: int, mission_type: int, target: tuple[int, int]) -> None:
        self.requests_sent += 1
        if self.legacy:
            link.mav.mission_request_send(target[0], target[1], seq, mission_type)
        else:
            link.mav.mission_request_int_send(target[0], target[1], seq, mission_type)

    def run(self) -> None:
        link = open_link(f"udpin:127.0.0.1:{self.port}", source_system=self.system,
                         source_component=1)
        self.ready.set()
        next_beat = 0.0
        try:
            while not self._stop_event.is_set():
                if self.mode != "dead" and time.monotonic() >= next_beat:
                    link.mav.heartbeat_send(11, 3, 0, 0, 0)  # surface boat, ArduPilot
                    next_beat = time.monotonic() + 0.2
                msg = link.recv_match(blocking=True, timeout=0.05)
                if msg is None or self.mode in ("dead", "silent"):
                    continue
                self._answer(link, msg)
        finally:
            link.close()

    def _answer(self, link, msg) -> None:
        kind = msg.get_type()
        target = (msg.get_srcSystem(), msg.get_srcComponent())
        mtype = getattr(msg, "mission_type", 0)
        if kind == "MISSION_COUNT":
            self._incoming[mtype] = [None] * msg.count
            if msg.count == 0:
                self.stored[mtype] = []
                link.mav.mission_ack_send(target[0], target[1], 0, mtype)
            else:
                self._request(link, 0, mtype, target)
        elif kind == "MISSION_ITEM_INT":
            items = self._incoming.get(mtype)
            if items is None or msg.seq >= len(items):
                return
            self.items_received += 1
            if self.mode == "drop_once" and not self._dropped and msg.seq == 1:
                self._dropped = True
                return
            if self.mode == "nack":
                link.mav.mission_ack_send(target[0], target[1], self.nack_code, mtype)
                self._incoming.pop(mtype)
                return
            items[msg.seq] = msg
            if all(i is not None for i in items):
                self.stored[mtype] = items
                self._incoming.pop(mtype)
                link.mav.mission_ack_send(target[0], target[1], 0, mtype)
            else:
                self._request(link, items.index(None), mtype, target)
        elif kind == "MISSION_REQUEST_LIST":
            link.mav.mission_count_send(target[0], target[1], len(self.stored.get(mtype, [])),
                                        mtype)
        elif kind == "MISSION_REQUEST_INT":
            stored = self.stored.get(mtype, [])
            if msg.seq >= len(stored):
                return
            item = stored[msg.seq]
            x, y = item.x, item.y
            if msg.seq == 0 and mtype == 0:
                x, y = x + 123, y - 456  # the vehicle reports its own home
            if self.mode == "mangle" and msg.seq == len(stored) - 1 and mtype == 0:
                x += 1000
            if self.mode == "mangle_fence" and msg.seq == 0 and mtype == 1:
                y += 1000
            link.mav.mission_item_int_send(
                target[0], target[1], msg.seq, item.frame, item.command, item.current,
                item.autocontinue, item.param1, item.param2, item.param3, item.param4, x, y,
                item.z, mtype)
