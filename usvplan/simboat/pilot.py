"""The sim-boat's autopilot: ArduPilot Rover's modes, arming and AUTO mission logic, without IO.

:class:`Autopilot` is driven by :mod:`usvplan.simboat.launch`: it is told of
commands (arm, mode, speed, mission start), and once per simulated step it
turns the boat's state into a :class:`~usvplan.simboat.boat_model.Demand` and a
list of :class:`PilotEvent` (item reached, current item, status text) for the
link. It follows ArduPilot Rover as it documents itself and as its source
(``Rover/mode_auto.cpp``, ``GCS_MAVLink_Rover.cpp``) reads:

- modes MANUAL 0 (no RC here: motors idle), HOLD 4 (motors stop, rudder
  centred: a boat drifts with the current), LOITER 5 (keeps within LOIT_RADIUS
  of the point where it entered), AUTO 10, RTL 11 (to home, then loiters),
  GUIDED 15 (loiters where it entered; no position targets). AUTO, LOITER,
  RTL and GUIDED need a position; AUTO needs a mission beyond home ("No
  Mission. Can't set AUTO.");
- arming (this simulator's rules, stricter than Rover's pre-arm checks): a
  3D GPS fix and a mission are needed; disarmed, the motors are off in every mode;
  arming sets home to the current position, as ArduPilot does;
- entering AUTO resets the speed to the default (WP_SPEED, here the cruise
  speed: ``AR_WPNav::init``), starts the mission, or resumes it at the current
  item (MIS_RESTART 0), or restarts it once it had completed;
- AUTO: the DO items between two NAV items run when the mission advances to the
  second (DO_CHANGE_SPEED sets the speed); NAV_WAYPOINT legs start at the
  previous destination, or at the boat's position after a (re)start; a leg is
  flown with LOS guidance at the set speed, slowing to stop at the last
  waypoint or one with a hold time (param1 s), elsewhere only as much as the
  next turn needs; a waypoint is reached within WP_RADIUS or once passed; the
  boat loiters through a hold; after the last item "Mission Complete" and
  MIS_DONE_BEHAVE: 0 (default) stops (motors off, drifts), 1 loiters;
  NAV_LOITER_TIME 19 holds param1 s, NAV_LOITER_UNLIM 17 loiters for ever,
  NAV_RETURN_TO_LAUNCH 20 drives home; other commands are skipped;
- MAV_CMD_DO_CHANGE_SPEED: speed types 0/1 (air = ground speed on Rover),
  2/3 denied; -1 no change, -2 the default; works in AUTO, LOITER, RTL and
  GUIDED, fails in HOLD and MANUAL (Rover's base ``set_desired_speed``). The
  hull never exceeds its top speed whatever is asked;
- MAV_CMD_MISSION_START: param1 and param2 must be 0 (Rover denies first/last
  item), then AUTO.

MISSION_ITEM_REACHED is reported for every item AUTO completes, DO items
included (ArduPilot's ``verify_command_callback``). Switching to AUTO after the
mission completed starts it again from the first item, as AP_Mission does.
Fences are stored (:mod:`~usvplan.simboat.missions`) but not enforced: the
boat goes where it is steered. Times are the simulated clock in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from usvplan.export.missions.items import MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_NAV_WAYPOINT, MissionItem
from usvplan.simboat.boat_model import (
    BoatLimits,
    BoatState,
    Demand,
    TangentPlane,
    arrival_speed,
    los_heading,
    station_demand,
    wrap_rad,
)

__all__ = [
    "MODE_AUTO",
    "MODE_GUIDED",
    "MODE_HOLD",
    "MODE_LOITER",
    "MODE_MANUAL",
    "MODE_NAMES",
    "MODE_RTL",
    "Autopilot",
    "CommandResult",
    "PilotEvent",
    "PilotSettings",
]

MODE_MANUAL = mavlink2.ROVER_MODE_MANUAL  # 0
MODE_HOLD = mavlink2.ROVER_MODE_HOLD  # 4
MODE_LOITER = mavlink2.ROVER_MODE_LOITER  # 5
MODE_AUTO = mavlink2.ROVER_MODE_AUTO  # 10
MODE_RTL = mavlink2.ROVER_MODE_RTL  # 11
MODE_GUIDED = mavlink2.ROVER_MODE_GUIDED  # 15
MODE_NAMES = {MODE_MANUAL: "MANUAL", MODE_HOLD: "HOLD", MODE_LOITER: "LOITER",
              MODE_AUTO: "AUTO", MODE_RTL: "RTL", MODE_GUIDED: "GUIDED"}
MAV_CMD_NAV_LOITER_UNLIM = mavlink2.MAV_CMD_NAV_LOITER_UNLIM
MAV_CMD_NAV_LOITER_TIME = mavlink2.MAV_CMD_NAV_LOITER_TIME
MAV_CMD_NAV_RETURN_TO_LAUNCH = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
_NAV_COMMANDS = (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LOITER_TIME,
                 MAV_CMD_NAV_RETURN_TO_LAUNCH)
_SPEED_MIN_MPS = 0.05  # AR_WPNav's floor on a set speed
SEVERITY_WARNING = mavlink2.MAV_SEVERITY_WARNING
SEVERITY_NOTICE = mavlink2.MAV_SEVERITY_NOTICE
SEVERITY_INFO = mavlink2.MAV_SEVERITY_INFO

#: A COMMAND_ACK result and, for a refusal, the reason said as STATUSTEXT (or "").
CommandResult = tuple[Literal["ACCEPTED", "DENIED", "FAILED", "UNSUPPORTED"], str]


@dataclass(frozen=True, slots=True)
class PilotSettings:
    """The autopilot's parameters (ArduPilot Rover's names in brackets).

    Attributes
    ----------
    cruise_speed_mps : float
        Default mission speed [WP_SPEED]; entering AUTO resets to it.
    wp_radius_m : float
        A waypoint counts as reached this close [WP_RADIUS, default 2].
    loiter_radius_m : float
        LOITER keeps within this [LOIT_RADIUS, default 2].
    loiter_gain_per_s : float
        LOITER's speed per metre outside the radius [LOIT_SPEED_GAIN, 0.5].
    lookahead_m : float
        LOS lookahead Δ, metres.
    mission_done_loiter : bool
        After the last item loiter [MIS_DONE_BEHAVE 1] instead of stopping (0).
    """

    cruise_speed_mps: float = 1.2
    wp_radius_m: float = 2.0
    loiter_radius_m: float = 2.0
    loiter_gain_per_s: float = 0.5
    lookahead_m: float = 1.6
    mission_done_loiter: bool = False

    def __post_init__(self) -> None:
        for name in ("cruise_speed_mps", "wp_radius_m", "loiter_radius_m", "loiter_gain_per_s",
                     "lookahead_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")


@dataclass(frozen=True, slots=True)
class PilotEvent:
    """Something the link must tell: ``reached`` (seq), ``current`` (seq), ``text``."""

    kind: Literal["reached", "current", "text"]
    seq: int = 0
    text: str = ""
    severity: int = SEVERITY_INFO


@dataclass(slots=True)
class _Auto:
    """AUTO's progress through the mission (mutable)."""

    started: bool = False
    complete: bool = False
    nav_seq: int = 0
    origin_xy: tuple[float, float] | None = None
    target_xy: tuple[float, float] = (0.0, 0.0)
    end_speed_mps: float = 0.0
    hold_until_s: float | None = None
    loiter_xy: tuple[float, float] | None = None
    reached: bool = False


@dataclass(slots=True)
class Autopilot:
    """Modes, arming and the AUTO mission of one sim-boat (see the module docstring).

    ``plane`` is the frame of the boat's state; ``home_xy`` is set by the boat
    once it has a position.
    """

    limits: BoatLimits
    settings: PilotSettings
    plane: TangentPlane
    mode: int = MODE_HOLD
    armed: bool = False
    home_xy: tuple[float, float] | None = None
    mission: tuple[MissionItem, ...] = ()
    speed_mps: float = 0.0
    current_seq: int = 0
    _auto: _Auto = field(default_factory=_Auto)
    _station_xy: tuple[float, float] | None = None
    _events: list[PilotEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.speed_mps = self.settings.cruise_speed_mps

    # --- commands ------------------------------------------------------------------------

    def arm(self, want: bool, *, has_fix: bool, here_xy: tuple[float, float] | None
            ) -> CommandResult:
        """Arm (``want``) or disarm; arming needs a 3D fix and a mission."""
        if not want:
            self.armed = False
            return "ACCEPTED", ""
        if self.armed:
            return "ACCEPTED", ""
        if not has_fix or here_xy is None:
            return "FAILED", "Arm: GPS 1: no 3D fix (usvplan sim-boat waits for its fix)"
        if len(self.mission) <= 1:
            return "FAILED", "Arm: no mission (usvplan sim-boat arms only with a mission)"
        self.armed = True
        self.home_xy = here_xy
        return "ACCEPTED", ""

    def set_mode(self, mode: int, state: BoatState | None) -> CommandResult:
        """Switch to Rover mode number ``mode`` (``state`` None: no position yet)."""
        if mode not in MODE_NAMES:
            return "FAILED", f"Mode change to {mode} failed: not a mode of this simulator"
        if mode in (MODE_AUTO, MODE_LOITER, MODE_RTL, MODE_GUIDED) and state is None:
            return "FAILED", f"Mode change to {MODE_NAMES[mode]} failed: requires position"
        if mode == MODE_AUTO and len(self.mission) <= 1:
            return "FAILED", "No Mission. Can't set AUTO."
        if mode == MODE_RTL and self.home_xy is None:
            return "FAILED", "Mode change to RTL failed: no home"
        if mode == self.mode:
            return "ACCEPTED", ""
        self.mode = mode
        here = None if state is None else (state.x_m, state.y_m)
        self._station_xy = here
        if mode == MODE_AUTO:
            self.speed_mps = self.settings.cruise_speed_mps
            self._start_or_resume(here)
        elif mode == MODE_RTL:
            self.speed_mps = self.settings.cruise_speed_mps
        return "ACCEPTED", ""

    def mission_start(self, first: float, last: float, state: BoatState | None
                      ) -> CommandResult:
        """MAV_CMD_MISSION_START: Rover takes only 0, 0 (the whole mission), then AUTO."""
        if first != 0 or last != 0:
            return "DENIED", ("MISSION_START: first/last item not supported (send 0, 0, as to "
                              "ArduPilot Rover)")
        return self.set_mode(MODE_AUTO, state)

    def change_speed(self, speed_type: float, speed_mps: float) -> CommandResult:
        """MAV_CMD_DO_CHANGE_SPEED from the ground station."""
        if int(speed_type) not in (0, 1):
            return "DENIED", "DO_CHANGE_SPEED: only ground speed (type 0 or 1) on a boat"
        if self.mode in (MODE_HOLD, MODE_MANUAL):
            return "FAILED", f"DO_CHANGE_SPEED: no speed to change in {MODE_NAMES[self.mode]}"
        if not math.isfinite(speed_mps):
            return "DENIED", "DO_CHANGE_SPEED: speed is not a number"
        if speed_mps == -1:
            return "ACCEPTED", ""
        if speed_mps == -2:
            self.speed_mps = self.settings.cruise_speed_mps
            return "ACCEPTED", ""
        if speed_mps < 0:
            return "FAILED", f"DO_CHANGE_SPEED: negative speed {speed_mps:g} m/s"
        self._set_speed(speed_mps)
        return "ACCEPTED", ""

    def set_current(self, seq: int, state: BoatState | None) -> bool:
        """MISSION_SET_CURRENT: make ``seq`` the next item (AUTO restarts there)."""
        if not 0 < seq < len(self.mission):
            return False
        self.current_seq = seq
        self._auto = _Auto(started=True, nav_seq=seq)
        if self.mode == MODE_AUTO and state is not None:
            self._begin(seq, (state.x_m, state.y_m), run_do=True)
        self._events.append(PilotEvent("current", seq))
        return True

    def load_mission(self, items: Sequence[MissionItem], state: BoatState | None) -> None:
        """A new mission was uploaded: AUTO restarts the current item if it still exists."""
        self.mission = tuple(items)
        if len(self.mission) <= 1:
            self._auto = _Auto()
            self.current_seq = 0
            if self.mode == MODE_AUTO:
                self.mode = MODE_HOLD
            return
        if self.mode == MODE_AUTO and state is not None and self._auto.started:
            seq = self.current_seq if 0 < self.current_seq < len(self.mission) else 1
            self._auto = _Auto(started=True)
            self._begin(seq, (state.x_m, state.y_m), run_do=True)
        else:
            self._auto = _Auto()
            self.current_seq = 0

    def mission_state(self) -> int:
        """The MAVLink MISSION_STATE: 1 none, 2 not started, 3 active, 4 paused, 5 complete."""
        if len(self.mission) <= 1:
            return 1
        if not self._auto.started:
            return 2
        if self._auto.complete:
            return 5
        return 3 if self.mode == MODE_AUTO else 4

    def take_events(self) -> list[PilotEvent]:
        """The events since the last call (and forget them)."""
        out, self._events = self._events, []
        return out

    # --- the control step ----------------------------------------------------------------

    def demand(self, state: BoatState, t_s: float) -> Demand:
        """What the hull should do this step, in the current mode."""
        if not self.armed or self.mode in (MODE_HOLD, MODE_MANUAL):
            return Demand.motors_off()
        if self.mode == MODE_AUTO:
            return self._auto_demand(state, t_s)
        if self.mode == MODE_RTL and self.home_xy is not None:
            distance = math.hypot(self.home_xy[0] - state.x_m, self.home_xy[1] - state.y_m)
            if distance > self.settings.wp_radius_m:
                return self._drive((state.x_m, state.y_m), self.home_xy, state, 0.0)
            self._station_xy = self.home_xy
        return self._station(state, self._station_xy)

    def _station(self, state: BoatState, point: tuple[float, float] | None) -> Demand:
        if point is None:
            return Demand.motors_off()
        return station_demand(state, point, self.settings.loiter_radius_m,
                              self.settings.loiter_gain_per_s, self.limits.max_speed_mps)

    def _drive(self, origin: tuple[float, float], target: tuple[float, float],
               state: BoatState, end_speed_mps: float) -> Demand:
        leg = los_heading(state.x_m, state.y_m, origin, target, self.settings.lookahead_m)
        distance = math.hypot(target[0] - state.x_m, target[1] - state.y_m)
        speed = min(self.speed_mps, arrival_speed(distance, end_speed_mps,
                                                  self.limits.accel_mps2))
        return Demand(leg.heading_rad, speed)

    def _set_speed(self, speed_mps: float) -> None:
        self.speed_mps = max(speed_mps, _SPEED_MIN_MPS)

    # --- AUTO ----------------------------------------------------------------------------

    def _start_or_resume(self, here: tuple[float, float] | None) -> None:
        auto = self._auto
        if here is None:
            return
        if not auto.started or auto.complete or not 0 < auto.nav_seq < len(self.mission):
            self._auto = _Auto(started=True)
            self._advance_from(0, here)
        else:
            self._auto = _Auto(started=True)
            self._begin(auto.nav_seq, here, run_do=True)

    def _advance_from(self, after_seq: int, here: tuple[float, float]) -> None:
        """Run the DO items after ``after_seq`` and start the next NAV item (or finish)."""
        seq = after_seq + 1
        while seq < len(self.mission) and self.mission[seq].command not in _NAV_COMMANDS:
            self._do(self.mission[seq])
            seq += 1
        if seq >= len(self.mission):
            self._finish()
            return
        self._begin(seq, here, run_do=False)

    def _begin(self, seq: int, origin: tuple[float, float], *, run_do: bool) -> None:
        """Start NAV item ``seq`` on a leg from ``origin`` (``run_do``: or the DO items there)."""
        item = self.mission[seq]
        if run_do and item.command not in _NAV_COMMANDS:
            self._advance_from(seq - 1, origin)
            return
        if item.command == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            target = self.home_xy or self._auto.target_xy
        elif item.lat_deg == 0 and item.lon_deg == 0:
            target = origin  # ArduPilot: a zero lat/lon is the vehicle's current position
        else:
            target = self.plane.to_xy_m(item.lat_deg, item.lon_deg)
        end = 0.0 if self._stops_at(seq) else self._turn_speed_mps(seq, origin, target)
        self._auto = _Auto(started=True, nav_seq=seq, origin_xy=origin, target_xy=target,
                           end_speed_mps=end)
        self.current_seq = seq
        self._events.append(PilotEvent("current", seq))

    def _do(self, item: MissionItem) -> None:
        if item.command == MAV_CMD_DO_CHANGE_SPEED:
            speed = item.params[1]
            if speed > 0:
                self._set_speed(speed)
                self._text(f"speed: {speed:.1f} m/s")
            elif speed == -2:
                self.speed_mps = self.settings.cruise_speed_mps
        else:
            self._text(f"Skipping invalid cmd #{item.command}", SEVERITY_WARNING)
        self._events.append(PilotEvent("reached", item.seq))

    def _finish(self) -> None:
        self._auto.complete = True
        self._auto.loiter_xy = self._auto.target_xy if self.settings.mission_done_loiter else None
        self._text("Mission Complete", SEVERITY_NOTICE)

    def _stops_at(self, seq: int) -> bool:
        """Whether AUTO stops at NAV item ``seq`` (a hold, a loiter, or no NAV item after it)."""
        item = self.mission[seq]
        if item.command != MAV_CMD_NAV_WAYPOINT or item.params[0] > 0:
            return True
        return self._next_nav(seq) is None

    def _next_nav(self, seq: int) -> int | None:
        for k in range(seq + 1, len(self.mission)):
            if self.mission[k].command in _NAV_COMMANDS:
                return k
        return None

    def _turn_speed_mps(self, seq: int, origin: tuple[float, float],
                        target: tuple[float, float]) -> float:
        """The speed at which the turn after NAV item ``seq`` fits inside WP_RADIUS."""
        nxt = self._next_nav(seq)
        if nxt is None or self.mission[nxt].command == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return 0.0
        if math.hypot(target[0] - origin[0], target[1] - origin[1]) < 1e-9:
            return 0.0
        after = self.plane.to_xy_m(self.mission[nxt].lat_deg, self.mission[nxt].lon_deg)
        a_in = math.atan2(target[1] - origin[1], target[0] - origin[0])
        a_out = math.atan2(after[1] - target[1], after[0] - target[0])
        half = 0.5 * abs(wrap_rad(a_out - a_in))
        if half < 1e-6:
            return math.inf
        return self.settings.wp_radius_m * self.limits.turn_rate_rad_s / math.tan(half)

    def _auto_demand(self, state: BoatState, t_s: float) -> Demand:
        auto = self._auto
        here = (state.x_m, state.y_m)
        if not auto.started:
            self._start_or_resume(here)
            auto = self._auto
        if auto.complete:
            return self._station(state, auto.loiter_xy) if auto.loiter_xy else Demand.motors_off()
        item = self.mission[auto.nav_seq]
        if auto.reached:
            return self._holding(state, t_s, item)
        origin = auto.origin_xy or here
        leg = los_heading(state.x_m, state.y_m, origin, auto.target_xy,
                          self.settings.lookahead_m)
        distance = math.hypot(auto.target_xy[0] - state.x_m, auto.target_xy[1] - state.y_m)
        if distance <= self.settings.wp_radius_m or (leg.length_m > 0 and leg.to_go_m <= 0):
            return self._arrive(state, t_s, item)
        speed = min(self.speed_mps, arrival_speed(distance, auto.end_speed_mps,
                                                  self.limits.accel_mps2))
        return Demand(leg.heading_rad, speed)

    def _arrive(self, state: BoatState, t_s: float, item: MissionItem) -> Demand:
        auto = self._auto
        auto.reached = True
        hold_s = 0.0
        if item.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME):
            hold_s = float(max(int(item.params[0]), 0))
        if item.command == MAV_CMD_NAV_LOITER_UNLIM:
            hold_s = math.inf
        if hold_s > 0:
            self._text(f"Reached waypoint #{item.seq}. Loiter for {hold_s:g} seconds")
        else:
            self._text(f"Reached waypoint #{item.seq}")
        auto.hold_until_s = t_s + hold_s
        return self._holding(state, t_s, item)

    def _holding(self, state: BoatState, t_s: float, item: MissionItem) -> Demand:
        auto = self._auto
        if auto.hold_until_s is not None and t_s < auto.hold_until_s:
            return self._station(state, auto.target_xy)
        self._events.append(PilotEvent("reached", item.seq))
        self._advance_from(item.seq, auto.target_xy)
        if self._auto.complete:
            return self.demand(state, t_s)
        return self._auto_demand(state, t_s)

    def _text(self, text: str, severity: int = SEVERITY_INFO) -> None:
        self._events.append(PilotEvent("text", text=text, severity=severity))
