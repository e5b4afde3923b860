"""One MAVLink link per vessel: heartbeats, telemetry, acknowledged commands, raw bytes.

A :class:`VesselLink` owns one pymavlink connection (MAVLink 2, as
:func:`usvplan.export.missions.upload.open_link` opens it). Before :meth:`VesselLink.start`
the connection is used directly (heartbeat wait, mission read-back); after it a
reader thread owns the receive side:

- it sends the ground station's HEARTBEAT at 1 Hz (MAV_TYPE_GCS), so a vehicle
  listening with ``udpin`` learns our address and ArduPilot's GCS failsafe sees us;
- it parses everything the vehicle sends and keeps the latest HEARTBEAT (mode,
  armed), GPS_RAW_INT fix, GLOBAL_POSITION_INT (with the wall time it arrived,
  so the vessel's own ``time_boot_ms`` can be mapped to the common start),
  MISSION_CURRENT and MISSION_ITEM_REACHED;
- it hands every packet's bytes, as they came in, to ``on_packet`` (the voyage log);
- it delivers COMMAND_ACKs to :meth:`VesselLink.command`, which sends COMMAND_LONG
  and waits for the ACK of that command, re-sending (``confirmation`` + 1) after
  ``timeout_s`` up to ``retries`` times (MAVLink command protocol).

Sends from the reader thread and from the caller are serialised by a lock.

**Rates.** Every message type's arrival times are kept (the last
:data:`RATE_WINDOW` of each), so :meth:`VesselLink.rates_hz` says what the
vessel really sends; :meth:`VesselLink.request_data_streams` asks for rates the
older way (REQUEST_DATA_STREAM), for autopilots that refuse
MAV_CMD_SET_MESSAGE_INTERVAL.

**Reboots.** A GLOBAL_POSITION_INT whose ``time_boot_ms`` is more than
:data:`REBOOT_MS` behind the last one is a vessel that rebooted: its clock is
made continuous (``VesselState.time_boot_ms`` is the vessel's time since it was
first heard, on its own clock: the new clock plus an offset that carries on
from the last sample before the reboot at the rate the clock ran), so the plan
clock mapped through it (:mod:`usvplan.sail.voyage_state`) keeps its place;
``VesselState.reboots`` counts them and ``resume_seq`` is the mission item it
was heading for before it rebooted. :meth:`VesselLink.check_mission` reads the
mission back (and uploads it) while the reader thread runs, every packet
still handled.

With a ``signing_key`` every packet sent is signed (MAVLink 2 signing), and
once the vessel signs its unsigned packets are ignored and counted
(:class:`usvplan.export.missions.signing.LinkSigning`, role "station");
:meth:`VesselLink.signing_line` says how it went.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.export.missions.signing import LinkSigning, signing_hint
from usvplan.export.missions.upload import (
    VesselFiles,
    open_link,
    transfer_on_link,
    wait_vehicle_heartbeat,
)

LOG = logging.getLogger(__name__)

__all__ = [
    "MAV_CMD_COMPONENT_ARM_DISARM",
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_CMD_DO_SET_MODE",
    "MAV_CMD_MISSION_START",
    "MAV_CMD_SET_MESSAGE_INTERVAL",
    "MAV_CMD_DO_SET_MISSION_CURRENT",
    "MAV_DATA_STREAM_EXTENDED_STATUS",
    "MAV_DATA_STREAM_POSITION",
    "REBOOT_MS",
    "MAV_MODE_FLAG_CUSTOM_MODE_ENABLED",
    "MODE_AUTO",
    "MODE_HOLD",
    "MODE_LOITER",
    "CommandResult",
    "VesselLink",
    "VesselState",
    "command_name",
    "result_name",
]

MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_MISSION_START = 300
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_DO_SET_MISSION_CURRENT = 224
#: REQUEST_DATA_STREAM groups (ArduPilot: POSITION has GLOBAL_POSITION_INT,
#: EXTENDED_STATUS has GPS_RAW_INT and MISSION_CURRENT).
MAV_DATA_STREAM_EXTENDED_STATUS = 2
MAV_DATA_STREAM_POSITION = 6
REBOOT_MS = 5000
"""A ``time_boot_ms`` this far behind the last one is a vessel that rebooted."""
RATE_WINDOW = 64
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
MAV_TYPE_GCS = 6
#: ArduPilot Rover mode numbers (custom_mode).
MODE_MANUAL, MODE_HOLD, MODE_LOITER, MODE_AUTO = 0, 4, 5, 10
MODE_NAMES = {0: "MANUAL", 3: "STEERING", 4: "HOLD", 5: "LOITER", 6: "FOLLOW", 7: "SIMPLE",
              10: "AUTO", 11: "RTL", 12: "SMART_RTL", 15: "GUIDED"}

PacketSink = Callable[[str, bytes], None]


def result_name(code: int | None) -> str:
    """MAV_RESULT name of ``code`` (``NO_ACK`` for None)."""
    if code is None:
        return "NO_ACK"
    entry = mavlink2.enums.get("MAV_RESULT", {}).get(int(code))
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else f"RESULT_{code}"


def command_name(command: int) -> str:
    """MAV_CMD name of ``command`` (e.g. ``DO_CHANGE_SPEED``)."""
    entry = mavlink2.enums.get("MAV_CMD", {}).get(int(command))
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else f"CMD_{command}"


@dataclass(frozen=True, slots=True)
class CommandResult:
    """A command sent to a vessel and how it was answered (``result`` None: no ACK)."""

    vessel: str
    command: int
    params: tuple[float, ...]
    result: int | None
    attempts: int

    @property
    def ok(self) -> bool:
        """Whether the vessel accepted it."""
        return self.result == MAV_RESULT_ACCEPTED

    def line(self) -> str:
        """One line for the operator."""
        return (f"{self.vessel}: {command_name(self.command)} -> {result_name(self.result)}"
                f" ({self.attempts} {'try' if self.attempts == 1 else 'tries'})")


@dataclass(frozen=True, slots=True)
class VesselState:
    """What the vessel last reported (None where nothing came yet); times are monotonic s."""

    heartbeat_s: float | None = None
    custom_mode: int | None = None
    armed: bool = False
    fix_type: int = 0
    lat_deg: float | None = None
    lon_deg: float | None = None
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    heading_deg: float | None = None
    time_boot_ms: int | None = None
    position_s: float | None = None
    mission_seq: int | None = None
    reached_seq: int | None = None
    clock: tuple[tuple[float, int], ...] = field(default=())
    reboots: int = 0
    resume_seq: int | None = None

    @property
    def speed_mps(self) -> float:
        """Speed over ground from GLOBAL_POSITION_INT's vx, vy, m/s."""
        return math.hypot(self.vx_mps, self.vy_mps)

    @property
    def mode_name(self) -> str:
        """The Rover mode's name."""
        if self.custom_mode is None:
            return "-"
        return MODE_NAMES.get(self.custom_mode, str(self.custom_mode))

    def boot_ms_at(self, mono_s: float) -> float | None:
        """The vessel's ``time_boot_ms`` at monotonic time ``mono_s``, from its clock samples.

        Linear between the two samples around ``mono_s`` (or the last two, beyond
        them), so a time-scaled simulator maps as well as a real boat (scale 1).
        """
        samples = self.clock
        if not samples:
            return None
        if len(samples) == 1:
            return float(samples[0][1])
        k = 1
        while k < len(samples) - 1 and samples[k][0] < mono_s:
            k += 1
        (w0, b0), (w1, b1) = samples[k - 1], samples[k]
        if w1 <= w0:
            return float(b1)
        return b0 + (b1 - b0) * (mono_s - w0) / (w1 - w0)


class VesselLink:
    """One vessel's MAVLink link (see the module docstring).

    Parameters
    ----------
    name, connection : str
        Vessel name and pymavlink connection string (``udpout:HOST:PORT`` ...).
    on_packet : callable, optional
        Called from the reader thread with ``(name, raw_bytes)`` for every packet.
    signing_key : bytes, optional
        The 32-byte MAVLink 2 signing secret (None: the link is not signed).
    """

    def __init__(self, name: str, connection: str, *, on_packet: PacketSink | None = None,
                 signing_key: bytes | None = None) -> None:
        self.name = name
        self.connection = connection
        self._on_packet = on_packet
        self._signing = LinkSigning(signing_key, role="station")
        self._link: Any = None
        self.target: tuple[int, int] | None = None
        self._state = VesselState()
        self._clock: deque[tuple[float, int]] = deque(maxlen=64)
        self._boot_offset_ms = 0
        self._last_raw_ms: int | None = None
        self._seq_at_position: int | None = None
        self._arrivals: dict[str, deque[float]] = {}
        self._recv_lock = threading.Lock()
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._acks: dict[int, int] = {}
        self._ack_ready = threading.Condition(self._lock)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # --- before start: direct use ----------------------------------------------------------

    def open(self) -> None:
        """Open the connection (nothing is sent)."""
        self._link = open_link(self.connection)
        self._signing.attach(self._link)

    @property
    def raw(self) -> Any:
        """The pymavlink connection, for direct use before :meth:`start`."""
        return self._link

    def wait_heartbeat(self, timeout_s: float) -> bool:
        """Wait for the vehicle's heartbeat, sending only GCS heartbeats; True when seen."""
        self.target = wait_vehicle_heartbeat(self._link, timeout_s)
        if self.target is not None:
            with self._lock:
                self._state = replace(self._state, heartbeat_s=time.monotonic())
        return self.target is not None

    def signing_line(self) -> str | None:
        """How the link was signed, for the voyage's summary (None: no key)."""
        return self._signing.line(self.name) if self._signing.enabled else None

    def unsigned_peer(self) -> bool:
        """Whether we sign but the vessel has not sent a packet signed with our key."""
        return self._signing.enabled and not self._signing.peer_signs()

    def silence_hint(self) -> str:
        """Why the vessel may not answer, from the signing counters ("" when none)."""
        return signing_hint(self._link, self._signing)

    # --- reader thread -----------------------------------------------------------------------

    def start(self) -> None:
        """Start the reader thread (heartbeats out, telemetry in)."""
        if self.target is None:
            raise RuntimeError(f"{self.name}: no vehicle heartbeat yet")
        self._thread = threading.Thread(target=self._run, name=f"link-{self.name}",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        next_beat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_beat:
                self._signing.keep_time()
                self._send(lambda mav: mav.heartbeat_send(
                    MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0))
                next_beat = now + 1.0
            with self._recv_lock:  # check_mission reads (and handles) meanwhile
                try:
                    msg = self._link.recv_match(blocking=True, timeout=0.05)
                except (OSError, ValueError) as exc:  # a closed socket while stopping
                    if not self._stop.is_set():
                        LOG.warning("%s: link read failed: %s", self.name, exc)
                        self._stop.wait(0.1)
                    continue
                if msg is not None:
                    self._handle(msg, time.monotonic())

    def _handle(self, msg: Any, now: float) -> None:
        if self._on_packet is not None:
            buf = msg.get_msgbuf()
            if buf:
                self._on_packet(self.name, bytes(buf))
        if self.target is None or msg.get_srcSystem() != self.target[0]:
            return
        kind = msg.get_type()
        with self._lock:
            arrivals = self._arrivals.get(kind)
            if arrivals is None:
                arrivals = self._arrivals[kind] = deque(maxlen=RATE_WINDOW)
            arrivals.append(now)
            s = self._state
            if kind == "HEARTBEAT" and msg.type != MAV_TYPE_GCS:
                s = replace(s, heartbeat_s=now, custom_mode=int(msg.custom_mode),
                             armed=bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED))
            elif kind == "GPS_RAW_INT":
                s = replace(s, fix_type=int(msg.fix_type))
            elif kind == "GLOBAL_POSITION_INT":
                s = self._reboot_check(s, int(msg.time_boot_ms), now)
                boot_ms = int(msg.time_boot_ms) + self._boot_offset_ms
                self._clock.append((now, boot_ms))
                self._seq_at_position = s.mission_seq
                s = replace(s, lat_deg=msg.lat * 1e-7, lon_deg=msg.lon * 1e-7,
                             vx_mps=msg.vx * 0.01, vy_mps=msg.vy * 0.01,
                             heading_deg=None if msg.hdg == 65535 else msg.hdg * 0.01,
                             time_boot_ms=boot_ms, position_s=now,
                             clock=tuple(self._clock))
            elif kind == "MISSION_CURRENT":
                s = replace(s, mission_seq=int(msg.seq))
            elif kind == "MISSION_ITEM_REACHED":
                s = replace(s, reached_seq=int(msg.seq))
            elif kind == "COMMAND_ACK" and int(msg.result) != MAV_RESULT_IN_PROGRESS:
                self._acks[int(msg.command)] = int(msg.result)
                self._ack_ready.notify_all()
            self._state = s

    def _reboot_check(self, s: VesselState, raw_ms: int, now: float) -> VesselState:
        """``s`` counting a reboot when ``raw_ms`` went back; the clock made continuous."""
        last = self._last_raw_ms
        self._last_raw_ms = raw_ms
        if last is None or raw_ms >= last - REBOOT_MS or not self._clock:
            return s
        (w0, b0), (w1, b1) = self._clock[0], self._clock[-1]
        rate = (b1 - b0) / (w1 - w0) if w1 > w0 else 1000.0  # vessel ms per wall s
        self._boot_offset_ms = round(b1 + rate * (now - w1)) - raw_ms
        LOG.warning("%s: rebooted (time_boot_ms went from %d to %d ms)", self.name, last, raw_ms)
        return replace(s, reboots=s.reboots + 1, resume_seq=self._seq_at_position)

    def rates_hz(self, since_s: float) -> dict[str, float]:
        """Each message type's rate (Hz) from the arrivals after monotonic ``since_s``.

        ``(n - 1) / span`` over the ``n`` arrivals since then (0 for one or none).
        """
        out: dict[str, float] = {}
        with self._lock:
            for kind, times in self._arrivals.items():
                seen = [t for t in times if t >= since_s]
                span = seen[-1] - seen[0] if len(seen) > 1 else 0.0
                out[kind] = (len(seen) - 1) / span if span > 0 else 0.0
        return out

    def arrivals_since(self, kind: str, since_s: float) -> int:
        """How many ``kind`` messages came after monotonic ``since_s`` (of the last kept)."""
        with self._lock:
            return sum(1 for t in self._arrivals.get(kind, ()) if t >= since_s)

    def request_data_streams(self, streams: tuple[int, ...], rate_hz: float) -> None:
        """REQUEST_DATA_STREAM for each stream at ``rate_hz`` (whole Hz, at least 1)."""
        if self.target is None:
            raise RuntimeError(f"{self.name}: no vehicle heartbeat yet")
        system, component = self.target
        rate = max(1, math.ceil(rate_hz - 1e-9))
        for stream in streams:
            def ask(mav: Any, k: int = stream) -> None:
                mav.request_data_stream_send(system, component, k, rate, 1)

            self._send(ask)

    def check_mission(self, files: VesselFiles, *, upload: bool, timeout_s: float,
                      retries: int) -> str | None:
        """Read back (``upload``: upload first) and compare the mission; None when it holds it.

        Runs while the reader thread is started: the reader waits, and every packet
        the transfer reads is handled (states, ACKs, the voyage log) as the reader would.
        """
        if self.target is None:
            raise RuntimeError(f"{self.name}: no vehicle heartbeat yet")
        with self._recv_lock:
            return transfer_on_link(_Borrowed(self), self.target, files, send=upload,
                                    timeout_s=timeout_s, retries=retries)

    def state(self) -> VesselState:
        """A snapshot of what the vessel last reported."""
        with self._lock:
            return self._state

    # --- sending -----------------------------------------------------------------------------

    def _send(self, action: Callable[[Any], None]) -> None:
        with self._send_lock:
            try:
                action(self._link.mav)
            except OSError as exc:
                LOG.warning("%s: send failed: %s", self.name, exc)

    def command(self, command: int, params: tuple[float, ...], *, timeout_s: float = 1.0,
                retries: int = 3) -> CommandResult:
        """Send COMMAND_LONG and wait for its COMMAND_ACK, re-sending on silence.

        ``params`` holds param1... (padded with zeros to 7).
        """
        if self.target is None:
            raise RuntimeError(f"{self.name}: no vehicle heartbeat yet")
        p = tuple(float(v) for v in params) + (0.0,) * (7 - len(params))
        system, component = self.target
        result: int | None = None
        attempts = 0
        for attempt in range(retries + 1):
            attempts = attempt + 1
            with self._lock:
                self._acks.pop(command, None)
            def send(mav: Any, confirmation: int = attempt) -> None:
                mav.command_long_send(system, component, command, confirmation, *p)

            self._send(send)
            deadline = time.monotonic() + timeout_s
            with self._lock:
                while command not in self._acks and time.monotonic() < deadline:
                    self._ack_ready.wait(max(deadline - time.monotonic(), 0.0))
                result = self._acks.pop(command, None)
            if result is not None:
                break
        return CommandResult(self.name, command, p, result, attempts)

    def close(self) -> None:
        """Stop the reader thread and close the connection (safe to call twice)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._link is not None:
            try:
                self._link.close()
            except OSError:
                pass
            self._link = None


class _LockedMav:
    """A pymavlink ``MAVLink`` whose ``*_send`` methods take the link's send lock."""

    def __init__(self, mav: Any, lock: threading.Lock) -> None:
        self._mav, self._lock = mav, lock

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._mav, name)
        if not (callable(attr) and name.endswith("_send")):
            return attr

        def locked(*args: Any, **kwargs: Any) -> Any:
            with self._lock:
                return attr(*args, **kwargs)

        return locked


class _Borrowed:
    """The link's connection lent to a mission transfer while the reader waits.

    ``recv_match`` reads everything, hands each packet to the link as the reader
    would (and sends the 1 Hz ground-station heartbeat), and returns the first of
    the types asked for.
    """

    def __init__(self, link: VesselLink) -> None:
        self._owner = link
        self.mav = _LockedMav(link.raw.mav, link._send_lock)
        self._next_beat = 0.0

    def recv_match(self, type: Any = None, blocking: bool = False,  # noqa: A002 - pymavlink's
                   timeout: float | None = None) -> Any:
        """As pymavlink's: the next message of ``type`` (a name or list), or None."""
        owner = self._owner
        wanted = None if type is None else ({type} if isinstance(type, str) else set(type))
        deadline = time.monotonic() + (timeout or 0.0)
        while True:
            now = time.monotonic()
            if now >= self._next_beat:
                owner._send(lambda mav: mav.heartbeat_send(
                    MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0))
                self._next_beat = now + 1.0
            left = deadline - now
            msg = owner.raw.recv_match(blocking=blocking and left > 0,
                                       timeout=min(max(left, 0.0), 0.05))
            if msg is not None:
                owner._handle(msg, time.monotonic())
                if wanted is None or msg.get_type() in wanted:
                    return msg
            elif not blocking or time.monotonic() >= deadline:
                return None
