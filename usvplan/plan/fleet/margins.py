"""The room a plan leaves for the boats' tracking error, measured with the simulated boat.

A boat does not sail its track exactly: the unicycle of
:mod:`usvplan.plan.safety.simulate` (paper 6.5: top turn rate, line-of-sight
guidance with its lookahead, heading and schedule gains) lags through every
bend. :func:`tracking_error` sails that boat, alone on open water, round the
bends the schedule (:mod:`usvplan.plan.fleet.schedule`) lets it sail at a
planned speed ``u``: a straight of :data:`RUN_IN_LOOKAHEADS` lookaheads, an arc
of heading change ψ and radius R, a straight out, for ψ in
:data:`TURNS_DEG` and R from the tightest arc it sails at ``u``
(``u / (η ω)``) to a corner of a tenth of a cell (sailed slower), timed by
:func:`~usvplan.plan.fleet.schedule.schedule_stations` exactly as a plan is,
and takes the largest distance of the boat from the track. Two vessels may
each be that far off towards each other, so the plan keeps every pair
``2 e`` farther apart than the minimum separation
(:func:`separation_allowance`). A smoothed track keeps at least ``e`` from the
obstacles too (:func:`with_tracking_clearance`): ``track_clearance_cells`` of a
cell is plenty on a chart of 10-80 m cells, not on a 1 m grid.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.fleet.schedule import TURN_RATE_SHARE, schedule_stations
from usvplan.plan.params import FleetParams
from usvplan.plan.safety.simulate import _simulate
from usvplan.types import Formation

TURNS_DEG = (30.0, 60.0, 90.0, 135.0)
"""Heading changes of the measured bends, degrees."""
RADII = (4.0, 2.0, 1.0, 0.5, 0.25)
"""Radii of the measured bends, in turning radii at the planned rate (``u / (η ω)``);
a radius below a tenth of a cell is raised to it."""
RUN_IN_LOOKAHEADS = 6.0
"""Straight before and after each bend, in lookaheads (the boat settles on it)."""
MAX_TRACK_CLEARANCE_CELLS = 0.3
"""The most track clearance asked for (the raw cell-centre path keeps 0.35 cells)."""
MIN_SPEED_SHARE = 0.05
"""The least share of the planned speed :func:`with_tracking_clearance` slows to."""
SPEED_STEPS = 7
"""Bisection halvings of the speed share (to within 1 %)."""
DT_S = 0.01
"""Integration step, seconds (as the plan's simulation: paper 6.5)."""


@dataclass(frozen=True, slots=True)
class TrackingError:
    """The simulated boat's largest distance from a planned track, and where it was measured.

    Attributes
    ----------
    error_m : float
        The largest distance from the track over every measured bend, metres.
    speed_mps : float
        The planned speed the bends were timed at.
    turn_rate_rad_s : float
        The boat's top turn rate.
    lookahead_m : float
        The line-of-sight lookahead the simulation uses at that speed.
    worst_turn_deg, worst_radius_m : float
        The bend where the error was largest.
    """

    error_m: float
    speed_mps: float
    turn_rate_rad_s: float
    lookahead_m: float
    worst_turn_deg: float
    worst_radius_m: float


def _bend(turn_rad: float, radius_m: float, straight_m: float,
          chord_m: float) -> NDArray[np.float64]:  # fmt: skip
    """A straight east, an arc turning left by ``turn_rad``, a straight out: vertices, metres."""
    n = max(2, int(math.ceil(turn_rad * radius_m / chord_m)) + 1)
    ang = np.linspace(-math.pi / 2, -math.pi / 2 + turn_rad, n)
    arc = np.stack([straight_m + radius_m * np.cos(ang), radius_m + radius_m * np.sin(ang)], 1)
    out = arc[-1] + straight_m * np.array([math.cos(turn_rad), math.sin(turn_rad)])
    return np.vstack([[0.0, 0.0], arc, out])


def distance_to_polyline(p: NDArray[np.float64], xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each point's distance to the polyline ``xy``, metres."""
    a, b = xy[:-1], xy[1:]
    d = b - a
    l2 = np.maximum((d * d).sum(axis=1), 1e-18)
    rel = p[:, None, :] - a[None]
    f = np.clip((rel * d[None]).sum(axis=2) / l2, 0.0, 1.0)
    gap = rel - f[..., None] * d[None]
    return np.asarray(np.sqrt((gap * gap).sum(axis=2)).min(axis=1), dtype=np.float64)


def _sail(xy: NDArray[np.float64], t: NDArray[np.float64], speed_mps: float, rmax: float,
          look: float) -> NDArray[np.float64]:  # fmt: skip
    """The simulated boat's positions along the timed track (every step)."""
    n = xy.shape[0]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    occ = np.zeros((1, 1), dtype=np.bool_)
    near = np.zeros((1, 1, 2), dtype=np.int64)
    rec, *_ = _simulate(
        xy[None].copy(), t[None].copy(), s[None].copy(), np.array([n], dtype=np.int64),
        np.array([speed_mps]), rmax, DT_S, look, float(t[-1]) + 5.0, occ, 1e9, near, False,
        -1.0, 1,
    )  # fmt: skip
    return np.asarray(rec[:, 0, :2])


@dataclass(frozen=True, slots=True)
class Bend:
    """One measured bend: a straight, an arc, a straight, timed as the plan's schedule times it.

    ``xy_m`` the vertices (metres, the bend starts at the origin heading east),
    ``t_s`` their times; ``turn_deg`` and ``radius_m`` say which bend it is.
    """

    turn_deg: float
    radius_m: float
    xy_m: NDArray[np.float64]
    t_s: NDArray[np.float64]


def lookahead_m(speed_mps: float, max_turn_rate_rad_s: float, cell_m: float,
                top_speed_mps: float | None = None) -> float:  # fmt: skip
    """The simulation's line-of-sight lookahead at a planned speed (at least half a cell)."""
    top = speed_mps if top_speed_mps is None else top_speed_mps
    return max(0.5 * cell_m, 2.0 * min(speed_mps, top) / max_turn_rate_rad_s)


def measured_bends(speed_mps: float, max_turn_rate_rad_s: float, cell_m: float,
                   top_speed_mps: float | None = None) -> list[Bend]:  # fmt: skip
    """The bends a boat planned at ``speed_mps`` is measured round (module docstring)."""
    look = lookahead_m(speed_mps, max_turn_rate_rad_s, cell_m, top_speed_mps)
    tight = speed_mps / (TURN_RATE_SHARE * max_turn_rate_rad_s)
    bends = []
    for turn_deg in TURNS_DEG:
        for k in RADII:
            radius = max(k * tight, 0.1 * cell_m)
            xy = _bend(math.radians(turn_deg), radius, RUN_IN_LOOKAHEADS * look, 0.5 * cell_m)
            t = schedule_stations(xy[None], [speed_mps], max_turn_rate_rad_s)
            bends.append(Bend(turn_deg, radius, xy, np.asarray(t, dtype=np.float64)))
    return bends


@lru_cache(maxsize=64)
def tracking_error(speed_mps: float, max_turn_rate_rad_s: float, cell_m: float,
                   top_speed_mps: float | None = None) -> TrackingError:  # fmt: skip
    """The simulated boat's largest distance from the bends it may be planned round.

    Parameters
    ----------
    speed_mps : float
        The planned speed (top speed times the speed margin), m/s.
    max_turn_rate_rad_s : float
        The boat's top turn rate.
    cell_m : float
        The chart's cell size (the simulation's lookahead is at least half a cell).
    top_speed_mps : float, optional
        The boat's top speed (it may sail faster than planned to regain the
        clock); default ``speed_mps``.
    """
    top = speed_mps if top_speed_mps is None else top_speed_mps
    look = lookahead_m(speed_mps, max_turn_rate_rad_s, cell_m, top_speed_mps)
    worst = (0.0, 0.0, 0.0)
    for bend in measured_bends(speed_mps, max_turn_rate_rad_s, cell_m, top_speed_mps):
        boat = _sail(bend.xy_m, bend.t_s, top, max_turn_rate_rad_s, look)
        err = float(distance_to_polyline(boat, bend.xy_m).max())
        if err > worst[0]:
            worst = (err, bend.turn_deg, bend.radius_m)
    return TrackingError(worst[0], speed_mps, max_turn_rate_rad_s, look, worst[1], worst[2])


@dataclass(frozen=True, slots=True)
class SeparationAllowance:
    """What the plan keeps between two vessels beyond the minimum separation, and why.

    Attributes
    ----------
    allowance_m : float
        Kept beyond ``min_separation_m``: the larger of ``2 e`` (or the value
        given) and ``separation_margin_cells``.
    needed_m : float
        What the tracking error asks for (``allowance_m`` unless relaxed).
    tracking_error_m : float or None
        ``e``, the simulated boat's largest distance from its track
        (:func:`tracking_error`; None when the allowance was given).
    speed_mps, turn_rate_rad_s, lookahead_m : float or None
        Where ``e`` was measured: the fastest planned speed, the top turn rate
        and the simulation's lookahead.
    worst_turn_deg, worst_radius_m : float or None
        The measured bend with the largest error.
    derived : str
        One sentence on how the allowance was found.
    relaxed : str or None
        Why the plan keeps less (the followers could not be placed with the
        allowance), or None.
    fallback_m : float or None
        What is kept first when the allowance cannot be: twice the plan's own
        unicycle's error, when ``tracking_error_m`` was given (else None: the
        separation margin).
    """

    allowance_m: float
    needed_m: float
    tracking_error_m: float | None
    speed_mps: float | None
    turn_rate_rad_s: float | None
    lookahead_m: float | None
    worst_turn_deg: float | None
    worst_radius_m: float | None
    derived: str
    relaxed: str | None = None
    fallback_m: float | None = None

    def as_dict(self) -> dict[str, object]:
        """The fields by name (for ``summary.json``)."""
        return asdict(self)


def separation_allowance(planned_mps: list[float], top_mps: list[float],
                         max_turn_rate_rad_s: float, cell_m: float, margin_m: float,
                         given_m: float | None,
                         tracking_error_m: float | None = None) -> SeparationAllowance:  # fmt: skip
    """The allowance the plan keeps beyond the minimum separation (module docstring).

    ``e`` is ``tracking_error_m`` when given (the boats', or the sim-boat's:
    :mod:`usvplan.simboat.tracking`), else measured with the plan's unicycle
    at the fastest planned speed (the error grows with the speed), the boat
    free to reach its top speed to regain the clock; ``margin_m``
    (``separation_margin_cells`` in metres) is the least kept.
    """
    if given_m is not None:
        kept = max(given_m, margin_m)
        return SeparationAllowance(kept, kept, None, None, None, None, None, None,
                                   "given (separation_allowance_m), at least the separation "
                                   "margin")  # fmt: skip
    v = int(np.argmax(planned_mps))
    e = tracking_error(float(planned_mps[v]), float(max_turn_rate_rad_s), float(cell_m),
                       float(top_mps[v]))  # fmt: skip
    turns = "/".join(f"{t:g}" for t in TURNS_DEG)
    bends = (f"round bends of {turns} deg and radii down to a tenth of a cell timed by the "
             "plan's schedule at the fastest planned speed")
    if tracking_error_m is not None:
        kept = max(2.0 * tracking_error_m, margin_m)
        return SeparationAllowance(
            kept, kept, tracking_error_m, e.speed_mps, e.turn_rate_rad_s, None, None, None,
            "twice the vessels' tracking error given in tracking_error_m (usvplan plan "
            "measures it by sailing its sim-boat, an ArduPilot Rover in AUTO with a 2 m "
            f"WP_RADIUS, {bends}; the plan's unicycle measures {e.error_m:.2f} m, kept where "
            "this cannot be); at least the separation margin", fallback_m=2.0 * e.error_m,
        )  # fmt: skip
    kept = max(2.0 * e.error_m, margin_m)
    return SeparationAllowance(
        kept, kept, e.error_m, e.speed_mps, e.turn_rate_rad_s,
        e.lookahead_m, e.worst_turn_deg, e.worst_radius_m,
        "twice the largest distance of the simulated boat (usvplan.plan.safety.simulate: "
        f"unicycle, line-of-sight guidance) from its track, sailed alone {bends} (two vessels "
        "may each be that far off towards each other); at least the separation margin",
    )  # fmt: skip


def planned_speeds(formation: Formation, fleet: FleetParams) -> tuple[list[float], list[float]]:
    """Each vessel's planned speed (top times the speed margin) and top speed, leader first."""
    top = [formation.leader_max_speed_mps, *(s.max_speed_mps for s in formation.followers)]
    return [fleet.speed_margin * u for u in top], top


def with_tracking_clearance(fleet: FleetParams, formation: Formation,
                            cell_m: float) -> FleetParams:  # fmt: skip
    """``fleet`` with a track clearance of at least the boat's tracking error ``e``.

    ``e`` at the fastest planned speed (:func:`tracking_error`). On the classic
    20x20 ACO map (1 m cells) it is 0.28 m where 0.1 cells is 0.1 m: the
    simulated boat grounded on a corner. The clearance is at most
    :data:`MAX_TRACK_CLEARANCE_CELLS`; where ``e`` is more than that (cells
    under about 1 m at 1 m/s), the speed margin is lowered, by bisection to
    :data:`SPEED_STEPS` halvings, until ``e`` fits.
    """
    planned, top = planned_speeds(formation, fleet)
    v = int(np.argmax(planned))

    def error_cells(share: float) -> float:
        e = tracking_error(float(share * planned[v]), float(fleet.max_turn_rate_rad_s),
                           float(cell_m), float(top[v]))  # fmt: skip
        return e.error_m / cell_m

    need = error_cells(1.0)
    if need <= fleet.track_clearance_cells:
        return fleet
    if need <= MAX_TRACK_CLEARANCE_CELLS:
        return replace(fleet, track_clearance_cells=need)
    lo, hi = MIN_SPEED_SHARE, 1.0  # hi: too fast; lo: assumed to fit
    for _ in range(SPEED_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if error_cells(mid) <= MAX_TRACK_CLEARANCE_CELLS else (lo, mid)
    return replace(fleet, track_clearance_cells=MAX_TRACK_CLEARANCE_CELLS,
                   speed_margin=lo * fleet.speed_margin)  # fmt: skip
