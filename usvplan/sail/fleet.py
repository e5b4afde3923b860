"""The fleet's links together: reach every vessel, check its mission, command all at once.

Order, so that bad input never reaches a vessel: every link is opened and
every vessel's HEARTBEAT awaited first, sending nothing but the ground
station's own heartbeats (a ``udpin`` vehicle cannot answer before it hears
one). A vessel silent for ``heartbeat_timeout_s`` is *unreachable*: a
:class:`VesselUnreachable` (bad input, exit 2) before any other packet is sent
to any vessel. Only then are missions uploaded (``--upload``) and read back
and compared with the run folder (:func:`usvplan.export.missions.upload.transfer_on_link`);
a difference stops the run before anything is armed.

Fleet-wide commands go to every vessel at once (one thread each) and each is
acknowledged or reported; every command and its ACK goes to the voyage log.

Telemetry rates (:meth:`Fleet.ask_rates`, :meth:`Fleet.measure_rates`): every
vessel is asked for GLOBAL_POSITION_INT, GPS_RAW_INT and MISSION_CURRENT with
MAV_CMD_SET_MESSAGE_INTERVAL (MAVLink's message interval protocol); a vessel
that does not accept it (UNSUPPORTED, an older or another autopilot; or no
answer) is asked the older way, REQUEST_DATA_STREAM of MAV_DATA_STREAM_POSITION
and MAV_DATA_STREAM_EXTENDED_STATUS (ArduPilot's groups of those messages, at
whole Hz; it sends no answer). What counts is what comes: the rates are
measured over a window, one :class:`StreamRates` line a vessel, and
:func:`require_position_rate` stops a start whose positions come slower than
:data:`MIN_POSITION_HZ` (the control loop and the GPS gate would act on stale
positions).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from usvplan.errors import ParameterError, SafetyError
from usvplan.sail.link import (
    MAV_CMD_DO_SET_MODE,
    MAV_CMD_SET_MESSAGE_INTERVAL,
    MAV_DATA_STREAM_EXTENDED_STATUS,
    MAV_DATA_STREAM_POSITION,
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    CommandResult,
    VesselLink,
    command_name,
    result_name,
)
from usvplan.sail.run_folder import VoyagePlan
from usvplan.sail.voyage_log import VoyageLog

LOG = logging.getLogger(__name__)

__all__ = ["MIN_POSITION_HZ", "STREAMS", "Fleet", "StreamRates", "VesselUnreachable",
           "require_position_rate"]

#: The messages ``run`` needs, and their ids.
STREAMS = (("GLOBAL_POSITION_INT", 33), ("GPS_RAW_INT", 24), ("MISSION_CURRENT", 42))
MIN_POSITION_HZ = 2.0
"""The slowest position stream ``run`` sails with, Hz."""
JITTER = 0.05
"""The share by which a measured rate may fall short of the bound (arrival jitter)."""


@dataclass(frozen=True, slots=True)
class StreamRates:
    """What one vessel was asked (``how``) and the rates it sends, Hz by message name."""

    vessel: str
    how: str
    rates_hz: dict[str, float]

    @property
    def position_hz(self) -> float:
        """The rate of GLOBAL_POSITION_INT, Hz."""
        return self.rates_hz.get("GLOBAL_POSITION_INT", 0.0)

    def line(self) -> str:
        """One line for the operator and the voyage log."""
        sent = ", ".join(f"{name} {self.rates_hz.get(name, 0.0):.1f} Hz" for name, _ in STREAMS)
        return f"{self.vessel}: sends {sent} ({self.how})"


def require_position_rate(rates: Sequence[StreamRates], min_hz: float = MIN_POSITION_HZ
                          ) -> None:
    """Raise SafetyError naming the vessels whose position comes slower than ``min_hz``."""
    slow = [r for r in rates if r.position_hz < min_hz * (1.0 - JITTER)]
    if slow:
        raise SafetyError(
            "position too slow: " + "; ".join(f"{r.vessel} {r.position_hz:.1f} Hz" for r in slow)
            + f" (at least {min_hz:g} Hz needed: raise the autopilot's stream rate, e.g. "
            "ArduPilot SRn_POSITION); the fleet was not started, nothing armed")


class VesselUnreachable(ParameterError):
    """A ``--connect`` connection gave no vehicle heartbeat (nothing was sent to any vessel)."""


class Fleet:
    """The links of a voyage, in the plan's vessel order.

    Parameters
    ----------
    plan : VoyagePlan
    connections : mapping of str to str
        Vessel name -> connection string.
    on_packet : callable
        Receives ``(vessel, raw_bytes)`` of every packet (from the link threads).
    signing_key : bytes, optional
        Sign every link with this MAVLink 2 secret (:class:`~usvplan.sail.link.VesselLink`).
    """

    def __init__(self, plan: VoyagePlan, connections: Mapping[str, str],
                 on_packet: Callable[[str, bytes], None], *,
                 signing_key: bytes | None = None) -> None:
        self.plan = plan
        self.links = {name: VesselLink(name, connections[name], on_packet=on_packet,
                                       signing_key=signing_key)
                      for name in plan.names}
        self.log: VoyageLog | None = None
        self._pool = ThreadPoolExecutor(max_workers=max(len(self.links), 1),
                                        thread_name_prefix="fleet")

    def reach(self, heartbeat_timeout_s: float) -> None:
        """Open every link and wait for every vessel's heartbeat (only heartbeats are sent).

        Raises
        ------
        VesselUnreachable
            Naming the first silent vessel and its connection.
        """
        for link in self.links.values():
            try:
                link.open()
            except (OSError, ValueError) as exc:
                raise VesselUnreachable(
                    f"vessel {link.name!r}: cannot open {link.connection} ({exc})") from None
        seen = list(self._pool.map(lambda k: k.wait_heartbeat(heartbeat_timeout_s),
                                   self.links.values()))
        for link, ok in zip(self.links.values(), seen, strict=True):
            if not ok:
                raise VesselUnreachable(
                    f"vessel {link.name!r} at {link.connection}: no heartbeat within "
                    f"{heartbeat_timeout_s:g} s (nothing was sent to any vessel)"
                    f"{link.silence_hint()}")

    def check_missions(self, *, upload: bool, timeout_s: float, retries: int) -> None:
        """Upload (when asked), read back and compare every vessel's mission, fence, rally.

        Raises
        ------
        SafetyError
            When a vessel does not hold the run folder's mission (the fleet is not started).
        """
        def one(link: VesselLink) -> str | None:
            return link.check_mission(self.plan.files[link.name], upload=upload,
                                      timeout_s=timeout_s, retries=retries)

        problems = list(self._pool.map(one, self.links.values()))
        for link, problem in zip(self.links.values(), problems, strict=True):
            verb = "uploaded and read back" if upload else "read back"
            if problem is not None:
                self.note("error", f"{link.name}: mission check failed: {problem}")
                hint = link.silence_hint()
                raise SafetyError(
                    f"vessel {link.name!r} does not hold the mission of {self.plan.run_dir} "
                    f"({problem}{hint}); the fleet was not started"
                    + ("" if hint else " (use --upload to send it)"))
            self.note("info", f"{link.name}: mission {verb}, identical to the run folder")
            if link.unsigned_peer():
                self.note("warning", f"{link.name}: does not sign its packets (no key on it?): "
                          "they are accepted unsigned; see usvplan upload --setup-signing")

    def recheck_mission(self, name: str, *, upload: bool, timeout_s: float, retries: int
                        ) -> str | None:
        """Check one vessel's mission again while sailing (after a reboot); None when it holds it.

        Read back and compared; when it differs and ``upload``, uploaded and read back.
        """
        link = self.links[name]
        files = self.plan.files[name]
        problem = link.check_mission(files, upload=False, timeout_s=timeout_s, retries=retries)
        verb = "read back"
        if problem is not None and upload:
            self.note("warning", f"{name}: mission check failed: {problem}; uploading it again")
            problem = link.check_mission(files, upload=True, timeout_s=timeout_s,
                                         retries=retries)
            verb = "uploaded and read back"
        if problem is None:
            self.note("info", f"{name}: mission {verb} again, identical to the run folder")
        else:
            self.note("warning", f"{name}: mission check failed: {problem}")
        return problem

    def signing_lines(self) -> list[str]:
        """One line per signed link: what was signed, ignored and accepted ([] without a key)."""
        return [line for k in self.links.values() if (line := k.signing_line()) is not None]

    def start(self) -> None:
        """Start every link's reader thread."""
        for link in self.links.values():
            link.start()

    def command_all(self, command: int, params: tuple[float, ...], *,
                    names: Sequence[str] | None = None, timeout_s: float = 1.0,
                    retries: int = 3, warn: bool = True) -> dict[str, CommandResult]:
        """Send one command to every vessel (or ``names``) at once; every ACK logged.

        ``warn``: a command not accepted is also a warning on stderr.
        """
        chosen = [self.links[n] for n in (names if names is not None else self.links)]
        results = list(self._pool.map(
            lambda k: k.command(command, params, timeout_s=timeout_s, retries=retries), chosen))
        for r in results:
            self.record(r, warn=warn)
        return {r.vessel: r for r in results}

    def ask_rates(self, rate_hz: float) -> dict[str, str]:
        """Ask every vessel for :data:`STREAMS` at ``rate_hz``; how each was asked, by vessel."""
        interval_us = 1e6 / rate_hz
        refused: dict[str, str] = {}
        for _, msg_id in STREAMS:  # a vessel that refused one is not asked the others
            asking = [n for n in self.links if n not in refused]
            for name, r in self.command_all(MAV_CMD_SET_MESSAGE_INTERVAL,
                                            (float(msg_id), interval_us), names=asking,
                                            warn=False).items():
                if not r.ok:
                    refused[name] = result_name(r.result)
        how: dict[str, str] = {}
        for name, link in self.links.items():
            if name in refused:
                link.request_data_streams((MAV_DATA_STREAM_POSITION,
                                           MAV_DATA_STREAM_EXTENDED_STATUS), rate_hz)
                how[name] = (f"asked {rate_hz:g} Hz: SET_MESSAGE_INTERVAL {refused[name]}, "
                             "then REQUEST_DATA_STREAM")
            else:
                how[name] = f"asked {rate_hz:g} Hz with SET_MESSAGE_INTERVAL"
        return how

    def measure_rates(self, how: Mapping[str, str], since_s: float, *, samples: int = 5,
                      max_wait_s: float = 3.0) -> list[StreamRates]:
        """The rates every vessel sends, from what came after monotonic ``since_s``.

        Waits until every vessel sent ``samples`` positions since then, or ``max_wait_s``
        wall seconds from now (a slow vessel: its rate from the few that came).
        """
        deadline = time.monotonic() + max_wait_s
        while time.monotonic() < deadline and any(
                k.arrivals_since("GLOBAL_POSITION_INT", since_s) < samples
                for k in self.links.values()):
            time.sleep(0.05)
        return [StreamRates(name, how.get(name, ""), link.rates_hz(since_s))
                for name, link in self.links.items()]

    def set_mode_all(self, mode: int, *, names: Sequence[str] | None = None
                     ) -> dict[str, CommandResult]:
        """MAV_CMD_DO_SET_MODE (custom mode ``mode``) to every vessel at once."""
        return self.command_all(MAV_CMD_DO_SET_MODE,
                                (float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(mode)),
                                names=names)

    def record(self, r: CommandResult, *, warn: bool = True) -> None:
        """Log a command and its ACK in the voyage log (and warn when not accepted)."""
        if self.log is not None:
            self.log.command(r.vessel, r.command, command_name(r.command), r.params, r.result,
                             result_name(r.result), r.attempts)
        if warn and not r.ok:
            LOG.warning("%s", r.line())

    def note(self, level: str, message: str) -> None:
        """A line for the voyage log's /log (and the Python log: a warning on stderr)."""
        if self.log is not None:
            self.log.log(level, message)
        LOG.log(logging.WARNING if level == "warning" else logging.INFO, "%s", message)

    def require(self, results: Mapping[str, CommandResult], what: str) -> None:
        """Raise SafetyError naming the vessels that did not accept ``what``."""
        failed = [r for r in results.values() if not r.ok]
        if failed:
            raise SafetyError(f"{what} failed: " + "; ".join(r.line() for r in failed))

    def close(self) -> None:
        """Close every link and the thread pool."""
        for link in self.links.values():
            link.close()
        self._pool.shutdown(wait=False, cancel_futures=True)
