"""The simulated boat's body: a unicycle with line-of-sight guidance, a current and a speed bias.

Pure and deterministic: the same state, demand and step give the same next
state. The sim-boat (:mod:`usvplan.simboat.launch`) calls :func:`step` at a fixed
simulated step and converts to and from lat/lon with a :class:`TangentPlane`.

Model (the unicycle of :mod:`usvplan.plan.safety.simulate`, paper 6.5, plus water):

- heading ``ψ`` (plane frame: radians from east, counter-clockwise) turns toward
  the demanded heading ``ψ_d`` at ``r = clip(k_ψ · wrap(ψ_d − ψ), ±r_max)``
  (``k_ψ`` = 3 /s as in ``simulate``; ``r_max`` 1.5 rad/s);
- speed through the water ``u`` moves toward ``bias · min(u_cmd, u_max)`` no
  faster than ``accel_mps2`` either way (``bias`` is ``--speed-bias``: a boat
  with 0.9 achieves 0.9 of what it is told, even at its top speed); with the
  motors off the target is 0, so the boat coasts to a stop at that rate;
- the ground velocity is ``u (cos ψ, sin ψ)`` plus the current at the boat (uniform,
  plus the chart's current field when one is given, :attr:`Water.flow`), which is how
  a current pushes the boat along and across its track. The speed loop regulates speed
  over the ground along the heading, as ArduPilot Rover's speed controller does (its
  forward speed is the EKF's ground velocity along the vehicle's heading): the target
  through the water is ``demand - c.(cos ψ, sin ψ)``, within ``[0, u_max]``, so a boat
  in a following current slows through the water and one stemming it runs at most
  flat out;
- explicit Euler in ``dt_s`` (``simulate`` uses 0.01 s; the sim-boat 0.05 s).

Guidance helpers, each a small pure function:

- :func:`los_heading`: on a leg from A to B, ``ψ_d = α − atan(e / Δ)`` with
  ``α`` the leg's bearing, ``e`` the cross-track error (positive left of the
  leg) and ``Δ`` the lookahead, the guidance law of ``simulate``;
- :func:`arrival_speed`: the fastest speed from which the boat can still slow
  to ``end_speed`` within ``distance_m`` at ``accel_mps2``;
- :func:`station_demand`: keep within a radius of a point (ArduPilot Rover's
  LOITER: inside ``radius_m`` the speed slews to zero; outside, head for the
  point at ``gain · distance``, capped at top speed).

The current's direction is where the water flows TOWARD, degrees from north,
clockwise (``--current-deg 90`` pushes the boat east).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = [
    "HEADING_GAIN_PER_S",
    "BoatLimits",
    "BoatState",
    "Demand",
    "LegProgress",
    "TangentPlane",
    "Water",
    "arrival_speed",
    "compass_deg_to_plane_rad",
    "los_heading",
    "plane_rad_to_compass_deg",
    "station_demand",
    "step",
    "wrap_rad",
]

#: Heading-error gain k_ψ, 1/s (the value of ``usvplan.plan.safety.simulate``).
HEADING_GAIN_PER_S = 3.0
_WGS84_A_M = 6378137.0
_WGS84_F = 1.0 / 298.257223563
_WGS84_E2 = _WGS84_F * (2.0 - _WGS84_F)


def wrap_rad(angle_rad: float) -> float:
    """An angle wrapped to [-π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def plane_rad_to_compass_deg(heading_rad: float) -> float:
    """A plane-frame heading (from east, counter-clockwise) as compass degrees [0, 360)."""
    return (90.0 - math.degrees(heading_rad)) % 360.0


def compass_deg_to_plane_rad(compass_deg: float) -> float:
    """Compass degrees (from north, clockwise) as a plane-frame heading in [-π, π)."""
    return wrap_rad(math.radians(90.0 - compass_deg))


@dataclass(frozen=True, slots=True)
class TangentPlane:
    """A local east/north plane in metres about an origin (WGS84 radii of curvature there).

    ``x_m`` east and ``y_m`` north of ``(lat0_deg, lon0_deg)``, scaled with the
    meridional and prime-vertical radii at the origin: within a few km the
    distances agree with the geodesic to about 1e-4 of their length, far below
    GPS noise, and the conversion round-trips exactly.
    """

    lat0_deg: float
    lon0_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat0_deg) and -89.0 <= self.lat0_deg <= 89.0):
            raise ValueError(f"tangent plane origin latitude must be within ±89°, got "
                             f"{self.lat0_deg}")
        if not (math.isfinite(self.lon0_deg) and -180.0 <= self.lon0_deg <= 180.0):
            raise ValueError(f"tangent plane origin longitude must be within ±180°, got "
                             f"{self.lon0_deg}")

    def _radii_m(self) -> tuple[float, float]:
        s = math.sin(math.radians(self.lat0_deg))
        w = 1.0 - _WGS84_E2 * s * s
        north = _WGS84_A_M * (1.0 - _WGS84_E2) / w ** 1.5
        east = _WGS84_A_M / math.sqrt(w) * math.cos(math.radians(self.lat0_deg))
        return north, east

    def to_xy_m(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(x_m east, y_m north) of a lat/lon in degrees."""
        north, east = self._radii_m()
        dlon = (lon_deg - self.lon0_deg + 180.0) % 360.0 - 180.0
        return math.radians(dlon) * east, math.radians(lat_deg - self.lat0_deg) * north

    def to_latlon_deg(self, x_m: float, y_m: float) -> tuple[float, float]:
        """(lat, lon) degrees of a plane point in metres."""
        north, east = self._radii_m()
        lon = self.lon0_deg + math.degrees(x_m / east)
        return self.lat0_deg + math.degrees(y_m / north), (lon + 180.0) % 360.0 - 180.0


@dataclass(frozen=True, slots=True)
class BoatLimits:
    """What the hull can do.

    Attributes
    ----------
    max_speed_mps : float
        Top speed through the water, m/s (paper 6.5: 1.2).
    turn_rate_rad_s : float
        Largest yaw rate, rad/s (paper 6.5: 1.5).
    accel_mps2 : float
        Largest change of speed, m/s², speeding up and slowing down (ArduPilot
        Rover's ATC_ACCEL_MAX default is 1).
    """

    max_speed_mps: float = 1.2
    turn_rate_rad_s: float = 1.5
    accel_mps2: float = 1.0

    def __post_init__(self) -> None:
        for name in ("max_speed_mps", "turn_rate_rad_s", "accel_mps2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")

    def default_lookahead_m(self) -> float:
        """The LOS lookahead Δ: twice the turning radius at top speed (as ``simulate``)."""
        return 2.0 * self.max_speed_mps / self.turn_rate_rad_s


@dataclass(frozen=True, slots=True)
class Water:
    """The disturbance: a uniform current and the boat's speed bias.

    Attributes
    ----------
    current_east_mps, current_north_mps : float
        Current velocity over the ground, m/s.
    speed_bias : float
        Achieved / commanded speed through the water (1 = exact).
    """

    current_east_mps: float = 0.0
    current_north_mps: float = 0.0
    speed_bias: float = 1.0
    flow: Callable[[float, float], tuple[float, float]] | None = field(default=None,
                                                                        compare=False)
    """The chart's current (east, north m/s) at a plane point (x, y m), added to the uniform one."""

    def at(self, x_m: float, y_m: float) -> tuple[float, float]:
        """The current (east, north) m/s at plane point ``(x_m, y_m)``."""
        if self.flow is None:
            return self.current_east_mps, self.current_north_mps
        east, north = self.flow(x_m, y_m)
        return east + self.current_east_mps, north + self.current_north_mps

    def __post_init__(self) -> None:
        if not (math.isfinite(self.current_east_mps) and math.isfinite(self.current_north_mps)):
            raise ValueError("the current must be finite")
        if not (math.isfinite(self.speed_bias) and self.speed_bias > 0):
            raise ValueError(f"speed bias must be finite and > 0, got {self.speed_bias}")

    @classmethod
    def from_current(cls, speed_mps: float, toward_deg: float, speed_bias: float = 1.0
                     ) -> Water:
        """A current of ``speed_mps`` flowing toward ``toward_deg`` (from north, clockwise)."""
        if not (math.isfinite(speed_mps) and speed_mps >= 0):
            raise ValueError(f"current speed must be finite and >= 0, got {speed_mps}")
        if not math.isfinite(toward_deg):
            raise ValueError(f"current direction must be finite, got {toward_deg}")
        a = math.radians(toward_deg)
        return cls(speed_mps * math.sin(a), speed_mps * math.cos(a), speed_bias)


@dataclass(frozen=True, slots=True)
class BoatState:
    """Where the boat is and how it moves, in a :class:`TangentPlane`.

    ``x_m``/``y_m`` metres east/north; ``heading_rad`` plane frame (from east,
    counter-clockwise); ``speed_mps`` speed through the water (>= 0).
    """

    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float = 0.0

    def ground_velocity_mps(self, water: Water) -> tuple[float, float]:
        """(east, north) velocity over the ground, m/s."""
        east, north = water.at(self.x_m, self.y_m)
        return (self.speed_mps * math.cos(self.heading_rad) + east,
                self.speed_mps * math.sin(self.heading_rad) + north)


@dataclass(frozen=True, slots=True)
class Demand:
    """What the autopilot asks of the hull for one step.

    ``heading_rad`` None keeps the rudder centred (no turn); ``speed_mps`` is
    the commanded speed through the water (before the bias); ``thrust`` False
    stops the motors (the boat coasts to a stop and drifts with the current).
    """

    heading_rad: float | None
    speed_mps: float
    thrust: bool = True

    @classmethod
    def motors_off(cls) -> Demand:
        """No thrust, rudder centred (ArduPilot Rover's HOLD)."""
        return cls(None, 0.0, False)


def step(state: BoatState, demand: Demand, limits: BoatLimits, water: Water, dt_s: float
         ) -> BoatState:
    """The boat ``dt_s`` seconds later (explicit Euler, see the module docstring)."""
    east, north = water.at(state.x_m, state.y_m)
    target = 0.0
    if demand.thrust:  # ground speed along the heading: the current's share is given
        along = east * math.cos(state.heading_rad) + north * math.sin(state.heading_rad)
        target = water.speed_bias * min(max(demand.speed_mps - along, 0.0),
                                        limits.max_speed_mps)  # fmt: skip
    dv = limits.accel_mps2 * dt_s
    speed = state.speed_mps + min(max(target - state.speed_mps, -dv), dv)
    heading = state.heading_rad
    if demand.heading_rad is not None:
        rate = HEADING_GAIN_PER_S * wrap_rad(demand.heading_rad - heading)
        rate = min(max(rate, -limits.turn_rate_rad_s), limits.turn_rate_rad_s)
        heading = wrap_rad(heading + rate * dt_s)
    ve = speed * math.cos(heading) + east
    vn = speed * math.sin(heading) + north
    return BoatState(state.x_m + ve * dt_s, state.y_m + vn * dt_s, heading, speed)


@dataclass(frozen=True, slots=True)
class LegProgress:
    """Where a boat stands against a leg: demanded heading, distance along, across, left."""

    heading_rad: float
    along_m: float
    cross_m: float
    length_m: float

    @property
    def to_go_m(self) -> float:
        """Distance still to go along the leg (0 once past its end)."""
        return max(self.length_m - self.along_m, 0.0)


def los_heading(x_m: float, y_m: float, start: tuple[float, float], end: tuple[float, float],
                lookahead_m: float) -> LegProgress:
    """Line-of-sight guidance on the leg ``start`` → ``end`` (plane metres).

    ``ψ_d = α − atan(e / Δ)``; a zero-length leg heads straight for ``end``.
    """
    lx, ly = end[0] - start[0], end[1] - start[1]
    length = math.hypot(lx, ly)
    if length < 1e-9:
        gx, gy = end[0] - x_m, end[1] - y_m
        return LegProgress(math.atan2(gy, gx), 0.0, 0.0, 0.0)
    ex, ey = x_m - start[0], y_m - start[1]
    along = (ex * lx + ey * ly) / length
    cross = (-ex * ly + ey * lx) / length
    alpha = math.atan2(ly, lx)
    return LegProgress(wrap_rad(alpha - math.atan2(cross, lookahead_m)), along, cross, length)


def arrival_speed(distance_m: float, end_speed_mps: float, accel_mps2: float) -> float:
    """The fastest speed from which the boat still slows to ``end_speed_mps`` in ``distance_m``."""
    return math.sqrt(max(end_speed_mps, 0.0) ** 2 + 2.0 * accel_mps2 * max(distance_m, 0.0))


def station_demand(state: BoatState, point: tuple[float, float], radius_m: float,
                   gain_per_s: float, max_speed_mps: float) -> Demand:
    """Keep within ``radius_m`` of ``point`` (ArduPilot Rover LOITER, for a motor boat).

    Inside the radius: speed 0, heading kept; outside: head for the point at
    ``min(gain · distance, max_speed_mps)``.
    """
    dx, dy = point[0] - state.x_m, point[1] - state.y_m
    distance = math.hypot(dx, dy)
    if distance <= radius_m:
        return Demand(None, 0.0)
    return Demand(math.atan2(dy, dx), min(gain_per_s * distance, max_speed_mps))
