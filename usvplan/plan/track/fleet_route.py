"""A formation leader's route: taut in a clearance widened to the formation's half-width.

A lone vessel's route (:func:`usvplan.plan.track.leader_route.leader_route`) is pulled
taut around the obstacles at the track clearance, so it hugs the inside of every
bend, just where a follower's slot beside it is over the bank. Shifting that
route off the banks afterwards adds meander (on a 10 px chart a shift is a whole
80 m cell). Here the route is pulled taut around the obstacles *grown by the
half-width* instead, so it is as straight as a lone vessel's wherever the water
is wide enough for the formation and turns only where the grown banks do:

1. the **tight** water, on a grid :func:`fine_factor` times finer than the
   chart's: cells whose centre is within the half-width (plus one fine cell)
   of an obstacle cell's (:func:`scipy.ndimage.distance_transform_edt`); the
   obstacles also grow by one ring of fine cells (a fifth or a third of a chart
   cell, more than the default track clearance; the exact check follows);
2. an 8-connected least-cost path (:class:`skimage.graph.MCP_Geometric`) from
   the colony's start to its goal within a corridor round the colony's cell
   path (so it passes every island on the colony's side), a tight cell costing
   :data:`TIGHT_COST` times a wide one: it uses tight water only where the
   river is narrower than the formation (a narrows, or an end near a bank);
3. around the tight cells that path must cross, the tight water within the
   half-width is opened again, so there the route keeps only the plain track
   clearance (and the followers close up to single file);
4. that path smoothed as a lone vessel's (shortest pruning, taut string, arcs)
   on the grown obstacles, which contain the real ones, so every clearance the
   smoothing keeps holds on the chart too.

All of it runs in a **corridor** (issue 23): the block of chart cells
(:func:`route_window`) round the colony's path, wide enough that every fine cell the
least-cost path or the smoothing can reach, and every obstacle within the half-width of
one, lies in it; the result is that of the whole chart, at a cost that grows with the
route's length, not with the chart's area.

Growing by the whole half-width costs length where the route bends (about the
half-width times the angle turned: 2.5 % on a winding channel at 20 m spacing),
so the largest share of it in :data:`GROWTH_SHARES` is taken whose route kept
the taut level, is at most ``max_ratio`` times the plain route's length and
turns at most :data:`TURN_RATIO` times as much (plus :data:`TURN_ALLOWANCE_RAD`);
else None, and the caller keeps the plain route (its followers close up where a
bank is near).

The formation's width comes first, length second (issue 20): a share that made a
longer route, up to ``room_ratio`` (:data:`ROOM_RATIO`) times the plain one and turning
up to :data:`ROOM_TURN_RAD` more, is taken instead when
it gives the formation room (:func:`room_share`: the route's clearance at least
the half-width) on at least :data:`ROOM_GAIN` more of the voyage; of those within
:data:`ROOM_TOL` of the most room, the shortest. Where no share buys room the
route is as short as before (no length without a gain); :func:`room_report` says
how much longer the leader sails and where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree
from skimage.graph import MCP_Geometric

from usvplan.frames import xy_m_to_grid_f
from usvplan.plan.params import FORMATION_ROOM_MAX, FleetParams
from usvplan.plan.safety.checks import min_clearance_m, point_clearances_cells
from usvplan.plan.track.leader_route import LeaderRoute, leader_route, obstacle_grid
from usvplan.plan.track.smooth import heading_change_rad
from usvplan.types import Grid

TIGHT_COST = 50.0
"""Cost of a step into tight water, in steps through wide water."""
CORRIDOR_CELLS = 2.0
"""The corridor reaches this many chart cells beyond the half-width from the colony's path."""
REOPEN_CELLS = 1.5
"""Tight water within the half-width plus this many cells of a crossed tight cell reopens."""
GROWTH_SHARES = (1.0, 0.75, 0.5, 0.35, 0.25)
"""Shares of the half-width tried in turn, until the route is short and straight enough."""
TURN_RATIO = 1.3
"""The route may turn this many times as much as the plain route (plus the allowance)."""
TURN_ALLOWANCE_RAD = math.radians(10.0)
"""Heading change allowed beyond :data:`TURN_RATIO` (a nearly straight plain route may
pass an island's corner that a formation must step round)."""
ROOM_RATIO = FORMATION_ROOM_MAX
"""Issue 20's allowance: a route that buys the formation room may be this many times the
plain one (``FleetParams.room_ratio()``, by default)."""
ROOM_TURN_RAD = math.radians(25.0)
"""Heading change a route that buys room may add beyond the plain budget (threading a
delta's islands at the formation's width turns more than a lone vessel's straight line)."""
ROOM_GAIN = 0.05
"""Share of the voyage more with room that a longer route must buy."""
ROOM_TOL = 0.01
"""Routes within this share of the most room count as roomy; the shortest of them wins."""
ROOM_STEP_CELLS = 0.5
"""Spacing of the points where :func:`room_share` measures the clearance, chart cells."""
_FINE_CLEARANCE = 0.05  # the taut string's band on the fine grid, fine cells
WINDOW_SLACK_CELLS = 3
"""Chart cells the corridor's window reaches beyond the corridor and the growth it needs."""


@dataclass(frozen=True, slots=True)
class Window:
    """A block of chart cells, rows ``r0:r1`` and columns ``c0:c1`` (ends excluded)."""

    r0: int
    r1: int
    c0: int
    c1: int

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the block."""
        return self.r1 - self.r0, self.c1 - self.c0

    @property
    def slices(self) -> tuple[slice, slice]:
        """The block as an index of a chart-sized array."""
        return slice(self.r0, self.r1), slice(self.c0, self.c1)

    def offset_m(self, rows: int, cell_m: float) -> NDArray[np.float64]:
        """Plane metres to add to a point of the block's own frame for the chart's frame."""
        return np.array([self.c0 * cell_m, (rows - self.r1) * cell_m], dtype=np.float64)


@dataclass(slots=True)
class CorridorWork:
    """What :func:`formation_route` allocated at fine resolution (a debug stat, issue 23).

    Attributes
    ----------
    fine_cells : int
        Fine cells of every fine grid built, all shares tried together.
    grids : int
        Fine grids built (one a share of :data:`GROWTH_SHARES` tried).
    """

    fine_cells: int = 0
    grids: int = 0


def route_window(shape: tuple[int, int], leader_rc: NDArray[np.int64],
                 half_cells: float) -> Window:  # fmt: skip
    """The chart cells the fine grid of :func:`grown_obstacles` needs, for a path and half-width.

    The least-cost path keeps within ``half_cells + CORRIDOR_CELLS`` of the colony's
    cells and the smoothing within that path's bounding box; whether a fine cell there
    is tight depends on the obstacles within ``half_cells`` (plus a fine cell) of it.
    So the bounding box of the colony's cells grown by ``2 half_cells + CORRIDOR_CELLS``
    (plus :data:`WINDOW_SLACK_CELLS`) holds every cell any of them looks at.

    Examples
    --------
    >>> route_window((100, 200), np.array([[50, 10], [52, 90]]), 1.0)
    Window(r0=43, r1=60, c0=3, c1=98)
    """
    rc = np.asarray(leader_rc, dtype=np.int64).reshape(-1, 2)
    margin = int(math.ceil(2.0 * half_cells + CORRIDOR_CELLS)) + WINDOW_SLACK_CELLS
    lo = np.maximum(rc.min(axis=0) - margin, 0)
    hi = np.minimum(rc.max(axis=0) + margin + 1, shape)
    return Window(int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1]))


def fine_factor(half_cells: float) -> int:
    """Fine cells per chart cell (odd, so chart cell centres are fine cell centres): 3 or 5.

    The grown banks are unions of fine cells, so a fine cell of at most a
    quarter of the half-width lets the growth follow the half-width closely.
    """
    return 5 if half_cells < 1.5 else 3


def _near(mask: NDArray[np.bool_], radius_cells: float) -> NDArray[np.bool_]:
    """Cells within ``radius_cells`` (centre to centre) of a True cell of ``mask``."""
    if not mask.any():
        return np.zeros_like(mask)
    return np.asarray(distance_transform_edt(~mask) <= radius_cells, dtype=bool)


def _least_cost_path(cost: NDArray[np.float64], start: tuple[int, int],
                     goal: tuple[int, int]) -> NDArray[np.int64] | None:  # fmt: skip
    """8-connected least-cost cell path from ``start`` to ``goal`` (None: unreachable)."""
    mcp = MCP_Geometric(cost, fully_connected=True)
    costs, _ = mcp.find_costs([start], [goal])
    if not math.isfinite(float(costs[goal])):
        return None
    return np.asarray(mcp.traceback(goal), dtype=np.int64).reshape(-1, 2)


def _uncut(path_rc: NDArray[np.int64], grown: NDArray[np.bool_],
           hard: NDArray[np.bool_]) -> NDArray[np.int64] | None:  # fmt: skip
    """The path with every diagonal step beside a ``grown`` cell split through a free side cell.

    A side cell blocked only by the growth (not ``hard``) is opened for it;
    None when both side cells are hard (the step cuts an obstacle corner).
    """
    out = [path_rc[0]]
    for a, b in zip(path_rc[:-1], path_rc[1:], strict=True):
        sides = ((int(a[0]), int(b[1])), (int(b[0]), int(a[1])))
        if a[0] != b[0] and a[1] != b[1] and any(grown[c] for c in sides):
            free = [c for c in sides if not grown[c]] or [c for c in sides if not hard[c]]
            if not free:
                return None
            grown[free[0]] = False
            out.append(np.array(free[0], dtype=np.int64))
        out.append(b)
    return np.array(out, dtype=np.int64)


def _corners(path_rc: NDArray[np.int64]) -> NDArray[np.int64]:
    """The path's ends and the cells where its step changes (straight runs are in sight)."""
    step = np.diff(path_rc, axis=0)
    turn = np.any(step[1:] != step[:-1], axis=1)
    keep = np.concatenate([[True], turn, [True]])
    return np.asarray(path_rc[keep], dtype=np.int64)


def grown_obstacles(occupancy: NDArray[np.bool_], leader_rc: NDArray[np.int64],
                    half_cells: float, k: int,
                    ) -> tuple[NDArray[np.bool_], NDArray[np.int64]] | None:  # fmt: skip
    """The obstacles grown by the half-width on a grid ``k`` times finer, and a path through.

    Parameters
    ----------
    occupancy : (rows, cols) bool
        The chart's obstacle cells, or a block of them that holds everything the
        path and its growth reach (:func:`route_window`).
    leader_rc : (n, 2) int
        The colony's cell path (row, col) in ``occupancy``.
    half_cells : float
        The formation's half-width, chart cells.
    k : int
        Fine cells per chart cell (odd).

    Returns
    -------
    occupancy : (k rows, k cols) bool
        The obstacles grown by one ring of fine cells (at least a third of a
        chart cell: the track clearance) and by the tight water, except near
        where the path must cross it.
    path_rc : (m, 2) int
        An 8-connected fine-cell path (no corner cut) from the colony's start to its goal, free in
        ``occupancy``. None when no such path stays in the corridor.
    """
    occ = np.kron(np.asarray(occupancy, dtype=np.uint8), np.ones((k, k), np.uint8)) > 0
    cells = np.asarray(leader_rc, dtype=np.int64) * k + k // 2
    # (with no obstacle at all the transform measures to a phantom one off the corner)
    dist = distance_transform_edt(~occ) if occ.any() else np.full(occ.shape, np.inf)
    ring = ~occ & (dist <= 1.5)
    tight = ~occ & (dist < k * half_cells + 1.0)  # a free fine cell keeps about the half-width
    del dist  # the one float array at fine resolution besides the path's cost
    on_path = np.zeros_like(occ)
    on_path[cells[:, 0], cells[:, 1]] = True
    corridor = _near(on_path, k * (half_cells + CORRIDOR_CELLS)) & ~occ & ~ring
    cost = np.where(corridor, np.where(tight, TIGHT_COST, 1.0), np.inf)
    ends = (int(cells[0, 0]), int(cells[0, 1])), (int(cells[-1, 0]), int(cells[-1, 1]))
    path = _least_cost_path(cost, *ends)
    if path is None:
        return None
    crossed = np.zeros_like(occ)
    crossed[path[:, 0], path[:, 1]] = True
    grown = occ | ring | (tight & ~_near(crossed & tight, k * (half_cells + REOPEN_CELLS)))
    grown[path[:, 0], path[:, 1]] = False
    path = _uncut(path, grown, occ | ring)
    return None if path is None else (grown, path)


def _fine_grid(grid: Grid, occupancy: NDArray[np.bool_], k: int, window: Window) -> Grid:
    """A grid of the fine obstacle cells of ``window`` (its own plane frame, cells / k).

    The chart's current there, if any, is repeated onto the fine cells.
    """
    current = None
    if grid.current_mps is not None:
        block = np.asarray(grid.current_mps)[window.slices]
        current = np.repeat(np.repeat(block, k, axis=0), k, axis=1)
        current = np.where(occupancy[..., None], np.float32(0.0), current)
    return Grid(occupancy, occupancy.astype(np.float32), np.zeros_like(occupancy),
                grid.cell_size_m / k, None, 1.0, 0.0, None, grid.source_name,
                grid.source_sha256, current_mps=current)  # fmt: skip


def formation_route(grid: Grid, leader_rc: NDArray[np.int64], half_width_m: float,
                    fleet: FleetParams, plain: LeaderRoute, *, max_ratio: float = 1.015,
                    room_ratio: float | None = None, water_speed_mps: float | None = None,
                    work: CorridorWork | None = None) -> LeaderRoute | None:  # fmt: skip
    """The leader's route pulled taut around the obstacles grown by (a share of) the half-width.

    Parameters
    ----------
    grid : Grid
        The chart grid.
    leader_rc : (n, 2) int
        The colony's cell path.
    half_width_m : float
        How far the widest slot sits beside the leader's track, metres.
    fleet : FleetParams
        Smoothing settings (as :func:`usvplan.plan.track.leader_route.leader_route`).
    plain : LeaderRoute
        The route smoothed at the plain track clearance (the length reference).
    max_ratio : float
        The route may be at most this many times longer than ``plain``.
    room_ratio : float, optional
        Or up to this many times (above ``max_ratio``; :data:`ROOM_RATIO` the
        issue's allowance), and turning up to :data:`ROOM_TURN_RAD` more, where
        that buys the formation room (:func:`_roomiest`).
    water_speed_mps : float, optional
        The leader's planned speed through the water. With it and a current on the
        grid (``plain.time_s`` set) the route is smoothed for time and may take at
        most ``max_ratio`` times as long as ``plain`` instead (issue 19).
    work : CorridorWork, optional
        Counts the fine cells allocated (it grows with the route, not the chart).

    Returns
    -------
    LeaderRoute or None
        The route for the largest share of :data:`GROWTH_SHARES` that is taut,
        keeps the track clearance on the chart and is short enough (level
        ``"taut, formation width"``, or ``"taut, NN % of the formation width"``),
        or a longer one that buys room (:func:`_roomiest`); None when no share
        gives one.
    """
    need_m = fleet.track_clearance_cells * grid.cell_size_m
    cells = np.asarray(leader_rc, dtype=np.int64)
    turn_budget = TURN_RATIO * heading_change_rad(plain.xy_m) + TURN_ALLOWANCE_RAD
    fine_fleet = replace(fleet, track_clearance_cells=_FINE_CLEARANCE)
    obstacles = obstacle_grid(grid)
    longer: list[tuple[float, LeaderRoute]] = []  # (ratio, route): shares over max_ratio
    chosen: tuple[float, LeaderRoute] | None = None
    for share in GROWTH_SHARES:
        half_cells = share * half_width_m / grid.cell_size_m
        if half_cells <= 0:
            break
        k = fine_factor(half_cells)
        window = route_window(grid.occupancy.shape, cells, half_cells)
        local = cells - np.array([window.r0, window.c0], dtype=np.int64)
        got = grown_obstacles(grid.occupancy[window.slices], local, half_cells, k)
        if work is not None:
            work.fine_cells += window.shape[0] * window.shape[1] * k * k
            work.grids += 1
        if got is None:
            continue
        grown, path = got
        path = _corners(path)
        fine = leader_route(_fine_grid(grid, grown, k, window), path, fine_fleet,
                            water_speed_mps=water_speed_mps)  # fmt: skip
        route = replace(fine, xy_m=fine.xy_m + window.offset_m(grid.rows, grid.cell_size_m))
        if route.time_s is not None and plain.time_s is not None:
            ratio = route.time_s / plain.time_s
        else:
            ratio = route.length_m / plain.length_m
        turn = heading_change_rad(route.xy_m)
        roomy = room_ratio is not None  # beyond today's limits only if it buys room
        if (route.level != "taut" or ratio > max(max_ratio, room_ratio or 0.0)
                or turn > turn_budget + (ROOM_TURN_RAD if roomy else 0.0)
                or min_clearance_m(obstacles, route.xy_m) < need_m):  # fmt: skip
            continue
        level = "taut, formation width" if share == 1.0 else \
            f"taut, {share:.0%} of the formation width"  # fmt: skip
        found = LeaderRoute(route.xy_m, route.turns, level, route.time_s)
        if ratio <= max_ratio and turn <= turn_budget:
            chosen = (ratio, found)
            break
        longer.append((ratio, found))
    return _roomiest(grid, half_width_m, plain, chosen, longer)


def room_share(grid: Grid, xy_m: NDArray[np.float64], half_width_m: float) -> float:
    """Share of a route's length whose clearance from the obstacle cells is at least the half-width.

    There a formation centred on the route fits whichever way it faces (the
    half-width already holds the slot's margin). Measured at points every
    :data:`ROOM_STEP_CELLS` of a cell along the route.
    """
    pts = _along(xy_m, ROOM_STEP_CELLS * grid.cell_size_m)[1]
    half_cells = half_width_m / grid.cell_size_m
    got = point_clearances_cells(grid.occupancy, xy_m_to_grid_f(pts, grid.rows, grid.cell_size_m),
                                 reach_cells=half_cells + 0.5)  # fmt: skip
    return float(np.mean(got >= half_cells - 1e-9))


def _along(xy_m: NDArray[np.float64], step_m: float
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """Arc lengths and points of a polyline every ``step_m`` (its ends included)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    n = max(int(math.ceil(s[-1] / step_m)), 1) + 1
    at = np.linspace(0.0, float(s[-1]), n)
    return at, np.stack([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])], axis=1)


def _roomiest(grid: Grid, half_width_m: float, plain: LeaderRoute,
              chosen: tuple[float, LeaderRoute] | None,
              longer: list[tuple[float, LeaderRoute]]) -> LeaderRoute | None:  # fmt: skip
    """The route to sail: ``chosen`` (within the plain budget) unless a longer one buys room.

    A candidate of ``longer`` (up to :data:`ROOM_RATIO`) replaces it when it has
    room (:func:`room_share`) on at least :data:`ROOM_GAIN` more of the voyage;
    then, of those within :data:`ROOM_TOL` of the most room, the shortest.
    """
    if not longer:
        return None if chosen is None else chosen[1]
    base = plain if chosen is None else chosen[1]
    base_room = room_share(grid, base.xy_m, half_width_m)
    rooms = [(room_share(grid, r.xy_m, half_width_m), ratio, r) for ratio, r in longer]
    best = max(room for room, _, _ in rooms)
    if best < base_room + ROOM_GAIN:
        return None if chosen is None else chosen[1]
    return min((c for c in rooms if c[0] >= best - ROOM_TOL), key=lambda c: c[1])[2]


def room_report(grid: Grid, plain: LeaderRoute, route: LeaderRoute,
                half_width_m: float) -> dict[str, object]:
    """How much longer the formation's route is than the plain one, where, and the room bought.

    Returns
    -------
    dict
        ``length_ratio`` (route ÷ plain), ``extra_m``, ``room_share`` and
        ``room_share_plain`` (:func:`room_share`), and ``stretches``: the reaches
        of the route more than a quarter of the half-width off the plain route,
        each ``{"from_m", "to_m"}`` along the route, ``x_m`` (its ends' x) and
        ``offset_max_m``.
    """
    s, pts = _along(route.xy_m, ROOM_STEP_CELLS * grid.cell_size_m)
    ref = _along(plain.xy_m, 0.25 * ROOM_STEP_CELLS * grid.cell_size_m)[1]
    # the nearest point of the dense plain route (a k-d tree: the route's length, not its square)
    off = np.asarray(cKDTree(ref).query(pts)[0], dtype=np.float64)
    away = off > 0.25 * half_width_m
    stretches = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], away.astype(np.int8), [0]])))
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        stretches.append({"from_m": round(float(s[a]), 1), "to_m": round(float(s[b - 1]), 1),
                          "x_m": [round(float(pts[a, 0]), 1), round(float(pts[b - 1, 0]), 1)],
                          "offset_max_m": round(float(off[a:b].max()), 1)})  # fmt: skip
    return {
        "length_ratio": round(route.length_m / plain.length_m, 4),
        "extra_m": round(route.length_m - plain.length_m, 1),
        "room_share": round(room_share(grid, route.xy_m, half_width_m), 3),
        "room_share_plain": round(room_share(grid, plain.xy_m, half_width_m), 3),
        "stretches": stretches,
    }
