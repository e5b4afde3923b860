"""The voyage log: ``missions/RUN/voyage-YYYYmmdd-HHMMSS.mcap``, what happened at sea.

Channels (JSON messages; ``foxglove.*`` under Foxglove's official schemas, the
vendored ones of :mod:`usvplan.export.log.foxglove_messages`; ours as small JSON
Schemas named ``usvplan.*``):

========================  =======================  =========================================
topic                     schema                   contents
========================  =======================  =========================================
/voyage/VESSEL/fix        foxglove.LocationFix     the vessel's actual position (Map panel)
/voyage/VESSEL/planned    foxglove.LocationFix     where the plan has it at the same moment
/voyage/VESSEL/schedule   usvplan.VoyageSample     plan time, lag, slot error, progress,
                                                   cross-track, speed and commanded speed
/voyage/fleet             usvplan.FleetSample      formation error, reference lag
/voyage/commands          usvplan.VoyageCommand    every command sent and its ACK
/voyage/holds             usvplan.VoyageHold       every hold, resume and end, and why
/mavlink/VESSEL           usvplan.MavlinkPacket    each packet of the link, as it came in
/log                      foxglove.Log             what ``usvplan run`` printed
========================  =======================  =========================================

The raw MAVLink is one message per received packet, its bytes (MAVLink 1 or 2
frame, header to signature, as pymavlink parsed them off the wire) base64 in a
JSON field ``data`` with ``contentEncoding: base64``, so Foxglove shows them
and a replay only has to decode ``data`` and feed it to a MAVLink parser in
log-time order (``pymavlink``'s ``MAVLink.parse_buffer``). Log times are wall
time (Unix ns) on a monotonic clock from the moment the log opened, so they
never go backwards; plan times, on each vessel's own clock, are fields.

The file is written under its final name from the start, as it goes, so it
outlives the process that writes it: messages gather in small zstd chunks
(``CHUNK_BYTES``), and at least every ``FLUSH_S`` seconds the chunk in
progress is closed, written and ``os.fsync``'d (a flusher thread does it when
the loop is quiet). A SIGKILL, an out-of-memory kill or a power cut leaves a
file whose header, metadata and every chunk up to the last second are whole,
with no summary or footer: MCAP's streaming readers (and
:func:`usvplan.sail.voyage_read.read_voyage`, which says the voyage was *cut
short*) read it up to there, and ``mcap recover`` rewrites it whole. When the
voyage ends by itself or by an exception (the end of the mission, Ctrl-C, a
lost link, a crash), :class:`VoyageLog` finishes it in ``__exit__``: summary,
indexes and footer. The metadata record ``usvplan.voyage`` (written and synced
first) holds the run folder and connections, ``usvplan.status`` (written last)
how it ended. Writing is serialised: link threads log packets while the
control loop logs its samples.
"""

from __future__ import annotations

import base64
import logging
import os
import threading
import time
import types
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, BinaryIO, Self

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from usvplan import __version__
from usvplan.export.log import foxglove_messages as fm
from usvplan.export.log.values import fix_topic
from usvplan.export.palette import RGB

LOG = logging.getLogger(__name__)

__all__ = ["CHUNK_BYTES", "FLUSH_S", "VoyageLog", "voyage_file_name", "voyage_schemas"]

CHUNK_BYTES = 32 * 1024
"""A chunk is closed once this much is in it (and at every flush)."""
FLUSH_S = 0.5
"""Longest time a logged message waits before it is written and synced to disk."""

TOPIC_FLEET = "/voyage/fleet"
TOPIC_COMMANDS = "/voyage/commands"
TOPIC_HOLDS = "/voyage/holds"
TOPIC_LOG = "/log"

_TIME = {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0},
                                          "nsec": {"type": "integer", "minimum": 0}}}


def _schema(title: str, description: str, props: Mapping[str, Any], required: list[str]
            ) -> dict[str, Any]:
    return {"title": title, "description": description, "type": "object",
            "properties": {"timestamp": _TIME, **props}, "required": ["timestamp", *required]}


def voyage_schemas() -> dict[str, dict[str, Any]]:
    """The JSON Schemas of the ``usvplan.*`` voyage messages, by name."""
    num, integer, text = {"type": "number"}, {"type": "integer"}, {"type": "string"}
    return {
        "usvplan.VoyageSample": _schema(
            "usvplan.VoyageSample", "One vessel against its schedule", {
                "vessel": text, "plan_time_s": num, "lag_s": num, "slot_error_m": num,
                "progress_m": num, "cross_track_m": num, "speed_mps": num,
                "commanded_mps": num, "leg": integer, "reference_lag_s": num},
            ["vessel", "plan_time_s", "lag_s", "progress_m", "cross_track_m", "speed_mps",
             "leg"]),
        "usvplan.FleetSample": _schema(
            "usvplan.FleetSample", "The fleet's formation (eq. 19) and clock", {
                "formation_error_m": num, "reference_lag_s": num, "plan_time_s": num},
            ["formation_error_m", "reference_lag_s", "plan_time_s"]),
        "usvplan.VoyageCommand": _schema(
            "usvplan.VoyageCommand", "A COMMAND_LONG sent and its COMMAND_ACK", {
                "vessel": text, "command": integer, "command_name": text,
                "params": {"type": "array", "items": num}, "result": integer,
                "result_name": text, "attempts": integer},
            ["vessel", "command", "command_name", "params", "result_name", "attempts"]),
        "usvplan.VoyageHold": _schema(
            "usvplan.VoyageHold", "A hold of the whole fleet, a resume or the end", {
                "action": text, "rule": text, "vessel": text, "detail": text},
            ["action", "rule", "vessel", "detail"]),
        "usvplan.MavlinkPacket": _schema(
            "usvplan.MavlinkPacket", "One MAVLink packet as received on a vessel's link", {
                "vessel": text, "data": {"type": "string", "contentEncoding": "base64"}},
            ["vessel", "data"]),
    }


#: Sees every message as it is logged: (topic, schema name, JSON bytes, log time ns).
Tap = Callable[[str, str, bytes, int], None]


def voyage_schema_data(name: str) -> bytes:
    """The JSON Schema of a voyage channel's schema ``name`` (``foxglove.*`` or ``usvplan.*``)."""
    if name.startswith("foxglove."):
        return fm.official_schema(name.removeprefix("foxglove."))
    return fm.dumps(voyage_schemas()[name])


def voyage_file_name(wall_s: float) -> str:
    """``voyage-YYYYmmdd-HHMMSS.mcap`` of a Unix time (UTC)."""
    return time.strftime("voyage-%Y%m%d-%H%M%S.mcap", time.gmtime(wall_s))


def _open_new(path: Path) -> tuple[BinaryIO, Path]:
    """``path`` created for writing (never an existing file: then ``STEM-2.mcap``, ...)."""
    for k in range(1, 1000):
        candidate = path if k == 1 else path.with_name(f"{path.stem}-{k}{path.suffix}")
        try:
            return candidate.open("xb"), candidate
        except FileExistsError:
            continue
    raise FileExistsError(f"{path}: and 998 more like it exist")


def vessel_topic(vessel: str, what: str) -> str:
    """``/voyage/VESSEL/what`` with the vessel name made topic-safe."""
    return fix_topic(vessel).replace("/fleet/", "/voyage/", 1).removesuffix("/fix") + f"/{what}"


class VoyageLog:
    """An open voyage MCAP; :meth:`create` it and use it as a context manager."""

    def __init__(self, path: Path, stream: BinaryIO) -> None:
        self._path = path
        self._stream = stream
        self._writer = Writer(stream, compression=CompressionType.ZSTD, chunk_size=CHUNK_BYTES)
        self._lock = threading.Lock()  # the writer
        self._sync = threading.Lock()  # flush + fsync against close
        self._t0_ns = time.time_ns()
        self._m0_ns = time.monotonic_ns()
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._messages = 0
        self._unsynced = 0
        self._status = "complete"
        self._detail = ""
        self._closed = False
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_often, name="voyage-log",
                                         daemon=True)

    @classmethod
    def create(cls, path: str | Path, *, metadata: Mapping[str, str]) -> VoyageLog:
        """Create ``path`` (or ``STEM-2.mcap``... when taken), record ``metadata``, sync it.

        The file is written under this name from the start (see the module docstring).
        """
        target = Path(path)
        stream, target = _open_new(target)
        try:
            log = cls(target, stream)
            log._writer.start(profile="", library=f"usvplan {__version__}")
            log._writer.add_metadata("usvplan.voyage", dict(metadata))
            log._writer.flush()  # type: ignore[no-untyped-call]
            os.fsync(stream.fileno())
        except BaseException:
            stream.close()
            target.unlink(missing_ok=True)
            raise
        log._flusher.start()
        return log

    @property
    def path(self) -> Path:
        """The file."""
        return self._path

    def now_ns(self) -> int:
        """The log's clock: wall time at opening plus monotonic time since, ns."""
        return self._t0_ns + time.monotonic_ns() - self._m0_ns

    def set_status(self, status: str, detail: str = "") -> None:
        """How the voyage ended (``complete``, ``held``, ``ended``, ``interrupted``, ``failed``)."""
        self._status, self._detail = status, detail

    #: The live view (:data:`Tap`): sees every message as it is logged, in the writing thread.
    tap: Tap | None = None

    # --- messages ---------------------------------------------------------------------------

    def fix(self, vessel: str, what: str, lat_deg: float, lon_deg: float, *,
            heading_rad: float | None, speed_mps: float | None, rgb: RGB) -> None:
        """A LocationFix on ``/voyage/VESSEL/{what}`` (``fix`` actual, ``planned``)."""
        def build(t: int) -> fm.Json:
            return fm.location_fix(t, vessel, lat_deg, lon_deg, heading_rad=heading_rad,
                                   speed_mps=speed_mps, rgb=rgb)
        self._add(vessel_topic(vessel, what), "foxglove.LocationFix", build)

    def sample(self, vessel: str, values: Mapping[str, float | int]) -> None:
        """A usvplan.VoyageSample of ``vessel``."""
        self._add(vessel_topic(vessel, "schedule"), "usvplan.VoyageSample",
                  lambda t: {"timestamp": fm.stamp(t), "vessel": vessel, **values})

    def fleet(self, values: Mapping[str, float]) -> None:
        """A usvplan.FleetSample."""
        self._add(TOPIC_FLEET, "usvplan.FleetSample",
                  lambda t: {"timestamp": fm.stamp(t), **values})

    def command(self, vessel: str, command: int, command_name: str, params: tuple[float, ...],
                result: int | None, result_name: str, attempts: int) -> None:
        """A command sent and its ACK (``result`` None: none came)."""
        def build(t: int) -> fm.Json:
            msg: fm.Json = {"timestamp": fm.stamp(t), "vessel": vessel, "command": command,
                            "command_name": command_name, "params": list(params),
                            "result_name": result_name, "attempts": attempts}
            if result is not None:
                msg["result"] = result
            return msg
        self._add(TOPIC_COMMANDS, "usvplan.VoyageCommand", build)

    def hold(self, action: str, rule: str, vessel: str, detail: str) -> None:
        """A hold (``action`` hold / resume / end) and why."""
        self._add(TOPIC_HOLDS, "usvplan.VoyageHold",
                  lambda t: {"timestamp": fm.stamp(t), "action": action, "rule": rule,
                             "vessel": vessel, "detail": detail})

    def packet(self, vessel: str, data: bytes) -> None:
        """One raw MAVLink packet of ``vessel``'s link."""
        text = base64.b64encode(data).decode("ascii")
        self._add(f"/mavlink/{fix_topic(vessel).split('/')[2]}", "usvplan.MavlinkPacket",
                  lambda t: {"timestamp": fm.stamp(t), "vessel": vessel, "data": text})

    def log(self, level: str, message: str) -> None:
        """A foxglove.Log line."""
        value = {"debug": 1, "info": 2, "warning": 3, "error": 4}.get(level, 2)
        self._add(TOPIC_LOG, "foxglove.Log", lambda t: fm.log_message(t, value, message))

    # --- closing ----------------------------------------------------------------------------

    def flush(self) -> None:
        """Close the chunk in progress, write it and ``os.fsync`` the file (a no-op when closed)."""
        with self._sync:
            with self._lock:
                if self._closed or not self._unsynced:
                    return
                self._writer.flush()  # type: ignore[no-untyped-call]
                self._unsynced = 0
            os.fsync(self._stream.fileno())

    def close(self) -> None:
        """Finish the MCAP (status, summary, indexes, footer), sync and close it; twice is fine."""
        self._stop.set()
        if self._flusher.is_alive() and threading.current_thread() is not self._flusher:
            self._flusher.join()
        with self._sync, self._lock:
            if self._closed:
                return
            self._closed = True
            status = {"status": self._status, "messages": str(self._messages)}
            if self._detail:
                status["detail"] = self._detail
            try:
                self._writer.add_metadata("usvplan.status", status)
                self._writer.finish()  # type: ignore[no-untyped-call]
                self._stream.flush()
                os.fsync(self._stream.fileno())
            finally:
                self._stream.close()

    def _flush_often(self) -> None:
        """The flusher thread: what the loop logged reaches the disk within ``FLUSH_S``."""
        while not self._stop.wait(FLUSH_S / 2):
            try:
                self.flush()
            except OSError as exc:
                LOG.warning("voyage log %s: %s", self._path, exc)
                return

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: types.TracebackType | None) -> None:
        if exc is not None and self._status == "complete":
            interrupted = isinstance(exc, KeyboardInterrupt)
            self.set_status("interrupted" if interrupted else "failed",
                            f"{type(exc).__name__}: {exc}")
        self.close()

    def _add(self, topic: str, schema: str, build: Any) -> None:
        with self._lock:
            if self._closed:
                return
            t = self.now_ns()
            if topic not in self._channels:
                self._channels[topic] = self._writer.register_channel(
                    topic=topic, message_encoding=MessageEncoding.JSON,
                    schema_id=self._schema_id(schema))
            data = fm.dumps(build(t))
            if self.tap is not None:
                self.tap(topic, schema, data, t)
            self._writer.add_message(channel_id=self._channels[topic], log_time=t,
                                     publish_time=t, data=data, sequence=self._messages)
            self._messages += 1
            self._unsynced += 1

    def _schema_id(self, name: str) -> int:
        if name not in self._schemas:
            self._schemas[name] = self._writer.register_schema(
                name=name, encoding=SchemaEncoding.JSONSchema, data=voyage_schema_data(name))
        return self._schemas[name]
