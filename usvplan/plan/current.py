"""A vessel in a current: ground speed along a direction, and the speed through the water it needs.

A vessel that holds speed ``V`` through the water and crabs against the cross-current makes good
a ground track along the unit direction ``d`` at the ground speed (DESIGN.md, Water)

    g = c.d + sqrt(V**2 - |c x d|**2),

where ``c`` is the current (m/s, east and north). There is no such ``g`` when the cross-current
alone exceeds ``V`` (``|c x d| > V``), and the vessel goes backwards when ``g <= 0`` (it cannot
stem the current): both directions are blocked, returned as NaN. Conversely, to make good a
ground velocity ``w`` the vessel needs ``|w - c|`` through the water.

With ``c = 0``, ``g = V`` in every direction: the still-water case, the paper's reading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.jit import kernel
from usvplan.types import Formation, Grid


def ground_speed_mps(
    current_mps: ArrayLike, direction: ArrayLike, water_speed_mps: ArrayLike
) -> NDArray[np.float64]:
    """Ground speed (m/s) along unit ``direction`` for a vessel making ``water_speed_mps``.

    Parameters
    ----------
    current_mps : (..., 2) array_like
        Current, east and north, m/s.
    direction : (..., 2) array_like
        Unit directions of travel over the ground, east and north (broadcast with the current).
    water_speed_mps : array_like
        The vessel's speed through the water, m/s (broadcast).

    Returns
    -------
    (...) ndarray
        ``g`` in m/s; NaN where the direction cannot be made good (``g <= 0`` or no solution).

    Examples
    --------
    >>> ground_speed_mps([1.0, 0.0], [1.0, 0.0], 2.0).item()  # with a 1 m/s current
    3.0
    >>> ground_speed_mps([1.0, 0.0], [-1.0, 0.0], 2.0).item()  # against it
    1.0
    >>> round(ground_speed_mps([0.0, 1.0], [1.0, 0.0], 2.0).item(), 6)  # across it, crabbing
    1.732051
    >>> bool(np.isnan(ground_speed_mps([3.0, 0.0], [-1.0, 0.0], 2.0)))  # cannot stem it
    True
    """
    c = np.asarray(current_mps, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    v = np.asarray(water_speed_mps, dtype=np.float64)
    along = c[..., 0] * d[..., 0] + c[..., 1] * d[..., 1]
    cross = c[..., 0] * d[..., 1] - c[..., 1] * d[..., 0]
    disc = v * v - cross * cross
    with np.errstate(invalid="ignore"):
        g = along + np.sqrt(disc)
    return np.where((disc >= 0.0) & (g > 0.0), g, np.nan)


def water_speed_needed_mps(
    ground_velocity_mps: ArrayLike, current_mps: ArrayLike
) -> NDArray[np.float64]:
    """Speed through the water (m/s) that makes good ``ground_velocity_mps`` in ``current_mps``.

    Examples
    --------
    >>> water_speed_needed_mps([2.0, 0.0], [1.0, 0.0]).item()  # 2 m/s over the ground, helped
    1.0
    >>> water_speed_needed_mps([0.0, 0.0], [0.0, 1.5]).item()  # holding station
    1.5
    """
    w = np.asarray(ground_velocity_mps, dtype=np.float64)
    c = np.asarray(current_mps, dtype=np.float64)
    return np.asarray(np.hypot(w[..., 0] - c[..., 0], w[..., 1] - c[..., 1]), dtype=np.float64)


# ---------------------------------------------------------------- time costs on the grid
#
# The planner's time index (issue 19, item 2): with a current, the paper's length index L
# (eq. 13, 15) becomes the travel time, expressed in *still-water cells*: a move of length
# ``l`` cells made good at ground speed ``g`` costs ``l V / g``, the cells the vessel would
# have covered in still water in that time (``time_s = cost * cell_m / V``). In still water
# ``g = V`` and the cost is the length, so the index keeps its units and the weights a, b of
# eq. 13 their meaning. A move or chord the vessel cannot make good is blocked.

#: Cost per cell of length of a chord the vessel cannot make good in the current: finite, so
#: a dynamic programme over chords still ends, and larger than any real time index.
BLOCKED_COST_PER_CELL = 1e9

#: 3-point Gauss-Legendre nodes on [0, 1] and weights (:func:`chord_cost`).
_GAUSS_X = np.array([0.5 - 0.5 * math.sqrt(0.6), 0.5, 0.5 + 0.5 * math.sqrt(0.6)])
_GAUSS_W = np.array([5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0])


@dataclass(frozen=True, slots=True)
class Water:
    """A current on the grid and the speed the vessel holds through the water.

    Attributes
    ----------
    current_mps : (rows, cols, 2) float64
        The current per cell, east and north, m/s (zero where the grid had none or NaN).
    water_speed_mps : float
        The vessel's planned speed through the water, m/s.
    cell_size_m : float
        Cell edge, metres.
    """

    current_mps: NDArray[np.float64]
    water_speed_mps: float
    cell_size_m: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.water_speed_mps) and self.water_speed_mps > 0):
            raise ValueError(f"water_speed_mps must be > 0, got {self.water_speed_mps}")
        if not (math.isfinite(self.cell_size_m) and self.cell_size_m > 0):
            raise ValueError(f"cell_size_m must be > 0, got {self.cell_size_m}")

    @property
    def flowing(self) -> bool:
        """Whether any cell has a current (else the planner keeps its still-water code)."""
        return bool(np.any(self.current_mps != 0.0))

    def seconds(self, cost_cells: float) -> float:
        """A time index in still-water cells as seconds."""
        return float(cost_cells) * self.cell_size_m / self.water_speed_mps


def planned_water_speed_mps(top_speeds_mps: Sequence[float], params: object) -> float:
    """The speed through the water the leader's route is planned for, m/s.

    ``params.cruise_speed_mps`` when the fleet parameters fix one; else the fleet's top
    speed (its slowest vessel's) times ``params.speed_margin`` when they have one (issue
    19, item 4), else the top speed itself.

    Examples
    --------
    >>> from usvplan.plan.params import FleetParams
    >>> planned_water_speed_mps([1.8, 2.0], FleetParams(speed_margin=1.0))
    1.8
    >>> round(planned_water_speed_mps([1.8, 2.0], FleetParams()), 3)  # the default margin 0.9
    1.62
    """
    cruise = getattr(params, "cruise_speed_mps", None)
    if cruise is not None:
        return float(cruise)
    margin = float(getattr(params, "speed_margin", 1.0) or 1.0)
    return float(min(top_speeds_mps)) * margin


def fleet_water_speed_mps(formation: Formation, params: object) -> float:
    """:func:`planned_water_speed_mps` of a formation's vessels (leader and followers)."""
    speeds = [formation.leader_max_speed_mps, *(f.max_speed_mps for f in formation.followers)]
    return planned_water_speed_mps(speeds, params)


def water_of(grid: Grid, water_speed_mps: float) -> Water | None:
    """The grid's current as :class:`Water`, or None when the grid carries none.

    NaN (on land) reads as still water.
    """
    uv = grid.current_mps
    if uv is None:
        return None
    current = np.nan_to_num(np.asarray(uv, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    return Water(np.ascontiguousarray(current), float(water_speed_mps),
                 float(grid.cell_size_m))  # fmt: skip


def flowing_water(grid: Grid, water_speed_mps: float | None) -> Water | None:
    """:func:`water_of` when the grid has a nonzero current and a speed is given, else None."""
    if water_speed_mps is None:
        return None
    water = water_of(grid, water_speed_mps)
    return water if water is not None and water.flowing else None


@kernel
def ground_speed(u: float, v: float, east: float, north: float, speed: float) -> float:
    """``g = c.d + sqrt(V^2 - |c x d|^2)`` for unit ``d = (east, north)``; NaN when blocked."""
    along = u * east + v * north
    cross = u * north - v * east
    disc = speed * speed - cross * cross
    if disc < 0.0:
        return math.nan
    g = along + math.sqrt(disc)
    if g <= 0.0:
        return math.nan
    return g


@kernel
def current_bilinear(
    current: NDArray[np.float64], col_f: float, row_f: float
) -> tuple[float, float]:
    """The current ``(u, v)`` at grid point ``(col_f, row_f)``, bilinear between cell centres.

    The one sampler of the current: :func:`usvplan.plan.safety.flow_field.current_at`
    (which the schedule, the check simulation and the simulated boat sail in) calls it at
    plane points. Cell ``(r, c)`` holds its current at ``(c + 1/2, r + 1/2)``, held beyond
    the outer centres; obstacle cells carry zero, so the flow tapers across the last half
    cell before a bank.
    """
    rows = current.shape[0]
    cols = current.shape[1]
    fc = min(max(col_f - 0.5, 0.0), cols - 1.0)
    fr = min(max(row_f - 0.5, 0.0), rows - 1.0)
    c0 = min(int(math.floor(fc)), max(cols - 2, 0))
    r0 = min(int(math.floor(fr)), max(rows - 2, 0))
    c1 = min(c0 + 1, cols - 1)
    r1 = min(r0 + 1, rows - 1)
    a = fc - c0
    b = fr - r0
    w00 = (1.0 - a) * (1.0 - b)
    w01 = a * (1.0 - b)
    w10 = (1.0 - a) * b
    w11 = a * b
    u = (w00 * current[r0, c0, 0] + w01 * current[r0, c1, 0] + w10 * current[r1, c0, 0]
         + w11 * current[r1, c1, 0])
    v = (w00 * current[r0, c0, 1] + w01 * current[r0, c1, 1] + w10 * current[r1, c0, 1]
         + w11 * current[r1, c1, 1])
    return u, v


@kernel
def _next_crossing(p0: float, dp: float, k: int) -> float:
    """The chord parameter where coordinate ``p0 + t dp`` meets the centre line ``k + 1/2``."""
    return (k + 0.5 - p0) / dp


@kernel
def _piece_cost(
    current: NDArray[np.float64], speed: float, c0: float, r0: float, dc: float, dr: float,
    east: float, north: float, length: float, ta: float, tb: float,
) -> float:  # fmt: skip
    """Time index of the chord's part ``[ta, tb]`` (3-point Gauss-Legendre); inf if blocked."""
    total = 0.0
    for k in range(3):
        t = ta + (tb - ta) * _GAUSS_X[k]
        u, v = current_bilinear(current, c0 + t * dc, r0 + t * dr)
        g = ground_speed(u, v, east, north, speed)
        if not math.isfinite(g):
            return math.inf
        total += _GAUSS_W[k] * speed / g
    return total * (tb - ta) * length


@kernel
def chord_cost(
    current: NDArray[np.float64], speed: float, c0: float, r0: float, c1: float, r1: float
) -> float:
    """Time index (still-water cells) of the chord between grid points ``(col_f, row_f)``.

    The chord is timed in the current bilinear between the cell centres
    (:func:`current_bilinear`), the water the schedule's clock and the check simulation
    sail in, so pruning, the taut string and the smoothing minimise the time the plan
    will take, down to the slack water in the last half cell by a bank. It is cut where
    it crosses the lines through the cell centres (the bilinear patches' edges) and each
    part integrated by 3-point Gauss-Legendre: splitting a straight chord at a cell
    centre gives the same parts, so a pruned path's time is the sum of its legs' and no
    collinear vertex is kept for the quadrature's sake. A chord the vessel cannot make
    good costs :data:`BLOCKED_COST_PER_CELL` per cell of length.
    """
    dc = c1 - c0
    dr = r1 - r0
    length = math.sqrt(dc * dc + dr * dr)
    if length == 0.0:
        return 0.0
    east = dc / length
    north = -dr / length
    # the next centre line each coordinate meets, walking from t = 0
    if dc > 0:
        kc = int(math.floor(c0 - 0.5)) + 1
    else:
        kc = int(math.ceil(c0 - 0.5)) - 1
    if dr > 0:
        kr = int(math.floor(r0 - 0.5)) + 1
    else:
        kr = int(math.ceil(r0 - 0.5)) - 1
    tc = _next_crossing(c0, dc, kc) if dc != 0.0 else 2.0
    tr = _next_crossing(r0, dr, kr) if dr != 0.0 else 2.0
    total = 0.0
    ta = 0.0
    while ta < 1.0:
        tb = min(tc, tr, 1.0)
        if tb > ta:
            part = _piece_cost(current, speed, c0, r0, dc, dr, east, north, length, ta, tb)
            if not math.isfinite(part):
                return BLOCKED_COST_PER_CELL * length
            total += part
        if tb == tc:
            kc += 1 if dc > 0 else -1
            tc = _next_crossing(c0, dc, kc)
        if tb == tr:
            kr += 1 if dr > 0 else -1
            tr = _next_crossing(r0, dr, kr)
        ta = tb
    return total


def polyline_cost(water: Water, points_cr: ArrayLike) -> float:
    """Time index (still-water cells) of a polyline in grid coordinates ``(col_f, row_f)``."""
    pts = np.asarray(points_cr, dtype=np.float64).reshape(-1, 2)
    cur = np.ascontiguousarray(water.current_mps, dtype=np.float64)
    v = float(water.water_speed_mps)
    return float(sum(chord_cost(cur, v, *pts[i], *pts[i + 1]) for i in range(len(pts) - 1)))


def track_time_s(water: Water, rows: int, points_xy_m: ArrayLike) -> float:
    """Seconds to sail a plane-metre polyline at the planned speed through the water."""
    xy = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    s = water.cell_size_m
    grid_f = np.column_stack([xy[:, 0] / s, rows - xy[:, 1] / s])
    return water.seconds(polyline_cost(water, grid_f))
