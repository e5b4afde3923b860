"""The fleet's schedule: each stretch as long as its slowest-needed vessel takes.

All vessels pass the same stations together (station ``i`` of every vessel at
the same time ``t_i``; :mod:`usvplan.plan.fleet.track_followers` puts them there).
Between stations ``i`` and ``i + 1`` vessel ``v`` sails ``d_v,i`` metres, so the
stretch lasts

    Δt_i = max over v of  max(d_v,i / u_v,  ψ_v,i / (η ω))

with ``u_v`` the vessel's planned speed (its top speed times
``FleetParams.speed_margin``, given by the caller), ``ψ_v,i`` the heading
change it makes on the stretch (half of the change at each end station), ``ω``
the top turn rate (paper 6.5: 1.5 rad/s) and ``η`` = :data:`TURN_RATE_SHARE`:
the plan turns at most at that share of the top rate, so the boat slows for a
turn (on an arc of radius R it sails at most ``η ω R``) and its guidance has
the rest of the rate to correct its error; at the full rate the simulated boat
of :mod:`usvplan.plan.safety.simulate` lags through every bend and runs wide of
it (on the classic 20x20 ACO map it grounded on a corner the track passes
0.11 m off). On a straight reach every vessel sails the same
distance and the fleet sails at the top speed of its slowest member; on a bend
the outer follower sails farther and sets the pace while the leader eases off;
a follower slower than the leader sets the pace everywhere. No vessel is ever
asked for more than its planned speed: ``d_v,i / Δt_i <= u_v``. In a current ``u_v``
is the ground speed the vessel makes on that stretch at its planned speed through
the water, every time a ground speed (:mod:`usvplan.plan.fleet.ground_speed`).

:func:`timed_tracks` then drops every station a vessel passes at constant
velocity (its position within ``tol_m`` of the straight, constant-speed motion
between the stations kept), so a straight reach is one leg and a speed change is
a waypoint; a kept leg is never faster than the stations it replaces (a chord
is no longer than the path it cuts, in the same time).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.fleet.ground_speed import Flow, holds_water_speed, stretch_ground_speeds
from usvplan.plan.fleet.timing import TimedTrack

TURN_RATE_SHARE = 0.5
"""The share of the top turn rate the schedule plans a turn at (``η``); the
guidance keeps the rest to correct the boat's tracking error."""


def _turns(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Heading change (rad) charged to each of the polyline's legs: half at each end."""
    step = np.diff(xy, axis=0)
    n = step.shape[0]
    out = np.zeros(n)
    if n < 2:
        return out
    moving = np.hypot(step[:, 0], step[:, 1]) > 1e-9
    heading = np.arctan2(step[:, 1], step[:, 0])
    idx = np.flatnonzero(moving)
    if idx.size < 2:
        return out
    change = np.abs(np.angle(np.exp(1j * np.diff(heading[idx]))))
    np.add.at(out, idx[:-1], 0.5 * change)
    np.add.at(out, idx[1:], 0.5 * change)
    return out


def schedule_stations(pos_m: NDArray[np.float64], speeds_mps: Sequence[float],
                      max_turn_rate_rad_s: float, *,
                      flow: Flow | None = None) -> NDArray[np.float64]:  # fmt: skip
    """The time of every station: each stretch as long as its slowest-needed vessel takes.

    Parameters
    ----------
    pos_m : (V, n, 2) float
        Every vessel's position at every station, plane metres.
    speeds_mps : sequence of float
        Each vessel's planned speed, m/s (its top speed times the speed margin).
    max_turn_rate_rad_s : float
        The vessels' top turn rate; turns are planned at
        :data:`TURN_RATE_SHARE` of it.
    flow : Flow, optional
        The current: ``u_v`` is then the ground speed the vessel makes on the
        stretch at its speed through the water
        (:func:`usvplan.plan.fleet.ground_speed.stretch_ground_speeds`).

    Returns
    -------
    (n,) float
        Seconds from the start, ``t[0] = 0``, strictly increasing where any
        vessel moves.

    Examples
    --------
    >>> lead = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]
    >>> slow = [[0.0, 5.0], [10.0, 5.0], [20.0, 5.0]]
    >>> schedule_stations(np.array([lead, slow]), [2.0, 1.0], 1.5).tolist()
    [0.0, 10.0, 20.0]
    """
    pos = np.asarray(pos_m, dtype=np.float64)
    speeds = np.asarray(speeds_mps, dtype=np.float64)
    step = np.diff(pos, axis=1)
    dist = np.hypot(step[..., 0], step[..., 1])  # (V, n - 1)
    need = dist / speeds[:, None]
    if flow is not None:  # ground speeds in the current (still water: the line above)
        need = np.where(dist > 1e-12, dist / stretch_ground_speeds(pos, speeds_mps, flow), 0.0)
    turn = np.stack([_turns(p) for p in pos]) / (TURN_RATE_SHARE * max_turn_rate_rad_s)
    dt = np.max(np.maximum(need, turn), axis=0) if pos.shape[1] > 1 else np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(dt)])


def _within(xy_m: NDArray[np.float64], t_s: NDArray[np.float64], i: int, j: int,
            tol_m: float) -> bool:  # fmt: skip
    """Whether every station strictly between ``i`` and ``j`` is within ``tol_m`` of the leg."""
    if j <= i + 1:
        return True
    k = np.arange(i + 1, j)
    span = t_s[j] - t_s[i]
    f = (t_s[k] - t_s[i]) / span if span > 0 else np.zeros(k.shape[0])
    lerp = xy_m[i] + f[:, None] * (xy_m[j] - xy_m[i])
    return bool(np.hypot(*(xy_m[k] - lerp).T).max() <= tol_m)


def keep_space_time(xy_m: NDArray[np.float64], t_s: NDArray[np.float64], tol_m: float,
                    ok: Callable[[int, int], bool] | None = None) -> NDArray[np.int64]:  # fmt: skip
    """Stations to keep so the constant-velocity legs between them stay within ``tol_m``.

    From each kept station the next is found by doubling the reach while the
    leg holds every station between within ``tol_m`` of where a vessel sailing
    straight at constant speed would be at that station's time, then by
    bisection; every leg kept is checked against all the stations it replaces
    (and, given ``ok``, a leg from station ``i`` to ``j`` only where ``ok(i, j)``).
    """

    def fits(i: int, j: int) -> bool:
        return _within(xy_m, t_s, i, j, tol_m) and (ok is None or ok(i, j))

    n = xy_m.shape[0]
    kept = [0]
    i = 0
    while i < n - 1:
        good, reach = i + 1, 1
        while good + reach < n and fits(i, good + reach):
            good += reach
            reach *= 2
        lo, hi = good, min(good + reach, n)  # good holds; hi - 1 may not
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if fits(i, mid):
                lo = mid
            else:
                hi = mid
        kept.append(lo)
        i = lo
    return np.asarray(kept, dtype=np.int64)


def _water_ok(xy_m: NDArray[np.float64], t_s: NDArray[np.float64], top_mps: float,
              flow: Flow) -> Callable[[int, int], bool]:  # fmt: skip
    """Whether the leg from station ``i`` to ``j`` needs at most ``top_mps`` through the water."""
    return lambda i, j: holds_water_speed(xy_m[[i, j]], t_s[[i, j]], top_mps, flow)


def timed_tracks(
    names: Sequence[str], pos_m: NDArray[np.float64], t_s: NDArray[np.float64],
    speeds_mps: Sequence[float], *, tol_m: float, flow: Flow | None = None,
    water_speeds_mps: Sequence[float] | None = None,
) -> tuple[TimedTrack, ...]:  # fmt: skip
    """Every vessel's timed track from the stations, with the constant-velocity ones dropped.

    ``speeds_mps`` are the vessels' top speeds (kept on each track). With a ``flow``,
    a merged leg is kept only where it needs no more than the vessel's planned speed
    through the water (``water_speeds_mps``, default the top speeds) at every sample:
    legs split where the current changes.
    """
    water = speeds_mps if water_speeds_mps is None else water_speeds_mps
    out = []
    for v, name in enumerate(names):
        ok = None if flow is None else _water_ok(pos_m[v], t_s, float(water[v]), flow)
        kept = keep_space_time(pos_m[v], t_s, tol_m, ok)
        xy, t = pos_m[v][kept], t_s[kept]
        length = np.hypot(*np.diff(xy, axis=0).T)
        duration = np.diff(t)
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.where((length > 1e-12) & (duration > 0), length / duration, 0.0)
        out.append(TimedTrack(name, xy, t, np.concatenate([[0.0], speed]),
                              kept.astype(np.float64), t_s, float(speeds_mps[v])))  # fmt: skip
    return tuple(out)


def stretches_over(t_s: NDArray[np.float64], mask: NDArray[np.bool_]) -> list[list[float]]:
    """The ``[start, end]`` times (s) of every run of stations where ``mask`` holds."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    edges = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [[float(t_s[a]), float(t_s[b])] for a, b in zip(starts, ends, strict=True)]
