"""The sim-boat's vehicle: one simulated ArduPilot Rover boat on one real MAVLink link.

A :class:`SimBoat` opens a pymavlink link (``udpin:HOST:PORT``, port 0 for a
free one; ``tcpin:``, or ``udpout:`` toward a ground station that listens),
and runs a real-time loop until its stop event is set:

1. read what came in: the mission protocol (:mod:`usvplan.simboat.missions`)
   and commands (COMMAND_LONG and COMMAND_INT, each answered with COMMAND_ACK;
   SET_MODE, answered as ArduPilot does with a COMMAND_ACK for message id 11;
   MISSION_SET_CURRENT);
2. advance the simulated clock by the wall time since the last turn times
   ``time_scale``, in fixed steps of ``step_s`` (the wall time taken per turn is
   bounded by ``max_wall_step_s``, so a stalled process slows the simulation
   instead of jumping it, and a loop that cannot keep up says so every 10 s in
   a warning and a STATUSTEXT); each step asks the autopilot
   (:mod:`usvplan.simboat.pilot`) for a demand and moves the hull
   (:mod:`usvplan.simboat.boat_model`);
3. send what is due (:mod:`usvplan.simboat.telemetry`): HEARTBEAT at 1 Hz,
   the streams at ``stream_hz`` (wall clock; MAV_CMD_SET_MESSAGE_INTERVAL
   changes them), MISSION_CURRENT and MISSION_ITEM_REACHED as they happen,
   the autopilot's STATUSTEXTs, and "usvplan sim-boat: SIMULATOR ..." after
   the first packet from a ground station and every 10 s; a ground station
   heard for the first time (a new UDP client, a new TCP connection) gets a
   HEARTBEAT and that text at once.

Its position: ``start`` (lat, lon) or, without it, the home (item 0) of the
first mission uploaded, or its first waypoint where home is 0, 0. Until then
it has no position (GPS_RAW_INT fix_type 0, no GLOBAL_POSITION_INT). The fix
comes ``fix_delay_s`` of simulated time after it has a position. Until it is
first armed it points along the mission's first leg (``heading_deg`` overrides).

Signing (``signing_key``, or a key installed by SETUP_SIGNING, kept in memory
only): every packet it sends is signed, and of the unsigned or badly signed
packets only RADIO_STATUS and RADIO are accepted, as ArduPilot does on a
telemetry port (:mod:`usvplan.export.missions.signing`); :meth:`SimBoat.signing`
counts the rest.

Commands: MAV_CMD_COMPONENT_ARM_DISARM (400), DO_SET_MODE (176, param1 with
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 the Rover mode), MISSION_START (300),
DO_CHANGE_SPEED (178), SET_MESSAGE_INTERVAL (511), REQUEST_MESSAGE (512: the
streams, AUTOPILOT_VERSION, HOME_POSITION), REQUEST_AUTOPILOT_CAPABILITIES
(520), DO_SET_MISSION_CURRENT (224), NAV_RETURN_TO_LAUNCH (20); anything else
MAV_RESULT_UNSUPPORTED. A refused command is MAV_RESULT_FAILED (or DENIED for a
bad parameter), as on ArduPilot, with the reason as STATUSTEXT.

Streams: SET_MESSAGE_INTERVAL retimes one message (``refuse_message_interval``:
UNSUPPORTED, as an autopilot that only knows data streams), REQUEST_DATA_STREAM
a group, as ArduPilot groups them (EXTENDED_STATUS, POSITION, EXTRA2, ALL).

Reboot (:meth:`SimBoat.reboot`, or once ``reboot_after_s`` simulated seconds
after first armed): silent for :data:`REBOOT_SILENT_S` wall seconds, then
``time_boot_ms`` starts again from 0, disarmed in HOLD, its mission kept but
not started, the default stream rates, the fix ``fix_delay_s`` later.

The public face, with the fleet helper, is :mod:`usvplan.simboat.launch`.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.export.missions.signing import LinkSigning, read_signing_key
from usvplan.export.missions.upload import open_link
from usvplan.simboat.boat_model import (
    BoatState,
    Demand,
    TangentPlane,
    compass_deg_to_plane_rad,
    plane_rad_to_compass_deg,
    step,
)
from usvplan.simboat.config import SimBoatConfig, chart_current
from usvplan.simboat.missions import MissionServer
from usvplan.simboat.pilot import MODE_NAMES, MODE_RTL, Autopilot
from usvplan.simboat.telemetry import (
    MSG_AUTOPILOT_VERSION,
    MSG_GLOBAL_POSITION_INT,
    MSG_GPS_RAW_INT,
    MSG_HOME_POSITION,
    MSG_MISSION_CURRENT,
    MSG_SYS_STATUS,
    MSG_VFR_HUD,
    STREAMS,
    BoatView,
    send_autopilot_version,
    send_heartbeat,
    send_home_position,
    send_statustext,
    send_stream,
)

LOG = logging.getLogger(__name__)

__all__ = ["SimBoat"]

ANNOUNCE_EVERY_S = 10.0
REBOOT_SILENT_S = 1.0
"""Wall seconds a rebooting boat neither sends nor hears anything."""
#: REQUEST_DATA_STREAM's stream ids and the messages ArduPilot Rover puts in them
#: (GCS_Mavlink.cpp: EXTENDED_STATUS has SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT;
#: POSITION GLOBAL_POSITION_INT; EXTRA2 VFR_HUD); MAV_DATA_STREAM_ALL (0) is every one.
_DATA_STREAMS = {2: (MSG_SYS_STATUS, MSG_MISSION_CURRENT, MSG_GPS_RAW_INT),
                 6: (MSG_GLOBAL_POSITION_INT,), 11: (MSG_VFR_HUD,)}
_MAX_STREAM_HZ = 50.0
LAG_CHECK_EVERY_S = 10.0
HEARTBEAT_EVERY_S = 1.0
_LOOP_WAIT_S = 0.01
_RESULTS = {"ACCEPTED": mavlink2.MAV_RESULT_ACCEPTED, "DENIED": mavlink2.MAV_RESULT_DENIED,
            "FAILED": mavlink2.MAV_RESULT_FAILED, "UNSUPPORTED": mavlink2.MAV_RESULT_UNSUPPORTED}


@dataclass(slots=True)
class _Links:
    """Per-link bookkeeping of the loop (mutable)."""

    intervals_s: dict[int, float]
    next_due_s: dict[int, float] = field(default_factory=dict)
    next_heartbeat_s: float = 0.0
    next_announce_s: float = math.inf
    gcs_seen: bool = False
    peers: object = None
    chunk_id: int = 0
    dropped_wall_s: float = 0.0
    next_lag_check_s: float = 0.0


class SimBoat:
    """One simulated boat on one MAVLink link (see the module docstring).

    Call :meth:`serve` in a thread (or the main thread, as the CLI does);
    :meth:`wait_ready` gives the connection string a ground station uses;
    :meth:`view` a thread-safe picture of the boat.
    """

    def __init__(self, config: SimBoatConfig) -> None:
        self.config = config
        self._limits = config.limits()
        self._water = config.water()
        self._ready = threading.Event()
        self._lock = threading.Lock()
        self._gcs_connection: str | None = None
        self._open_error = "the link did not open"
        self._steps = 0
        self._budget_s = 0.0
        self._state: BoatState | None = None
        self._plane = TangentPlane(*(config.start or (0.0, 0.0)))
        if config.current_grid is not None:  # the chart's current where the boat is
            here = chart_current(config.current_grid)
            self._water = replace(self._water, flow=lambda x, y: here(
                *self._plane.to_latlon_deg(x, y)))
        self._fix_at_s = math.inf
        self._ever_armed = False
        self._armed_at_s: float | None = None
        self._reboot_asked = threading.Event()
        self.reboots = 0
        self._last_demand: Demand | None = None
        self._pilot = Autopilot(self._limits, config.settings(), self._plane)
        self._view: BoatView = self._make_view()  # refreshed below, once placed
        self._mav: Any = None
        key = None if config.signing_key is None else read_signing_key(config.signing_key)
        self._signing = LinkSigning(key, role="vessel")
        if config.start is not None:
            self._place(*config.start)
        self._refresh_view()

    # --- public ----------------------------------------------------------------------------

    @property
    def t_s(self) -> float:
        """The simulated clock, seconds since the boat started."""
        return self._steps * self.config.step_s

    def wait_ready(self, timeout_s: float = 10.0) -> str:
        """Block until the link is open; the connection string a ground station should use."""
        if not self._ready.wait(timeout_s):
            raise TimeoutError(f"sim-boat {self.config.name} did not open "
                               f"{self.config.connect} within {timeout_s:g} s")
        if self._gcs_connection is None:
            raise OSError(f"cannot open {self.config.connect}: {self._open_error}")
        return self._gcs_connection

    @property
    def signing(self) -> LinkSigning:
        """The link's signing: whether it signs, and what it accepted and ignored."""
        return self._signing

    def reboot(self) -> None:
        """Reboot the boat at its next loop turn (thread- and signal-safe)."""
        self._reboot_asked.set()

    def view(self) -> BoatView:
        """The boat as it was at the end of the last loop turn (thread-safe)."""
        with self._lock:
            return self._view

    def serve(self, stop: threading.Event) -> None:
        """Run the boat until ``stop`` is set (the link is closed on the way out)."""
        try:
            link = open_link(self.config.connect, source_system=self.config.sysid,
                             source_component=1)
        except OSError as exc:
            self._open_error = str(exc)
            self._ready.set()
            raise
        self._signing.attach(link)
        try:
            self._serve(link, stop)
        finally:
            link.close()

    # --- the loop --------------------------------------------------------------------------

    def _serve(self, link: Any, stop: threading.Event) -> None:
        self._mav = link.mav
        self._gcs_connection = _gcs_connection_of(self.config.connect, link)
        missions = MissionServer(link.mav, self._mission_changed, self._home_latlon)
        period = 1.0 / self.config.stream_hz
        links = _Links({m: period for m in STREAMS})
        self._ready.set()
        LOG.info("sim-boat %s: SIMULATOR listening on %s (system %d)", self.config.name,
                 self.config.connect, self.config.sysid)
        wall = time.monotonic()
        links.next_lag_check_s = wall + LAG_CHECK_EVERY_S
        while not stop.is_set():
            if self._reboot_due():
                self._reboot(link, links, stop)
                wall = time.monotonic()
            msg = link.recv_match(blocking=True, timeout=_LOOP_WAIT_S)
            while msg is not None:
                self._on_message(msg, missions, links)
                msg = link.recv_match(blocking=False)
            peers = _peers_of(link)
            if peers != links.peers:  # a new ground station: greet it at once
                links.peers = peers
                links.next_announce_s = links.next_heartbeat_s = 0.0
            now = time.monotonic()
            elapsed = now - wall
            links.dropped_wall_s += max(elapsed - self.config.max_wall_step_s, 0.0)
            self._advance(min(elapsed, self.config.max_wall_step_s), links)
            wall = now
            if now >= links.next_lag_check_s:
                self._check_lag(links)
                links.next_lag_check_s = now + LAG_CHECK_EVERY_S
            missions.tick(now)
            self._send_due(now, links)

    def _reboot_due(self) -> bool:
        after = self.config.reboot_after_s
        if self._reboot_asked.is_set():
            return True
        return (after is not None and self.reboots == 0 and self._armed_at_s is not None
                and self.t_s - self._armed_at_s >= after)

    def _reboot(self, link: Any, links: _Links, stop: threading.Event) -> None:
        """A reboot: silent for a while, then the clock from 0, disarmed in HOLD.

        As ArduPilot: the mission (stored) and a signing key survive, the message
        intervals asked for do not, the mission restarts from its first item unless
        told otherwise (DO_SET_MISSION_CURRENT), and the GPS needs its fix again.
        """
        self._reboot_asked.clear()
        self.reboots += 1
        LOG.warning("sim-boat %s: rebooting at t = %.1f s", self.config.name, self.t_s)
        stop.wait(REBOOT_SILENT_S)
        while link.recv_match(blocking=False) is not None:
            pass  # what came in while it was down is lost
        old = self._pilot
        self._pilot = Autopilot(self._limits, self.config.settings(), self._plane)
        self._pilot.home_xy = old.home_xy
        if self._state is not None:
            self._state = replace(self._state, speed_mps=0.0)
        self._pilot.load_mission(old.mission, self._state)
        self._steps, self._budget_s = 0, 0.0
        self._last_demand = None
        self._fix_at_s = self.config.fix_delay_s if self._state is not None else math.inf
        links.intervals_s = {m: 1.0 / self.config.stream_hz for m in STREAMS}
        links.next_due_s.clear()
        links.next_heartbeat_s = links.next_announce_s = 0.0
        self._refresh_view()

    def _check_lag(self, links: _Links) -> None:
        """Warn when the loop could not keep up with the time scale (it dropped wall time)."""
        share = links.dropped_wall_s / LAG_CHECK_EVERY_S
        links.dropped_wall_s = 0.0
        if share < 0.02:
            return
        achieved = self.config.time_scale * (1.0 - min(share, 1.0))
        text = (f"sim-boat {self.config.name} lags: time x{achieved:.0f}, not "
                f"x{self.config.time_scale:g}; lower --time-scale")
        LOG.warning("%s", text)
        self._say(text, mavlink2.MAV_SEVERITY_WARNING, links)

    def _advance(self, wall_s: float, links: _Links) -> None:
        """Run the whole steps of simulated time that ``wall_s`` of wall time buys."""
        self._budget_s += wall_s * self.config.time_scale
        dt = self.config.step_s
        while self._budget_s >= dt:
            self._budget_s -= dt
            if self._state is not None:
                demand = self._pilot.demand(self._state, self.t_s)
                self._state = step(self._state, demand, self._limits, self._water, dt)
                self._last_demand = demand
            self._steps += 1
            self._flush_events(links)
        self._refresh_view()

    def _refresh_view(self) -> None:
        view = self._make_view()
        with self._lock:
            self._view = view

    def _flush_events(self, links: _Links) -> None:
        for event in self._pilot.take_events():
            if event.kind == "reached":
                self._mav.mission_item_reached_send(event.seq)
            elif event.kind == "current":
                send_stream(self._mav, MSG_MISSION_CURRENT, self._make_view())
            else:
                LOG.info("sim-boat %s: t = %.1f s: %s", self.config.name, self.t_s, event.text)
                self._say(event.text, event.severity, links)

    def _send_due(self, now: float, links: _Links) -> None:
        view = self.view()
        if now >= links.next_heartbeat_s:
            self._signing.keep_time()
            send_heartbeat(self._mav, view)
            links.next_heartbeat_s = now + HEARTBEAT_EVERY_S
        if now >= links.next_announce_s:
            self._announce(links)
            links.next_announce_s = now + ANNOUNCE_EVERY_S
        for msg_id, interval in links.intervals_s.items():
            if interval <= 0 or now < links.next_due_s.get(msg_id, 0.0):
                continue
            send_stream(self._mav, msg_id, view)
            links.next_due_s[msg_id] = now + interval

    def _announce(self, links: _Links) -> None:
        head, tail = "usvplan sim-boat: SIMULATOR ", f" time x{self.config.time_scale:g}"
        name = self.config.name[:50 - len(head) - len(tail)]  # one 50-byte STATUSTEXT
        self._say(head + name + tail, mavlink2.MAV_SEVERITY_NOTICE, links)

    def _say(self, text: str, severity: int, links: _Links) -> None:
        links.chunk_id = links.chunk_id % 65535 + 1
        send_statustext(self._mav, text, severity, links.chunk_id)

    # --- what came in ----------------------------------------------------------------------

    def _on_message(self, msg: Any, missions: MissionServer, links: _Links) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA" or msg.get_srcSystem() == self.config.sysid:
            return
        if not links.gcs_seen:
            links.gcs_seen = True
            links.next_announce_s = 0.0
            links.next_heartbeat_s = 0.0
        target = getattr(msg, "target_system", 0)
        if target not in (0, self.config.sysid):
            return
        if missions.handle(msg, time.monotonic()):
            return
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._on_command(msg, links)
        elif kind == "SET_MODE":
            self._ack(msg, 11, *self._set_mode(msg.base_mode, msg.custom_mode), links)
        elif kind == "MISSION_SET_CURRENT":
            self._pilot.set_current(int(msg.seq), self._state)
            self._flush_events(links)
        elif kind == "REQUEST_DATA_STREAM":
            self._request_stream(int(msg.req_stream_id), int(msg.req_message_rate),
                                 int(msg.start_stop), links)
        elif kind == "SETUP_SIGNING":
            signs = self._signing.install(bytes(msg.secret_key), int(msg.initial_timestamp))
            LOG.info("sim-boat %s: SETUP_SIGNING: signing %s", self.config.name,
                     "on" if signs else "off")

    def _on_command(self, msg: Any, links: _Links) -> None:
        command = int(msg.command)
        p = (msg.param1, msg.param2, msg.param3, msg.param4)
        result = self._command(command, p, links)
        self._ack(msg, command, *result, links)

    def _command(self, command: int, p: tuple[float, ...], links: _Links) -> tuple[str, str]:
        pilot, state = self._pilot, self._state
        if command == mavlink2.MAV_CMD_COMPONENT_ARM_DISARM:
            result = pilot.arm(p[0] == 1, has_fix=self._has_fix(),
                               here_xy=None if state is None else (state.x_m, state.y_m))
            self._ever_armed = self._ever_armed or pilot.armed
            if pilot.armed and self._armed_at_s is None:
                self._armed_at_s = self.t_s
            return result
        if command == mavlink2.MAV_CMD_DO_SET_MODE:
            return self._set_mode(int(p[0]), int(p[1]))
        if command == mavlink2.MAV_CMD_MISSION_START:
            return pilot.mission_start(p[0], p[1], state)
        if command == mavlink2.MAV_CMD_DO_CHANGE_SPEED:
            return pilot.change_speed(p[0], p[1])
        if command == mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return pilot.set_mode(MODE_RTL, state)
        if command == mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT:
            ok = pilot.set_current(int(p[0]), state)
            return ("ACCEPTED", "") if ok else ("FAILED", f"no mission item {int(p[0])}")
        if command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL:
            if self.config.refuse_message_interval:
                return "UNSUPPORTED", ""
            return self._set_interval(int(p[0]), p[1], links)
        if command in (mavlink2.MAV_CMD_REQUEST_MESSAGE,
                       mavlink2.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            wanted = MSG_AUTOPILOT_VERSION if command != mavlink2.MAV_CMD_REQUEST_MESSAGE \
                else int(p[0])
            return self._send_requested(wanted)
        return "UNSUPPORTED", ""

    def _set_mode(self, base_mode: int, custom_mode: int) -> tuple[str, str]:
        if not base_mode & mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return "FAILED", "Mode change: set MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and a Rover mode"
        result = self._pilot.set_mode(custom_mode, self._state)
        if result[0] == "ACCEPTED":
            LOG.info("sim-boat %s: mode %s", self.config.name, MODE_NAMES[custom_mode])
        return result

    def _set_interval(self, msg_id: int, interval_us: float, links: _Links) -> tuple[str, str]:
        if msg_id not in STREAMS:
            return "UNSUPPORTED", ""
        if interval_us == 0:
            links.intervals_s[msg_id] = 1.0 / self.config.stream_hz
        elif interval_us < 0:
            links.intervals_s[msg_id] = 0.0
        else:
            links.intervals_s[msg_id] = interval_us / 1e6
        links.next_due_s[msg_id] = 0.0
        return "ACCEPTED", ""

    def _request_stream(self, stream: int, rate_hz: int, start: int, links: _Links) -> None:
        """REQUEST_DATA_STREAM (no answer), as ArduPilot: stop at 0, else ``rate_hz`` Hz."""
        if start and rate_hz <= 0:
            return  # ArduPilot ignores a start without a rate
        chosen = ([m for ms in _DATA_STREAMS.values() for m in ms] if stream == 0
                  else list(_DATA_STREAMS.get(stream, ())))
        for msg_id in chosen:
            links.intervals_s[msg_id] = 1.0 / min(rate_hz, _MAX_STREAM_HZ) if start else 0.0
            links.next_due_s[msg_id] = 0.0

    def _send_requested(self, msg_id: int) -> tuple[str, str]:
        if msg_id == MSG_AUTOPILOT_VERSION:
            send_autopilot_version(self._mav, self.config.sysid)
        elif msg_id == MSG_HOME_POSITION:
            if not send_home_position(self._mav, self.view()):
                return "FAILED", "no home position yet"
        elif msg_id in STREAMS:
            send_stream(self._mav, msg_id, self.view())
        else:
            return "UNSUPPORTED", ""
        return "ACCEPTED", ""

    def _ack(self, msg: Any, command: int, result: str, reason: str, links: _Links) -> None:
        self._refresh_view()  # what the ACK says is already in view()
        self._mav.command_ack_send(command, _RESULTS[result], 0, 0, msg.get_srcSystem(),
                                   msg.get_srcComponent())
        if reason:
            self._say(reason, mavlink2.MAV_SEVERITY_WARNING, links)

    # --- position, mission -----------------------------------------------------------------

    def _place(self, lat_deg: float, lon_deg: float) -> None:
        """Put the boat at its first position; the fix comes ``fix_delay_s`` later."""
        self._plane = TangentPlane(lat_deg, lon_deg)
        self._pilot.plane = self._plane
        heading = 0.0 if self.config.heading_deg is None else self.config.heading_deg
        self._state = BoatState(0.0, 0.0, compass_deg_to_plane_rad(heading))
        self._pilot.home_xy = (0.0, 0.0)
        self._fix_at_s = self.t_s + self.config.fix_delay_s

    def _mission_changed(self, mission_type: int, items: tuple[Any, ...]) -> None:
        if mission_type != 0:
            return
        if self._state is None and items:
            home = items[0]
            if (home.lat_deg, home.lon_deg) == (0.0, 0.0) and len(items) > 1:
                home = items[1]
            if (home.lat_deg, home.lon_deg) != (0.0, 0.0):
                self._place(home.lat_deg, home.lon_deg)
        if not self._ever_armed and self.config.heading_deg is None and self._state is not None:
            self._state = replace(self._state, heading_rad=self._first_leg_heading(items))
        self._pilot.load_mission(items, self._state)
        self._refresh_view()

    def _first_leg_heading(self, items: tuple[Any, ...]) -> float:
        navs = [self._plane.to_xy_m(i.lat_deg, i.lon_deg) for i in items[1:]
                if i.command == 16]
        for a, b in zip(navs, navs[1:], strict=False):
            if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-3:
                return math.atan2(b[1] - a[1], b[0] - a[0])
        return 0.0 if self._state is None else self._state.heading_rad

    def _home_latlon(self) -> tuple[float, float] | None:
        home = self._pilot.home_xy
        return None if home is None else self._plane.to_latlon_deg(*home)

    def _has_fix(self) -> bool:
        return self._state is not None and self.t_s >= self._fix_at_s

    def _make_view(self) -> BoatView:
        state, pilot = self._state, self._pilot
        lat = lon = None
        north = east = 0.0
        heading = 0.0
        if state is not None:
            lat, lon = self._plane.to_latlon_deg(state.x_m, state.y_m)
            east, north = state.ground_velocity_mps(self._water)
            heading = plane_rad_to_compass_deg(state.heading_rad)
        return BoatView(
            t_s=self.t_s, lat_deg=lat, lon_deg=lon, heading_deg=heading,
            speed_mps=0.0 if state is None else state.speed_mps, north_mps=north, east_mps=east,
            mode=pilot.mode, armed=pilot.armed, has_fix=self._has_fix(),
            current_seq=pilot.current_seq, mission_items=len(pilot.mission),
            mission_state=pilot.mission_state(), home=self._home_latlon(),
            throttle_pct=self._throttle_pct(),
        )

    def _throttle_pct(self) -> int:
        demand = self._last_demand
        if demand is None or not demand.thrust or not self._pilot.armed:
            return 0
        return round(100.0 * min(demand.speed_mps, self._limits.max_speed_mps)
                     / self._limits.max_speed_mps)


def _peers_of(link: Any) -> object:
    """Who is connected: the UDP clients heard (udpin), the TCP client (tcpin), else None."""
    clients = getattr(link, "clients", None)
    if getattr(link, "udp_server", False) and clients is not None:
        return frozenset(clients)
    if hasattr(link, "listen"):
        return link.port
    return None


def _gcs_connection_of(connect: str, link: Any) -> str:
    """The connection string a ground station on this host uses to reach ``link``."""
    scheme, _, rest = connect.partition(":")
    host = rest.rpartition(":")[0] or "127.0.0.1"
    if host in ("0.0.0.0", ""):
        host = "127.0.0.1"
    if scheme in ("udpin", "udp"):  # pymavlink's legacy udp: listens, as udpin: does
        return f"udpout:{host}:{link.port.getsockname()[1]}"
    if scheme == "tcpin":
        return f"tcp:{host}:{link.listen.getsockname()[1]}"
    if scheme == "udpout":  # the boat sends to a ground station that listens
        return f"udpin:{rest}"
    if scheme == "tcp":
        return f"tcpin:{rest}"
    return connect


