"""The improved ant colony of LF-ACO for one vessel (paper 3, eq. 2-17).

:func:`plan_leader` runs the colony: every iteration each ant walks from the
start (:mod:`usvplan.plan.colony.ant`), then the pheromone on directed edges
``(row, col, direction)`` is updated by eq. 9-14:

1. evaporation ``τ ← (1 − ρ) τ`` on every edge (eq. 9);
2. each ant that reached the goal deposits ``Q / S_k`` on its edges, with the
   comprehensive index ``S_k = a L_k + b T_k`` (eq. 10, 12, 13; L in cell units,
   T the number of turning points, eq. 15-16);
3. the iteration-best ant also deposits ``Q / F_k``, ``F_k`` the summed
   length + turns of its followers (eq. 12, 14) when the fleet planner gives a
   ``follower_index`` that returns a number;
4. enhancement (eq. 2-3, 9): ``q(t) = (b / w) S_w / S_b``, ``b`` and ``w`` the
   numbers of arrived ants whose index equals the iteration's best and worst;
   ``+δ q(t)`` goes on the best path's edges and ``−δ q(t)`` on the worst's
   (only when best and worst differ);
5. clamp to ``[τmin, τmax]`` (MMAS, eq. 17).

MMAS bounds (our choice, after Stützle and Hoos 2000): unless given,
``τmax = m Q / (ρ S_gb)`` with ``S_gb`` the best index found so far (before any
arrival: ``a`` times the start's geodesic distance, a lower bound). Stützle and
Hoos's ``τmax = 1 / (ρ f_gb)`` is the steady state of an edge that the one
depositing ant uses every iteration; here every arrived ant deposits (eq. 10),
so the steady state of an edge all ``m`` ants use is ``m Q / (ρ S)``. Measured
on the Table 3 maps this finds the optimal index on every seed, while the
unscaled ``Q / (ρ S_gb)`` saturates every used edge and stalls (see
``docs/benchmarks.md``). ``τmin = τmax / (2 n)`` with ``n`` the number of cells of
the best path (before any arrival: the geodesic distance + 1), a simple form of
their ``p_best`` rule. ``τ0 = τmax`` at the start, so early iterations explore.
Both bounds are recomputed whenever a better path is found.

Iterations are numbered from 1 (the paper's "iteration times" of Table 3).

References
----------
Stützle, T., Hoos, H. H. "MAX-MIN ant system", Future Generation Computer
Systems 16(8), 2000.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError, PlanningError
from usvplan.plan.colony.ant import MODE_LFACO, ColonyWalk, WalkSettings, walk_colony
from usvplan.plan.colony.costs import move_costs
from usvplan.plan.colony.heuristic import (
    dead_end_cells,
    heuristic_field,
    index_to_go,
    time_to_go,
    unreachable_cells,
)
from usvplan.plan.colony.window import ColonyWindow, colony_window
from usvplan.plan.current import Water
from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH
from usvplan.plan.params import AcoParams, ConcreteHeuristic
from usvplan.types import Cell, CellPath, IterationRecord

logger = logging.getLogger(__name__)

FollowerIndex = Callable[[NDArray[np.int64]], float | None]
_INDEX_TOL = 1e-9


@dataclass(frozen=True, slots=True)
class AcoResult:
    """The outcome of a colony run.

    Attributes
    ----------
    cells : CellPath or None
        The best path found (grid cells, start to goal), None when no ant arrived.
    best_index : float or None
        Its comprehensive index S = a L + b T (eq. 13).
    length_cells : float or None
        Its length in cell units (eq. 15).
    turns : int or None
        Its number of turning points (eq. 16).
    best_iteration : int or None
        The iteration (from 1) in which it was first found.
    history : tuple of IterationRecord
        One record per completed iteration.
    arrival_rate : float
        Share of the last iteration's ants that reached the goal.
    interrupted : bool
        True when a KeyboardInterrupt stopped the run early.
    runtime_s : float
        Wall time of the run, seconds (set-up included).
    closed_cells : int
        Free cells closed to the ants before the run (dead ends, unreachable).
    length_m : float or None
        The best path's length in metres (when the colony was given :class:`Water`).
    time_s : float or None
        Its travel time at the planned speed through the water, in the current if any.
    move_time_s : (n - 1,) float64 or None
        The time of each of its moves, seconds (summing to ``time_s``).
    colony_cells : int
        Cells the colony's per-cell state covered: the start's water and a rim
        (:mod:`usvplan.plan.colony.window`), not the whole chart.
    """

    cells: CellPath | None
    best_index: float | None
    length_cells: float | None
    turns: int | None
    best_iteration: int | None
    history: tuple[IterationRecord, ...]
    arrival_rate: float
    interrupted: bool
    runtime_s: float
    closed_cells: int = 0
    length_m: float | None = None
    time_s: float | None = None
    move_time_s: NDArray[np.float64] | None = None
    colony_cells: int = 0


@dataclass(frozen=True, slots=True)
class ColonyRule:
    """How a colony variant walks and updates pheromone (LF-ACO or a baseline).

    Attributes
    ----------
    walk : WalkSettings
        The per-step rule.
    evaporation, deposit : float
        ρ and Q.
    weight_length, weight_turns : float
        a, b of the index S (eq. 13); the classic ant-cycle deposit Q / L_k is a = 1, b = 0.
    enhancement : float
        δ; 0 disables eq. 2-3.
    mmas : bool
        Clamp to [τmin, τmax] (eq. 17); False leaves pheromone unbounded.
    tau0, tau_min, tau_max : float or None
        Fixed values; None = automatic (module docstring). Without ``mmas``
        ``tau0`` None means 1.
    heuristic : {"index", "geodesic", "paper"}
        Which d(j, E) (never ``"auto"``: :meth:`AcoParams.heuristic_for` decides first).
    close_dead_ends : bool
        Close proven dead ends before the run.
    """

    walk: WalkSettings
    evaporation: float
    deposit: float
    weight_length: float
    weight_turns: float
    enhancement: float
    mmas: bool
    tau0: float | None
    tau_min: float | None
    tau_max: float | None
    heuristic: ConcreteHeuristic
    close_dead_ends: bool


def lfaco_rule(params: AcoParams, max_steps: int) -> ColonyRule:
    """The colony rule of LF-ACO for ``params`` (``heuristic="auto"``: one vessel's)."""
    walk = WalkSettings(
        alpha=params.alpha,
        beta=params.beta,
        xi=params.xi,
        psi=params.psi,
        straight_bonus=params.straight_bonus,
        mode=MODE_LFACO,
        use_coordination=params.use_coordination,
        max_steps=max_steps,
        weight_length=params.weight_length,
        weight_turns=params.weight_turns,
        trap_budget=params.trap_budget,
    )
    return ColonyRule(
        walk=walk,
        evaporation=params.evaporation,
        deposit=params.deposit,
        weight_length=params.weight_length,
        weight_turns=params.weight_turns,
        enhancement=params.enhancement,
        mmas=True,
        tau0=params.tau0,
        tau_min=params.tau_min,
        tau_max=params.tau_max,
        heuristic=params.heuristic_for(1),
        close_dead_ends=params.close_dead_ends,
    )


# ---------------------------------------------------------------- pheromone update


@kernel
def _direction_of(dr: int, dc: int) -> int:
    for d in range(8):
        if DIRECTIONS_RC[d, 0] == dr and DIRECTIONS_RC[d, 1] == dc:
            return d
    return -1


@kernel
def _add_on_path(
    tau: NDArray[np.float64],
    cells: NDArray[np.int32],
    lo: int,
    hi: int,
    amount: float,
) -> None:
    for i in range(lo, hi - 1):
        r = cells[i, 0]
        c = cells[i, 1]
        d = _direction_of(cells[i + 1, 0] - r, cells[i + 1, 1] - c)
        tau[r, c, d] += amount


@kernel
def _clamp_path(
    tau: NDArray[np.float64], cells: NDArray[np.int32], lo: int, hi: int, tmin: float, tmax: float
) -> None:
    for i in range(lo, hi - 1):
        r = cells[i, 0]
        c = cells[i, 1]
        d = _direction_of(cells[i + 1, 0] - r, cells[i + 1, 1] - c)
        v = tau[r, c, d]
        if v > tmax:
            tau[r, c, d] = tmax
        elif v < tmin:
            tau[r, c, d] = tmin


@kernel
def _update_pheromone(
    tau: NDArray[np.float64],
    cells: NDArray[np.int32],
    offsets: NDArray[np.int64],
    deposit_per_ant: NDArray[np.float64],
    best_k: int,
    best_extra: float,
    worst_k: int,
    worst_take: float,
    rho: float,
    tmin: float,
    tmax: float,
) -> None:
    """Eq. 9-14 and 17 in place: evaporate, deposit, enhance, clamp."""
    flat = tau.reshape(-1)
    keep = 1.0 - rho
    for i in range(flat.shape[0]):
        v = flat[i] * keep
        if v < tmin:
            v = tmin
        elif v > tmax:
            v = tmax
        flat[i] = v
    m = deposit_per_ant.shape[0]
    for k in range(m):
        if deposit_per_ant[k] > 0.0:
            _add_on_path(tau, cells, offsets[k], offsets[k + 1], deposit_per_ant[k])
    if best_k >= 0 and best_extra != 0.0:
        _add_on_path(tau, cells, offsets[best_k], offsets[best_k + 1], best_extra)
    if worst_k >= 0 and worst_take != 0.0:
        _add_on_path(tau, cells, offsets[worst_k], offsets[worst_k + 1], -worst_take)
    for k in range(m):
        if deposit_per_ant[k] > 0.0 or k == best_k or k == worst_k:
            _clamp_path(tau, cells, offsets[k], offsets[k + 1], tmin, tmax)


# ---------------------------------------------------------------- the colony


def _check_inputs(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_] | None,
    start: Cell,
    goal: Cell,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    if occ.ndim != 2 or occ.size == 0:
        raise ParameterError(f"occupancy must be a non-empty 2-D grid, got shape {occ.shape}")
    if coordination is None:
        coord = np.zeros_like(occ)
    else:
        coord = np.ascontiguousarray(coordination, dtype=np.bool_)
        if coord.shape != occ.shape:
            raise ParameterError(
                f"coordination grid has shape {coord.shape}, occupancy {occ.shape}"
            )
    rows, cols = occ.shape
    for name, cell in (("start", start), ("goal", goal)):
        if not (0 <= cell.row < rows and 0 <= cell.col < cols):
            raise PlanningError(
                f"{name} cell ({cell.row}, {cell.col}) is off the {rows}x{cols} grid; "
                f"choose a row in 0..{rows - 1} and a column in 0..{cols - 1}"
            )
        if occ[cell.row, cell.col]:
            raise PlanningError(
                f"{name} cell ({cell.row}, {cell.col}) is an obstacle; choose a water cell"
            )
    return occ, coord


def run_colony(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_] | None,
    start: Cell,
    goal: Cell,
    rule: ColonyRule | Callable[[int], ColonyRule],
    *,
    ants: int,
    iterations: int,
    rng: np.random.Generator | int | None,
    follower_index: FollowerIndex | None = None,
    on_iteration: Callable[[IterationRecord], None] | None = None,
    water: Water | None = None,
) -> AcoResult:
    """Run an ant colony variant (shared by LF-ACO and the classic ACA baseline).

    ``rule`` may be a function of the number of open cells (to size ``max_steps``).
    Other arguments as :func:`plan_leader`.
    """
    t0 = time.perf_counter()
    occ, coord = _check_inputs(occupancy, coordination, start, goal)
    free_all = int((~occ).sum())
    win = colony_window(occ, (start.row, start.col), (goal.row, goal.col))
    if win is None:
        raise PlanningError(
            f"goal cell ({goal.row}, {goal.col}) cannot be reached from start cell "
            f"({start.row}, {start.col}) through water; pick both in the same water region"
        )
    # every per-cell array below covers the window only (the results are the chart's)
    flowing = water is not None and water.flowing
    occ, coord = win.crop(occ), win.crop(coord)
    if water is not None:
        water = replace(water, current_mps=win.crop(water.current_mps))
    costs = move_costs(water, occ) if water is not None and flowing else None
    rng = np.random.default_rng(rng)
    start_rc = win.to_window((start.row, start.col))
    goal_rc = win.to_window((goal.row, goal.col))
    outside = free_all - int((~occ).sum())  # free cells outside: water the start cannot reach

    # d(j, E) and reachability; the geodesic field is needed either way for the check
    first = rule if isinstance(rule, ColonyRule) else rule(free_all)
    use_coord = first.walk.use_coordination
    geo = heuristic_field("geodesic", occ, coord, goal_rc, use_coordination=use_coord)
    if not math.isfinite(geo[start_rc]):
        raise PlanningError(
            f"goal cell ({goal.row}, {goal.col}) cannot be reached from start cell "
            f"({start.row}, {start.col}) through water; pick both in the same water region"
        )
    # in a current the length index is the time index (still-water cells): time-to-go
    reach = geo if costs is None else time_to_go(occ, coord, goal_rc, costs,
                                                 use_coordination=use_coord)  # fmt: skip
    if not math.isfinite(reach[start_rc]):
        raise PlanningError(
            f"goal cell ({goal.row}, {goal.col}) cannot be reached from start cell "
            f"({start.row}, {start.col}) at {water.water_speed_mps if water else 0:g} m/s "
            "through the water: the current is faster than the vessel on every way there"
        )
    if first.heuristic == "geodesic":
        dist = reach
    elif first.heuristic == "index":
        dist = index_to_go(
            occ, coord, goal_rc, weight_length=first.weight_length,
            weight_turns=first.weight_turns, use_coordination=use_coord, move_cost=costs,
        )  # fmt: skip
    else:
        dist = heuristic_field("paper", occ, coord, goal_rc, use_coordination=use_coord)
    if first.close_dead_ends:
        closed = dead_end_cells(
            occ, coord, start_rc, goal_rc, use_coordination=use_coord,
            closed=unreachable_cells(reach, occ),
        )  # fmt: skip
        n_closed = int(closed.sum()) + outside
    else:
        closed = np.zeros_like(occ)
        n_closed = 0
    open_cells = free_all - n_closed
    rule = rule if isinstance(rule, ColonyRule) else rule(open_cells)
    logger.debug("colony: %d open cells, %d closed as dead ends; state on %d of the chart's "
                 "%d cells", open_cells, n_closed, win.cells, np.size(occupancy))

    # pheromone bounds and initial value (eq. 17)
    a, b = rule.weight_length, rule.weight_turns
    q_dep, rho = rule.deposit, rule.evaporation

    def bounds(s_best: float, n_cells: int) -> tuple[float, float]:
        if not rule.mmas:
            return 0.0, math.inf
        tmax = rule.tau_max if rule.tau_max is not None else ants * q_dep / (rho * s_best)
        tmin = rule.tau_min if rule.tau_min is not None else tmax / (2.0 * n_cells)
        return (min(tmin, 0.5 * tmax), tmax) if rule.tau_min is None else (tmin, tmax)

    s_est = max(a * float(reach[start_rc]), 1e-9) if a > 0 else max(b, 1e-9)
    tmin, tmax = bounds(s_est, int(math.ceil(geo[start_rc])) + 1)
    if rule.tau0 is not None:
        tau0 = rule.tau0
    else:
        tau0 = tmax if rule.mmas else 1.0
    tau = np.full((*occ.shape, 8), float(tau0), dtype=np.float64)
    stamp = np.zeros(occ.shape, dtype=np.int64)

    history: list[IterationRecord] = []
    best_cells: NDArray[np.int64] | None = None
    best_s: float | None = None
    best_len: float | None = None
    best_turns: int | None = None
    best_iter: int | None = None
    interrupted = False
    completed: tuple[NDArray[np.int64] | None, float | None, float | None, int | None,
                     int | None] = (None, None, None, None, None)  # fmt: skip
    try:
        for it in range(1, iterations + 1):
            seeds = rng.integers(0, np.iinfo(np.uint64).max, size=ants, dtype=np.uint64,
                                 endpoint=True)  # fmt: skip
            walk = walk_colony(occ, coord, closed, dist, tau, start_rc, goal_rc, seeds,
                               rule.walk, stamp=stamp, mark0=1 + (it - 1) * ants,
                               move_cost=costs)  # fmt: skip
            record, it_best, it_worst, s_all = _score(walk, a, b, it, win)
            deposit = np.zeros(ants, dtype=np.float64)
            best_extra = 0.0
            worst_take = 0.0
            if it_best >= 0:
                deposit[walk.arrived] = q_dep / s_all[walk.arrived]  # eq. 12-13
                s_b = float(s_all[it_best])
                if best_s is None or s_b < best_s - _INDEX_TOL:
                    best_s = s_b
                    best_cells = win.to_chart(walk.path(it_best))
                    best_len = float(walk.length_cells[it_best])
                    best_turns = int(walk.turns[it_best])
                    best_iter = it
                    tmin, tmax = bounds(best_s, best_cells.shape[0])
                if follower_index is not None:
                    f_k = follower_index(win.to_chart(walk.path(it_best)))
                    if f_k is not None and f_k > 0 and math.isfinite(f_k):
                        best_extra += q_dep / f_k  # eq. 12, 14
                s_w = float(s_all[it_worst])
                if rule.enhancement > 0 and s_w > s_b + _INDEX_TOL:
                    arrived_s = s_all[walk.arrived]
                    n_best = int(np.count_nonzero(np.abs(arrived_s - s_b) <= _INDEX_TOL))
                    n_worst = int(np.count_nonzero(np.abs(arrived_s - s_w) <= _INDEX_TOL))
                    q_t = (n_best / n_worst) * (s_w / s_b)  # eq. 2-3
                    best_extra += rule.enhancement * q_t
                    worst_take = rule.enhancement * q_t
            _update_pheromone(
                tau, walk.cells_rc, walk.offsets, deposit,
                it_best if best_extra else -1, best_extra,
                it_worst if worst_take else -1, worst_take, rho, tmin, tmax,
            )  # fmt: skip
            history.append(record)
            completed = (best_cells, best_s, best_len, best_turns, best_iter)
            if on_iteration is not None:
                on_iteration(record)
    except KeyboardInterrupt:
        interrupted = True
        # the result holds completed iterations only, so the best is one of theirs
        best_cells, best_s, best_len, best_turns, best_iter = completed
        logger.warning(
            "colony interrupted after %d iterations; keeping the best path", len(history)
        )
    length_m, time_s, move_time_s = _timing(
        None if best_cells is None else best_cells - np.array([win.r0, win.c0]), water, costs
    )
    return AcoResult(
        cells=None if best_cells is None else CellPath(best_cells),
        best_index=best_s,
        length_cells=best_len,
        turns=best_turns,
        best_iteration=best_iter,
        history=tuple(history),
        arrival_rate=history[-1].arrival_rate if history else 0.0,
        interrupted=interrupted,
        runtime_s=time.perf_counter() - t0,
        closed_cells=n_closed,
        length_m=length_m,
        time_s=time_s,
        move_time_s=move_time_s,
        colony_cells=win.cells,
    )


def _timing(
    cells: NDArray[np.int64] | None, water: Water | None, costs: NDArray[np.float32] | None
) -> tuple[float | None, float | None, NDArray[np.float64] | None]:
    """Length (m), time (s) and per-move times (s) of a path at the planned water speed."""
    if cells is None or water is None:
        return None, None, None
    steps = np.diff(cells, axis=0)
    dirs = np.array([_direction_of(int(dr), int(dc)) for dr, dc in steps], dtype=np.int64)
    length_m = float(STEP_LENGTH[dirs].sum()) * water.cell_size_m if dirs.size else 0.0
    if costs is None:
        index = STEP_LENGTH[dirs]
    else:
        index = costs[cells[:-1, 0], cells[:-1, 1], dirs].astype(np.float64)
    move_time_s = index * water.cell_size_m / water.water_speed_mps
    return length_m, float(move_time_s.sum()), move_time_s


def _score(
    walk: ColonyWalk, a: float, b: float, iteration: int, win: ColonyWindow
) -> tuple[IterationRecord, int, int, NDArray[np.float64]]:
    """Index S_k of every ant (eq. 13), the iteration's best and worst, and its record.

    In a current the length L_k is the walk's time index (still-water cells). The
    record's cells are in the chart's frame (the walk's in the window's).
    """
    span = walk.length_cells if walk.cost_cells is None else walk.cost_cells
    s_all = a * span + b * walk.turns.astype(np.float64)
    arrived = walk.arrived
    n_arr = int(arrived.sum())
    if n_arr == 0:
        record = IterationRecord(iteration, None, None, None, None, 0, walk.ants, walk.ants)
        return record, -1, -1, s_all
    masked = np.where(arrived, s_all, np.inf)
    k_best = int(np.argmin(masked))
    k_worst = int(np.argmax(np.where(arrived, s_all, -np.inf)))
    record = IterationRecord(
        iteration=iteration,
        best_index=float(s_all[k_best]),
        mean_index=float(s_all[arrived].mean()),
        best_length=float(walk.length_cells[k_best]),
        best_turns=int(walk.turns[k_best]),
        arrived=n_arr,
        dead=walk.ants - n_arr,
        ants=walk.ants,
        best_cells_rc=win.to_chart(walk.path(k_best)),
    )
    return record, k_best, k_worst, s_all


def plan_leader(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_] | None,
    start: Cell,
    goal: Cell,
    params: AcoParams,
    *,
    rng: np.random.Generator | int | None,
    follower_index: FollowerIndex | None = None,
    on_iteration: Callable[[IterationRecord], None] | None = None,
    water: Water | None = None,
) -> AcoResult:
    """Plan the leader's path with the improved ant colony (paper 3, Algorithm 1).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    coordination : (rows, cols) bool or None
        The T^h cells (free cells 4-adjacent to an obstacle); None = no T^h cells.
    start, goal : Cell
        Start and goal cells (grid frame).
    params : AcoParams
        Colony parameters; ``heuristic="auto"`` plans for a lone vessel (geodesic
        d(j, E)); :func:`usvplan.plan.fleet.orchestrate.plan_fleet` makes it concrete first.
    rng : numpy.random.Generator or int or None
        Source of all randomness (normalised by ``numpy.random.default_rng``).
        The same grid, parameters and seed give the same path.
    follower_index : callable, optional
        ``follower_index(cells_rc) -> F_k or None``: the followers' summed
        length + turns (eq. 14) when the leader takes the path ``cells_rc``
        ``(n, 2)`` int64; the iteration-best leader deposits ``Q / F_k`` more.
    on_iteration : callable, optional
        Called with each iteration's :class:`~usvplan.types.IterationRecord`.
    water : Water, optional
        The current and the vessel's planned speed through the water
        (:func:`usvplan.plan.current.water_of`). With a nonzero current the colony
        minimises travel time (issue 19): the length index L (eq. 13, 15) becomes the
        time index, each move costing ``l V / g`` still-water cells (``g`` the ground
        speed along it, the vessel crabbing), a move the vessel cannot make good is
        blocked, and the geodesic and index heuristics become times to go. Given at
        all, the result reports ``length_m``, ``time_s`` and ``move_time_s``. None or
        still water: the paper's colony, unchanged.

    Returns
    -------
    AcoResult
        The best path, its metrics and the convergence history.

    Raises
    ------
    PlanningError
        Start or goal off the grid or on an obstacle, or the goal unreachable.
    ParameterError
        Inconsistent grids.

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool); occ[1:4, 2] = True
    >>> res = plan_leader(occ, None, Cell(2, 0), Cell(2, 4), AcoParams(ants=10, iterations=5),
    ...                   rng=0)
    >>> res.cells.start, res.cells.end, res.arrival_rate > 0
    (Cell(row=2, col=0), Cell(row=2, col=4), True)
    """
    if not isinstance(params, AcoParams):
        raise ParameterError(f"params must be AcoParams, got {type(params).__name__}")

    def rule(open_cells: int) -> ColonyRule:
        steps = params.max_steps if params.max_steps is not None else max(open_cells, 1)
        return lfaco_rule(params, steps)

    return run_colony(
        occupancy, coordination, start, goal, rule, ants=params.ants,
        iterations=params.iterations, rng=rng, follower_index=follower_index,
        on_iteration=on_iteration, water=water,
    )  # fmt: skip


__all__ = [
    "AcoParams",
    "AcoResult",
    "ColonyRule",
    "lfaco_rule",
    "plan_leader",
    "run_colony",
]
