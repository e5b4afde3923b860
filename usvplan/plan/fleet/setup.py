"""A fleet plan's first stage: the endpoints validated and the lengths and speeds resolved.

:func:`validate_endpoints` checks the leader's start and goal before any colony
runs (on the grid, on water, in one connected water region: regions are
4-connected, which equals 8-moves without corner cutting). :func:`resolve_setup`
turns :class:`~usvplan.plan.params.FleetParams` and the formation into cells and
metres (:class:`FleetSetup`), which every later stage reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usvplan.errors import ParameterError, PlanningError
from usvplan.plan.fleet.margins import SeparationAllowance, planned_speeds, separation_allowance
from usvplan.plan.params import FleetParams
from usvplan.types import Cell, Formation, Grid


@dataclass(frozen=True, slots=True)
class FleetSetup:
    """Resolved lengths and speeds of one plan (cells and metres)."""

    cell_m: float
    spacing_cells: float
    sep_cells: float
    plan_sep_cells: float
    cruise_mps: float
    ratios: NDArray[np.float64]
    chart_heading_rad: float
    tolerance_m: float
    allowance: SeparationAllowance | None = None
    """Track followers: what ``plan_sep_cells`` keeps beyond ``sep_cells`` (issue 19)."""

    def relaxed(self, margin_cells: float, why: str, allowance_m: float | None = None
                ) -> FleetSetup | None:
        """The setup keeping only ``allowance_m`` (default: ``margin_cells``) beyond the minimum.

        Never less than ``margin_cells``; None when the allowance is no more than
        that already.
        """
        got = self.allowance
        least = margin_cells * self.cell_m
        target = least if allowance_m is None else max(allowance_m, least)
        if got is None or got.allowance_m <= target + 1e-12:
            return None
        eased = replace(got, allowance_m=target, relaxed=why)
        return replace(self, plan_sep_cells=self.sep_cells + target / self.cell_m, allowance=eased)

    @property
    def spacing_m(self) -> float:
        """The formation spacing (l_d = 1), metres."""
        return self.spacing_cells * self.cell_m

    @property
    def alone(self) -> bool:
        """One vessel, no followers: no formation to keep on the clock."""
        return self.ratios.size == 0


# --- validation --------------------------------------------------------------------------------


def water_regions(occupancy: NDArray[np.bool_]) -> NDArray[np.int32]:
    """Label of every cell's connected water region (0 on obstacles).

    Regions are 4-connected: a diagonal 8-move without corner cutting needs both
    orthogonal neighbours free, so it never joins cells 4-connectivity does not.
    """
    labels, _ = ndimage.label(~np.asarray(occupancy, dtype=bool))
    return np.asarray(labels, dtype=np.int32)


def _nearest_water(occ: NDArray[np.bool_], cell: Cell) -> Cell | None:
    free = np.argwhere(~occ)
    if free.size == 0:
        return None
    d = (free[:, 0] - cell.row) ** 2 + (free[:, 1] - cell.col) ** 2
    r, c = free[int(np.argmin(d))]
    return Cell(int(r), int(c))


def validate_endpoints(grid: Grid, start: Cell, goal: Cell) -> NDArray[np.int32]:
    """Check the leader's start and goal; return the water-region labels.

    Raises
    ------
    PlanningError
        A cell off the grid, on an obstacle (naming the nearest water cell),
        start and goal the same cell, or in different water regions.
    """
    occ = np.asarray(grid.occupancy, dtype=bool)
    for what, cell in (("start", start), ("goal", goal)):
        if not grid.contains(cell):
            raise PlanningError(
                f"{what} cell ({cell.row}, {cell.col}) lies outside the {grid.rows}x{grid.cols} "
                f"grid; use a row in 0..{grid.rows - 1} and a column in 0..{grid.cols - 1}"
            )
        if occ[cell.row, cell.col]:
            near = _nearest_water(occ, cell)
            hint = (
                f"the nearest water cell is ({near.row}, {near.col})"
                if near is not None else "the grid has no water"
            )
            raise PlanningError(
                f"{what} cell ({cell.row}, {cell.col}) is on land or an obstacle; {hint}"
            )
    if start == goal:
        raise PlanningError(
            f"start and goal are the same cell ({start.row}, {start.col}); pick a different goal"
        )
    labels = water_regions(occ)
    if labels[start.row, start.col] != labels[goal.row, goal.col]:
        raise PlanningError(
            f"goal cell ({goal.row}, {goal.col}) cannot be reached from start cell "
            f"({start.row}, {start.col}): they lie in different water regions; pick a goal in "
            "the start's region"
        )
    return labels


def resolve_setup(grid: Grid, formation: Formation, start: Cell, goal: Cell,
             fleet: FleetParams) -> FleetSetup:  # fmt: skip
    """The plan's lengths (cells) and speeds from the fleet settings.

    Raises
    ------
    ParameterError
        A minimum separation not below the closest slot, a cruise speed above
        the leader's top speed, or a follower slower than the cruise speed.
    """
    cell_m = float(grid.cell_size_m)
    if fleet.spacing_m is not None:
        spacing_cells = fleet.spacing_m / cell_m
    elif fleet.spacing_cells is not None:
        spacing_cells = float(fleet.spacing_cells)
    else:
        spacing_cells = 1.0
    spacing_m = spacing_cells * cell_m
    sep_m = 0.5 * spacing_m if fleet.min_separation_m is None else fleet.min_separation_m
    if formation.followers and sep_m >= spacing_m * min(s.distance for s in formation.followers):
        raise ParameterError(
            f"min_separation_m {sep_m:g} m is not below the formation's closest slot "
            f"({spacing_m * min(s.distance for s in formation.followers):g} m); lower it or "
            "widen the spacing"
        )
    speeds = [formation.leader_max_speed_mps, *(s.max_speed_mps for s in formation.followers)]
    if fleet.cruise_speed_mps is not None:
        cruise = fleet.cruise_speed_mps
    elif formation.followers:
        cruise = min(speeds) / fleet.catch_up_ratio
    else:
        cruise = formation.leader_max_speed_mps
    if fleet.cruise_speed_mps is None:
        cruise = min(cruise, fleet.max_turn_rate_rad_s * fleet.turn_radius_cells * cell_m)
    if cruise > formation.leader_max_speed_mps + 1e-12:
        raise ParameterError(
            f"cruise_speed_mps {cruise:g} exceeds the leader's top speed "
            f"{formation.leader_max_speed_mps:g} m/s"
        )
    ratios = []
    for s in formation.followers:
        if s.max_speed_mps < cruise - 1e-12:
            raise ParameterError(
                f"follower {s.name!r} tops out at {s.max_speed_mps:g} m/s, below the cruise speed "
                f"{cruise:g} m/s; lower cruise_speed_mps"
            )
        ratios.append(min(s.max_speed_mps / cruise, fleet.catch_up_ratio))
    if fleet.chart_heading_deg is not None:
        heading = math.radians(fleet.chart_heading_deg)
    elif start != goal:
        heading = math.atan2(start.row - goal.row, goal.col - start.col)
    else:
        heading = math.pi / 2
    tol = fleet.formation_tolerance_m
    if tol is None:
        tol = max(cell_m, 0.5 * spacing_m)
    sep_cells = sep_m / cell_m
    plan_sep = sep_cells + fleet.separation_margin_cells if formation.followers else 0.0
    allowance = None
    if formation.followers and fleet.followers == "track":  # the paper's followers: Tables 4-6
        allowance = separation_allowance(
            *planned_speeds(formation, fleet), fleet.max_turn_rate_rad_s, cell_m,
            fleet.separation_margin_cells * cell_m, fleet.separation_allowance_m,
            fleet.tracking_error_m)  # fmt: skip
        plan_sep = sep_cells + allowance.allowance_m / cell_m
    return FleetSetup(cell_m, spacing_cells, sep_cells, plan_sep, cruise, np.array(ratios, float),
                  heading, tol, allowance)  # fmt: skip

