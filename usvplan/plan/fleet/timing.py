"""The fleet's common clock: one tick period, arrival times and leg speeds (DESIGN.md).

All vessels share tick ``k`` of the planner (leader and followers move, or
wait, one tick at a time). After pruning and smoothing, each vessel's track
keeps some of its tick positions as waypoints; the clock puts every vessel at
its tick-``k`` position at time ``t = k * dt_s`` at those waypoints, so the
formation holds there:

- a point a share ``f`` of the way along the leg between kept waypoints of
  ticks ``k_a`` and ``k_b`` is reached at tick ``k_a + f (k_b - k_a)`` (constant
  speed on a straight leg);
- the tangent points of an arc get their times so; the vertices inside the arc
  get times interpolated in arc length between them (constant speed on the arc);
- ``dt_s`` is the smallest period at which no vessel needs more than its
  maximum speed on any leg (paper 6.5: 1.2 m/s), optionally also keeping the
  turn rate ``v / R`` on arcs within a bound;
- or the ticks follow a given uneven schedule (the fleet planner's: a tick
  lasts the leader's move length at the cruise speed); a leg between kept
  waypoints is then still flown at constant speed, its time split in
  proportion to distance.

:func:`check_leg_speeds` re-derives every leg's speed from the exported
geometry and times (distance over time between consecutive vertices) and
fails when one exceeds the vessel's top speed.

Frames: plane metres, x east, y north; times in seconds from the start.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.errors import ParameterError, SafetyError
from usvplan.plan.safety.checks import position_at
from usvplan.plan.track.smooth import SmoothedTrack
from usvplan.types import PlaneXY, Waypoint

_SPEED_RTOL = 1e-9  # rounding slack on the speed limit


def _readonly(a: ArrayLike, dtype: type) -> NDArray[np.generic]:
    out: NDArray[np.generic] = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class VesselMotion:
    """One vessel's input to the clock.

    Attributes
    ----------
    name : str
        Vessel name.
    cells_rc : (n, 2) int
        The cell at every tick (tick k is row k; a repeated cell is a wait).
    kept : (k,) int
        The tick of each vertex of ``smoothed.input_xy_m`` (the indices
        :func:`usvplan.plan.track.prune.tpoa_prune` returned): strictly increasing,
        from 0 to ``n - 1``.
    smoothed : SmoothedTrack
        The vessel's smoothed track, whose input polyline is the kept cells'
        centres.
    max_speed_mps : float
        Top speed, m/s.
    """

    name: str
    cells_rc: NDArray[np.int64]
    kept: NDArray[np.int64]
    smoothed: SmoothedTrack
    max_speed_mps: float = 1.2

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells_rc)
        kept = np.asarray(self.kept)
        if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] == 0:
            raise ValueError(f"vessel {self.name!r}: cells_rc must have shape (n>0, 2)")
        n = cells.shape[0]
        if kept.ndim != 1 or kept.shape[0] == 0 or kept[0] != 0 or kept[-1] != n - 1:
            raise ValueError(f"vessel {self.name!r}: kept ticks must run from 0 to {n - 1}")
        if np.any(np.diff(kept) <= 0):
            raise ValueError(f"vessel {self.name!r}: kept ticks must be strictly increasing")
        if kept.shape[0] != self.smoothed.input_xy_m.shape[0]:
            raise ValueError(
                f"vessel {self.name!r}: {kept.shape[0]} kept ticks for "
                f"{self.smoothed.input_xy_m.shape[0]} smoothed-track input points"
            )
        if not (math.isfinite(self.max_speed_mps) and self.max_speed_mps > 0):
            raise ValueError(f"vessel {self.name!r}: max speed must be > 0 m/s")
        object.__setattr__(self, "cells_rc", _readonly(cells, np.int64))
        object.__setattr__(self, "kept", _readonly(kept, np.int64))


@dataclass(frozen=True, slots=True)
class TimedTrack:
    """A vessel's smoothed track with a time and a speed at every vertex.

    Attributes
    ----------
    name : str
        Vessel name.
    xy_m : (m, 2) float
        Track vertices, plane metres (the smoothed track).
    t_s : (m,) float
        Arrival time at each vertex, seconds; non-decreasing, ``t_s[0] = 0``.
    speed_mps : (m,) float
        Speed on the leg that ends at each vertex (0 at vertex 0 and on waits).
    tick : (m,) float
        Each vertex's time in ticks (``t_s / dt_s``); integers at kept waypoints.
    tick_times_s : (n,) float
        Time of every planner tick, ``k * dt_s``.
    max_speed_mps : float
        The vessel's top speed.
    """

    name: str
    xy_m: NDArray[np.float64]
    t_s: NDArray[np.float64]
    speed_mps: NDArray[np.float64]
    tick: NDArray[np.float64]
    tick_times_s: NDArray[np.float64]
    max_speed_mps: float

    def __post_init__(self) -> None:
        for name in ("xy_m", "t_s", "speed_mps", "tick", "tick_times_s"):
            object.__setattr__(self, name, _readonly(getattr(self, name), np.float64))

    @property
    def duration_s(self) -> float:
        """Arrival time at the last vertex, seconds."""
        return float(self.t_s[-1])

    def position_at(self, t_s: ArrayLike) -> NDArray[np.float64]:
        """Positions (plane metres) at times ``t_s`` (held at the ends)."""
        return position_at(self, t_s)

    def waypoints(self) -> tuple[Waypoint, ...]:
        """The vertices as :class:`usvplan.types.Waypoint` (no lat/lon; exporters add it)."""
        return tuple(
            Waypoint(PlaneXY(float(x), float(y)), float(t), float(v))
            for (x, y), t, v in zip(self.xy_m, self.t_s, self.speed_mps, strict=True)
        )


@dataclass(frozen=True, slots=True)
class TimedFleet:
    """All vessels on one clock.

    Attributes
    ----------
    dt_s : float or None
        The tick period, seconds; None when an uneven tick schedule was given.
    tick_times_s : (N,) float
        The time of every tick of the longest vessel's path, seconds.
    tracks : tuple of TimedTrack
        One per vessel, in the order given.
    limiting_vessel : str or None
        The vessel whose leg set ``dt_s`` (None when no vessel moves, or the
        period or schedule was given).
    """

    dt_s: float | None
    tick_times_s: NDArray[np.float64]
    tracks: tuple[TimedTrack, ...]
    limiting_vessel: str | None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tick_times_s", _readonly(self.tick_times_s, np.float64))

    def track(self, name: str) -> TimedTrack:
        """The timed track of vessel ``name``."""
        for tr in self.tracks:
            if tr.name == name:
                return tr
        raise KeyError(name)


def _vertex_clock(
    motion: VesselMotion, tick_times: NDArray[np.float64], constant_speed: bool = False
) -> NDArray[np.float64]:
    """Time of every smoothed-track vertex when tick ``k`` falls at ``tick_times[k]``.

    ``constant_speed``: one speed from the first tick to the vessel's last, the
    kept waypoints in between not held to their ticks.

    Between two kept waypoints the vessel runs at constant speed: a point a
    share ``f`` of the way along the leg from kept tick ``k_a`` to ``k_b`` is
    reached at ``T[k_a] + f (T[k_b] - T[k_a])``, whatever the ticks in between
    last (so an uneven schedule never makes a part of a leg faster than the
    leg's mean). Inside an arc the time is linear in arc length between the
    arc's tangent points. With ``tick_times = arange(n)`` this is the vertex's
    fractional tick.
    """
    sm = motion.smoothed
    if constant_speed:
        times = np.asarray(tick_times, dtype=np.float64)
        t0, t1 = times[0], times[motion.cells_rc.shape[0] - 1]
        share = sm.s_m / sm.s_m[-1] if sm.s_m[-1] > 0 else np.zeros_like(sm.s_m)
        return np.asarray(t0 + (t1 - t0) * share, dtype=np.float64)
    kt = np.asarray(tick_times, dtype=np.float64)[motion.kept]
    u = sm.input_param
    if kt.shape[0] == 1:
        return np.zeros(u.shape[0])
    seg = np.clip(np.floor(u).astype(np.int64), 0, kt.shape[0] - 2)
    f = u - seg
    t = kt[seg] + f * (kt[seg + 1] - kt[seg])
    inner = sm.arc_interior
    if inner.any():
        idx = np.arange(u.shape[0])
        prev_knot = np.maximum.accumulate(np.where(inner, 0, idx))
        next_knot = np.minimum.accumulate(np.where(inner, idx[-1], idx)[::-1])[::-1]
        s = sm.s_m
        a, b = prev_knot[inner], next_knot[inner]
        share = (s[inner] - s[a]) / (s[b] - s[a])
        t[inner] = t[a] + share * (t[b] - t[a])
    return t


def time_tracks(
    motions: Sequence[VesselMotion],
    *,
    dt_s: float | None = None,
    tick_times_s: ArrayLike | None = None,
    max_turn_rate_rad_s: float | None = None,
    constant_speed: bool = False,
) -> TimedFleet:
    """Put every vessel on one clock: tick period, arrival times and leg speeds.

    Parameters
    ----------
    motions : sequence of VesselMotion
        Per vessel its tick-indexed cells, kept ticks, smoothed track and top speed.
    dt_s : float, optional
        Use this tick period instead of the smallest feasible one; it must not
        be smaller than that.
    tick_times_s : (N,) float, optional
        An uneven schedule instead of a period: the time of every tick,
        seconds, from 0, strictly increasing, at least as many ticks as the
        longest vessel's path. Each vessel runs at constant speed between its
        kept waypoints (a leg's time is split in proportion to distance, not
        to the ticks it spans), arcs linear in arc length between their
        tangent points. Every leg's speed is then checked against the limit.
    max_turn_rate_rad_s : float, optional
        Also keep ``v / R`` on arc legs within this rate (paper 6.5 uses 1.5 rad/s):
        an arc of radius R is then flown at most at ``R * max_turn_rate_rad_s``.
    constant_speed : bool
        Each vessel sails its whole track at one speed, from its first tick to its
        last; the kept waypoints in between are not held to their ticks. For a
        lone vessel, which keeps no formation: a taut track's vertices slide off
        their tick cells, and holding them to their ticks can ask for more than
        the top speed on a leg.

    Returns
    -------
    TimedFleet
        ``dt_s`` and per vessel the times of its vertices; every vessel is at
        its tick-``k`` position at ``t = k * dt_s`` at each kept waypoint, and
        no leg needs more than the vessel's top speed.

    Raises
    ------
    ParameterError
        When ``dt_s`` or ``tick_times_s`` is given and too short for some
        vessel's speed limit (naming the vessel and the leg).
    ValueError
        For inconsistent input (a leg of positive length with no ticks to fly it).

    Examples
    --------
    >>> from usvplan.plan.track.smooth import smooth_cells
    >>> occ = np.zeros((3, 5), dtype=bool)
    >>> cells = np.array([[1, 0], [1, 1], [1, 2], [1, 2], [1, 3], [1, 4]])
    >>> kept, sm = smooth_cells(occ, 2.0, cells, must_keep=np.array([0, 0, 1, 1, 0, 1], bool))
    >>> fleet = time_tracks([VesselMotion("v", cells, kept, sm, max_speed_mps=1.0)])
    >>> fleet.dt_s, fleet.tracks[0].t_s.tolist(), fleet.tracks[0].speed_mps.tolist()
    (2.0, [0.0, 4.0, 6.0, 10.0], [0.0, 1.0, 0.0, 1.0])
    """
    if max_turn_rate_rad_s is not None and not max_turn_rate_rad_s > 0:
        raise ValueError(f"max_turn_rate_rad_s must be > 0, got {max_turn_rate_rad_s}")
    names = [m.name for m in motions]
    if len(set(names)) != len(names):
        raise ValueError(f"vessel names must be unique, got {names}")
    ticks = [_vertex_clock(m, np.arange(m.cells_rc.shape[0], dtype=np.float64), constant_speed)
             for m in motions]  # fmt: skip
    need = 0.0
    limiting: str | None = None
    legs: list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = []
    for m, tick in zip(motions, ticks, strict=True):
        sm = m.smoothed
        length = np.diff(sm.s_m)
        span = np.diff(tick)
        allowed = np.full(length.shape, m.max_speed_mps)
        if max_turn_rate_rad_s is not None:
            allowed = np.minimum(allowed, max_turn_rate_rad_s * sm.leg_radius_m[1:])
        moving = length > 1e-12
        bad = moving & (span <= 0)
        if bad.any():
            j = int(np.argmax(bad)) + 1
            raise ValueError(
                f"vessel {m.name!r}: leg ending at vertex {j} ({sm.track_xy_m[j].tolist()} m) "
                "has length but no ticks to fly it"
            )
        legs.append((length, span, allowed))
        if moving.any():
            per_leg = length[moving] / (span[moving] * allowed[moving])
            worst = float(per_leg.max())
            if worst > need:
                need, limiting = worst, m.name
    n_ticks = max(m.cells_rc.shape[0] for m in motions) if motions else 1
    if tick_times_s is not None:
        if dt_s is not None:
            raise ValueError("give either dt_s or tick_times_s, not both")
        schedule = np.asarray(tick_times_s, dtype=np.float64)
        if schedule.ndim != 1 or schedule.shape[0] < n_ticks:
            raise ParameterError(
                f"tick_times_s has {schedule.size} times; the longest vessel path needs "
                f"{n_ticks}, one per tick"
            )
        if not np.isfinite(schedule).all() or schedule[0] != 0 or np.any(np.diff(schedule) <= 0):
            raise ParameterError("tick_times_s must start at 0 s and increase strictly")
        period: float | None = None
        limiting = None
    else:
        if dt_s is None:
            chosen = need if need > 0 else 1.0  # nobody moves: any period will do
        else:
            if not (math.isfinite(dt_s) and dt_s > 0):
                raise ParameterError(f"tick period {dt_s} s must be a positive number")
            if dt_s < need * (1 - _SPEED_RTOL):
                raise ParameterError(
                    f"tick period {dt_s:g} s is too short: vessel {limiting!r} needs at "
                    f"least {need:.4g} s a tick to stay within its speed limit; use a longer "
                    "period"
                )
            chosen = float(dt_s)
        period = chosen
        schedule = np.arange(n_ticks) * chosen
        limiting = limiting if dt_s is None else None
    tick_axis = np.arange(schedule.shape[0], dtype=np.float64)
    out = []
    for m, tick, (length, _span, allowed) in zip(motions, ticks, legs, strict=True):
        if period is None:
            t = _vertex_clock(m, schedule, constant_speed)
            tick = np.interp(t, schedule, tick_axis)
        else:
            t = tick * period
        t[0] = 0.0
        duration = np.diff(t)
        moving = length > 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.where(moving & (duration > 0), length / duration, 0.0)
        over = speed > allowed * (1 + _SPEED_RTOL)
        if over.any():
            j = int(np.argmax(speed / allowed))
            raise ParameterError(
                f"vessel {m.name!r}: the leg ending at {m.smoothed.track_xy_m[j + 1].tolist()} m "
                f"(t = {t[j + 1]:.2f} s) needs {speed[j]:.3f} m/s, above its limit "
                f"{allowed[j]:.3f} m/s; lengthen the ticks"
            )
        speed = np.minimum(speed, allowed)  # rounding only
        out.append(
            TimedTrack(
                name=m.name,
                xy_m=m.smoothed.track_xy_m,
                t_s=t,
                speed_mps=np.concatenate([[0.0], speed]),
                tick=tick,
                tick_times_s=schedule[: m.cells_rc.shape[0]],
                max_speed_mps=m.max_speed_mps,
            )
        )
    return TimedFleet(
        dt_s=period, tick_times_s=schedule, tracks=tuple(out), limiting_vessel=limiting
    )


def check_leg_speeds(tracks: Sequence[TimedTrack], *, rtol: float = _SPEED_RTOL) -> float:
    """Check that no leg of any track needs more than the vessel's top speed.

    The speed of a leg is recomputed from the track itself, the distance
    between consecutive vertices (plane metres) over the difference of their
    times (seconds), not read from ``speed_mps``, so it is what an autopilot
    flying the exported waypoints would need.

    Parameters
    ----------
    tracks : sequence of TimedTrack
        The timed tracks, each with its ``max_speed_mps``.
    rtol : float
        Relative slack on the top speed (rounding only).

    Returns
    -------
    float
        The largest leg speed over top speed, over all vessels (0 when no
        vessel moves).

    Raises
    ------
    SafetyError
        Naming the vessel, the leg, its length, time and speed and the top
        speed, when a leg is too fast (or has length but no time).

    Examples
    --------
    >>> tr = TimedTrack("v", [[0, 0], [3, 4]], [0, 5], [0, 1], [0, 1], [0, 5], 1.2)
    >>> round(check_leg_speeds([tr]), 3)
    0.833
    """
    worst = 0.0
    for tr in tracks:
        xy = np.asarray(tr.xy_m, dtype=np.float64)
        t = np.asarray(tr.t_s, dtype=np.float64)
        if xy.shape[0] < 2:
            continue
        length = np.hypot(*np.diff(xy, axis=0).T)
        duration = np.diff(t)
        moving = length > 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.where(moving, length / np.where(duration > 0, duration, 0.0), 0.0)
        ratio = speed / tr.max_speed_mps
        j = int(np.argmax(ratio))
        if ratio[j] > 1.0 + rtol:
            raise SafetyError(
                f"vessel {tr.name!r}: leg {j + 1} ({length[j]:.3f} m from "
                f"({xy[j, 0]:.2f}, {xy[j, 1]:.2f}) m, t = {t[j]:.2f} s to {t[j + 1]:.2f} s) needs "
                f"{speed[j]:.3f} m/s, more than its top speed {tr.max_speed_mps:g} m/s"
            )
        worst = max(worst, float(ratio[j]))
    return worst
