"""The one interface between the fleet pipeline and its follower strategies.

After the colony has found the leader's cell path, a follower strategy turns
it into every vessel's timed track (:class:`FleetMotion`). Two strategies sit
behind :class:`FollowerStage`, chosen by ``FleetParams.followers``:

- ``paper``: the paper's grid followers tick by tick, each track pruned and
  arc-smoothed on its own, on the tick clock (:mod:`usvplan.plan.fleet.grid_fleet`);
- ``track``: followers as heading-relative offsets of the leader's smoothed
  track, falling in on its wake through narrows, on a schedule at top speed
  (:mod:`usvplan.plan.fleet.track_followers`, :mod:`usvplan.plan.fleet.schedule`);
  where rigid slots on that one clock cannot hold, each follower a time gap
  behind on its own (:mod:`usvplan.plan.fleet.time_gap`).

:mod:`usvplan.plan.fleet.orchestrate` runs the colony before and the checks after either.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.fleet.setup import FleetSetup
from usvplan.plan.fleet.timing import TimedTrack
from usvplan.plan.params import FleetParams
from usvplan.stages import StageClock
from usvplan.types import Formation, Grid


@dataclass(frozen=True, slots=True)
class FleetContext:
    """What a follower strategy is given: the chart, the fleet and the leader's cell path.

    Attributes
    ----------
    grid, formation, fleet, setup
        The chart grid, the fleet shape, its settings and their resolved values.
    labels : (rows, cols) int
        Water-region labels (:func:`usvplan.plan.fleet.setup.water_regions`).
    leader_rc : (n, 2) int
        The colony's best leader path, one cell per move.
    clock : StageClock
        Stage wall times; strategies time ``followers``, ``smoothing`` and
        ``schedule``.
    """

    grid: Grid
    formation: Formation
    fleet: FleetParams
    setup: FleetSetup
    labels: NDArray[np.int32]
    leader_rc: NDArray[np.int64]
    clock: StageClock

    @property
    def names(self) -> list[str]:
        """Vessel names, leader first."""
        return [self.formation.leader_name, *(s.name for s in self.formation.followers)]

    @property
    def speeds_mps(self) -> list[float]:
        """Top speeds, leader first."""
        f = self.formation
        return [f.leader_max_speed_mps, *(s.max_speed_mps for s in f.followers)]


@dataclass(frozen=True, slots=True)
class FleetMotion:
    """Every vessel's timed track and the per-tick record the plan keeps.

    Attributes
    ----------
    timed : tuple of TimedTrack
        One per vessel, leader first, on one clock (seconds, plane metres).
    cells_rc : (n, V, 2) int
        Each vessel's cell at every tick.
    tick_times_s : (n,) float
        Time of every tick.
    headings_rad : (n,) float
        The formation heading θ (eq. 18) at every tick.
    formation_error_m : (n, F) float
        Each follower's distance from its ideal eq. 19 point at every tick.
    turns, turns_raw : tuple of int
        Turning points of each vessel's track, and of its raw path.
    length_raw_m : tuple of float
        Length of each vessel's raw path, metres.
    resolved : dict
        Strategy-specific figures for ``parameters["resolved"]``.
    """

    timed: tuple[TimedTrack, ...]
    cells_rc: NDArray[np.int64]
    tick_times_s: NDArray[np.float64]
    headings_rad: NDArray[np.float64]
    formation_error_m: NDArray[np.float64]
    turns: tuple[int, ...]
    turns_raw: tuple[int, ...]
    length_raw_m: tuple[float, ...]
    resolved: dict[str, object] = field(default_factory=dict)


class FollowerStage(Protocol):
    """A follower strategy: the leader's cell path in, every vessel's timed track out."""

    def __call__(self, ctx: FleetContext) -> FleetMotion:
        """Plan the followers and the clock for ``ctx``.

        Raises
        ------
        PlanningError
            The formation cannot be placed or cannot follow the leader.
        """
        ...
