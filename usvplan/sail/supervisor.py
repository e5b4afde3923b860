"""``usvplan run``'s supervisor: start the fleet together, keep it on its clock, hold it safe.

Sequence (:func:`run_voyage`):

1. reach every vessel and check its mission (:class:`usvplan.sail.fleet.Fleet`);
   nothing but heartbeats is sent before every vessel answered;
2. ask for GLOBAL_POSITION_INT, GPS_RAW_INT and MISSION_CURRENT at
   ``message_rate_hz`` (MAV_CMD_SET_MESSAGE_INTERVAL), wait for a 3D GPS fix on
   every vessel, arm all (each acknowledged), then MAV_CMD_DO_SET_MODE AUTO and
   MAV_CMD_MISSION_START (0, 0: the whole mission) to all at once, then each its
   first leg's speed (entering AUTO sets Rover's default WP_SPEED until the
   mission's first DO_CHANGE_SPEED item). Each vessel's plan time is its own
   ``time_boot_ms`` since the start (midway between sending AUTO and its
   acknowledgements, mapped through each vessel's position stream), less the
   time the fleet was held: a held fleet's schedule is paused, not lost;
3. the control loop (``control_hz``): each vessel's progress, lag and slot error
   (:mod:`usvplan.sail.plan_clock`), the safety rules (:mod:`usvplan.sail.rules`),
   the speed law (:mod:`usvplan.sail.control`) turned into MAV_CMD_DO_CHANGE_SPEED
   (ground speed; sent when the wanted speed differs from what the autopilot is
   using by more than 0.02 m/s, and again after the mission's own DO_CHANGE_SPEED
   items may have replaced it), the live table and the voyage log;
4. a broken rule holds the **whole fleet** in LOITER (ArduPilot Rover's HOLD
   stops the motors and a boat drifts with the current; LOITER keeps it within
   ``LOIT_RADIUS`` of where it stopped, so a held fleet stays where it was),
   says which rule and vessel, and waits for the operator (:class:`ResumePolicy`);
   resuming sends AUTO, which continues the mission at its current item;
5. the voyage ends when every vessel reached its last waypoint: all are put in
   LOITER (acknowledged) before it returns. Ctrl-C and any error also put every
   vessel in LOITER before the exception goes on, so ``run`` never leaves the
   fleet moving when it exits on its own.
"""

from __future__ import annotations

import logging
import math
import queue
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from usvplan.errors import ParameterError, SafetyError
from usvplan.export.palette import vessel_rgb
from usvplan.sail.control import SpeedLaw
from usvplan.sail.fleet import Fleet
from usvplan.sail.link import (
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_MISSION_START,
    MAV_CMD_SET_MESSAGE_INTERVAL,
    MODE_AUTO,
    MODE_LOITER,
    VesselState,
)
from usvplan.sail.live_table import LiveTable
from usvplan.sail.plan_clock import scheduled_formation_errors_m
from usvplan.sail.rules import Hold, RuleLimits
from usvplan.sail.run_folder import VoyagePlan
from usvplan.sail.voyage_log import Tap, VoyageLog, voyage_file_name
from usvplan.sail.voyage_state import VoyageTracker

LOG = logging.getLogger(__name__)

__all__ = ["ResumePolicy", "RunOptions", "VoyageOutcome", "run_voyage"]

_STREAMS = (("GLOBAL_POSITION_INT", 33), ("GPS_RAW_INT", 24), ("MISSION_CURRENT", 42))


@dataclass(frozen=True, slots=True)
class ResumePolicy:
    """What happens after a hold.

    ``operator`` (default): wait until the operator types ``resume`` (then the
    fleet resumes; a rule still broken holds it again at once) or Ctrl-C.
    ``end``: end the voyage at the first hold, the fleet left in LOITER (exit 1).
    ``auto-after:S``: resume by itself S wall seconds after the hold, once no
    rule is broken (for unattended tests and trials).
    """

    kind: str = "operator"
    after_s: float = 0.0

    @classmethod
    def parse(cls, text: str) -> ResumePolicy:
        """``operator``, ``end`` or ``auto-after:S``.

        Raises
        ------
        ParameterError
            For anything else.
        """
        if text in ("operator", "end"):
            return cls(text)
        head, _, value = text.partition(":")
        if head == "auto-after":
            try:
                after = float(value)
            except ValueError:
                after = math.nan
            if math.isfinite(after) and after >= 0:
                return cls("auto-after", after)
        raise ParameterError(f"--resume {text!r}: use operator, end or auto-after:SECONDS")


@dataclass(frozen=True, slots=True)
class RunOptions:
    """Options of a voyage (the ``usvplan run`` flags).

    ``correct_speeds`` and ``enforce_rules`` are for measurement only (the open-loop
    arm of ``benchmarks/bench_voyage.py``: the missions flown as uploaded, watched
    and logged); ``usvplan run`` always corrects and enforces.
    """

    law: SpeedLaw = field(default_factory=SpeedLaw)
    link_timeout_s: float = 5.0
    heartbeat_timeout_s: float = 10.0
    fix_timeout_s: float = 30.0
    upload: bool = False
    resume: ResumePolicy = field(default_factory=ResumePolicy)
    off_track_m: float | None = None
    message_rate_hz: float = 5.0
    control_hz: float = 10.0
    mission_timeout_s: float = 1.5
    mission_retries: int = 3
    correct_speeds: bool = True
    enforce_rules: bool = True
    signing_key: bytes | None = None  # MAVLink 2 signing of every link (sail.link)
    tap: Tap | None = None  # the live view: sees every voyage log message


@dataclass(frozen=True, slots=True)
class VoyageOutcome:
    """How a voyage ended and its figures.

    ``status`` is ``complete`` (every vessel reached its last waypoint) or
    ``held`` (ended at a hold by ``--resume end``); ``holds`` every hold's line.
    """

    status: str
    log_path: Path
    holds: tuple[Hold, ...]
    formation_error_mean_m: float
    formation_error_max_m: float
    arrival_spread_s: float | None
    speed_commands: int
    scheduled_formation_error_max_m: float


def _scheduled_max_m(plan: VoyagePlan) -> float:
    """The largest formation error of the missions sailed exactly on the clock (1 s steps)."""
    if plan.formation is None:
        return 0.0
    end = max(t.end_t_s for t in plan.tracks)
    times = np.arange(0.0, end + 1.0, 1.0)
    return float(scheduled_formation_errors_m(plan.tracks, plan.formation, times).max())


def _stdin_lines(stream: TextIO | None) -> queue.Queue[str]:
    """A queue of the lines typed on ``stream`` (read by a daemon thread)."""
    lines: queue.Queue[str] = queue.Queue()
    if stream is None:
        return lines

    def read() -> None:
        try:
            for line in stream:
                lines.put(line.strip().lower())
        except (OSError, ValueError):
            return

    threading.Thread(target=read, name="stdin", daemon=True).start()
    return lines


class _Voyage:
    """One voyage in progress (the loop of :func:`run_voyage`)."""

    def __init__(self, plan: VoyagePlan, fleet: Fleet, log: VoyageLog, options: RunOptions,
                 out: TextIO, stdin: TextIO | None) -> None:
        self.plan, self.fleet, self.log, self.options = plan, fleet, log, options
        self.table = LiveTable(out, tty=out.isatty())
        self.lines = _stdin_lines(stdin) if options.resume.kind == "operator" else None
        limits = RuleLimits(
            link_timeout_s=options.link_timeout_s, min_separation_m=plan.min_separation_m,
            off_track_m=options.off_track_m if options.off_track_m else plan.off_track_m,
            fences=plan.fences)
        self.tracker = VoyageTracker(plan, options.law, limits, correct=options.correct_speeds,
                                     enforce=options.enforce_rules)
        self.holds: list[Hold] = []
        self.moving = False

    # --- start ----------------------------------------------------------------------------

    def start(self) -> None:
        fleet, o = self.fleet, self.options
        interval_us = 1e6 / o.message_rate_hz
        for _, msg_id in _STREAMS:
            fleet.command_all(MAV_CMD_SET_MESSAGE_INTERVAL, (float(msg_id), interval_us))
        self._wait_fix()
        fleet.require(fleet.command_all(MAV_CMD_COMPONENT_ARM_DISARM, (1.0,)), "arming")
        self.moving = True
        sent = time.monotonic()
        started = fleet.set_mode_all(MODE_AUTO)
        acked = time.monotonic()
        fleet.require(started, "AUTO")
        fleet.require(fleet.command_all(MAV_CMD_MISSION_START, (0.0, 0.0)), "MISSION_START")
        # entering AUTO sets Rover's WP_SPEED until the mission's first DO_CHANGE_SPEED item:
        # tell every vessel its first leg's speed at once
        for name in self.plan.names:
            speed = self.plan.track(name).planned_speed_mps(1)
            link = fleet.links[name]
            r = link.command(*self.tracker.speed_command(speed), timeout_s=0.5, retries=2)
            fleet.record(r)
            self.tracker.speed_sent(name, speed, r.ok, link.state())
        self.tracker.started(0.5 * (sent + acked))
        self.say("info", f"fleet started: {', '.join(self.plan.names)} in AUTO")

    def _wait_fix(self) -> None:
        deadline = time.monotonic() + self.options.fix_timeout_s
        while True:
            states = self._states()
            waiting = [n for n, s in states.items() if s.fix_type < 3 or s.lat_deg is None]
            if not waiting:
                return
            if time.monotonic() > deadline:
                raise SafetyError(f"no 3D GPS fix and position from {', '.join(waiting)} within "
                                  f"{self.options.fix_timeout_s:g} s; the fleet was not started")
            time.sleep(0.05)

    # --- loop -----------------------------------------------------------------------------

    def sail(self) -> str:
        period = 1.0 / self.options.control_hz
        while True:
            now = time.monotonic()
            states = self._states()
            step = self.tracker.step(states, now)
            for name, values in step.samples.items():
                self.log.sample(name, values)
            for name, fix in step.fixes:
                self.log.fix(name, fix.what, fix.lat_deg, fix.lon_deg,
                             heading_rad=fix.heading_rad, speed_mps=fix.speed_mps,
                             rgb=vessel_rgb(self.plan.names.index(name)))
            if step.fleet is not None:
                self.log.fleet(step.fleet)
            self.table.update(step.rows, plan_time_s=step.plan_time_s)
            if step.done:
                self.hold_all("end", "mission complete")
                return "complete"
            if step.hold is not None:
                if not self._held(step.hold):
                    return "held"
                continue
            for name, speed in step.speed_commands.items():
                r = self.fleet.links[name].command(*self.tracker.speed_command(speed),
                                                   timeout_s=0.5, retries=2)
                self.fleet.record(r)
                self.tracker.speed_sent(name, speed, r.ok, states[name])
            time.sleep(max(period - (time.monotonic() - now), 0.0))

    def _held(self, hold: Hold) -> bool:
        """Hold the fleet for ``hold``; True once resumed, False to end the voyage."""
        self.holds.append(hold)
        self.log.hold("hold", hold.rule, hold.vessel, hold.detail)
        self.table.note(hold.line())
        self.hold_all("hold", hold.line())
        self.tracker.paused(time.monotonic(), self._states())
        policy = self.options.resume
        if policy.kind == "end":
            self.log.hold("end", hold.rule, hold.vessel, "voyage ended at the hold")
            return False
        self.table.note("fleet held in LOITER; type 'resume' to go on, Ctrl-C to end"
                        if policy.kind == "operator" else
                        f"fleet held in LOITER; resuming {policy.after_s:g} s after the hold "
                        "once no rule is broken")
        since = time.monotonic()
        while True:
            time.sleep(0.1)
            now = time.monotonic()
            states = self._states()
            if policy.kind == "operator":
                assert self.lines is not None
                try:
                    if self.lines.get_nowait() == "resume":
                        break
                except queue.Empty:
                    pass
            elif now - since >= policy.after_s and self.tracker.broken(states, now) is None:
                break
        self.log.hold("resume", hold.rule, hold.vessel, "resumed")
        self.table.note(f"resuming: AUTO to {', '.join(self.plan.names)}")
        self.fleet.set_mode_all(MODE_AUTO)
        self.tracker.resumed(time.monotonic(), self._states())
        return True

    def _states(self) -> dict[str, VesselState]:
        return {n: k.state() for n, k in self.fleet.links.items()}

    def hold_all(self, why: str, detail: str) -> None:
        """LOITER to every vessel (acknowledged or reported)."""
        if not self.moving:
            return
        results = self.fleet.set_mode_all(MODE_LOITER)
        failed = [r.line() for r in results.values() if not r.ok]
        self.say("warning" if failed else "info",
                 f"{why}: fleet in LOITER ({detail})" +
                 (f"; NOT acknowledged: {'; '.join(failed)}" if failed else ""))

    def say(self, level: str, message: str) -> None:
        self.log.log(level, message)
        self.table.note(message)


def run_voyage(plan: VoyagePlan, connections: Mapping[str, str], options: RunOptions, *,
               out: TextIO | None = None, stdin: TextIO | None = None) -> VoyageOutcome:
    """Sail ``plan`` with the vessels at ``connections`` (see the module docstring).

    Raises
    ------
    VesselUnreachable
        A vessel gave no heartbeat (nothing was sent to any vessel).
    SafetyError
        A vessel does not hold its mission, has no fix, or refused to arm or start.
    KeyboardInterrupt
        After Ctrl-C, once every vessel was put in LOITER.
    """
    out = sys.stdout if out is None else out
    sink: list[VoyageLog] = []

    def on_packet(name: str, data: bytes) -> None:
        if sink:
            sink[0].packet(name, data)

    fleet = Fleet(plan, connections, on_packet, signing_key=options.signing_key)
    voyage: _Voyage | None = None
    try:
        fleet.reach(options.heartbeat_timeout_s)
        path = plan.run_dir / voyage_file_name(time.time())
        with VoyageLog.create(path, metadata={
                "run": str(plan.run_dir), "vessels": ",".join(plan.names),
                **{f"connect.{n}": c for n, c in connections.items()}}) as log:
            sink.append(log)
            fleet.log = log
            log.tap = options.tap  # the live view, or None
            fleet.check_missions(upload=options.upload, timeout_s=options.mission_timeout_s,
                                 retries=options.mission_retries)
            fleet.start()
            voyage = _Voyage(plan, fleet, log, options, out, stdin)
            try:
                voyage.start()
                status = voyage.sail()
            except BaseException as exc:
                voyage.hold_all("stopped", f"{type(exc).__name__}: {exc}")
                raise
            finally:
                for line in fleet.signing_lines():  # what signing let in and kept out
                    voyage.say("info", line)
            log.set_status(status, "; ".join(h.line() for h in voyage.holds))
        stats = voyage.tracker.summary()
        return VoyageOutcome(status, path, tuple(voyage.holds), stats.formation_error_mean_m,
                             stats.formation_error_max_m, stats.arrival_spread_s,
                             stats.speed_commands, _scheduled_max_m(plan))
    finally:
        fleet.close()
