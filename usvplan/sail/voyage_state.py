"""The voyage as the supervisor sees it, step by step: clocks, schedule, rules, speeds.

:class:`VoyageTracker` turns the links' latest reports into what the control
loop acts on and logs, without doing any I/O itself:

- **plan time** of a vessel: its own ``time_boot_ms`` of its latest position
  minus its ``time_boot_ms`` at the start (the moment its AUTO was acknowledged,
  mapped through its position stream, :meth:`VesselState.boot_ms_at`), minus the
  plan seconds the fleet was held (a hold pauses the schedule);
- progress, lag and slot error (:mod:`usvplan.sail.plan_clock`), the rules
  (:mod:`usvplan.sail.rules`) and the speed law (:mod:`usvplan.sail.control`);
- which DO_CHANGE_SPEED commands are due: when the wanted speed differs by more
  than :data:`SPEED_STEP_MPS` from the one the autopilot uses (the last we sent
  while the vessel is still on the same mission item, else the leg's planned
  speed, which the mission's own DO_CHANGE_SPEED items set), at most every
  :data:`SPEED_EVERY_S` plan seconds per vessel (plan time, so a time-scaled
  simulator is corrected as often, per simulated second, as a boat); and at
  once after a resume, because entering AUTO resets Rover's speed to WP_SPEED;
- the figures of the voyage: formation error mean and max over the steps, the
  arrival spread (plan times at which the vessels reached their last waypoint).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from usvplan.sail.control import SpeedLaw, SpeedOrder, VesselSchedule, fleet_speeds
from usvplan.sail.link import MAV_CMD_DO_CHANGE_SPEED, VesselState
from usvplan.sail.live_table import TableRow
from usvplan.sail.plan_clock import formation_error_m, slot_errors_m
from usvplan.sail.rules import Hold, RuleLimits, check_rules
from usvplan.sail.run_folder import VoyagePlan

__all__ = ["SPEED_EVERY_S", "SPEED_STEP_MPS", "Fix", "Step", "VoyageStats", "VoyageTracker"]

SPEED_STEP_MPS = 0.02
SPEED_EVERY_S = 1.0
SPEED_TYPE_GROUND = 1.0


@dataclass(frozen=True, slots=True)
class Fix:
    """A position to log: ``what`` is ``fix`` (actual) or ``planned``."""

    what: str
    lat_deg: float
    lon_deg: float
    heading_rad: float | None
    speed_mps: float | None


@dataclass(frozen=True, slots=True)
class Step:
    """What one control step found."""

    rows: tuple[TableRow, ...]
    samples: dict[str, dict[str, float | int]]
    fixes: tuple[tuple[str, Fix], ...]
    fleet: dict[str, float] | None
    plan_time_s: float | None
    hold: Hold | None
    done: bool
    speed_commands: dict[str, float]


@dataclass(frozen=True, slots=True)
class VoyageStats:
    """The voyage's figures (formation error over timed steps, arrival spread, commands)."""

    formation_error_mean_m: float
    formation_error_max_m: float
    arrival_spread_s: float | None
    speed_commands: int


@dataclass(slots=True)
class _Vessel:
    zero_ms: float | None = None
    paused_s: float = 0.0
    pause_boot_ms: float | None = None
    sent_speed: float | None = None
    sent_seq: int | None = None
    sent_at: float = -math.inf
    correcting: bool = False
    arrived_t_s: float | None = None
    last_fix_s: float | None = None
    commanded: float | None = None
    unknown_speed: bool = False


@dataclass(slots=True)
class VoyageTracker:
    """See the module docstring."""

    plan: VoyagePlan
    law: SpeedLaw
    limits: RuleLimits
    correct: bool = True
    enforce: bool = True
    start_s: float | None = None
    vessels: dict[str, _Vessel] = field(default_factory=dict)
    errors_m: list[float] = field(default_factory=list)
    commands: int = 0
    held: bool = False

    def __post_init__(self) -> None:
        self.vessels = {name: _Vessel() for name in self.plan.names}

    # --- clock ------------------------------------------------------------------------------

    def started(self, mono_s: float) -> None:
        """The fleet was started (AUTO acknowledged) at monotonic ``mono_s``."""
        self.start_s = mono_s

    def paused(self, mono_s: float, states: Mapping[str, VesselState] | None = None) -> None:
        """The fleet was held at ``mono_s``: the schedule stops."""
        self.held = True
        for name, v in self.vessels.items():
            state = states.get(name) if states else None
            v.pause_boot_ms = None if state is None else state.boot_ms_at(mono_s)
            v.sent_speed, v.correcting = None, False

    def resumed(self, mono_s: float, states: Mapping[str, VesselState] | None = None) -> None:
        """The fleet was resumed at ``mono_s``: the held plan seconds are taken off."""
        self.held = False
        for name, v in self.vessels.items():
            state = states.get(name) if states else None
            boot = None if state is None else state.boot_ms_at(mono_s)
            if boot is not None and v.pause_boot_ms is not None:
                v.paused_s += (boot - v.pause_boot_ms) / 1000.0
            v.pause_boot_ms = None
            v.unknown_speed = True  # entering AUTO resets the speed to WP_SPEED (Rover)

    def plan_time_s(self, name: str, state: VesselState) -> float | None:
        """The vessel's plan time at its latest position, or None before it is known."""
        v = self.vessels[name]
        if self.start_s is None or state.time_boot_ms is None:
            return None
        if v.zero_ms is None:
            if not state.clock or state.clock[-1][0] < self.start_s:
                return None
            v.zero_ms = state.boot_ms_at(self.start_s)
        assert v.zero_ms is not None
        return (state.time_boot_ms - v.zero_ms) / 1000.0 - v.paused_s

    # --- rules ------------------------------------------------------------------------------

    def _where(self, states: Mapping[str, VesselState]
               ) -> tuple[dict[str, tuple[float, float]], dict[str, tuple[float, float, int]]]:
        """Plane positions, and (progress, cross-track, leg) per vessel with a position."""
        xy: dict[str, tuple[float, float]] = {}
        where: dict[str, tuple[float, float, int]] = {}
        for name, s in states.items():
            if s.lat_deg is None or s.lon_deg is None:
                continue
            p = self.plan.geo.latlon_to_xy_m([[s.lat_deg, s.lon_deg]])[0]
            xy[name] = (float(p[0]), float(p[1]))
            pr = self.plan.track(name).locate(xy[name], s.mission_seq, reached_seq=s.reached_seq)
            where[name] = (pr.s_m, pr.cross_m, pr.leg)
        return xy, where

    def broken(self, states: Mapping[str, VesselState], now_s: float) -> Hold | None:
        """The first broken rule now, or None."""
        xy, where = self._where(states)
        return self._rules(states, now_s, xy, where)

    def _rules(self, states: Mapping[str, VesselState], now_s: float,
               xy: Mapping[str, tuple[float, float]],
               where: Mapping[str, tuple[float, float, int]]) -> Hold | None:
        ages = {n: (math.inf if s.heartbeat_s is None else now_s - s.heartbeat_s)
                for n, s in states.items()}
        return check_rules(self.limits, heartbeat_age_s=ages, positions_xy_m=xy,
                           cross_track_m={n: w[1] for n, w in where.items()})

    # --- one step ---------------------------------------------------------------------------

    def step(self, states: Mapping[str, VesselState], now_s: float) -> Step:
        """Evaluate the fleet at ``now_s`` (monotonic) from the links' ``states``."""
        plan = self.plan
        xy, where = self._where(states)
        times = {n: self.plan_time_s(n, s) for n, s in states.items()}
        lags: dict[str, float] = {}
        taus: dict[str, float] = {}
        for name, w in where.items():
            t = times[name]
            if t is not None:
                taus[name] = plan.track(name).time_of(w[0], t)
                lags[name] = t - taus[name]
        slot = self._slot_errors(xy, taus)
        done = all(self._arrived(n, s, times[n]) for n, s in states.items())
        orders, ref = self._orders(lags, where, done)
        commands = {} if self.held else self._due(orders, states, times)
        samples, fixes = self._records(states, xy, where, times, lags, slot, orders, ref)
        fleet = None
        timed = len(lags) == len(plan.names)
        if timed and plan.formation is not None and slot:
            err = formation_error_m(list(slot.values()))
            self.errors_m.append(err)
            fleet = {"formation_error_m": err, "reference_lag_s": ref,
                     "plan_time_s": float(times[plan.names[0]] or 0.0)}
        rows = tuple(
            TableRow(n, s.mode_name, f"{where[n][2]}/{len(plan.track(n).nav_seq) - 1}"
                     if n in where else "-", lags.get(n), slot.get(n), s.speed_mps,
                     self.vessels[n].commanded)
            for n, s in states.items())
        lead_t = times.get(plan.names[0])
        hold = None if done or not self.enforce else self._rules(states, now_s, xy, where)
        return Step(rows, samples, fixes, fleet, lead_t, hold, done, commands)

    def _slot_errors(self, xy: Mapping[str, tuple[float, float]],
                     taus: Mapping[str, float]) -> dict[str, float]:
        ref = self.plan.formation
        lead = self.plan.names[0]
        if ref is None or lead not in xy or lead not in taus:
            return {}
        followers = [n for n in ref.follower_names if n in xy]
        if not followers:
            return {}
        errors = slot_errors_m(ref, xy[lead], taus[lead], [xy[n] for n in followers])
        return {n: float(e) for n, e in zip(followers, errors, strict=True)}

    def _arrived(self, name: str, state: VesselState, t_s: float | None) -> bool:
        v = self.vessels[name]
        last = int(self.plan.track(name).nav_seq[-1])
        if v.arrived_t_s is None and state.reached_seq is not None and state.reached_seq >= last:
            v.arrived_t_s = t_s if t_s is not None else math.nan
        return v.arrived_t_s is not None

    def _orders(self, lags: Mapping[str, float], where: Mapping[str, tuple[float, float, int]],
                done: bool) -> tuple[dict[str, SpeedOrder], float]:
        sailing = [n for n in lags if self.vessels[n].arrived_t_s is None]
        if done or self.held or not sailing or not self.correct:
            return {}, 0.0
        schedules = [VesselSchedule(n, lags[n], self.plan.track(n).planned_speed_mps(where[n][2]),
                                    self.plan.track(n).top_speed_mps, self.vessels[n].correcting)
                     for n in sailing]
        orders, ref = fleet_speeds(self.law, schedules)
        for n, o in orders.items():
            self.vessels[n].correcting = o.correcting
        return orders, ref

    def _due(self, orders: Mapping[str, SpeedOrder], states: Mapping[str, VesselState],
             times: Mapping[str, float | None]) -> dict[str, float]:
        due: dict[str, float] = {}
        for name, order in orders.items():
            v, s = self.vessels[name], states[name]
            track = self.plan.track(name)
            leg = track.leg_index(s.mission_seq)
            using = (v.sent_speed if v.sent_speed is not None and v.sent_seq == s.mission_seq
                     else track.planned_speed_mps(leg))
            speed = min(order.speed_mps, track.top_speed_mps)
            t = times.get(name)
            if t is not None and v.unknown_speed:
                due[name] = speed
            elif (t is not None and abs(speed - using) > SPEED_STEP_MPS
                    and t - v.sent_at >= SPEED_EVERY_S):
                due[name] = speed
            v.commanded = speed
        return due

    def _records(self, states: Mapping[str, VesselState], xy: Mapping[str, tuple[float, float]],
                 where: Mapping[str, tuple[float, float, int]],
                 times: Mapping[str, float | None], lags: Mapping[str, float],
                 slot: Mapping[str, float], orders: Mapping[str, SpeedOrder], ref: float
                 ) -> tuple[dict[str, dict[str, float | int]], tuple[tuple[str, Fix], ...]]:
        samples: dict[str, dict[str, float | int]] = {}
        fixes: list[tuple[str, Fix]] = []
        for name, s in states.items():
            v = self.vessels[name]
            if name not in xy or s.position_s == v.last_fix_s:
                continue
            v.last_fix_s = s.position_s
            heading = None if s.heading_deg is None else math.radians(90.0 - s.heading_deg)
            assert s.lat_deg is not None and s.lon_deg is not None
            fixes.append((name, Fix("fix", s.lat_deg, s.lon_deg, heading, s.speed_mps)))
            t = times[name]
            if t is None or name not in lags:
                continue
            track = self.plan.track(name)
            px, py = track.position_at(t)
            lat, lon = self.plan.geo.xy_m_to_latlon([[px, py]])[0]
            fixes.append((name, Fix("planned", float(lat), float(lon), None, None)))
            sample: dict[str, float | int] = {
                "plan_time_s": t, "lag_s": lags[name], "progress_m": where[name][0],
                "cross_track_m": where[name][1], "speed_mps": s.speed_mps, "leg": where[name][2],
                "reference_lag_s": ref}
            if name in slot:
                sample["slot_error_m"] = slot[name]
            if name in orders:
                sample["commanded_mps"] = orders[name].speed_mps
            samples[name] = sample
        return samples, tuple(fixes)

    # --- commands ---------------------------------------------------------------------------

    @staticmethod
    def speed_command(speed_mps: float) -> tuple[int, tuple[float, ...]]:
        """MAV_CMD_DO_CHANGE_SPEED: ground speed ``speed_mps``, throttle unchanged."""
        return MAV_CMD_DO_CHANGE_SPEED, (SPEED_TYPE_GROUND, float(speed_mps), -1.0)

    def speed_sent(self, name: str, speed_mps: float, ok: bool, state: VesselState) -> None:
        """Record a DO_CHANGE_SPEED sent to ``name`` (accepted or not), at its plan time."""
        v = self.vessels[name]
        t = self.plan_time_s(name, state)
        v.sent_at = -math.inf if t is None else t
        self.commands += 1
        if ok:
            v.sent_speed, v.sent_seq = speed_mps, state.mission_seq
            v.unknown_speed = False

    def summary(self) -> VoyageStats:
        """The voyage's figures so far."""
        errors = self.errors_m
        arrivals = [v.arrived_t_s for v in self.vessels.values()
                    if v.arrived_t_s is not None and math.isfinite(v.arrived_t_s)]
        spread = (max(arrivals) - min(arrivals)) if len(arrivals) == len(self.vessels) else None
        return VoyageStats(
            formation_error_mean_m=sum(errors) / len(errors) if errors else 0.0,
            formation_error_max_m=max(errors, default=0.0),
            arrival_spread_s=spread, speed_commands=self.commands)
