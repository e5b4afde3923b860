"""``usvplan run``'s supervisor: start the fleet together, keep it on its clock, hold it safe.

Sequence (:func:`run_voyage`):

1. reach every vessel and check its mission (:class:`usvplan.sail.fleet.Fleet`);
   nothing but heartbeats is sent before every vessel answered;
2. ask for GLOBAL_POSITION_INT, GPS_RAW_INT and MISSION_CURRENT at
   ``message_rate_hz`` (MAV_CMD_SET_MESSAGE_INTERVAL, or REQUEST_DATA_STREAM where
   that is refused: :meth:`usvplan.sail.fleet.Fleet.ask_rates`; asked before the
   missions are checked, so they are measured meanwhile), wait for a 3D GPS fix on
   every vessel, measure and report the rates each sends (one line a vessel; a
   position slower than ``min_position_hz`` stops the start), arm all (each
   acknowledged), then MAV_CMD_DO_SET_MODE AUTO and
   MAV_CMD_MISSION_START (0, 0: the whole mission) to all at once, then each its
   first leg's speed (entering AUTO sets Rover's default WP_SPEED until the
   mission's first DO_CHANGE_SPEED item). Each vessel's plan time is its own
   ``time_boot_ms`` since the start (midway between sending AUTO and its
   acknowledgements, mapped through each vessel's position stream), less the
   time the fleet was held: a held fleet's schedule is paused, not lost;
3. the control loop (``control_hz``): each vessel's position through the GPS
   gate (:mod:`usvplan.sail.fix_gate`: a lone jump is ignored and logged, a
   lasting one taken), its progress, lag and slot error
   (:mod:`usvplan.sail.plan_clock`), the safety rules (:mod:`usvplan.sail.rules`),
   the speed law (:mod:`usvplan.sail.control`) turned into MAV_CMD_DO_CHANGE_SPEED
   (ground speed; sent when the wanted speed differs from what the autopilot is
   using by more than 0.02 m/s, and again after the mission's own DO_CHANGE_SPEED
   items may have replaced it), the live table and the voyage log;
4. a broken rule holds the **whole fleet** in LOITER (ArduPilot Rover's HOLD
   stops the motors and a boat drifts with the current; LOITER keeps it within
   ``LOIT_RADIUS`` of where it stopped, so a held fleet stays where it was),
   says which rule and vessel, and waits for the operator (:class:`ResumePolicy`);
   resuming sends AUTO, which continues the mission at its current item. The
   schedule stops when the hold is decided and goes on when AUTO goes out, so a
   vessel whose link is down (its LOITER re-sent until it times out) costs the
   others no plan time; a vessel heard again while held but not in LOITER (its
   LOITER was lost with its link) is told LOITER again. An
   operator away from the terminal resumes or ends the voyage with
   ``usvplan run RUN --command resume|end`` (:mod:`usvplan.sail.command_socket`).
   A vessel that rebooted holds the fleet until its mission was checked again
   and it is armed at its mission item (:mod:`usvplan.sail.reboots`); no resume
   before that;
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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from usvplan.errors import ParameterError, SafetyError
from usvplan.export.palette import vessel_rgb
from usvplan.sail.command_socket import CommandBox, CommandServer
from usvplan.sail.control import SpeedLaw
from usvplan.sail.fix_gate import FixGate
from usvplan.sail.fleet import MIN_POSITION_HZ, Fleet, require_position_rate
from usvplan.sail.link import (
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_MISSION_START,
    MODE_AUTO,
    MODE_LOITER,
    CommandResult,
    VesselState,
)
from usvplan.sail.live_table import LiveTable
from usvplan.sail.plan_clock import scheduled_formation_errors_m
from usvplan.sail.reboots import RebootWatch
from usvplan.sail.rules import Hold, RuleLimits
from usvplan.sail.run_folder import VoyagePlan
from usvplan.sail.voyage_log import Tap, VoyageLog, voyage_file_name
from usvplan.sail.voyage_state import VoyageTracker

LOG = logging.getLogger(__name__)

#: Wall seconds a voyage's end keeps re-sending LOITER to a vessel that did not answer it.
LEAVE_LOITERING_S = 15.0

__all__ = ["ResumePolicy", "RunOptions", "VoyageOutcome", "run_voyage"]


@dataclass(frozen=True, slots=True)
class ResumePolicy:
    """What happens after a hold.

    ``operator`` (default): wait until the operator types ``resume`` (then the
    fleet resumes; a rule still broken holds it again at once) or ``end``, or sends
    either with ``usvplan run RUN --command``, or Ctrl-C. Nobody can type on a stdin
    at end of file (``/dev/null``, a closed pipe, a service): then the hold ends the
    voyage with the fleet in LOITER (exit 1), and says so.
    ``command``: wait only for ``usvplan run RUN --command resume|end`` (a voyage run
    as a service, its operator elsewhere).
    ``end``: end the voyage at the first hold, the fleet left in LOITER (exit 1).
    ``auto-after:S``: resume by itself S wall seconds after the hold, once no
    rule is broken (for unattended tests and trials).

    Under every policy ``--command resume`` resumes a hold at once and ``--command
    end`` ends the voyage, held or sailing, with the fleet in LOITER.
    """

    kind: str = "operator"
    after_s: float = 0.0

    @classmethod
    def parse(cls, text: str) -> ResumePolicy:
        """``operator``, ``command``, ``end`` or ``auto-after:S``.

        Raises
        ------
        ParameterError
            For anything else.
        """
        if text in ("operator", "command", "end"):
            return cls(text)
        head, _, value = text.partition(":")
        if head == "auto-after":
            try:
                after = float(value)
            except ValueError:
                after = math.nan
            if math.isfinite(after) and after >= 0:
                return cls("auto-after", after)
        raise ParameterError(f"--resume {text!r}: use operator, command, end or "
                             "auto-after:SECONDS")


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
    min_position_hz: float = MIN_POSITION_HZ  # slower: the start is refused
    rate_window_s: float = 3.0  # most wall seconds spent measuring rates after the fix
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

    ``status`` is ``complete`` (every vessel reached its last waypoint), ``held``
    (ended at a hold: ``--resume end``, ``--command end``, or nobody to answer it)
    or ``ended`` (by ``--command end`` while sailing); ``holds`` every hold's line,
    ``end_detail`` how a voyage that did not complete ended.
    """

    status: str
    log_path: Path
    holds: tuple[Hold, ...]
    formation_error_mean_m: float
    formation_error_max_m: float
    arrival_spread_s: float | None
    speed_commands: int
    scheduled_formation_error_max_m: float
    end_detail: str = ""


def _scheduled_max_m(plan: VoyagePlan) -> float:
    """The largest formation error of the missions sailed exactly on the clock (1 s steps)."""
    if plan.formation is None:
        return 0.0
    end = max(t.end_t_s for t in plan.tracks)
    times = np.arange(0.0, end + 1.0, 1.0)
    return float(scheduled_formation_errors_m(plan.tracks, plan.formation, times).max())


class _Stdin:
    """The lines typed on a stream (read by a daemon thread), and whether it reached its end."""

    def __init__(self, stream: TextIO | None) -> None:
        self.lines: queue.Queue[str] = queue.Queue()
        self.closed = threading.Event()
        if stream is None:
            self.closed.set()
            return
        threading.Thread(target=self._read, args=(stream,), name="stdin", daemon=True).start()

    def _read(self, stream: TextIO) -> None:
        try:
            for line in stream:
                self.lines.put(line.strip().lower())
        except (OSError, ValueError):
            pass
        self.closed.set()

    def take(self) -> str | None:
        """The oldest line typed, or None."""
        try:
            return self.lines.get_nowait()
        except queue.Empty:
            return None


_NOBODY = ("stdin is closed, so nobody can type resume: the voyage ends at a hold with the "
           "fleet in LOITER (--resume command waits for usvplan run RUN --command instead)")


def _plane_xy(plan: VoyagePlan, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    xy = plan.geo.latlon_to_xy_m([[lat_deg, lon_deg]])[0]
    return float(xy[0]), float(xy[1])


class _Voyage:
    """One voyage in progress (the loop of :func:`run_voyage`)."""

    def __init__(self, plan: VoyagePlan, fleet: Fleet, log: VoyageLog, options: RunOptions,
                 out: TextIO, stdin: TextIO | None, commands: CommandBox) -> None:
        self.plan, self.fleet, self.log, self.options = plan, fleet, log, options
        self.table = LiveTable(out, tty=out.isatty())
        self.stdin = _Stdin(stdin if options.resume.kind == "operator" else None)
        self.commands = commands
        self.end_detail = ""
        self.gate = FixGate(lambda lat, lon: _plane_xy(plan, lat, lon),
                            {t.name: t.top_speed_mps for t in plan.tracks})
        self.reheld: dict[str, float] = {}
        self.held_at = math.inf
        self.unconfirmed: set[str] = set()  # vessels whose last LOITER was not acknowledged
        limits = RuleLimits(
            link_timeout_s=options.link_timeout_s, min_separation_m=plan.min_separation_m,
            off_track_m=options.off_track_m if options.off_track_m else plan.off_track_m,
            fences=plan.fences)
        self.tracker = VoyageTracker(plan, options.law, limits, correct=options.correct_speeds,
                                     enforce=options.enforce_rules)
        self.holds: list[Hold] = []
        self.moving = False
        self.reboots = RebootWatch(fleet, options.upload, options.mission_timeout_s,
                                   options.mission_retries)

    # --- start ----------------------------------------------------------------------------

    def start(self, how: Mapping[str, str], asked: float) -> None:
        """Start the fleet; the rates were asked (``how``) before monotonic ``asked``."""
        fleet, o = self.fleet, self.options
        self._wait_fix()
        rates = fleet.measure_rates(how, asked, samples=3, max_wait_s=o.rate_window_s)
        for measured in rates:
            self.say("info", measured.line())
        require_position_rate(rates, o.min_position_hz)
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
            if self.commands.take() == "end":
                self._end_now()
                return "ended"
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
            hold = step.hold or self.reboots.hold(states)
            if hold is not None:
                if not self._held(hold):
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
        # the schedule stops now, not once every LOITER was acknowledged (a vessel whose
        # link is down takes every re-send's timeout to refuse, while the others wait)
        self.tracker.paused(time.monotonic(), self._states())
        self.hold_all("hold", hold.line())
        self.held_at = time.monotonic()
        self.commands.set_state("held", hold.line())
        policy = self.options.resume
        if policy.kind == "end":
            return self._end_at(hold, "voyage ended at the hold (--resume end)")
        self.table.note({
            "operator": "fleet held in LOITER; type 'resume' to go on, 'end' or Ctrl-C to end",
            "command": "fleet held in LOITER; waiting for usvplan run RUN --command resume|end",
        }.get(policy.kind, f"fleet held in LOITER; resuming {policy.after_s:g} s after the "
                           "hold once no rule is broken"))
        since = time.monotonic()
        while True:
            wanted = self.commands.take()
            if wanted is None and policy.kind == "operator":
                if self.stdin.closed.is_set() and self.stdin.lines.empty():
                    return self._end_at(hold, f"voyage ended at the hold: {_NOBODY}")
                wanted = self.stdin.take()
            if wanted == "end":
                return self._end_at(hold, "voyage ended at the hold by the operator")
            ready = self.reboots.settle(self._states(), self.say)
            if wanted == "resume" and not ready:
                self.say("warning", "resume refused: " + ", ".join(
                    self.reboots.pending(self._states())) + " not ready again after a reboot")
            elif wanted == "resume":
                break
            time.sleep(0.1)
            self._keep_holding()
            now = time.monotonic()
            if (policy.kind == "auto-after" and now - since >= policy.after_s and ready
                    and self.tracker.broken(self._states(), now) is None):
                break
        self.log.hold("resume", hold.rule, hold.vessel, "resumed")
        self.table.note(f"resuming: AUTO to {', '.join(self.plan.names)}")
        sent = time.monotonic()  # the schedule goes on as AUTO goes out (acknowledged or not)
        self.fleet.set_mode_all(MODE_AUTO)
        self.tracker.resumed(sent, self._states())
        self.commands.set_state("sailing")
        return True

    def _end_at(self, hold: Hold, why: str) -> bool:
        """End the voyage at ``hold`` (the fleet is in LOITER already): False."""
        self.log.hold("end", hold.rule, hold.vessel, why)
        self.say("warning", why)
        self.end_detail = why
        self.commands.set_state("ending")
        return False

    def _end_now(self) -> None:
        """``--command end`` while sailing: every vessel to LOITER, the voyage over."""
        why = "voyage ended by the operator (usvplan run --command end)"
        self.commands.set_state("ending")
        self.log.hold("end", "operator", ",".join(self.plan.names), why)
        self.hold_all("end", why)
        self.end_detail = why

    def _states(self) -> dict[str, VesselState]:
        """Every link's state, its position through the GPS gate (jumps said and logged)."""
        states = {}
        for name, link in self.fleet.links.items():
            states[name], note = self.gate.gate(name, link.state())
            if note is not None:
                self.say("warning", note.line())
        return states

    def _keep_holding(self) -> None:
        """LOITER again to a vessel heard while held but not loitering (its LOITER was lost).

        Only heartbeats sent well after the hold's LOITER went out count (one sent just
        before it may arrive after its acknowledgement).
        """
        now = time.monotonic()
        states = self._states()
        strays = [n for n, st in states.items()
                  if st.heartbeat_s is not None and st.heartbeat_s > self.held_at + 0.5
                  and st.custom_mode is not None and st.custom_mode != MODE_LOITER
                  and now - self.reheld.get(n, -math.inf) > 2.0]
        if strays:
            self.reheld.update(dict.fromkeys(strays, now))
            modes = ", ".join(f"{n} in {states[n].mode_name}" for n in strays)
            self.say("warning", f"{modes} while the fleet is held: LOITER again")
            self._loiter(strays)

    def _loiter(self, names: Sequence[str] | None = None) -> dict[str, CommandResult]:
        """LOITER to ``names`` (every vessel); who did not acknowledge it is kept."""
        results = self.fleet.set_mode_all(MODE_LOITER, names=names)
        for name, r in results.items():
            (self.unconfirmed.discard if r.ok else self.unconfirmed.add)(name)
        return results

    def leave_loitering(self, within_s: float = LEAVE_LOITERING_S) -> None:
        """At the voyage's end: LOITER again to every vessel whose LOITER went unanswered.

        Each is confirmed by an acknowledgement or by a heartbeat in LOITER sent after the
        first one went out; after ``within_s`` wall seconds the rest are named in a warning.
        """
        if not self.moving or not self.unconfirmed:
            return
        since = time.monotonic()
        while self.unconfirmed and time.monotonic() - since < within_s:
            states = self._states()
            self.unconfirmed -= {n for n in self.unconfirmed
                                 if (st := states[n]).heartbeat_s is not None
                                 and st.heartbeat_s > since + 0.5
                                 and st.custom_mode == MODE_LOITER}
            if self.unconfirmed:
                self._loiter(sorted(self.unconfirmed))
        if self.unconfirmed:
            self.say("warning", f"{', '.join(sorted(self.unconfirmed))} not seen in LOITER "
                                f"{within_s:g} s after the voyage ended: check them")
        else:
            self.say("info", "every vessel in LOITER (confirmed after re-sending)")

    def hold_all(self, why: str, detail: str) -> None:
        """LOITER to every vessel (acknowledged or reported)."""
        if not self.moving:
            return
        results = self._loiter()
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
    ParameterError
        Another voyage of this run is running (nothing was sent).
    """
    out = sys.stdout if out is None else out
    sink: list[VoyageLog] = []

    def on_packet(name: str, data: bytes) -> None:
        if sink:
            sink[0].packet(name, data)

    commands = CommandBox()
    server = CommandServer.open(plan.run_dir, commands)
    fleet: Fleet | None = None
    try:
        fleet = Fleet(plan, connections, on_packet, signing_key=options.signing_key)
        fleet.reach(options.heartbeat_timeout_s)
        path = plan.run_dir / voyage_file_name(time.time())
        with VoyageLog.create(path, metadata={
                "run": str(plan.run_dir), "vessels": ",".join(plan.names),
                **{f"connect.{n}": c for n, c in connections.items()}}) as log:
            sink.append(log)
            fleet.log = log
            log.tap = options.tap  # the live view, or None
            fleet.start()
            # the rates are asked first, so they are measured while the missions are checked
            how = fleet.ask_rates(options.message_rate_hz)
            asked = time.monotonic() + 0.1  # REQUEST_DATA_STREAM has no answer: let it act
            fleet.check_missions(upload=options.upload, timeout_s=options.mission_timeout_s,
                                 retries=options.mission_retries)
            voyage = _Voyage(plan, fleet, log, options, out, stdin, commands)
            if options.resume.kind == "operator" and voyage.stdin.closed.wait(0.05):
                voyage.say("warning", _NOBODY)
            try:
                voyage.start(how, asked)
                commands.set_state("sailing")
                status = voyage.sail()
            except BaseException as exc:
                voyage.hold_all("stopped", f"{type(exc).__name__}: {exc}")
                raise
            finally:
                voyage.leave_loitering()
                for line in fleet.signing_lines():  # what signing let in and kept out
                    voyage.say("info", line)
            log.set_status(status, "; ".join(
                [h.line() for h in voyage.holds] + [voyage.end_detail] * bool(voyage.end_detail)))
        stats = voyage.tracker.summary()
        return VoyageOutcome(status, log.path, tuple(voyage.holds),
                             stats.formation_error_mean_m, stats.formation_error_max_m,
                             stats.arrival_spread_s, stats.speed_commands,
                             _scheduled_max_m(plan), voyage.end_detail)
    finally:
        commands.set_state("ending")
        if fleet is not None:
            fleet.close()
        if server is not None:
            server.close()
