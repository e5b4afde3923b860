"""The run-time safety rules: any one broken holds the whole fleet.

Checked in this order, the first broken rule wins (so a silent link, which
makes every other figure of that vessel stale, is named before anything else):

1. ``link``: no HEARTBEAT from a vessel for ``link_timeout_s`` seconds of wall
   time (``--link-timeout``);
2. ``separation``: two vessels closer than the run's minimum separation
   (``summary.json`` ``parameters.resolved.min_separation_m``, the one the plan
   was made and checked to);
3. ``fence``: a vessel outside the inclusion polygons of its own ``.plan``
   geofence, or inside one of its exclusion polygons;
4. ``track``: a vessel farther off its track than the off-track limit. We take
   ``max(grid clearance_m, the plan's min_clearance_m)``: the plan keeps every
   track at least ``min_clearance_m`` from land (and the grid's clearance band,
   when the chart was ingested with one, is water kept free on purpose), so a
   vessel within that distance of its track cannot be on land, while one beyond
   it may be. ``--off-track-m`` overrides it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError
from usvplan.export.missions.fence import signed_distance_m

__all__ = ["FencePolygonXY", "Hold", "RuleLimits", "check_rules", "off_track_limit_m"]

RULES = ("link", "separation", "fence", "track")


@dataclass(frozen=True, slots=True)
class Hold:
    """Why the fleet is held: the broken ``rule``, the ``vessel`` (or pair) and a sentence."""

    rule: str
    vessel: str
    detail: str

    def line(self) -> str:
        """One line for the operator."""
        return f"HOLD ({self.rule}, {self.vessel}): {self.detail}"


@dataclass(frozen=True, slots=True)
class FencePolygonXY:
    """A fence polygon in plane metres (closed implicitly); inclusion or exclusion."""

    vertices_xy_m: NDArray[np.float64]
    inclusion: bool = True


@dataclass(frozen=True, slots=True)
class RuleLimits:
    """The limits of the rules (see the module docstring)."""

    link_timeout_s: float
    min_separation_m: float
    off_track_m: float
    fences: Mapping[str, Sequence[FencePolygonXY]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.link_timeout_s) and self.link_timeout_s > 0):
            raise ParameterError(f"link timeout must be > 0 s, got {self.link_timeout_s}")
        if not (self.min_separation_m >= 0 and self.off_track_m > 0):
            raise ParameterError(
                f"minimum separation ({self.min_separation_m} m) must be >= 0 and the "
                f"off-track limit ({self.off_track_m} m) > 0")


def off_track_limit_m(grid_clearance_m: float, plan_min_clearance_m: float) -> float:
    """The off-track limit: ``max(grid clearance, the plan's min clearance to land)``, m.

    Examples
    --------
    >>> off_track_limit_m(0.0, 13.8)
    13.8
    """
    return float(max(grid_clearance_m, plan_min_clearance_m))


def _inside_fence(polygons: Sequence[FencePolygonXY], xy_m: tuple[float, float]) -> str | None:
    """None when ``xy_m`` is inside the fence, else what it broke."""
    point = np.asarray([xy_m], dtype=np.float64)
    inclusions = [p for p in polygons if p.inclusion]
    margins = [float(signed_distance_m(p.vertices_xy_m, point)[0]) for p in inclusions]
    if inclusions and max(margins) < 0:
        return f"outside its inclusion fence by {-max(margins):.1f} m"
    for p in polygons:
        if not p.inclusion:
            depth = float(signed_distance_m(p.vertices_xy_m, point)[0])
            if depth > 0:
                return f"inside an exclusion fence by {depth:.1f} m"
    return None


def check_rules(
    limits: RuleLimits,
    *,
    heartbeat_age_s: Mapping[str, float],
    positions_xy_m: Mapping[str, tuple[float, float]],
    cross_track_m: Mapping[str, float],
) -> Hold | None:
    """The first broken rule, as a :class:`Hold`, or None when all hold.

    Parameters
    ----------
    limits : RuleLimits
    heartbeat_age_s : mapping of str to float
        Wall seconds since each vessel's last HEARTBEAT.
    positions_xy_m : mapping of str to (float, float)
        Each vessel's latest position, plane metres (vessels without one are skipped).
    cross_track_m : mapping of str to float
        Each vessel's distance from its planned track, metres.
    """
    for name, age in heartbeat_age_s.items():
        if age > limits.link_timeout_s:
            return Hold("link", name, f"no heartbeat for {age:.1f} s "
                        f"(link timeout {limits.link_timeout_s:g} s)")
    for (a, pa), (b, pb) in combinations(positions_xy_m.items(), 2):
        gap = math.hypot(pa[0] - pb[0], pa[1] - pb[1])
        if gap < limits.min_separation_m:
            return Hold("separation", f"{a}+{b}", f"{a} and {b} are {gap:.1f} m apart, closer "
                        f"than the minimum separation {limits.min_separation_m:g} m")
    for name, xy in positions_xy_m.items():
        problem = _inside_fence(limits.fences.get(name, ()), xy)
        if problem is not None:
            return Hold("fence", name, f"{name} is {problem}")
    for name, cross in cross_track_m.items():
        if cross > limits.off_track_m:
            return Hold("track", name, f"{name} is {cross:.1f} m off its track (limit "
                        f"{limits.off_track_m:.1f} m)")
    return None
