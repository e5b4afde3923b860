"""The sim-boat's tracking error, measured offline round the bends a plan may ask of it (issue 19).

The plan keeps every pair of vessels ``2 e`` beyond the minimum separation,
``e`` the largest distance of a boat from its track
(:func:`usvplan.plan.fleet.margins.separation_allowance`). The planner's own
unicycle follows a timed track point by point; a Rover sails waypoints: it
takes each as reached within WP_RADIUS and turns for the next one there, and
slows only as much as the turn needs to fit inside that radius. On tracks
of 4 m cells its cross-track error is about twice the unicycle's. So
:func:`rover_tracking_error` sails this package's boat, the autopilot of
:mod:`.pilot` and the body of :mod:`.boat_model` stepped as ``usvplan sim-boat``
steps them but with no link, round the same bends
(:func:`~usvplan.plan.fleet.margins.measured_bends`), each written as the
mission the exporter would write (:func:`~usvplan.export.missions.items.
waypoint_mission_items`), in still water, and takes the largest distance from
the bend. :func:`with_rover_tracking_error` gives it to the plan
(``FleetParams.tracking_error_m``), which ``usvplan plan`` does when the user
gives none.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np

from usvplan.export.missions.items import waypoint_mission_items
from usvplan.plan.fleet.margins import distance_to_polyline, measured_bends, planned_speeds
from usvplan.plan.params import FleetParams
from usvplan.simboat.boat_model import BoatLimits, BoatState, TangentPlane, Water, step
from usvplan.simboat.pilot import MODE_AUTO, Autopilot, PilotSettings
from usvplan.types import Formation, LatLon, PlaneXY, Waypoint

__all__ = ["ROVER_WP_RADIUS_M", "rover_tracking_error", "with_rover_tracking_error"]

ROVER_WP_RADIUS_M = 2.0
"""WP_RADIUS the boat is measured with: ArduPilot Rover's default, and the missions' param2."""
STEP_S = 0.05
"""The simulated step, seconds (the sim-boat's)."""
_ORIGIN = TangentPlane(0.0, 0.0)


def _sail_bend(xy_m: np.ndarray, t_s: np.ndarray, limits: BoatLimits,
               settings: PilotSettings) -> np.ndarray:
    """The boat's positions (every step) sailing the bend's mission, from rest at its start."""
    wps = [Waypoint(PlaneXY(float(x), float(y)), float(t), 0.0,
                    LatLon(*_ORIGIN.to_latlon_deg(float(x), float(y))))
           for (x, y), t in zip(xy_m, t_s, strict=True)]
    items = waypoint_mission_items(wps, "bend", acceptance_radius_m=settings.wp_radius_m)
    pilot = Autopilot(limits, settings, _ORIGIN)
    state = BoatState(0.0, 0.0, 0.0, 0.0)
    pilot.load_mission(items, state)
    pilot.arm(True, has_fix=True, here_xy=(0.0, 0.0))
    pilot.set_mode(MODE_AUTO, state)
    water = Water()
    end_s = float(t_s[-1]) * 2.0 + 30.0
    out = [(state.x_m, state.y_m)]
    t = 0.0
    while t < end_s and pilot.mission_state() != 5:
        state = step(state, pilot.demand(state, t), limits, water, STEP_S)
        t += STEP_S
        out.append((state.x_m, state.y_m))
    return np.asarray(out, dtype=np.float64)


@lru_cache(maxsize=64)
def rover_tracking_error(speed_mps: float, max_turn_rate_rad_s: float, cell_m: float,
                         top_speed_mps: float, wp_radius_m: float = ROVER_WP_RADIUS_M) -> float:
    """The sim-boat's largest distance from the measured bends at a planned speed, metres.

    ``top_speed_mps`` is the hull's (the boat may be told more than planned to
    regain the clock); its lookahead is the sim-boat's (twice the turning
    radius at top speed).
    """
    limits = BoatLimits(top_speed_mps, max_turn_rate_rad_s)
    settings = PilotSettings(cruise_speed_mps=speed_mps, wp_radius_m=wp_radius_m,
                             lookahead_m=limits.default_lookahead_m())
    worst = 0.0
    for bend in measured_bends(speed_mps, max_turn_rate_rad_s, cell_m, top_speed_mps):
        boat = _sail_bend(bend.xy_m, bend.t_s, limits, settings)
        worst = max(worst, float(distance_to_polyline(boat, bend.xy_m).max()))
    return worst


def with_rover_tracking_error(fleet: FleetParams, formation: Formation, cell_m: float
                              ) -> FleetParams:
    """``fleet`` with ``tracking_error_m`` measured with the sim-boat, unless one is given.

    Measured at the fastest planned speed (the error grows with it) round the
    bends of a chart of ``cell_m`` cells; only a fleet with followers needs it.
    """
    if fleet.tracking_error_m is not None or not formation.followers:
        return fleet
    planned, top = planned_speeds(formation, fleet)
    v = int(np.argmax(planned))
    e = rover_tracking_error(float(planned[v]), float(fleet.max_turn_rate_rad_s),
                             float(cell_m), float(top[v]))
    return replace(fleet, tracking_error_m=e)
