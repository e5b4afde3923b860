"""A gate on GPS fixes: a lone sample that jumps too far is ignored, a lasting jump is kept.

A boat cannot move farther between two GLOBAL_POSITION_INT samples than its top
speed times the time between them (on its own ``time_boot_ms`` clock, so a
time-scaled simulator is gated alike) plus ``margin_m`` (GPS noise, a current).
A sample beyond that is a *jump* (multipath, a receiver glitch): the vessel's
last good position stands in for it, and the jump is reported. When
``persist`` jumped samples in a row agree with one another (within the same
bound), the receiver is telling the truth, or at least insisting: the new
position is taken, and the safety rules judge it (a boat really off its track
or out of its fence is held). A clock that goes back more than ``REBOOT_MS``
(a reboot) restarts the gate at the new sample; a sample a little older than
the last good one (a packet reordered) is gated as if no time had passed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from usvplan.sail.link import REBOOT_MS, VesselState

__all__ = ["REBOOT_MS", "FixGate", "GateNote"]


Plane = Callable[[float, float], tuple[float, float]]


@dataclass(frozen=True, slots=True)
class GateNote:
    """What the gate did with one sample: ``ignored`` a jump, or ``accepted`` a lasting one."""

    vessel: str
    action: str
    jump_m: float
    limit_m: float
    samples: int

    def line(self) -> str:
        """One line for the operator and the log."""
        if self.action == "ignored":
            return (f"{self.vessel}: GPS jump of {self.jump_m:.0f} m ignored (at most "
                    f"{self.limit_m:.0f} m possible since its last good fix)")
        return (f"{self.vessel}: GPS position {self.jump_m:.0f} m from its last good fix for "
                f"{self.samples} samples in a row: taken as the vessel's position")


@dataclass(slots=True)
class _Track:
    good_xy: tuple[float, float]
    good_ms: int
    jumped: list[tuple[tuple[float, float], int]]
    seen_s: float | None
    shown: VesselState


class FixGate:
    """Gate each vessel's positions (see the module docstring)."""

    def __init__(self, plane: Plane, top_speed_mps: dict[str, float], *,
                 margin_m: float = 15.0, persist: int = 3) -> None:
        self._plane = plane
        self._top = top_speed_mps
        self.margin_m = margin_m
        self.persist = persist
        self._tracks: dict[str, _Track] = {}

    def _limit_m(self, name: str, dt_ms: int) -> float:
        return self._top[name] * max(dt_ms, 0) / 1000.0 + self.margin_m

    def gate(self, name: str, state: VesselState) -> tuple[VesselState, GateNote | None]:
        """``state`` with a jumped position replaced by the last good one, and what was done."""
        if state.lat_deg is None or state.lon_deg is None or state.time_boot_ms is None:
            return state, None
        track = self._tracks.get(name)
        if track is not None and state.position_s == track.seen_s:
            return replace(state, lat_deg=track.shown.lat_deg, lon_deg=track.shown.lon_deg), None
        xy = self._plane(state.lat_deg, state.lon_deg)
        ms = state.time_boot_ms
        if track is None or ms < track.good_ms - REBOOT_MS:
            self._tracks[name] = _Track(xy, ms, [], state.position_s, state)
            return state, None
        jump = math.dist(xy, track.good_xy)
        limit = self._limit_m(name, ms - track.good_ms)
        track.seen_s = state.position_s
        if jump <= limit:
            track.good_xy, track.good_ms, track.jumped, track.shown = xy, ms, [], state
            return state, None
        if track.jumped:
            last_xy, last_ms = track.jumped[-1]
            if math.dist(xy, last_xy) > self._limit_m(name, ms - last_ms):
                track.jumped = []  # jumping about: the count starts again
        track.jumped.append((xy, ms))
        if len(track.jumped) >= self.persist:
            note = GateNote(name, "accepted", jump, limit, len(track.jumped))
            track.good_xy, track.good_ms, track.jumped, track.shown = xy, ms, [], state
            return state, note
        note = GateNote(name, "ignored", jump, limit, len(track.jumped))
        return replace(state, lat_deg=track.shown.lat_deg, lon_deg=track.shown.lon_deg), note
