"""Distance-to-goal fields for the ant heuristic, and dead-end closure.

The paper's heuristic (eq. 5-7) uses d(j, E), the Euclidean distance from a
candidate cell to the goal. On large charts that lures ants into bays and side
channels that point at the goal but do not lead there; they die in the dead
end (paper 6.4). Two fixes, measured in ``docs/benchmarks.md``:

- :func:`geodesic_distance`: d(j, E) through water under the ants' own move
  rule (8 moves, no corner cutting, optionally the T^h rule), computed once from
  the goal by Dijkstra. Cells that cannot reach the goal get ``inf``; the walk
  never enters them.
- :func:`dead_end_cells`: free cells proven never to lie on a simple path from
  start to goal, found by peeling: a cell other than start and goal with at
  most one open neighbour cannot be the inside of a tabu (simple) path, so it is
  closed, and its neighbours are looked at again, until nothing changes. This
  removes every dead-end corridor and tree-like pocket; ants can still trap
  themselves in open water with their own tabu list, which the geodesic field
  makes rare.

- :func:`index_to_go`: per heading, the least remaining comprehensive index
  ``a L + b T`` (eq. 13) through water, so the heuristic sees turns too. The
  colony's default for a fleet (``AcoParams.heuristic = "auto"``; the geodesic
  field for one vessel, whose smoothed route it makes shorter).

Measured by ``usvplan bench`` (``docs/benchmarks.md``, 10 seeds): the
Euclidean d(j, E) fails on the Moving AI street and maze maps (0-7 of 10 seeds
find any path, 0 % of the last iteration's ants arrive); the geodesic and index
fields find a path on every seed with 100 % of the last iteration's ants
arriving; the index field gives the
fewest turns (e.g. 3 vs 6-7 on the 40 x 40 map, 264 vs 690 on a 512 x 512 maze
problem). Dead-end peeling closes next to nothing on these maps (the cells it
reports there are whole water regions that cannot reach the goal), because
their dead ends are wider than one cell; with a goal-aware field ants do not
enter them anyway.

- :func:`time_to_go`: with a current (issue 19), the geodesic field with each move
  costing its time index (:func:`usvplan.plan.colony.costs.move_costs`); :func:`index_to_go`
  takes the same costs.

All distances are in cell units (Lgrid = 1): 1 for orthogonal and √2 for
diagonal moves.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.jit import kernel
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH, move_allowed

# ---------------------------------------------------------------- binary heap


@kernel
def heap_push(
    keys: NDArray[np.float64], items: NDArray[np.int64], size: int, key: float, item: int
) -> int:
    """Push ``(key, item)`` on an array min-heap of ``size`` entries; return the new size."""
    i = size
    keys[i] = key
    items[i] = item
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        items[parent], items[i] = items[i], items[parent]
        i = parent
    return size + 1


@kernel
def _heap_room(
    keys: NDArray[np.float64], items: NDArray[np.int64], size: int
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The heap arrays, doubled when one more push would not fit."""
    if size + 1 < keys.shape[0]:
        return keys, items
    keys2 = np.empty(2 * keys.shape[0], dtype=np.float64)
    items2 = np.empty(2 * keys.shape[0], dtype=np.int64)
    for i in range(size):  # element-wise: a slice copy compiles numba's shape errors (~2 s)
        keys2[i] = keys[i]
        items2[i] = items[i]
    return keys2, items2


@kernel
def heap_pop(
    keys: NDArray[np.float64], items: NDArray[np.int64], size: int
) -> tuple[float, int, int]:
    """Pop the smallest entry; return ``(key, item, new size)``."""
    key = keys[0]
    item = items[0]
    size -= 1
    keys[0] = keys[size]
    items[0] = items[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        small = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            small = left + 1
        if keys[i] <= keys[small]:
            break
        keys[small], keys[i] = keys[i], keys[small]
        items[small], items[i] = items[i], items[small]
        i = small
    return key, item, size


# ---------------------------------------------------------------- distance fields


def euclidean_distance(shape: tuple[int, int], goal_rc: tuple[int, int]) -> NDArray[np.float64]:
    """The paper's d(j, E): straight-line distance between cell centres, cell units.

    Examples
    --------
    >>> bool(euclidean_distance((2, 3), (0, 0))[1, 2] == np.hypot(1, 2))
    True
    """
    rows, cols = np.indices(shape, dtype=np.float64)
    return np.hypot(rows - goal_rc[0], cols - goal_rc[1])


@kernel
def _dijkstra(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    source_r: int,
    source_c: int,
    use_coordination: bool,
) -> NDArray[np.float64]:
    rows, cols = occupancy.shape
    dist = np.full((rows, cols), np.inf)
    cap = 8 * rows * cols + 1
    keys = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int64)
    dist[source_r, source_c] = 0.0
    size = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
    size = heap_push(keys, items, size, 0.0, source_r * cols + source_c)
    while size > 0:
        key, item, size = heap_pop(keys, items, size)
        r = item // cols
        c = item - r * cols
        if key > dist[r, c]:
            continue
        for d in range(8):
            # the move graph is symmetric (corner and T^h tests involve the same cells
            # both ways), so distances *from* the goal equal distances *to* it
            if not move_allowed(occupancy, coordination, r, c, d, use_coordination):
                continue
            r2 = r + DIRECTIONS_RC[d, 0]
            c2 = c + DIRECTIONS_RC[d, 1]
            nd = key + STEP_LENGTH[d]
            if nd < dist[r2, c2]:
                dist[r2, c2] = nd
                size = heap_push(keys, items, size, nd, r2 * cols + c2)
    return dist


def geodesic_distance(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    goal_rc: tuple[int, int],
    *,
    use_coordination: bool = True,
) -> NDArray[np.float64]:
    """Shortest 8-grid distance from every cell to the goal through water, cell units.

    Moves are those of the ants (:func:`usvplan.plan.moves.move_allowed`): no
    corner cutting, and the T^h rule when ``use_coordination``. Obstacles and
    cells that cannot reach the goal get ``inf``.

    Parameters
    ----------
    occupancy, coordination : (rows, cols) bool
        Obstacles and T^h cells.
    goal_rc : (int, int)
        Goal cell (row, col); must be free.
    use_coordination : bool
        Apply the T^h rule to diagonal moves.

    Returns
    -------
    (rows, cols) float64
        The distance field.

    Raises
    ------
    ValueError
        When the goal is off the grid or on an obstacle.

    Examples
    --------
    >>> occ = np.zeros((3, 3), dtype=bool); occ[1, 1] = True
    >>> d = geodesic_distance(occ, np.zeros_like(occ), (0, 0))
    >>> float(d[2, 2]), bool(np.isinf(d[1, 1]))
    (4.0, True)
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    coord = np.ascontiguousarray(coordination, dtype=np.bool_)
    gr, gc = int(goal_rc[0]), int(goal_rc[1])
    if not (0 <= gr < occ.shape[0] and 0 <= gc < occ.shape[1]) or occ[gr, gc]:
        raise ValueError(f"goal {goal_rc} is off the {occ.shape} grid or on an obstacle")
    return _dijkstra(occ, coord, gr, gc, bool(use_coordination))


@kernel
def _index_dijkstra(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    goal_r: int,
    goal_c: int,
    weight_length: float,
    weight_turns: float,
    use_coordination: bool,
    move_cost: NDArray[np.float32],
    use_cost: bool,
) -> NDArray[np.float64]:
    rows, cols = occupancy.shape
    n = rows * cols
    # state s = cell * 9 + k: k < 8 "arrived heading k", k = 8 "heading still free"
    value = np.full(n * 9, np.inf)
    done = np.zeros(n * 9, dtype=np.bool_)
    cap = 4 * n + 64
    keys = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int64)
    size = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
    g = goal_r * cols + goal_c
    for k in range(9):
        value[g * 9 + k] = 0.0
        size = heap_push(keys, items, size, 0.0, g * 9 + k)
    while size > 0:
        key, item, size = heap_pop(keys, items, size)
        if done[item]:
            continue
        done[item] = True
        cell = item // 9
        k = item - cell * 9
        r = cell // cols
        c = cell - r * cols
        if k == 8:
            # W(j) = min over first moves; an arrival heading k may turn here for b
            for kk in range(8):
                s2 = cell * 9 + kk
                nv = key + weight_turns
                if nv < value[s2]:
                    value[s2] = nv
                    keys, items = _heap_room(keys, items, size)
                    size = heap_push(keys, items, size, nv, s2)
            continue
        # state (j', k) is reached from j = j' - step(k) by moving in direction k
        pr = r - DIRECTIONS_RC[k, 0]
        pc = c - DIRECTIONS_RC[k, 1]
        if pr < 0 or pc < 0 or pr >= rows or pc >= cols or occupancy[pr, pc]:
            continue
        if not move_allowed(occupancy, coordination, pr, pc, k, use_coordination):
            continue
        pcell = pr * cols + pc
        if use_cost:
            step = float(move_cost[pr, pc, k])
            if not np.isfinite(step):
                continue  # blocked against the current
            nv = key + weight_length * step
        else:
            nv = key + weight_length * STEP_LENGTH[k]
        for s2 in (pcell * 9 + k, pcell * 9 + 8):
            if nv < value[s2]:
                value[s2] = nv
                keys, items = _heap_room(keys, items, size)
                size = heap_push(keys, items, size, nv, s2)
    out = np.empty((rows, cols, 8), dtype=np.float64)
    for cell in range(n):
        r = cell // cols
        c = cell - r * cols
        for k in range(8):
            out[r, c, k] = value[cell * 9 + k]
    return out


def index_to_go(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    goal_rc: tuple[int, int],
    *,
    weight_length: float = 1.0,
    weight_turns: float = 1.0,
    use_coordination: bool = True,
    move_cost: NDArray[np.float32] | None = None,
) -> NDArray[np.float64]:
    """Least remaining comprehensive index ``a L + b T`` (eq. 13) to the goal, per heading.

    With ``move_cost`` (a current, :func:`usvplan.plan.colony.costs.move_costs`) ``L`` is the
    time index, each move costing its entry there (``inf``: blocked).

    ``V[r, c, k]`` is the smallest ``a L + b T`` of a path from cell ``(r, c)`` to
    the goal for a vessel that arrived at ``(r, c)`` moving in direction ``k``
    (a first move in another direction is a turn and costs ``b``). Moves are the
    ants' (no corner cutting, the T^h rule when ``use_coordination``). Computed
    once by Dijkstra backwards from the goal over (cell, heading) states, plus a
    "heading free" state per cell that makes a turn one transition, not eight.

    Returns
    -------
    (rows, cols, 8) float64
        ``inf`` on obstacles and cells that cannot reach the goal.

    Examples
    --------
    >>> occ = np.zeros((1, 4), dtype=bool)
    >>> v = index_to_go(occ, np.zeros_like(occ), (0, 3))
    >>> float(v[0, 0, 2]), float(v[0, 0, 0])  # heading east: 3 steps; north: a turn too
    (3.0, 4.0)
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    coord = np.ascontiguousarray(coordination, dtype=np.bool_)
    gr, gc = int(goal_rc[0]), int(goal_rc[1])
    if not (0 <= gr < occ.shape[0] and 0 <= gc < occ.shape[1]) or occ[gr, gc]:
        raise ValueError(f"goal {goal_rc} is off the {occ.shape} grid or on an obstacle")
    cost, use_cost = _cost_arg(move_cost, occ.shape)
    return _index_dijkstra(
        occ, coord, gr, gc, float(weight_length), float(weight_turns), bool(use_coordination),
        cost, use_cost,
    )  # fmt: skip


def _cost_arg(
    move_cost: NDArray[np.float32] | None, shape: tuple[int, ...]
) -> tuple[NDArray[np.float32], bool]:
    """The kernels' move-cost argument: the checked costs, or a dummy (same type) and False."""
    if move_cost is None:
        return np.zeros((1, 1, 8), dtype=np.float32), False
    cost = np.ascontiguousarray(move_cost, dtype=np.float32)
    if cost.shape != (*shape, 8):
        raise ValueError(f"move_cost must have shape {(*shape, 8)}, got {cost.shape}")
    return cost, True


@kernel
def _time_dijkstra(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    move_cost: NDArray[np.float32],
    goal_r: int,
    goal_c: int,
    use_coordination: bool,
) -> NDArray[np.float64]:
    rows, cols = occupancy.shape
    value = np.full((rows, cols), np.inf)
    cap = 8 * rows * cols + 1
    keys = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int64)
    value[goal_r, goal_c] = 0.0
    size = int(0)  # noqa: UP018 - int64, not Literal[int](0): one compile (jit.py)
    size = heap_push(keys, items, size, 0.0, goal_r * cols + goal_c)
    while size > 0:
        key, item, size = heap_pop(keys, items, size)
        r = item // cols
        c = item - r * cols
        if key > value[r, c]:
            continue
        for d in range(8):
            # costs are not symmetric in a current: relax the cell that moves *into* (r, c)
            pr = r - DIRECTIONS_RC[d, 0]
            pc = c - DIRECTIONS_RC[d, 1]
            if pr < 0 or pc < 0 or pr >= rows or pc >= cols or occupancy[pr, pc]:
                continue
            if not move_allowed(occupancy, coordination, pr, pc, d, use_coordination):
                continue
            step = float(move_cost[pr, pc, d])
            if not np.isfinite(step):
                continue
            nv = key + step
            if nv < value[pr, pc]:
                value[pr, pc] = nv
                size = heap_push(keys, items, size, nv, pr * cols + pc)
    return value


def time_to_go(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    goal_rc: tuple[int, int],
    move_cost: NDArray[np.float32],
    *,
    use_coordination: bool = True,
) -> NDArray[np.float64]:
    """Least time index (still-water cells) from every cell to the goal in a current.

    The geodesic d(j, E) with the paper's length index read as travel time (issue 19):
    Dijkstra backwards from the goal over the ants' moves, each costing its entry of
    ``move_cost`` (:func:`usvplan.plan.colony.costs.move_costs`; ``inf`` = blocked). Cells
    that cannot reach the goal get ``inf``.

    Examples
    --------
    >>> occ = np.zeros((1, 3), dtype=bool)
    >>> cost = np.ones((1, 3, 8), dtype=np.float32); cost[:, :, 2] = 3.0  # east is slow
    >>> time_to_go(occ, np.zeros_like(occ), (0, 2), cost).tolist()
    [[6.0, 3.0, 0.0]]
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    coord = np.ascontiguousarray(coordination, dtype=np.bool_)
    gr, gc = int(goal_rc[0]), int(goal_rc[1])
    if not (0 <= gr < occ.shape[0] and 0 <= gc < occ.shape[1]) or occ[gr, gc]:
        raise ValueError(f"goal {goal_rc} is off the {occ.shape} grid or on an obstacle")
    cost, _ = _cost_arg(move_cost, occ.shape)
    return _time_dijkstra(occ, coord, cost, gr, gc, bool(use_coordination))


# ---------------------------------------------------------------- dead ends


@kernel
def _peel_dead_ends(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    start_r: int,
    start_c: int,
    goal_r: int,
    goal_c: int,
    use_coordination: bool,
) -> int:
    rows, cols = occupancy.shape
    degree = np.zeros((rows, cols), dtype=np.int64)
    queue = np.empty(rows * cols, dtype=np.int64)
    head = 0
    tail = 0
    for r in range(rows):
        for c in range(cols):
            if occupancy[r, c] or closed[r, c]:
                continue
            n = 0
            for d in range(8):
                if move_allowed(occupancy, coordination, r, c, d, use_coordination):
                    if not closed[r + DIRECTIONS_RC[d, 0], c + DIRECTIONS_RC[d, 1]]:
                        n += 1
            degree[r, c] = n
    # close only after every degree is known, so each closing is counted once
    for r in range(rows):
        for c in range(cols):
            if occupancy[r, c] or closed[r, c]:
                continue
            is_end = (r == start_r and c == start_c) or (r == goal_r and c == goal_c)
            if degree[r, c] <= 1 and not is_end:
                closed[r, c] = True
                queue[tail] = r * cols + c
                tail += 1
    while head < tail:
        item = queue[head]
        head += 1
        r = item // cols
        c = item - r * cols
        for d in range(8):
            if not move_allowed(occupancy, coordination, r, c, d, use_coordination):
                continue
            r2 = r + DIRECTIONS_RC[d, 0]
            c2 = c + DIRECTIONS_RC[d, 1]
            if closed[r2, c2]:
                continue
            degree[r2, c2] -= 1
            is_end = (r2 == start_r and c2 == start_c) or (r2 == goal_r and c2 == goal_c)
            if degree[r2, c2] <= 1 and not is_end:
                closed[r2, c2] = True
                queue[tail] = r2 * cols + c2
                tail += 1
    return tail


def dead_end_cells(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    start_rc: tuple[int, int],
    goal_rc: tuple[int, int],
    *,
    use_coordination: bool = True,
    closed: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """Free cells proven never to lie inside a simple path from start to goal.

    A free cell other than start and goal whose open neighbours (cells an ant may
    move to, :func:`usvplan.plan.moves.move_allowed`, not yet closed) number at
    most one is a dead end: an ant entering it cannot leave without revisiting a
    cell. Closing it may make a neighbour a dead end; repeat until none is left.

    Parameters
    ----------
    occupancy, coordination : (rows, cols) bool
        Obstacles and T^h cells.
    start_rc, goal_rc : (int, int)
        Start and goal (row, col); never closed.
    use_coordination : bool
        Apply the T^h rule to diagonal moves.
    closed : (rows, cols) bool, optional
        Cells already closed (e.g. those that cannot reach the goal); not changed.

    Returns
    -------
    (rows, cols) bool
        ``closed`` plus the dead ends found.

    Examples
    --------
    >>> occ = np.array([[0, 0, 0], [1, 1, 0], [0, 0, 0]], dtype=bool)
    >>> dead_end_cells(occ, np.zeros_like(occ), (0, 0), (0, 2)).astype(int)
    array([[0, 0, 0],
           [0, 0, 1],
           [1, 1, 1]])
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    coord = np.ascontiguousarray(coordination, dtype=np.bool_)
    out = np.zeros(occ.shape, dtype=np.bool_) if closed is None else np.array(closed, dtype=bool)
    _peel_dead_ends(
        occ, coord, out, int(start_rc[0]), int(start_rc[1]), int(goal_rc[0]), int(goal_rc[1]),
        bool(use_coordination),
    )  # fmt: skip
    return out


def unreachable_cells(dist: NDArray[np.float64], occupancy: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Free cells whose distance to the goal is infinite (another water region)."""
    unreachable: NDArray[np.bool_] = ~np.asarray(occupancy, dtype=bool) & ~np.isfinite(dist)
    return unreachable


def heuristic_field(
    kind: str,
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    goal_rc: tuple[int, int],
    *,
    use_coordination: bool = True,
) -> NDArray[np.float64]:
    """d(j, E) of the named kind: ``"paper"`` (Euclidean, eq. 7) or ``"geodesic"``."""
    if kind == "paper":
        return euclidean_distance(np.shape(occupancy), goal_rc)
    if kind == "geodesic":
        return geodesic_distance(
            occupancy, coordination, goal_rc, use_coordination=use_coordination
        )
    raise ValueError(f"heuristic {kind!r} is not 'paper' or 'geodesic'")


__all__ = [
    "dead_end_cells",
    "euclidean_distance",
    "geodesic_distance",
    "heap_pop",
    "heap_push",
    "heuristic_field",
    "index_to_go",
    "time_to_go",
    "unreachable_cells",
]
