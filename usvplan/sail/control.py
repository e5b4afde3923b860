"""The speed law that keeps a fleet on its common clock.

Every vessel has a lag ``lag_s`` (positive behind its schedule, see
:mod:`usvplan.sail.plan_clock`), the planned speed ``v_p`` of the leg it drives
and its top speed ``v_top``. The law, evaluated for the whole fleet at once:

1. **Who cannot catch up.** To regain a lag within the horizon ``H`` a vessel
   needs the factor ``1 + lag/H`` on its planned speed. One whose factor exceeds
   ``v_top / v_p`` cannot; even at top speed it is still
   ``lag - (v_top/v_p - 1) H`` seconds late after the horizon.
2. **The fleet's reference lag** ``L`` is the largest such residual (0 when every
   vessel can make it). The whole fleet keeps to the schedule shifted by ``L``:
   the others are *eased* so the fleet stays together rather than leave the slow
   one behind.
3. **Each vessel's command** is ``v_p (1 + (lag - L)/H)``, clipped to
   ``[min_factor v_p, v_top]``: never above the top speed, never so slow that it
   loses steerage. The vessel that sets ``L`` gets exactly its top speed.
4. **Tolerance.** A vessel corrects only while its relative lag ``lag - L`` is
   over ``tolerance_s`` or the along-track distance ``|lag - L| v_p`` over
   ``tolerance_m``; once correcting, it goes on until it is within
   ``release`` of those (hysteresis, so it does not toggle at the edge), then
   returns to the planned speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from usvplan.errors import ParameterError

__all__ = ["SpeedLaw", "SpeedOrder", "VesselSchedule", "fleet_speeds", "reference_lag_s"]


@dataclass(frozen=True, slots=True)
class SpeedLaw:
    """Parameters of the speed law.

    Attributes
    ----------
    tolerance_s : float
        Lag (s) the fleet tolerates before it corrects (``--tolerance-s``).
    tolerance_m : float
        Along-track distance (m) from the planned position tolerated (``--tolerance-m``).
    horizon_s : float
        Plan seconds within which a correction is to regain the clock.
    min_factor : float
        Lowest commanded speed as a share of the planned one.
    release : float
        A correction ends within ``release`` times the tolerances (0 < release <= 1).
    """

    tolerance_s: float = 2.0
    tolerance_m: float = 2.0
    horizon_s: float = 10.0
    min_factor: float = 0.25
    release: float = 0.5

    def __post_init__(self) -> None:
        for name in ("tolerance_s", "tolerance_m", "horizon_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name.replace('_', ' ')} must be > 0, got {value}")
        if not 0 < self.min_factor <= 1:
            raise ParameterError(f"min factor must be in (0, 1], got {self.min_factor}")
        if not 0 < self.release <= 1:
            raise ParameterError(f"release must be in (0, 1], got {self.release}")


@dataclass(frozen=True, slots=True)
class VesselSchedule:
    """One vessel's state for the law: lag, planned and top speed, correcting before."""

    name: str
    lag_s: float
    planned_speed_mps: float
    top_speed_mps: float
    correcting: bool = False


@dataclass(frozen=True, slots=True)
class SpeedOrder:
    """The speed the law wants for a vessel, and why.

    ``reason`` is one of ``on schedule``, ``behind``, ``ahead``, ``at top speed``
    (it sets the fleet's reference lag) or ``eased`` (slowed for a slower vessel).
    """

    name: str
    speed_mps: float
    correcting: bool
    relative_lag_s: float
    reason: str


def _residual_s(law: SpeedLaw, v: VesselSchedule) -> float:
    """Lag left after the horizon at top speed (<= 0: it can regain the clock)."""
    if v.planned_speed_mps <= 0:
        return -math.inf
    return v.lag_s - (v.top_speed_mps / v.planned_speed_mps - 1.0) * law.horizon_s


def reference_lag_s(law: SpeedLaw, vessels: Sequence[VesselSchedule]) -> float:
    """The fleet's reference lag L (step 2): the largest lag nobody can regain, or 0."""
    return max([0.0] + [_residual_s(law, v) for v in vessels if v.lag_s > law.tolerance_s])


def fleet_speeds(law: SpeedLaw, vessels: Sequence[VesselSchedule]
                 ) -> tuple[dict[str, SpeedOrder], float]:
    """The speed of every vessel under the law, and the fleet's reference lag L (s).

    Examples
    --------
    A follower 10 s behind at 1.0 m/s planned, 1.2 m/s top, 30 s horizon needs
    1.33 m/s: it gets its top speed, and the leader is eased for the 4 s it
    cannot regain (10 - 0.2 x 30):

    >>> law = SpeedLaw(tolerance_s=2, tolerance_m=100, horizon_s=30)
    >>> orders, lag = fleet_speeds(law, [VesselSchedule("leader", 0.0, 1.0, 1.2),
    ...                                  VesselSchedule("follower", 10.0, 1.0, 1.2)])
    >>> round(lag, 3), orders["follower"].speed_mps, round(orders["leader"].speed_mps, 3)
    (4.0, 1.2, 0.867)
    """
    ref = reference_lag_s(law, vessels)
    setter = max(vessels, key=lambda v: _residual_s(law, v)).name if ref > 0 else None
    orders: dict[str, SpeedOrder] = {}
    for v in vessels:
        rel = v.lag_s - ref
        along_m = abs(rel) * v.planned_speed_mps
        limit = law.release if v.correcting else 1.0
        correcting = abs(rel) > limit * law.tolerance_s or along_m > limit * law.tolerance_m
        if v.name == setter:
            correcting = True
        if not correcting or v.planned_speed_mps <= 0:
            speed, reason = min(v.planned_speed_mps, v.top_speed_mps), "on schedule"
            correcting = False
        else:
            factor = max(1.0 + rel / law.horizon_s, law.min_factor)
            speed = min(v.planned_speed_mps * factor, v.top_speed_mps)
            if v.name == setter or speed >= v.top_speed_mps:
                reason = "at top speed"
            elif rel > 0:
                reason = "behind"
            elif ref > 0:
                reason = "eased"
            else:
                reason = "ahead"
        orders[v.name] = SpeedOrder(v.name, max(speed, 0.0), correcting, rel, reason)
    return orders, ref
