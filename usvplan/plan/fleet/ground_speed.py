"""The schedule in a current: ground speeds a vessel can make, and the water speed a leg needs.

ArduPilot Rover regulates speed over the ground (``WP_SPEED``, ``MAV_CMD_DO_CHANGE_SPEED``
with speed type ground) and steers its course over the ground, crabbing against a
cross-current. So every time and leg speed of a plan is a ground speed, and what a
vessel's top speed bounds is its speed *through the water*.

Along a stretch from ``a`` to ``b`` (unit direction ``d``) a vessel of speed ``V``
through the water makes good at most

    g = min over the stretch's samples of  c.d + sqrt(V**2 - |c x d|**2)

(``V`` here :data:`PLAN_WATER_SHARE` of the top speed, a thousandth in hand for the
missions' rounding)
(:func:`usvplan.plan.current.ground_speed_mps`), the current ``c`` sampled every
:data:`SAMPLE_CELLS` of a cell, ends included (:mod:`usvplan.plan.safety.flow_field`).
:func:`stretch_ground_speeds` gives it for every vessel and stretch of the fleet's
stations; :func:`usvplan.plan.fleet.schedule.schedule_stations` then times a stretch
by its slowest-needed vessel, as in still water. Sailing a leg at ground speed ``s``
along ``d`` needs ``|s d - c|`` through the water at each sample
(:func:`usvplan.plan.current.water_speed_needed_mps`); :func:`leg_water_speeds`
measures it on a timed track and :func:`check_water_speeds` fails a plan where any
sample of any leg needs more than the vessel's speed. When stations are merged into
one constant-speed leg, :func:`holds_water_speed` keeps the merge only where the
merged leg still passes that check, so legs split where the current changes.

Without a current (:meth:`Flow.of_grid` is None) nothing here runs: the still-water
schedule is unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.errors import PlanningError, SafetyError
from usvplan.plan.current import ground_speed_mps, water_speed_needed_mps
from usvplan.plan.fleet.timing import TimedTrack
from usvplan.plan.safety.flow_field import currents_at, grid_current
from usvplan.types import Grid

SAMPLE_CELLS = 0.25
"""Largest gap between the current's samples along a leg, cells."""

WATER_RTOL = 1e-9
"""Relative slack on the speed through the water (rounding only)."""

PLAN_WATER_SHARE = 0.999
"""The schedule's share of each vessel's top speed through the water. The missions drive
straight chords between waypoints rounded to 1e-7 degrees, thinned within the acceptance
radius, with whole-second holds; on a leg planned at exactly the top speed through the
water that rounding alone can ask for a few millionths more in a cross-current, which
``usvplan check`` (and the boat) would not have. A thousandth in hand covers it."""

_F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Flow:
    """A grid's current, ready to sample.

    Attributes
    ----------
    current_mps : (rows, cols, 2) float
        East and north current at each cell centre, m/s.
    cell_m : float
        Cell size, metres.
    """

    current_mps: _F
    cell_m: float

    @classmethod
    def of_grid(cls, grid: Grid) -> Flow | None:
        """The grid's flow, or None for still water (no current, or zero everywhere)."""
        cur = grid_current(grid)
        return None if cur is None else cls(cur, float(grid.cell_size_m))

    @property
    def step_m(self) -> float:
        """Largest gap between samples along a leg, metres."""
        return SAMPLE_CELLS * self.cell_m

    def at(self, xy_m: ArrayLike) -> _F:
        """The current (..., 2) m/s at plane points (..., 2) m."""
        return currents_at(self.current_mps, xy_m, self.cell_m)


def leg_samples(a: _F, b: _F, step_m: float) -> tuple[_F, NDArray[np.int64]]:
    """Points along every leg ``a[k] -> b[k]`` no farther apart than ``step_m``, ends included.

    Returns the points (P, 2) and the leg of each (P,).

    Examples
    --------
    >>> pts, leg = leg_samples(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]), 0.5)
    >>> pts[:, 0].tolist(), leg.tolist()
    ([0.0, 0.5, 1.0], [0, 0, 0])
    """
    length = np.hypot(*(b - a).T)
    parts = np.maximum(np.ceil(length / step_m - 1e-9), 1).astype(np.int64)
    leg = np.repeat(np.arange(a.shape[0]), parts + 1)
    first = np.concatenate([[0], np.cumsum(parts + 1)[:-1]])
    j = np.arange(leg.shape[0]) - first[leg]
    f = j / parts[leg]
    return a[leg] + f[:, None] * (b - a)[leg], leg


def _unit(step: _F) -> tuple[_F, _F]:
    length = np.hypot(step[:, 0], step[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(length[:, None] > 1e-12, step / length[:, None], 0.0)
    return d, length


def stretch_ground_speeds(pos_m: _F, speeds_mps: Sequence[float], flow: Flow) -> _F:
    """The ground speed (V, n - 1) each vessel can make on each stretch of its stations.

    ``inf`` on a stretch of zero length (it takes no time).

    Raises
    ------
    PlanningError
        A vessel cannot stem the current somewhere on its track (naming where).
    """
    pos = np.asarray(pos_m, dtype=np.float64)
    out = np.full((pos.shape[0], max(pos.shape[1] - 1, 0)), np.inf)
    for v in range(pos.shape[0]):
        a, b = pos[v, :-1], pos[v, 1:]
        d, length = _unit(b - a)
        moving = length > 1e-12
        if not moving.any():
            continue
        pts, leg = leg_samples(a[moving], b[moving], flow.step_m)
        top = PLAN_WATER_SHARE * float(speeds_mps[v])
        g = ground_speed_mps(flow.at(pts), d[moving][leg], top)
        if np.isnan(g).any():
            k = int(np.argmax(np.isnan(g)))
            c = flow.at(pts[k])
            raise PlanningError(
                f"vessel {v} (0 = leader) cannot stem the current at ({pts[k, 0]:.1f}, "
                f"{pts[k, 1]:.1f}) m: {math.hypot(*c):.2f} m/s against its "
                f"{float(speeds_mps[v]):g} m/s through the water"
            )
        least = np.full(int(moving.sum()), np.inf)
        np.minimum.at(least, leg, g)
        out[v, moving] = least
    return out


@dataclass(frozen=True, slots=True)
class LegWater:
    """Per leg of a timed track: ground speed, the most it needs through the water, the current.

    Attributes
    ----------
    ground_mps : (m - 1,) float
        Leg length over its duration (0 on a wait or a leg of no time).
    water_mps : (m - 1,) float
        The largest speed through the water the leg needs at any sample (a wait
        needs the current's speed, holding station; ``inf`` for length in no time).
    current_mps : (m - 1, 2) float
        The mean current over the leg's samples, east and north.
    """

    ground_mps: _F
    water_mps: _F
    current_mps: _F


def leg_water_speeds(xy_m: ArrayLike, t_s: ArrayLike, flow: Flow) -> LegWater:
    """Ground speed, the water speed needed and the current on every leg of a timed track."""
    xy = np.asarray(xy_m, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    m = max(xy.shape[0] - 1, 0)
    if m == 0:
        return LegWater(np.zeros(0), np.zeros(0), np.zeros((0, 2)))
    d, length = _unit(np.diff(xy, axis=0))
    span = np.diff(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        ground = np.where(span > 0, length / span, 0.0)
    pts, leg = leg_samples(xy[:-1], xy[1:], flow.step_m)
    cur = flow.at(pts)
    need = water_speed_needed_mps(ground[leg, None] * d[leg], cur)
    quiet = span[leg] <= 0  # no time on the clock: nothing to sail
    need = np.where(quiet, 0.0, need)
    water = np.zeros(m)
    np.maximum.at(water, leg, need)
    water[(length > 1e-12) & (span <= 0)] = np.inf
    count = np.bincount(leg, minlength=m).astype(np.float64)
    mean = np.stack([np.bincount(leg, cur[:, k], minlength=m) for k in range(2)], axis=1)
    return LegWater(ground, water, mean / count[:, None])


def holds_water_speed(xy_m: _F, t_s: _F, top_mps: float, flow: Flow) -> bool:
    """Whether the leg ``xy_m[0] -> xy_m[1]`` needs at most the planned share of ``top_mps``.

    The share is :data:`PLAN_WATER_SHARE`, through the water, the leg timed by ``t_s``.
    """
    legs = leg_water_speeds(xy_m, t_s, flow)
    return bool(legs.water_mps.max(initial=0.0)
                <= PLAN_WATER_SHARE * top_mps * (1 + WATER_RTOL))  # fmt: skip


def check_water_speeds(tracks: Sequence[TimedTrack], flow: Flow, *,
                       rtol: float = WATER_RTOL) -> float:  # fmt: skip
    """Check that no leg of any track needs more than its vessel's speed through the water.

    Re-derived from the exported geometry and times (ground velocity of each leg)
    and the current at every sample of the leg, as :func:`usvplan.plan.fleet.timing.
    check_leg_speeds` does in still water.

    Returns
    -------
    float
        The largest need through the water over top speed, over all vessels.

    Raises
    ------
    SafetyError
        Naming the vessel, the leg, its ground speed, the need and the current.
    """
    worst = 0.0
    for tr in tracks:
        if tr.xy_m.shape[0] < 2:
            continue
        legs = leg_water_speeds(tr.xy_m, tr.t_s, flow)
        ratio = legs.water_mps / tr.max_speed_mps
        j = int(np.argmax(ratio))
        if ratio[j] > 1.0 + rtol:
            xy, t = tr.xy_m, tr.t_s
            raise SafetyError(
                f"vessel {tr.name!r}: leg {j + 1} (from ({xy[j, 0]:.2f}, {xy[j, 1]:.2f}) m, "
                f"t = {t[j]:.2f} s to {t[j + 1]:.2f} s) at {legs.ground_mps[j]:.3f} m/s over the "
                f"ground needs {legs.water_mps[j]:.3f} m/s through the water in a current of "
                f"{math.hypot(*legs.current_mps[j]):.2f} m/s, more than its top speed "
                f"{tr.max_speed_mps:g} m/s"
            )
        worst = max(worst, float(ratio[j]))
    return worst
