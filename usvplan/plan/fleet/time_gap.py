"""Followers a time gap behind, waiting or slowing on their own tracks (issue 20, item 1).

Where a rigid slot on the common station clock cannot hold (a passage
narrower than the file, a hairpin where single file on the leader's track
would back into the leader), each follower keeps its *path* (its slot where
the water has room, the leader's track where it has not) but sails it on its
own clock, a time gap behind its place in the formation:

- the vessels are timed one after another, leader first on the common
  schedule (:func:`usvplan.plan.fleet.schedule.schedule_stations`), then the
  followers in file order, each against the whole timed voyage of every
  vessel before it (vessels behind give way);
- leg by leg a follower sets off as soon as the leg keeps the planned
  separation from every vessel ahead at every moment (:func:`clear_while`,
  exact: both move linearly between breakpoints) and the leg's end stays clear
  of them for the rest of the voyage (:func:`free_after_s`, exact on every
  leg of theirs; a vessel at rest at its end keeps the water round it for
  ever), so it can always wait where it arrives: no deadlock. Else it sails
  the leg slower, or sets off later, and at last waits until the whole leg
  is clear for good (:func:`leg_free_s`): so it waits on its track before a
  neck or a hairpin until the vessels ahead have cleared it (:func:`retime`);
- it arrives nowhere earlier than its place in the formation (the common
  schedule) nor than its own top speed and turn rate allow;
- where a follower has fallen behind its place for good and sails freely
  again, the leader eases off: it waits, at the first station clear of the
  follower's way (:func:`_wait_for`), for as long as the follower lags, so
  the fleet re-forms after the narrows instead of sailing on strung out; a
  wait that does not bring the fleet together is undone (:func:`time_gap_motion`).

Positions between stations are linear in time, so :func:`common_ticks` puts
every vessel on one clock (the union of their station times) for the exact
safety gate and the exported tracks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import PlanningError
from usvplan.plan.fleet.ground_speed import Flow
from usvplan.plan.fleet.schedule import schedule_stations

_F = NDArray[np.float64]
LAG_TOL_S = 0.5
"""A follower this many seconds or less behind its place is on time."""
MAX_WAITS = 24
"""The leader waits for a lagging follower at most this many times."""
LEG_SAMPLES = 4
"""Each leg of a follower is checked against the vessels ahead at this many points and its ends."""
TRIES = 8
"""Slower legs and later departures a follower tries on a leg (a quarter of the leg's time
apart) before it waits for the whole leg to clear for good."""
SLACK_SHARE = 0.1
"""On the move a follower may come this share of the separation margin inside the planned
separation (the synchronous stations keep it exactly; a time gap shifts them a hair)."""
_CHUNK = 64


@dataclass(frozen=True, slots=True)
class Voyage:
    """One vessel's stations and its arrival and departure time at each (seconds)."""

    xy_m: _F
    arrive_s: _F
    depart_s: _F

    def legs(self) -> tuple[_F, _F, _F, _F, _F]:
        """Every piece of its motion: from, to (plane metres), its start and end time, and rest.

        Returns ``(a, b, t0, t1, rest)``: the legs ``a -> b`` sailed linearly
        from ``t0`` to ``t1`` (a wait is a leg of no length); ``rest`` is the
        station it rests at after the voyage.
        """
        a = np.concatenate([self.xy_m[:-1], self.xy_m])
        b = np.concatenate([self.xy_m[1:], self.xy_m])
        t0 = np.concatenate([self.depart_s[:-1], self.arrive_s])
        t1 = np.concatenate([self.arrive_s[1:], self.depart_s])
        return a, b, t0, t1, self.xy_m[-1]

    def times_points(self) -> tuple[_F, _F]:
        """Its motion as (times, points), strictly increasing in time (waits as two points)."""
        t = np.stack([self.arrive_s, self.depart_s], axis=1).ravel()
        xy = np.repeat(self.xy_m, 2, axis=0)
        keep = np.concatenate([[True], np.diff(t) > 1e-9])
        keep[-1] = True
        t, xy = t[keep], xy[keep]
        if t.shape[0] > 1 and t[-1] - t[-2] <= 1e-9:  # the end kept over a tie
            t, xy = np.delete(t, -2), np.delete(xy, -2, axis=0)
        return t, xy


def free_after_s(points_m: _F, ahead: list[Voyage], need_m: float) -> _F:
    """The last time any voyage in ``ahead`` is within ``need_m`` of each point (exact).

    ``-inf`` where none ever is, ``inf`` where one rests within reach at its end.
    On a leg ``a + u (b - a)`` the distance is below ``need_m`` for ``u`` in an
    interval; its upper end, in time, is the leg's last moment in reach.
    """
    out = np.full(points_m.shape[0], -np.inf)
    for v in ahead:
        a_all, b_all, t0_all, t1_all, rest = v.legs()
        lo_xy = np.minimum(a_all, b_all) - need_m
        hi_xy = np.maximum(a_all, b_all) + need_m
        for lo in range(0, points_m.shape[0], _CHUNK):
            chunk = points_m[lo : lo + _CHUNK]
            # only the legs whose box (grown by the reach) meets the chunk's
            meets = np.all((lo_xy <= chunk.max(axis=0)) & (hi_xy >= chunk.min(axis=0)), axis=1)
            if not meets.any():
                continue
            a, t0, t1 = a_all[meets], t0_all[meets], t1_all[meets]
            d = b_all[meets] - a
            dd = np.einsum("ij,ij->i", d, d)
            w = a[None, :, :] - chunk[:, None, :]  # (p, k, 2)
            wd = np.einsum("pkj,kj->pk", w, d)
            ww = np.einsum("pkj,pkj->pk", w, w) - need_m * need_m
            with np.errstate(divide="ignore", invalid="ignore"):
                disc = wd * wd - dd * ww
                u_hi = np.where(dd > 0, (-wd + np.sqrt(np.maximum(disc, 0.0))) / dd, 1.0)
                u_lo = np.where(dd > 0, (-wd - np.sqrt(np.maximum(disc, 0.0))) / dd, 0.0)
            inside = np.where(dd > 0, (disc > 0) & (u_hi > 0) & (u_lo < 1), ww < 0)
            when = t0 + np.clip(u_hi, 0.0, 1.0) * (t1 - t0)
            late = np.where(inside, when, -np.inf).max(axis=1)
            out[lo : lo + _CHUNK] = np.maximum(out[lo : lo + _CHUNK], late)
        out[np.hypot(*(points_m - rest).T) < need_m] = np.inf
    return out


def clear_while(a: _F, b: _F, go: float, arrive: float,
                ahead: list[tuple[_F, _F]], need_m: float) -> bool:  # fmt: skip
    """Whether sailing ``a -> b`` linearly from ``go`` to ``arrive`` keeps ``need_m`` from all.

    ``ahead`` holds the other vessels' motions as (times, points)
    (:meth:`Voyage.times_points`); between their breakpoints both move
    linearly, so the closest approach is found in closed form.
    """
    for tv, xy in ahead:
        lo = int(np.searchsorted(tv, go, side="right"))
        hi = int(np.searchsorted(tv, arrive, side="left"))
        t = np.concatenate([[go], tv[lo:hi], [arrive]])
        f = (t - go) / (arrive - go) if arrive > go else np.zeros(t.shape[0])
        me = a + f[:, None] * (b - a)
        # the others' positions: their breakpoints inside, interpolated at the ends
        k0, k1 = max(lo - 1, 0), min(hi + 1, tv.shape[0])
        tw, xw = tv[k0:k1], xy[k0:k1]
        them = np.stack([np.interp(t, tw, xw[:, 0]), np.interp(t, tw, xw[:, 1])], axis=1)
        d0 = (me - them)[:-1]
        w = (me - them)[1:] - d0
        ww = np.einsum("ij,ij->i", w, w)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0)
        e = d0 + np.clip(tau, 0.0, 1.0)[:, None] * w
        if t.shape[0] < 2 or np.hypot(*e.T).min() < need_m - 1e-9:
            return False
        if np.hypot(*(me[-1] - them[-1])) < need_m - 1e-9:
            return False
    return True


def leg_free_s(xy_m: _F, ahead: list[Voyage], need_m: float) -> _F:
    """(n - 1,) from when each leg of ``xy_m`` stays clear of the voyages ``ahead``."""
    u = np.linspace(0.0, 1.0, LEG_SAMPLES + 1)
    a, b = xy_m[:-1], xy_m[1:]
    pts = a[:, None, :] + u[None, :, None] * (b - a)[:, None, :]  # (n - 1, k, 2)
    free = free_after_s(pts.reshape(-1, 2), ahead, need_m)
    return np.asarray(free.reshape(pts.shape[:2]).max(axis=1), dtype=np.float64)


def retime(xy_m: _F, earliest_s: _F, leg_s: _F, ahead: list[Voyage], need_m: float,
           slack_m: float = 0.0) -> Voyage:  # fmt: skip
    """A follower's arrival and departure at its stations (see the module docstring).

    Leg by leg it sets off as soon as the leg keeps the planned separation
    from every vessel ahead at every moment (:func:`clear_while`) and it may
    rest at the leg's end for good (:func:`free_after_s`): at once at its top
    speed, else sailing the leg slower or setting off later, by up to
    :data:`TRIES` quarter-legs; else it waits until the whole leg is clear for
    good (:func:`leg_free_s`), which always holds.

    Parameters
    ----------
    xy_m : (n, 2) float
        Its stations, plane metres.
    earliest_s : (n,) float
        Its place in the formation's schedule: it arrives no earlier.
    leg_s : (n - 1,) float
        The least time of each leg at its top speed and turn rate.
    ahead : list of Voyage
        The vessels timed before it.
    need_m : float
        The planned separation, metres.
    slack_m : float
        How far inside ``need_m`` it may come on the move (never at rest).

    Raises
    ------
    PlanningError
        A station never comes clear (a vessel ahead rests within reach of it).
    """
    n = xy_m.shape[0]
    rest = free_after_s(xy_m, ahead, need_m)
    whole = leg_free_s(xy_m, ahead, need_m)
    motions = [v.times_points() for v in ahead]
    arrive = np.zeros(n)
    depart = np.zeros(n)
    for i in range(n - 1):
        soonest = max(float(earliest_s[i + 1]), float(rest[i + 1]))
        step = max(0.25 * float(leg_s[i]), 0.5)
        for k in range(2 * TRIES - 1):
            # slow down on the leg by k steps, else wait k steps before it
            late = (k + 1) // 2 * step
            go = float(arrive[i]) + (late if k % 2 == 0 else 0.0)
            end = max(go + float(leg_s[i]), soonest) + (late if k % 2 else 0.0)
            if math.isfinite(end) and clear_while(xy_m[i], xy_m[i + 1], go, end, motions,
                                                  need_m - slack_m) and (
                    i or _start_clear(xy_m[0], go, motions, need_m - slack_m)):  # fmt: skip
                break
        else:
            go = max(float(arrive[i]), float(whole[i]))
            end = max(go + float(leg_s[i]), soonest)
            if i == 0 and not _start_clear(xy_m[0], go, motions, need_m - slack_m):
                raise PlanningError("a vessel ahead passes a follower's start before it leaves")
        if not math.isfinite(end):
            raise PlanningError("a vessel ahead rests for good on the follower's way")
        depart[i], arrive[i + 1] = go, end
    depart[-1] = arrive[-1]
    return Voyage(xy_m, arrive, depart)


def _start_clear(xy: _F, until_s: float, motions: list[tuple[_F, _F]], need_m: float) -> bool:
    """Whether a follower waiting at its start until ``until_s`` keeps ``need_m`` from all.

    Elsewhere a follower rests only where the vessels ahead are clear for good;
    its start it did not choose.
    """
    return until_s <= 0.0 or clear_while(xy, xy, 0.0, until_s, motions, need_m)


def _leader(xy_m: _F, t_s: _F, waits_s: _F) -> Voyage:
    """The leader on the common schedule, waiting ``waits_s[i]`` at station ``i``."""
    shift = np.cumsum(waits_s)
    return Voyage(xy_m, t_s + shift - waits_s, t_s + shift)


def time_gap_motion(pos_m: _F, t_s: _F, speeds_mps: list[float], max_turn_rate_rad_s: float,
                    need_m: float, order: list[int], room_m: float,
                    slack_m: float = 0.0, flow: Flow | None = None) -> list[Voyage]:  # fmt: skip
    """Every vessel's voyage (leader first) with the followers a time gap behind.

    Parameters
    ----------
    pos_m : (V, n, 2) float
        Every vessel's station positions (its path), leader first.
    t_s : (n,) float
        The common schedule of the stations (the formation's places).
    speeds_mps : list of float
        Planned speeds through the water, leader first.
    max_turn_rate_rad_s : float
        The vessels' top turn rate.
    need_m : float
        The planned separation, metres.
    order : list of int
        The followers (0-based) in file order, nearest the leader first.
    room_m : float
        How far the leader keeps from a lagging follower's way when it waits for it.
    slack_m : float
        How far inside ``need_m`` a follower may come on the move (:func:`retime`).
    flow : Flow, optional
        The current: each leg's least time is at the vessel's ground speed in it.

    Raises
    ------
    PlanningError
        A follower can never pass (a vessel ahead rests on its way).
    """
    nv, n = pos_m.shape[:2]
    legs = [np.diff(schedule_stations(pos_m[v][None], [speeds_mps[v]], max_turn_rate_rad_s,
                                      flow=flow))
            for v in range(nv)]  # fmt: skip
    waits = np.zeros(n)
    best: tuple[float, _F] | None = None
    for _ in range(MAX_WAITS + 1):
        lead = _leader(pos_m[0], t_s, waits)
        voyages = dict(enumerate(_followers(pos_m, lead, legs, order, need_m, slack_m)))
        at = _wait_for(voyages, lead, order, room_m)
        if at is None:
            return [voyages[v] for v in range(nv)]
        late = sum(float(voyages[f + 1].arrive_s[-1] - lead.arrive_s[-1]) for f in order)
        if best is not None and late >= best[0] - LAG_TOL_S:
            waits = best[1]  # the last wait did not bring the fleet together: undo it
            break
        best = (late, waits.copy())
        i, lag = at
        waits[i] += lag
    if best is not None and not np.array_equal(waits, best[1]):
        waits = best[1]
    lead = _leader(pos_m[0], t_s, waits)
    return _followers(pos_m, lead, legs, order, need_m, slack_m)


def _followers(pos_m: _F, lead: Voyage, legs: list[_F], order: list[int],
               need_m: float, slack_m: float) -> list[Voyage]:  # fmt: skip
    """Every vessel's voyage, leader first, the followers timed in file order."""
    voyages: dict[int, Voyage] = {0: lead}
    ahead = [lead]
    for f in order:
        got = retime(pos_m[f + 1], lead.arrive_s, legs[f + 1], ahead, need_m, slack_m)
        voyages[f + 1] = got
        ahead.append(got)
    return [voyages[v] for v in range(pos_m.shape[0])]


def _wait_for(voyages: dict[int, Voyage], lead: Voyage, order: list[int], room_m: float
              ) -> tuple[int, float] | None:  # fmt: skip
    """Where the leader waits, and how long, for the first follower still behind at the end.

    The follower's lag settles where it sails freely again (the first station
    from which it never grows). The leader waits at the first station from
    there that is ``room_m`` or more from the follower's path between (a
    leader waiting in the bend the follower is still to round would hold it
    up again).
    """
    best: tuple[int, int, float] | None = None
    n = lead.xy_m.shape[0]
    s_m = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(lead.xy_m, axis=0).T))])
    for f in order:
        got = voyages[f + 1]
        lag = got.arrive_s - lead.depart_s  # behind the formation moving on (after a wait)
        if lag[-1] <= LAG_TOL_S:
            continue
        on_time = np.flatnonzero(lag <= LAG_TOL_S)
        first = int(on_time[-1]) + 1 if on_time.size else 0  # the last run behind its place
        tail = np.maximum.accumulate(lag[first:][::-1])[::-1]
        settled = first + int(np.flatnonzero(lag[first:] >= tail - LAG_TOL_S)[0])
        i = settled
        while i < n - 1:
            # the follower's way from where it sails freely to its place ``room_m`` behind
            upto = int(np.searchsorted(s_m, s_m[i] - room_m, side="right"))
            way = got.xy_m[settled:upto]
            if way.shape[0] and np.hypot(*(way - lead.xy_m[i]).T).min() >= room_m:
                break
            i += 1
        if best is None or i < best[1]:
            best = (f, i, float(lag[i]))
    if best is None or best[2] <= LAG_TOL_S:
        return None
    return best[1], best[2]


def common_ticks(voyages: list[Voyage]) -> tuple[_F, _F]:
    """Every vessel's position (V, k, 2) at the union of their times (k,)."""
    parts = [v.times_points() for v in voyages]
    t = np.unique(np.concatenate([p[0] for p in parts]))
    t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    pos = np.stack([np.stack([np.interp(t, tv, xy[:, 0]), np.interp(t, tv, xy[:, 1])], axis=1)
                    for tv, xy in parts])  # fmt: skip
    return pos, t


def lag_stretches(voyage: Voyage, lead: Voyage) -> NDArray[np.bool_]:
    """(n,) where a follower is more than :data:`LAG_TOL_S` behind its place."""
    return np.asarray(voyage.arrive_s - lead.arrive_s > LAG_TOL_S, dtype=bool)
