"""The plan's clock at sea: where each vessel should be, how late it is, how far from its slot.

Pure functions over the mission a vessel holds (the straight legs the autopilot
drives, :func:`usvplan.export.missions.items.mission_legs`, in the plan's plane frame:
metres, x east, y north):

- a vessel's **planned position** at plan time ``t``: it holds ``hold_s`` at a
  waypoint, then drives the next leg at the leg's speed, so the planned
  progress ``s_plan(t)`` (metres along its track) is piecewise linear;
- its **actual progress** ``s``: the projection of its position on the leg it
  is driving (the one ending at the mission item it is heading for, from
  MISSION_CURRENT), so a track that passes near itself is never confused;
- its **lag** ``lag_s = t - t_plan(s)``, where ``t_plan(s)`` is the plan time at
  which the planned progress equals the actual one. Positive means *behind*
  the schedule, negative *ahead*. At a waypoint where the plan holds, every
  time of the hold has the same progress; ``t_plan`` is then ``t`` clamped into
  the hold, so a vessel waiting there on time has no lag;
- the **slot error** of a follower (paper eq. 19, heading-relative as
  :func:`usvplan.plan.formation.slot_offsets`): its distance from the point
  ``P_1 - l_d (cos(φ_d + θ), sin(φ_d + θ))`` next to the leader's *actual*
  position ``P_1``, with θ the plan's formation heading at the leader's own plan
  time ``t_plan(s_leader)`` (so a fleet eased as a whole keeps its shape measured
  where it is, not where the clock says it should be). The fleet's formation
  error is the largest over the followers, as the plan's and the simulator's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.formation import slot_offsets
from usvplan.types import Formation

__all__ = [
    "FormationRef",
    "PlannedTrack",
    "Progress",
    "formation_error_m",
    "slot_errors_m",
]

_EPS_M = 1e-6


@dataclass(frozen=True, slots=True)
class PlannedTrack:
    """One vessel's mission as a timed track in the plane frame.

    Attributes
    ----------
    name, role : str
        Vessel name and ``leader`` / ``follower``.
    points_xy_m : (n, 2) float
        The mission's NAV_WAYPOINTs from the start, plane metres.
    nav_seq : (n,) int
        Their mission item numbers (seq; 0 is home, not among them).
    arrive_t_s, depart_t_s : (n,) float
        Plan time of arrival at each point and of leaving it (arrival + hold), s.
    arclength_m : (n,) float
        Distance along the track to each point, metres.
    leg_speed_mps : (n - 1,) float
        Ground speed of the leg from point k to k + 1, m/s.
    top_speed_mps : float
        The vessel's top speed (no command ever exceeds it), m/s.
    """

    name: str
    role: str
    points_xy_m: NDArray[np.float64]
    nav_seq: NDArray[np.int64]
    arrive_t_s: NDArray[np.float64]
    depart_t_s: NDArray[np.float64]
    arclength_m: NDArray[np.float64]
    leg_speed_mps: NDArray[np.float64]
    top_speed_mps: float

    @classmethod
    def from_legs(
        cls,
        name: str,
        role: str,
        *,
        points_xy_m: Sequence[Sequence[float]] | NDArray[np.float64],
        nav_seq: Sequence[int],
        leg_speed_mps: Sequence[float],
        hold_s: Sequence[float],
        top_speed_mps: float,
    ) -> PlannedTrack:
        """Time a track from its points, leg speeds and the hold at each point.

        ``hold_s[k]`` is the time held at point k before leg k (one per leg).

        Raises
        ------
        ValueError
            When the sizes disagree, a speed is not positive or a hold negative.
        """
        pts = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
        speeds = np.asarray(leg_speed_mps, dtype=np.float64)
        holds = np.asarray(hold_s, dtype=np.float64)
        n = len(pts)
        if n < 1 or len(speeds) != n - 1 or len(holds) != n - 1 or len(nav_seq) != n:
            raise ValueError(f"vessel {name!r}: {n} points need {n - 1} leg speeds and holds")
        if np.any(speeds <= 0) or np.any(holds < 0) or not np.all(np.isfinite(pts)):
            raise ValueError(f"vessel {name!r}: leg speeds must be > 0 and holds >= 0")
        lengths = np.hypot(*np.diff(pts, axis=0).T) if n > 1 else np.zeros(0)
        arc = np.concatenate([[0.0], np.cumsum(lengths)])
        arrive = np.zeros(n)
        depart = np.zeros(n)
        for k in range(n - 1):
            depart[k] = arrive[k] + holds[k]
            arrive[k + 1] = depart[k] + lengths[k] / speeds[k]
        depart[n - 1] = arrive[n - 1]
        return cls(name, role, pts, np.asarray(nav_seq, dtype=np.int64), arrive, depart, arc,
                   speeds, float(top_speed_mps))

    @property
    def end_t_s(self) -> float:
        """Plan time of arrival at the last point, s."""
        return float(self.arrive_t_s[-1])

    def progress_at(self, t_s: float) -> float:
        """Planned progress along the track at plan time ``t_s``, metres."""
        k = int(np.searchsorted(self.depart_t_s, t_s, side="right")) - 1
        if k < 0:
            return 0.0
        if k >= len(self.leg_speed_mps):
            return float(self.arclength_m[-1])
        moved = min((t_s - self.depart_t_s[k]) * self.leg_speed_mps[k],
                    self.arclength_m[k + 1] - self.arclength_m[k])
        return float(self.arclength_m[k] + moved)

    def position_at(self, t_s: float) -> tuple[float, float]:
        """Planned position at plan time ``t_s``, plane metres."""
        return self.position_of(self.progress_at(t_s))

    def position_of(self, s_m: float) -> tuple[float, float]:
        """The point ``s_m`` metres along the track (clamped to its ends)."""
        s = min(max(s_m, 0.0), float(self.arclength_m[-1]))
        k = int(np.searchsorted(self.arclength_m, s, side="right")) - 1
        k = min(k, len(self.points_xy_m) - 2)
        if k < 0:
            return float(self.points_xy_m[0, 0]), float(self.points_xy_m[0, 1])
        span = self.arclength_m[k + 1] - self.arclength_m[k]
        u = 0.0 if span <= 0 else (s - self.arclength_m[k]) / span
        p = self.points_xy_m[k] + u * (self.points_xy_m[k + 1] - self.points_xy_m[k])
        return float(p[0]), float(p[1])

    def time_of(self, s_m: float, t_s: float) -> float:
        """Plan time at which the planned progress is ``s_m``; ``t_s`` clamped into a hold.

        Where the plan holds at a point (or before the start and after the end)
        every time in the hold has that progress; the one nearest ``t_s`` is taken.
        """
        arc = self.arclength_m
        s = min(max(s_m, 0.0), float(arc[-1]))
        at = np.flatnonzero(np.abs(arc - s) <= _EPS_M)
        if at.size:
            k = int(at[0])
            hi = math.inf if k == len(arc) - 1 else float(self.depart_t_s[k])
            lo = -math.inf if k == 0 else float(self.arrive_t_s[k])
            return min(max(t_s, lo), hi)
        k = int(np.searchsorted(arc, s, side="right")) - 1
        return float(self.depart_t_s[k] + (s - arc[k]) / self.leg_speed_mps[k])

    def leg_index(self, current_seq: int | None) -> int:
        """Index k of the point the vessel heads for (1..n-1) from MISSION_CURRENT's seq.

        A DO item's seq maps to the NAV_WAYPOINT after it; None (not known yet)
        and the start map to the first leg; past the end to the last point.
        """
        n = len(self.nav_seq)
        if n < 2 or current_seq is None:
            return min(1, n - 1)
        k = int(np.searchsorted(self.nav_seq, current_seq, side="left"))
        return min(max(k, 1), n - 1)

    def locate(self, xy_m: Sequence[float], current_seq: int | None, *,
               reached_seq: int | None = None) -> Progress:
        """Actual progress and cross-track distance of a vessel at ``xy_m``.

        Parameters
        ----------
        xy_m : (2,) float
            The vessel's position, plane metres.
        current_seq : int or None
            MISSION_CURRENT's seq (the item it is heading for).
        reached_seq : int or None
            The last MISSION_ITEM_REACHED seq: a vessel that reached the point it
            heads for (holding there, or done) has that point's progress.

        Returns
        -------
        Progress
        """
        k = self.leg_index(current_seq)
        p = np.asarray(xy_m, dtype=np.float64)
        if len(self.points_xy_m) == 1:
            d = float(np.hypot(*(p - self.points_xy_m[0])))
            return Progress(0.0, d, 0)
        cross = math.inf
        s_best = float(self.arclength_m[k - 1])
        for j in (k, k - 1) if k >= 2 else (k,):
            a, b = self.points_xy_m[j - 1], self.points_xy_m[j]
            ab = b - a
            span = float(ab @ ab)
            u = 0.0 if span <= 0 else float(np.clip((p - a) @ ab / span, 0.0, 1.0))
            d = float(np.hypot(*(p - (a + u * ab))))
            if j == k:
                s_best = float(self.arclength_m[j - 1] + u * math.sqrt(span))
            cross = min(cross, d)
        if reached_seq is not None and reached_seq >= int(self.nav_seq[k]):
            s_best = float(self.arclength_m[k])
        return Progress(s_best, cross, k)

    def planned_speed_mps(self, leg_to: int) -> float:
        """Speed of the leg ending at point ``leg_to`` (1..n-1), m/s."""
        if len(self.leg_speed_mps) == 0:
            return 0.0
        return float(self.leg_speed_mps[min(max(leg_to, 1), len(self.leg_speed_mps)) - 1])


@dataclass(frozen=True, slots=True)
class Progress:
    """Where a vessel is on its track: ``s_m`` along it, ``cross_m`` off it, heading for ``leg``."""

    s_m: float
    cross_m: float
    leg: int


@dataclass(frozen=True, slots=True)
class FormationRef:
    """The plan's formation: shape, spacing and heading over the leader's plan time.

    Attributes
    ----------
    formation : Formation
        Followers' φ_d and l_d (eq. 19), in the order of ``follower_names``.
    follower_names : tuple of str
    spacing_m : float
        The length of l_d = 1, metres.
    heading_t_s, heading_rad : (m,) float
        The formation heading θ (eq. 18) from each leader tick time on, radians
        counter-clockwise from east (held until the next tick).
    """

    formation: Formation
    follower_names: tuple[str, ...]
    spacing_m: float
    heading_t_s: NDArray[np.float64]
    heading_rad: NDArray[np.float64]

    def heading_at(self, t_s: float) -> float:
        """θ at the leader's plan time ``t_s`` (0 when the plan recorded none)."""
        if len(self.heading_rad) == 0:
            return 0.0
        k = int(np.searchsorted(self.heading_t_s, t_s, side="right")) - 1
        return float(self.heading_rad[min(max(k, 0), len(self.heading_rad) - 1)])

    def slots_xy_m(self, leader_xy_m: Sequence[float], leader_t_s: float) -> NDArray[np.float64]:
        """Every follower's slot next to the leader at ``leader_xy_m`` (F, 2), plane metres."""
        offsets = slot_offsets(self.formation, self.heading_at(leader_t_s)) * self.spacing_m
        return np.asarray(leader_xy_m, dtype=np.float64)[None, :] + offsets


def slot_errors_m(ref: FormationRef, leader_xy_m: Sequence[float], leader_t_s: float,
                  followers_xy_m: Sequence[Sequence[float]]) -> NDArray[np.float64]:
    """Each follower's distance from its eq. 19 slot next to the leader (F,), metres."""
    slots = ref.slots_xy_m(leader_xy_m, leader_t_s)
    d = np.asarray(followers_xy_m, dtype=np.float64).reshape(-1, 2) - slots
    return np.asarray(np.hypot(d[:, 0], d[:, 1]), dtype=np.float64)


def formation_error_m(errors_m: Sequence[float]) -> float:
    """The fleet's formation error: the largest slot error (0 for a lone vessel)."""
    return float(max(errors_m, default=0.0))


def scheduled_formation_errors_m(tracks: Sequence[PlannedTrack], ref: FormationRef,
                                 times_s: Sequence[float] | NDArray[np.float64]
                                 ) -> NDArray[np.float64]:
    """The formation error of the missions themselves, sailed exactly on the clock.

    Every vessel at its planned position at each time (leader ``tracks[0]``), the
    followers measured as :func:`slot_errors_m` does at sea: the baseline a voyage's
    formation error is compared with.
    """
    by_name = {t.name: t for t in tracks}
    lead = tracks[0]
    out = np.zeros(len(times_s))
    for k, t in enumerate(times_s):
        followers = [by_name[n].position_at(t) for n in ref.follower_names]
        out[k] = formation_error_m(list(slot_errors_m(ref, lead.position_at(t), t, followers)))
    return out
