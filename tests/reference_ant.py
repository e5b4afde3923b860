"""The ant walk in plain Python: the reference the compiled kernel is held to, bit for bit.

Kept beside the tests, not in the package: only ``tests/test_plan_ant.py`` walks it, against
:func:`usvplan.plan.colony.ant.ant_walk` on random grids.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.colony.ant import (
    _INV53,
    _MASK64,
    _SQRT2,
    MODE_LFACO,
    WalkSettings,
    _as_field,
)
from usvplan.plan.moves import DIRECTIONS_RC, STEP_LENGTH


def _splitmix_next_ref(state: int) -> tuple[int, float]:
    """Plain-Python splitmix64, identical to the kernel's."""
    state = (state + 0x9E3779B97F4A7C15) & _MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    z = z ^ (z >> 31)
    return state, float(z >> 11) * _INV53


def _move_allowed_ref(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    r: int,
    c: int,
    d: int,
    use_coordination: bool,
) -> bool:
    rows, cols = occupancy.shape

    def blocked(rr: int, cc: int) -> bool:
        return not (0 <= rr < rows and 0 <= cc < cols) or bool(occupancy[rr, cc])

    dr, dc = int(DIRECTIONS_RC[d, 0]), int(DIRECTIONS_RC[d, 1])
    if blocked(r + dr, c + dc):
        return False
    if d % 2 == 1:
        if blocked(r + dr, c) or blocked(r, c + dc):
            return False
        if use_coordination and coordination[r, c] and coordination[r + dr, c + dc]:
            return False
    return True


def _trap_filter_ref(
    occupancy: NDArray[np.bool_],
    coordination: NDArray[np.bool_],
    closed: NDArray[np.bool_],
    field: NDArray[np.float64],
    visited: set[tuple[int, int]],
    r: int,
    c: int,
    goal: tuple[int, int],
    use_coordination: bool,
    cands: list[tuple[int, float]],
    budget: int,
) -> list[tuple[int, float]]:
    """Plain-Python twin of the kernel's trap test (same order, same result)."""
    rows, cols = occupancy.shape

    def is_open(rr: int, cc: int) -> bool:
        if not (0 <= rr < rows and 0 <= cc < cols):
            return False
        if occupancy[rr, cc] or closed[rr, cc] or (rr, cc) in visited:
            return False
        return math.isfinite(float(field[rr, cc, 0]))

    ring = [is_open(r + int(DIRECTIONS_RC[p, 0]), c + int(DIRECTIONS_RC[p, 1])) for p in range(8)]
    if all(ring):
        return cands
    first_shut = ring.index(False)
    group = [-1] * 8
    ng = 0
    for i in range(1, 9):
        p = (first_shut + i) % 8
        if ring[p]:
            q = (p + 7) % 8
            if ring[q] and group[q] >= 0:
                group[p] = group[q]
            else:
                group[p] = ng
                ng += 1
    has_cand = [False] * 4
    for d, _ in cands:
        has_cand[group[d]] = True
    if sum(has_cand[:ng]) <= 1:
        return cands
    parent = list(range(4))

    def find(g: int) -> int:
        while parent[g] != g:
            g = parent[g]
        return g

    has_goal = [False] * 4
    queues: list[list[tuple[int, int]]] = [[] for _ in range(4)]
    head = [0] * 4
    cap = budget + 16
    label: dict[tuple[int, int], int] = {}
    for p in range(8):
        if ring[p] and has_cand[group[p]]:
            g = group[p]
            cell = (r + int(DIRECTIONS_RC[p, 0]), c + int(DIRECTIONS_RC[p, 1]))
            label[cell] = g
            queues[g].append(cell)
            if cell == goal:
                has_goal[g] = True
    pops = 0

    def exhausted_roots() -> set[int]:
        busy = {find(g) for g in range(ng) if has_cand[g] and head[g] < len(queues[g])}
        return {g for g in range(4) if g not in busy}

    while True:
        exhausted = exhausted_roots()
        roots: list[int] = []
        for g in range(ng):
            if has_cand[g] and find(g) not in roots:
                roots.append(find(g))
        live = sum(1 for root in roots if has_goal[root] or root not in exhausted)
        if live <= 1 or pops >= budget:
            break
        progressed = False
        for g in range(ng):
            if not has_cand[g] or head[g] >= len(queues[g]):
                continue
            xr, xc = queues[g][head[g]]
            head[g] += 1
            pops += 1
            progressed = True
            for d in range(8):
                if not _move_allowed_ref(occupancy, coordination, xr, xc, d, use_coordination):
                    continue
                y = (xr + int(DIRECTIONS_RC[d, 0]), xc + int(DIRECTIONS_RC[d, 1]))
                if not is_open(*y):
                    continue
                if y in label:
                    a, b = find(g), find(label[y])
                    if a != b:
                        parent[b] = a
                        has_goal[a] = has_goal[a] or has_goal[b]
                    continue
                label[y] = g
                if len(queues[g]) < cap:
                    queues[g].append(y)
                else:
                    pops = budget
                if y == goal:
                    has_goal[find(g)] = True
        if not progressed:
            break
    exhausted = exhausted_roots()
    return [
        (d, dj) for d, dj in cands
        if not (find(group[d]) in exhausted and not has_goal[find(group[d])])
    ]  # fmt: skip


def walk_ant_reference(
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
    """One ant's walk in plain Python: the specification the kernel is tested against.

    Same arguments as :func:`walk_colony` for a single ant with ``seed``.

    Returns
    -------
    cells_rc : (n, 2) int64
        The ant's cells, start first.
    arrived : bool
        Whether it reached the goal (False: it died in a dead end or ran out of steps).
    """
    s = settings
    field = _as_field(dist)
    per_heading = field.shape[2] == 8
    state = int(seed) & _MASK64
    r, c = int(start_rc[0]), int(start_rc[1])
    visited = {(r, c)}
    path = [(r, c)]
    prev_dir = -1
    while True:
        if (r, c) == (int(goal_rc[0]), int(goal_rc[1])):
            return np.array(path, dtype=np.int64), True
        if len(path) > s.max_steps:
            return np.array(path, dtype=np.int64), False
        cands: list[tuple[int, float]] = []
        goal_dir = -1
        for d in range(8):
            if not _move_allowed_ref(occupancy, coordination, r, c, d, s.use_coordination):
                continue
            r2, c2 = r + int(DIRECTIONS_RC[d, 0]), c + int(DIRECTIONS_RC[d, 1])
            if (r2, c2) in visited or closed[r2, c2]:
                continue
            if per_heading:
                dj = float(field[r2, c2, d])
                if not math.isfinite(dj):
                    continue
                dj = dj + s.weight_length * float(STEP_LENGTH[d])
                if prev_dir >= 0 and d != prev_dir:
                    dj = dj + s.weight_turns
            else:
                dj = float(field[r2, c2, 0])
                if not math.isfinite(dj):
                    continue
            if (r2, c2) == (int(goal_rc[0]), int(goal_rc[1])):
                goal_dir = d
            cands.append((d, dj))
        if len(cands) >= 2 and goal_dir < 0 and s.trap_budget > 0:
            cands = _trap_filter_ref(
                occupancy, coordination, closed, field, visited, r, c,
                (int(goal_rc[0]), int(goal_rc[1])), s.use_coordination, cands, s.trap_budget,
            )  # fmt: skip
        if not cands:
            return np.array(path, dtype=np.int64), False
        if goal_dir >= 0:
            chosen = goal_dir
        else:
            weights = []
            dmax, span = 0.0, 1.0
            if s.mode == MODE_LFACO:
                dmax = max(dj for _, dj in cands)
                dmin = min(dj for _, dj in cands)
                span = dmax - dmin + 1.0
            for d, dj in cands:
                if s.mode == MODE_LFACO:
                    phi = s.xi * abs(dmax - dj) / span + s.psi  # eq. 7
                    straight = prev_dir < 0 or d == prev_dir
                    rr = s.straight_bonus if straight else s.straight_bonus / _SQRT2  # eq. 8
                    eta = phi + rr  # eq. 6
                else:
                    eta = 1.0 / dj  # eq. 5
                weights.append(float(tau[r, c, d]) ** s.alpha * eta**s.beta)  # eq. 4
            total = 0.0
            for w in weights:
                total += w
            state, u = _splitmix_next_ref(state)
            target = u * total
            chosen = cands[-1][0]
            acc = 0.0
            for (d, _), w in zip(cands, weights, strict=True):
                acc += w
                if target < acc:
                    chosen = d
                    break
        prev_dir = chosen
        r, c = r + int(DIRECTIONS_RC[chosen, 0]), c + int(DIRECTIONS_RC[chosen, 1])
        visited.add((r, c))
        path.append((r, c))
