"""The ant walk of the colony (paper 3.2.2-3.2.3), compiled.

One ant starts on the start cell and moves cell by cell on the 8-grid until it
reaches the goal or has no allowed move (it dies). A move is allowed when
:func:`usvplan.plan.moves.move_allowed` says so (no corner cutting, the T^h
rule), the target is not on the ant's tabu list (the cells it has visited), the
target is not closed (a proven dead end, see :mod:`usvplan.plan.colony.heuristic`) and
its distance to the goal is finite. The next cell is drawn by the roulette wheel
of eq. 4, ``p ∝ τ^α η^β``, with pheromone ``τ`` on directed edges
``(row, col, direction)``.

Heuristic ``η`` (DESIGN.md, LF-ACO):

- ``MODE_LFACO``: ``η = φ + r`` (eq. 6). ``φ = ξ |MAX − d(j,E)| / (MAX − MIN + Lgrid) + ψ``
  (eq. 7) where MAX and MIN are the largest and smallest ``d`` over the allowed
  candidates of this step; ``r = U`` when the move keeps the previous direction
  and ``U / (√2 Lgrid)`` otherwise (eq. 8). On the first move there is no previous
  direction and every candidate gets ``r = U`` (no turn can be made there).
- ``MODE_CLASSIC``: ``η = 1 / d(j, E)`` (eq. 5), the classic ant colony.

``d`` is whatever distance-to-goal array the caller passes (Euclidean as in the
paper, or geodesic), in cell units with ``Lgrid = 1``; or a per-heading
cost-to-go ``V[row, col, k]`` of the index ``a L + b T`` (eq. 13), in which case
the move in direction ``k`` is rated by ``d = a step_k + b [k turns] + V[j, k]``,
the least index of the whole trip left if the ant takes that move. When the goal
itself is an allowed candidate the ant steps onto it without a draw (for eq. 5,
``η`` is infinite there; for eq. 6 it is the largest).

In a current (issue 19, item 2) the caller passes per-move costs, the time index of
each move in still-water cells (:func:`usvplan.plan.colony.costs.move_costs`): a move with an
infinite cost (the vessel cannot make it good against the current) is not a candidate,
``d`` is then a time-to-go field and a candidate is rated by its move's cost plus the
time-to-go of its cell (``a cost + b [turn] + V[j, k]`` per heading), and each walk's
summed cost is its time index. Without costs the walk is the paper's, operation for
operation.

Trap test (optional, ``trap_budget > 0``): when the open neighbours of the
ant's cell (water, not closed, not tabu) fall into separate runs around it, the
runs holding candidates are flood-filled in turn, one cell each; runs that meet
are one region, and a region whose flood ends without reaching the goal is a
pocket the tabu list has sealed: its moves are dropped. The flood stops when a
single region is left or after ``trap_budget`` cells. Ants then die only where
the budget ran out (these are the cells "from which the goal is unreachable
without revisiting tabu cells", found as the ant walks).

Randomness: each ant gets one ``uint64`` seed drawn by the caller from its
``numpy.random.Generator``. Inside the walk a splitmix64 counter generator
(Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
OOPSLA 2014) turns it into uniform doubles ``(z >> 11) * 2**-53``, one per
roulette draw. ``tests/reference_ant.py`` keeps a plain-Python walk that reproduces
the kernel bit for bit.

References
----------
Dorigo, M., Maniezzo, V., Colorni, A. "Ant system: optimization by a colony of
cooperating agents", IEEE Trans. SMC-B 26(1), 1996.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH, move_allowed

MODE_LFACO = 0
MODE_CLASSIC = 1

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
_MASK64 = (1 << 64) - 1
_SQRT2 = math.sqrt(2.0)
# still water: a writeable float32 array like move_costs' (a read-only one would compile apart)
_NO_COST = np.zeros((1, 1, 8), dtype=np.float32)


@dataclass(frozen=True, slots=True)
class WalkSettings:
    """The per-step rule of an ant walk.

    Attributes
    ----------
    alpha, beta : float
        Weights of pheromone and heuristic in eq. 4.
    xi, psi : float
        Distance factor ξ and correction ψ of eq. 7 (``MODE_LFACO`` only).
    straight_bonus : float
        U of eq. 8 (``MODE_LFACO`` only).
    mode : int
        ``MODE_LFACO`` (η = φ + r, eq. 6) or ``MODE_CLASSIC`` (η = 1/d, eq. 5).
    use_coordination : bool
        Apply the T^h rule to diagonal moves.
    max_steps : int
        An ant that has made this many moves without arriving dies.
    weight_length, weight_turns : float
        a, b of eq. 13; used only with a per-heading cost-to-go field (below).
    trap_budget : int
        0: no trap test. Otherwise, when the ant's open neighbours fall into
        separate runs, drop the moves into regions its tabu list has sealed off
        from the goal (flood fill of at most this many cells a step; module docstring).
    """

    alpha: float
    beta: float
    xi: float = 10.0
    psi: float = 1.0
    straight_bonus: float = 5.0
    mode: int = MODE_LFACO
    use_coordination: bool = True
    max_steps: int = 1_000_000
    weight_length: float = 1.0
    weight_turns: float = 1.0
    trap_budget: int = 0

    def __post_init__(self) -> None:
        if self.trap_budget < 0:
            raise ValueError(f"trap_budget must be >= 0, got {self.trap_budget}")
        if self.mode not in (MODE_LFACO, MODE_CLASSIC):
            raise ValueError(f"walk mode must be {MODE_LFACO} or {MODE_CLASSIC}, got {self.mode}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")


@dataclass(frozen=True, slots=True)
class ColonyWalk:
    """The walks of one iteration's ants.

    Attributes
    ----------
    cells_rc : (N, 2) int32
        Every ant's cells, ant after ant (start included; dead ants' cells too).
    offsets : (m + 1,) int64
        Ant ``k``'s cells are ``cells_rc[offsets[k]:offsets[k + 1]]``.
    arrived : (m,) bool
        Whether ant ``k`` reached the goal.
    length_cells : (m,) float64
        Length of each walk in cell units (eq. 15, Lgrid = 1).
    turns : (m,) int64
        Number of direction changes of each walk (eq. 16).
    cost_cells : (m,) float64 or None
        With move costs (a current): each walk's time index in still-water cells, the sum
        of its moves' costs; None in still water (the index is the length).
    """

    cells_rc: NDArray[np.int32]
    offsets: NDArray[np.int64]
    arrived: NDArray[np.bool_]
    length_cells: NDArray[np.float64]
    turns: NDArray[np.int64]
    cost_cells: NDArray[np.float64] | None = None

    @property
    def ants(self) -> int:
        """Number of ants."""
        return int(self.arrived.shape[0])

    def path(self, k: int) -> NDArray[np.int32]:
        """Cells ``(n, 2)`` (row, col) of ant ``k``."""
        return self.cells_rc[self.offsets[k] : self.offsets[k + 1]]


# ---------------------------------------------------------------- compiled core


@kernel
def _splitmix_next(state: np.uint64) -> tuple[np.uint64, float]:
    """Advance a splitmix64 state; return the new state and a double in [0, 1)."""
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return state, float(z >> _S11) * _INV53


@kernel
def _is_open(
    occupancy: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    stamp: NDArray[np.int64],
    ant_mark: int,
    r: int,
    c: int,
) -> bool:
    """A cell an ant may still use: on the grid, water, not closed, not tabu, reaches the goal."""
    rows, cols = occupancy.shape
    if r < 0 or c < 0 or r >= rows or c >= cols:
        return False
    if occupancy[r, c] or closed[r, c] or stamp[r, c] == ant_mark:
        return False
    return math.isfinite(dist[r, c, 0])


@kernel
def _find(parent: NDArray[np.int64], g: int) -> int:
    while parent[g] != g:
        g = parent[g]
    return g


@kernel
def _trap_filter(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    stamp: NDArray[np.int64],
    ant_mark: int,
    r: int,
    c: int,
    goal_r: int,
    goal_c: int,
    use_coordination: bool,
    cand_dir: NDArray[np.int64],
    cand_d: NDArray[np.float64],
    k: int,
    seen: NDArray[np.int64],
    epoch: NDArray[np.int64],
    queues: NDArray[np.int64],
    budget: int,
) -> int:
    """Drop candidates that lead into a pocket the ant's tabu list has sealed off.

    The open neighbours of ``(r, c)`` form runs around it; runs holding
    candidates are flooded in turn, one cell each, through open cells. Runs
    that meet are one region. A region whose flood ends without the goal is a
    pocket: its candidates are dropped. Stops when one region is left, or
    after ``budget`` flooded cells (then no further candidate is dropped).
    Returns the new number of candidates (kept in their order).
    """
    rows, cols = occupancy.shape
    ring_open = np.zeros(8, dtype=np.bool_)
    group = np.full(8, -1, dtype=np.int64)
    first_shut = -1
    for p in range(8):
        ring_open[p] = _is_open(occupancy, closed, dist, stamp, ant_mark,
                                r + DIRECTIONS_RC[p, 0], c + DIRECTIONS_RC[p, 1])  # fmt: skip
        if not ring_open[p] and first_shut < 0:
            first_shut = p
    if first_shut < 0:
        return k
    ng = 0
    for i in range(1, 9):
        p = (first_shut + i) % 8
        if ring_open[p]:
            q = (p + 7) % 8
            if ring_open[q] and group[q] >= 0:
                group[p] = group[q]
            else:
                group[p] = ng
                ng += 1
    has_cand = np.zeros(4, dtype=np.bool_)
    for i in range(k):
        has_cand[group[cand_dir[i]]] = True
    n_cand_groups = 0
    for g in range(ng):
        if has_cand[g]:
            n_cand_groups += 1
    if n_cand_groups <= 1:
        return k
    epoch[0] += 1
    base = epoch[0] * 4
    parent = np.arange(4, dtype=np.int64)
    has_goal = np.zeros(4, dtype=np.bool_)
    head = np.zeros(4, dtype=np.int64)
    tail = np.zeros(4, dtype=np.int64)
    cap = queues.shape[1]
    for p in range(8):
        if ring_open[p] and has_cand[group[p]]:
            g = group[p]
            rr = r + DIRECTIONS_RC[p, 0]
            cc = c + DIRECTIONS_RC[p, 1]
            seen[rr, cc] = base + g
            queues[g, tail[g]] = rr * cols + cc
            tail[g] += 1
            if rr == goal_r and cc == goal_c:
                has_goal[g] = True
    pops = 0
    exhausted = np.zeros(4, dtype=np.bool_)
    roots = np.zeros(4, dtype=np.int64)
    while True:
        # regions: roots of the candidate runs; a pocket is exhausted and goal-free
        for g in range(4):
            exhausted[g] = True
        for g in range(ng):
            if has_cand[g] and head[g] < tail[g]:
                exhausted[_find(parent, g)] = False
        live = 0
        n_roots = 0
        for g in range(ng):
            if not has_cand[g]:
                continue
            root = _find(parent, g)
            duplicate = False
            for j in range(n_roots):
                if roots[j] == root:
                    duplicate = True
            if not duplicate:
                roots[n_roots] = root
                n_roots += 1
                if has_goal[root] or not exhausted[root]:
                    live += 1
        if live <= 1 or pops >= budget:
            break
        progressed = False
        for g in range(ng):
            if not has_cand[g] or head[g] >= tail[g]:
                continue
            item = queues[g, head[g]]
            head[g] += 1
            pops += 1
            progressed = True
            xr = item // cols
            xc = item - xr * cols
            for d in range(8):
                if not move_allowed(occupancy, coordination, xr, xc, d, use_coordination):
                    continue
                yr = xr + DIRECTIONS_RC[d, 0]
                yc = xc + DIRECTIONS_RC[d, 1]
                if not _is_open(occupancy, closed, dist, stamp, ant_mark, yr, yc):
                    continue
                label = seen[yr, yc]
                if label >= base:
                    a = _find(parent, g)
                    b = _find(parent, label - base)
                    if a != b:
                        parent[b] = a
                        has_goal[a] = has_goal[a] or has_goal[b]
                    continue
                seen[yr, yc] = base + g
                if tail[g] < cap:
                    queues[g, tail[g]] = yr * cols + yc
                    tail[g] += 1
                else:
                    pops = budget
                if yr == goal_r and yc == goal_c:
                    root = _find(parent, g)
                    has_goal[root] = True
        if not progressed:
            break
    for g in range(4):
        exhausted[g] = True
    for g in range(ng):
        if has_cand[g] and head[g] < tail[g]:
            exhausted[_find(parent, g)] = False
    kept = 0
    for i in range(k):
        root = _find(parent, group[cand_dir[i]])
        if exhausted[root] and not has_goal[root]:
            continue
        cand_dir[kept] = cand_dir[i]
        cand_d[kept] = cand_d[i]
        kept += 1
    return kept


@kernel
def _walk_one(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    tau: NDArray[np.float64],
    stamp: NDArray[np.int64],
    ant_mark: int,
    start_r: int,
    start_c: int,
    goal_r: int,
    goal_c: int,
    seed: np.uint64,
    alpha: float,
    beta: float,
    xi: float,
    psi: float,
    straight_bonus: float,
    mode: int,
    use_coordination: bool,
    max_steps: int,
    weight_length: float,
    weight_turns: float,
    trap_budget: int,
    move_cost: NDArray[np.float32],
    use_cost: bool,
    seen: NDArray[np.int64],
    epoch: NDArray[np.int64],
    queues: NDArray[np.int64],
    out_rc: NDArray[np.int32],
    out_start: int,
) -> tuple[int, bool, float, int, float]:
    """Walk one ant, writing its cells into ``out_rc[out_start:]``.

    Returns (number of cells, arrived, length, turns, cost). ``stamp`` is the tabu
    list of all ants: a cell is tabu for this ant when ``stamp == ant_mark``.
    ``out_rc`` must have room for ``max_steps + 1`` cells after ``out_start``.
    With ``use_cost`` (a current) a move's cost is ``move_cost[r, c, d]`` instead of
    its length (``inf``: blocked), and a candidate is rated by that cost plus the
    cost-to-go of its cell; ``cost`` is the walk's summed move costs (its length
    without).
    """
    state = seed
    r = start_r
    c = start_c
    stamp[r, c] = ant_mark
    out_rc[out_start, 0] = r
    out_rc[out_start, 1] = c
    n = 1
    prev_dir = -1
    length = 0.0
    cost = 0.0
    turns = 0
    cand_dir = np.empty(8, dtype=np.int64)
    cand_w = np.empty(8, dtype=np.float64)
    cand_d = np.empty(8, dtype=np.float64)
    per_heading = dist.shape[2] == 8
    while True:
        if r == goal_r and c == goal_c:
            return n, True, length, turns, cost
        if n > max_steps:
            return n, False, length, turns, cost
        k = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
        goal_dir = -1
        for d in range(8):
            if not move_allowed(occupancy, coordination, r, c, d, use_coordination):
                continue
            r2 = r + DIRECTIONS_RC[d, 0]
            c2 = c + DIRECTIONS_RC[d, 1]
            if stamp[r2, c2] == ant_mark or closed[r2, c2]:
                continue
            if use_cost:
                step = float(move_cost[r, c, d])
                if not math.isfinite(step):
                    continue  # the vessel cannot make this move good against the current
                if per_heading:
                    dj = dist[r2, c2, d] + weight_length * step
                    if prev_dir >= 0 and d != prev_dir:
                        dj = dj + weight_turns
                else:
                    dj = dist[r2, c2, 0] + step
                if not math.isfinite(dj):
                    continue
            elif per_heading:
                dj = dist[r2, c2, d]
                if not math.isfinite(dj):
                    continue
                dj = dj + weight_length * STEP_LENGTH[d]
                if prev_dir >= 0 and d != prev_dir:
                    dj = dj + weight_turns
            else:
                dj = dist[r2, c2, 0]
                if not math.isfinite(dj):
                    continue
            if r2 == goal_r and c2 == goal_c:
                goal_dir = d
            cand_dir[k] = d
            cand_d[k] = dj
            k += 1
        if k >= 2 and goal_dir < 0 and trap_budget > 0:
            k = _trap_filter(
                occupancy, coordination, closed, dist, stamp, ant_mark, r, c, goal_r, goal_c,
                use_coordination, cand_dir, cand_d, k, seen, epoch, queues, trap_budget,
            )  # fmt: skip
        if k == 0:
            return n, False, length, turns, cost
        if goal_dir >= 0:
            chosen = goal_dir
        else:
            dmax = 0.0
            span = 1.0
            if mode == 0:
                dmax = cand_d[0]
                dmin = cand_d[0]
                for i in range(1, k):
                    if cand_d[i] > dmax:
                        dmax = cand_d[i]
                    if cand_d[i] < dmin:
                        dmin = cand_d[i]
                span = dmax - dmin + 1.0
            total = 0.0
            for i in range(k):
                d = cand_dir[i]
                if mode == 0:
                    phi = xi * abs(dmax - cand_d[i]) / span + psi
                    if prev_dir < 0 or d == prev_dir:
                        rr = straight_bonus
                    else:
                        rr = straight_bonus / _SQRT2
                    eta = phi + rr
                else:
                    eta = 1.0 / cand_d[i]
                w = tau[r, c, d] ** alpha * eta**beta
                cand_w[i] = w
                total += w
            state, u = _splitmix_next(state)
            target = u * total
            chosen = cand_dir[k - 1]
            acc = 0.0
            for i in range(k):
                acc += cand_w[i]
                if target < acc:
                    chosen = cand_dir[i]
                    break
        if prev_dir >= 0 and chosen != prev_dir:
            turns += 1
        if chosen % 2 == 1:
            length += _SQRT2
        else:
            length += 1.0
        if use_cost:
            cost += float(move_cost[r, c, chosen])
        prev_dir = chosen
        r = r + DIRECTIONS_RC[chosen, 0]
        c = c + DIRECTIONS_RC[chosen, 1]
        stamp[r, c] = ant_mark
        out_rc[out_start + n, 0] = r
        out_rc[out_start + n, 1] = c
        n += 1


@kernel
def _walk_colony(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    tau: NDArray[np.float64],
    stamp: NDArray[np.int64],
    mark0: int,
    start_r: int,
    start_c: int,
    goal_r: int,
    goal_c: int,
    seeds: NDArray[np.uint64],
    alpha: float,
    beta: float,
    xi: float,
    psi: float,
    straight_bonus: float,
    mode: int,
    use_coordination: bool,
    max_steps: int,
    weight_length: float,
    weight_turns: float,
    trap_budget: int,
    move_cost: NDArray[np.float32],
    use_cost: bool,
) -> tuple[
    NDArray[np.int32], NDArray[np.int64], NDArray[np.bool_], NDArray[np.float64],
    NDArray[np.int64], NDArray[np.float64],
]:
    """Walk ``len(seeds)`` ants one after another; ant ``k`` uses tabu mark ``mark0 + k``."""
    m = seeds.shape[0]
    offsets = np.zeros(m + 1, dtype=np.int64)
    arrived = np.zeros(m, dtype=np.bool_)
    lengths = np.zeros(m, dtype=np.float64)
    turns = np.zeros(m, dtype=np.int64)
    costs = np.zeros(m, dtype=np.float64)
    cap = 4 * (max_steps + 1)
    limit = 8 * (occupancy.shape[0] + occupancy.shape[1]) + 64
    if cap > limit:
        cap = limit
    if cap < max_steps + 1:
        cap = max_steps + 1
    buf = np.empty((cap, 2), dtype=np.int32)
    used = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
    if trap_budget > 0:
        seen = np.zeros(occupancy.shape, dtype=np.int64)
        queues = np.empty((4, trap_budget + 16), dtype=np.int64)
    else:
        seen = np.zeros((1, 1), dtype=np.int64)
        queues = np.empty((4, 1), dtype=np.int64)
    epoch = np.zeros(1, dtype=np.int64)
    for k in range(m):
        if used + max_steps + 1 > buf.shape[0]:
            bigger = np.empty((max(2 * buf.shape[0], used + max_steps + 1), 2), dtype=np.int32)
            for i in range(used):  # element-wise: a slice copy compiles numba's shape errors
                bigger[i, 0] = buf[i, 0]
                bigger[i, 1] = buf[i, 1]
            buf = bigger
        n, ok, length, nturn, cost = _walk_one(
            occupancy, coordination, closed, dist, tau, stamp, mark0 + k,
            start_r, start_c, goal_r, goal_c, seeds[k], alpha, beta, xi, psi,
            straight_bonus, mode, use_coordination, max_steps, weight_length, weight_turns,
            trap_budget, move_cost, use_cost, seen, epoch, queues, buf, used,
        )  # fmt: skip
        used += n
        offsets[k + 1] = used
        arrived[k] = ok
        lengths[k] = length
        turns[k] = nturn
        costs[k] = cost
    return buf[:used].copy(), offsets, arrived, lengths, turns, costs


# ---------------------------------------------------------------- public wrappers


def _as_field(dist: NDArray[np.float64]) -> NDArray[np.float64]:
    """A distance field as (rows, cols, K) float64, K = 1 (per cell) or 8 (per heading)."""
    out = np.ascontiguousarray(dist, dtype=np.float64)
    return out[:, :, None] if out.ndim == 2 else out


def _check_arrays(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    tau: NDArray[np.float64],
) -> None:
    shape = occupancy.shape
    if occupancy.ndim != 2:
        raise ValueError(f"occupancy must be 2-D, got shape {occupancy.shape}")
    if dist.shape not in ((*shape, 1), (*shape, 8)):
        raise ValueError(f"dist must have shape {shape} or {(*shape, 8)}, got {dist.shape}")
    for name, arr in (("coordination", coordination), ("closed", closed)):
        if arr.shape != shape:
            raise ValueError(f"{name} has shape {arr.shape}, occupancy {shape}")
    if tau.shape != (*shape, 8):
        raise ValueError(f"tau must have shape {(*shape, 8)}, got {tau.shape}")


def walk_colony(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    tau: NDArray[np.float64],
    start_rc: tuple[int, int],
    goal_rc: tuple[int, int],
    seeds: NDArray[np.uint64],
    settings: WalkSettings,
    *,
    stamp: NDArray[np.int64] | None = None,
    mark0: int = 1,
    move_cost: NDArray[np.float32] | None = None,
) -> ColonyWalk:
    """Walk one iteration's ants with the compiled kernel.

    Parameters
    ----------
    occupancy, coordination, closed : (rows, cols) bool
        Obstacles, T^h cells, and free cells closed to ants (proven dead ends).
    dist : (rows, cols) or (rows, cols, 8) float64
        d(j, E), distance from each cell to the goal in cell units; ``inf`` = never
        entered. With a heading axis it is the cost-to-go ``V[j, k]`` of
        :func:`usvplan.plan.colony.heuristic.index_to_go`, and a move in direction ``k``
        is rated by ``d = a step_k + b [k turns] + V[j, k]``.
    tau : (rows, cols, 8) float64
        Pheromone on the directed edge leaving ``(row, col)`` in each direction.
    start_rc, goal_rc : (int, int)
        Start and goal cells (row, col).
    seeds : (m,) uint64
        One seed per ant, drawn from the caller's ``numpy.random.Generator``.
    settings : WalkSettings
        The step rule.
    stamp : (rows, cols) int64, optional
        Reusable tabu store; a cell is tabu for ant ``k`` when it holds ``mark0 + k``.
        Pass the same array with increasing ``mark0`` across iterations to skip
        clearing it. A fresh zero array when omitted.
    mark0 : int
        Tabu mark of the first ant (> 0 and larger than any mark in ``stamp``).
    move_cost : (rows, cols, 8) float32, optional
        With a current: the time index of every move in still-water cells
        (:func:`usvplan.plan.colony.costs.move_costs`; ``inf`` = blocked). A candidate is
        then rated by its move's cost plus ``dist`` of its cell (a time-to-go), and
        the walks' summed costs are returned. None: still water, the paper's rule.

    Returns
    -------
    ColonyWalk
        All ants' cells and outcomes.
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    coord = np.ascontiguousarray(coordination, dtype=np.bool_)
    clo = np.ascontiguousarray(closed, dtype=np.bool_)
    dst = _as_field(dist)
    if not (tau.dtype == np.float64 and tau.flags.c_contiguous):
        raise ValueError("tau must be a C-contiguous float64 array")
    _check_arrays(occ, coord, clo, dst, tau)
    if stamp is None:
        stamp = np.zeros(occ.shape, dtype=np.int64)
    if mark0 < 1:
        raise ValueError(f"mark0 must be >= 1, got {mark0}")
    seeds = np.ascontiguousarray(seeds, dtype=np.uint64)
    use_cost = move_cost is not None
    if move_cost is None:
        cost_arr = _NO_COST
    else:
        cost_arr = np.ascontiguousarray(move_cost, dtype=np.float32)
        if cost_arr.shape != (*occ.shape, 8):
            raise ValueError(f"move_cost must have shape {(*occ.shape, 8)}, got {cost_arr.shape}")
    cells, offsets, arrived, lengths, turns, costs = _walk_colony(
        occ, coord, clo, dst, tau, stamp, int(mark0),
        int(start_rc[0]), int(start_rc[1]), int(goal_rc[0]), int(goal_rc[1]), seeds,
        float(settings.alpha), float(settings.beta), float(settings.xi), float(settings.psi),
        float(settings.straight_bonus), int(settings.mode), bool(settings.use_coordination),
        int(settings.max_steps), float(settings.weight_length), float(settings.weight_turns),
        int(settings.trap_budget), cost_arr, use_cost,
    )  # fmt: skip
    return ColonyWalk(cells, offsets, arrived, lengths, turns, costs if use_cost else None)


def ant_walk(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    dist: NDArray[np.float64],
    tau: NDArray[np.float64],
    start_rc: tuple[int, int],
    goal_rc: tuple[int, int],
    seed: int,
    settings: WalkSettings,
) -> tuple[NDArray[np.int64], bool]:
    """One ant's walk with the compiled kernel; the twin of ``tests/reference_ant.py``.

    Arguments as :func:`walk_colony` with a single ``seed`` (an unsigned 64-bit integer).

    Returns
    -------
    cells_rc : (n, 2) int64
        The ant's cells, start first.
    arrived : bool
        Whether it reached the goal.

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> cells, ok = ant_walk(occ, np.zeros_like(occ), np.zeros_like(occ),
    ...                      np.zeros((3, 3)), np.ones((3, 3, 8)), (0, 0), (2, 2), 7,
    ...                      WalkSettings(alpha=1.0, beta=3.0))
    >>> ok, len(cells)
    (True, 5)
    """
    walk = walk_colony(
        occupancy, coordination, closed, dist, tau, start_rc, goal_rc,
        np.array([seed], dtype=np.uint64), settings,
    )  # fmt: skip
    return walk.path(0).astype(np.int64), bool(walk.arrived[0])
