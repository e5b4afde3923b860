"""Baselines beside LF-ACO: the classic ant colony, A* and Theta* (DESIGN.md, LF-ACO).

- :func:`plan_aca`: the classic ant colony ACA of the paper's Table 2, row 1
  (α 1, β 7, ρ 0.3, Q 10), η = 1 / d(j, E) with the Euclidean distance (eq. 5),
  the ant-cycle deposit Q / L_k (eq. 11); no T^h rule, no enhancement, no MMAS
  bounds, no dead-end closure. It shares the ant walk and colony loop with
  :func:`usvplan.plan.colony.lfaco.plan_leader`.
- :func:`astar`: the shortest path on the 8-grid, no corner cutting (octile
  costs 1 and √2), as the Moving AI benchmarks define it.
- :func:`theta_star`: any-angle Theta* over the same moves, with the exact
  closed-square line of sight of :func:`usvplan.plan.moves.segment_clear_f`
  between cell centres; the length reference of the benchmark.

References
----------
Hart, P. E., Nilsson, N. J., Raphael, B. "A formal basis for the heuristic
determination of minimum cost paths", IEEE Trans. SSC 4(2), 1968.
Nash, A., Daniel, K., Koenig, S., Felner, A. "Theta*: any-angle path planning on
grids", AAAI 2007.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError, PlanningError
from usvplan.plan.colony.ant import MODE_CLASSIC, WalkSettings
from usvplan.plan.colony.heuristic import heap_pop, heap_push
from usvplan.plan.colony.lfaco import AcoResult, ColonyRule, FollowerIndex, run_colony
from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH, move_allowed, segment_clear_f
from usvplan.types import Cell, CellPath, IterationRecord

_SQRT2 = math.sqrt(2.0)


# ---------------------------------------------------------------- classic ACA


@dataclass(frozen=True, slots=True)
class AcaParams:
    """Parameters of the classic ant colony (paper Table 2, row "ACA").

    Attributes
    ----------
    ants, iterations : int
        m and N_max.
    alpha, beta : float
        Weights of pheromone and of η = 1/d(j, E) in eq. 4.
    evaporation : float
        ρ in (0, 1].
    deposit : float
        Q of the ant-cycle deposit Q / L_k (eq. 11).
    tau0 : float
        Initial pheromone on every edge.
    max_steps : int or None
        Moves after which an ant dies; None = the number of free cells.
    """

    ants: int = 50
    iterations: int = 50
    alpha: float = 1.0
    beta: float = 7.0
    evaporation: float = 0.3
    deposit: float = 10.0
    tau0: float = 1.0
    max_steps: int | None = None

    def __post_init__(self) -> None:
        for name in ("ants", "iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name} {value!r} must be an integer >= 1")
        steps = self.max_steps
        if steps is not None and (not isinstance(steps, int) or steps < 1):
            raise ParameterError(f"max_steps {self.max_steps!r} must be an integer >= 1")
        for name in ("alpha", "beta"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} {value!r} must be a finite number >= 0")
        if not (math.isfinite(self.evaporation) and 0 < self.evaporation <= 1):
            raise ParameterError(f"evaporation (rho) {self.evaporation!r} must be in (0, 1]")
        for name in ("deposit", "tau0"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} {value!r} must be a finite number > 0")


def aca_rule(params: AcaParams, max_steps: int) -> ColonyRule:
    """The colony rule of the classic ACA for ``params``."""
    walk = WalkSettings(
        alpha=params.alpha, beta=params.beta, mode=MODE_CLASSIC, use_coordination=False,
        max_steps=max_steps,
    )  # fmt: skip
    return ColonyRule(
        walk=walk,
        evaporation=params.evaporation,
        deposit=params.deposit,
        weight_length=1.0,
        weight_turns=0.0,
        enhancement=0.0,
        mmas=False,
        tau0=params.tau0,
        tau_min=None,
        tau_max=None,
        heuristic="paper",
        close_dead_ends=False,
    )


def plan_aca(
    occupancy: NDArray[np.bool_],
    start: Cell,
    goal: Cell,
    params: AcaParams,
    *,
    rng: np.random.Generator | int | None,
    follower_index: FollowerIndex | None = None,
    on_iteration: Callable[[IterationRecord], None] | None = None,
) -> AcoResult:
    """Plan with the classic ant colony (ACA); same contract as ``plan_leader``.

    ``best_index`` of the result is the length L (the classic objective), while
    ``turns`` still counts turning points.

    Examples
    --------
    >>> occ = np.zeros((4, 4), dtype=bool)
    >>> res = plan_aca(occ, Cell(0, 0), Cell(3, 3), AcaParams(ants=5, iterations=3), rng=0)
    >>> round(res.length_cells, 4)
    4.2426
    """

    def rule(open_cells: int) -> ColonyRule:
        steps = params.max_steps if params.max_steps is not None else max(open_cells, 1)
        return aca_rule(params, steps)

    return run_colony(
        occupancy, None, start, goal, rule, ants=params.ants, iterations=params.iterations,
        rng=rng, follower_index=follower_index, on_iteration=on_iteration,
    )  # fmt: skip


# ---------------------------------------------------------------- A*


@kernel
def _grid_search(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    sr: int,
    sc: int,
    gr: int,
    gc: int,
    use_coordination: bool,
    any_angle: bool,
) -> NDArray[np.int64]:
    """A* on the 8-grid, or Theta* when ``any_angle``.

    One search: Theta* also tries the line of sight from the parent (its "path 2")
    and uses the Euclidean heuristic, which stays admissible for any-angle lengths.
    """
    rows, cols = occupancy.shape
    g = np.full(rows * cols, np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int64)
    done = np.zeros(rows * cols, dtype=np.bool_)
    cap = 8 * rows * cols + 1
    keys = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int64)
    s = sr * cols + sc
    goal = gr * cols + gc
    g[s] = 0.0
    parent[s] = s
    size = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
    size = heap_push(keys, items, size, 0.0, s)
    while size > 0:
        _, item, size = heap_pop(keys, items, size)
        if done[item]:
            continue
        done[item] = True
        if item == goal:
            break
        r = item // cols
        c = item - r * cols
        p = parent[item]
        pr = p // cols
        pc = p - pr * cols
        for d in range(8):
            if not move_allowed(occupancy, coordination, r, c, d, use_coordination):
                continue
            r2 = r + DIRECTIONS_RC[d, 0]
            c2 = c + DIRECTIONS_RC[d, 1]
            j = r2 * cols + c2
            if done[j]:
                continue
            if (
                any_angle
                and p != item
                and segment_clear_f(occupancy, pc + 0.5, pr + 0.5, c2 + 0.5, r2 + 0.5)
            ):
                ng = g[p] + math.hypot(r2 - pr, c2 - pc)
                via = p
            else:
                ng = g[item] + STEP_LENGTH[d]
                via = item
            if ng < g[j] - 1e-12:
                g[j] = ng
                parent[j] = via
                dr = abs(r2 - gr)
                dc = abs(c2 - gc)
                if any_angle:
                    h = math.hypot(dr, dc)
                else:
                    h = (_SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)  # octile, admissible
                size = heap_push(keys, items, size, ng + h, j)
    if not done[goal]:
        return np.empty((0, 2), dtype=np.int64)
    n = 1
    j = goal
    while j != s:
        j = parent[j]
        n += 1
    out = np.empty((n, 2), dtype=np.int64)
    j = goal
    for i in range(n - 1, -1, -1):
        out[i, 0] = j // cols
        out[i, 1] = j - (j // cols) * cols
        j = parent[j]
    return out


def _prepare(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_] | None,
    start: Cell,
    goal: Cell,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    if occ.ndim != 2:
        raise ParameterError(f"occupancy must be a 2-D grid, got shape {occ.shape}")
    coord = (
        np.zeros_like(occ) if coordination is None
        else np.ascontiguousarray(coordination, dtype=np.bool_)
    )  # fmt: skip
    if coord.shape != occ.shape:
        raise ParameterError(f"coordination grid has shape {coord.shape}, occupancy {occ.shape}")
    rows, cols = occ.shape
    for name, cell in (("start", start), ("goal", goal)):
        if not (0 <= cell.row < rows and 0 <= cell.col < cols) or occ[cell.row, cell.col]:
            raise PlanningError(
                f"{name} cell ({cell.row}, {cell.col}) is off the {rows}x{cols} grid or on an "
                "obstacle; choose a water cell"
            )
    return occ, coord


def astar(
    occupancy: NDArray[np.bool_],
    start: Cell,
    goal: Cell,
    *,
    coordination: NDArray[np.bool_] | None = None,
) -> CellPath | None:
    """Shortest 8-connected path without corner cutting (A*, octile heuristic).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    start, goal : Cell
        Grid cells.
    coordination : (rows, cols) bool, optional
        T^h cells; when given, the T^h rule also applies to diagonal moves.

    Returns
    -------
    CellPath or None
        The cells from start to goal, None when the goal cannot be reached.

    Raises
    ------
    PlanningError
        Start or goal off the grid or on an obstacle.

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> astar(occ, Cell(0, 0), Cell(2, 2)).cells_rc.tolist()
    [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]
    """
    occ, coord = _prepare(occupancy, coordination, start, goal)
    cells = _grid_search(
        occ, coord, start.row, start.col, goal.row, goal.col, coordination is not None, False
    )
    return CellPath(cells) if cells.shape[0] else None


# ---------------------------------------------------------------- Theta*


@dataclass(frozen=True, slots=True)
class ThetaStarResult:
    """An any-angle path.

    Attributes
    ----------
    points_rc_f : (n, 2) float64
        Vertices (row_f, col_f) in fractional grid coordinates, at cell centres
        (``row + 0.5``, ``col + 0.5``), start first.
    length_cells : float
        Euclidean length of the polyline, cell units.
    """

    points_rc_f: NDArray[np.float64]
    length_cells: float


def theta_star(
    occupancy: NDArray[np.bool_],
    start: Cell,
    goal: Cell,
    *,
    coordination: NDArray[np.bool_] | None = None,
) -> ThetaStarResult | None:
    """Any-angle path by Theta* (Nash et al. 2007) over the 8-grid moves.

    A vertex may link to its grandparent when the segment between their cell
    centres touches no obstacle cell, corners included
    (:func:`usvplan.plan.moves.segment_clear_f`).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    start, goal : Cell
        Grid cells.
    coordination : (rows, cols) bool, optional
        T^h cells; when given, the T^h rule applies to the grid moves.

    Returns
    -------
    ThetaStarResult or None
        The polyline and its length; None when the goal cannot be reached.

    Examples
    --------
    >>> occ = np.zeros((3, 5), dtype=bool)
    >>> bool(theta_star(occ, Cell(0, 0), Cell(2, 4)).length_cells == np.hypot(2, 4))
    True
    """
    occ, coord = _prepare(occupancy, coordination, start, goal)
    cells = _grid_search(
        occ, coord, start.row, start.col, goal.row, goal.col, coordination is not None, True
    )
    if cells.shape[0] == 0:
        return None
    pts = cells.astype(np.float64) + 0.5
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else 0.0
    pts.setflags(write=False)
    return ThetaStarResult(pts, length)


__all__ = [
    "AcaParams",
    "ThetaStarResult",
    "aca_rule",
    "astar",
    "plan_aca",
    "theta_star",
]
