"""Followers tick by tick behind a leader path (paper 4.2; DESIGN.md, Formation control).

The fleet moves on a common tick. In every tick the leader makes its next move
along its path (or waits, see below) and each follower, in formation order,
chooses one straight move of at most two cells:

- **to its slot** (eq. 19 rounded to a cell, :mod:`usvplan.plan.formation`) when
  the slot is a free cell that the follower reaches through water without a
  detour (a bounded breadth-first search from the slot, at most ``detour_slack``
  moves longer than the straight Chebyshev distance); it moves to the reachable
  cell nearest to the slot along that search, so it catches up at up to
  ``ratio`` times the leader's tick length;
- **along the leader's trail** otherwise (the slot is on land, behind an
  obstacle, or in a passage too narrow for the formation): it heads for the
  trail cell ``gap`` moves behind the leader, following a breadth-first field
  built once from the leader's path. It so waits in front of a narrow passage,
  goes through it single file on the leader's trail (paper 6.2, Figure 13), and
  takes up its slot again as soon as the slot is reachable once more.

Every move is checked in code, exactly:

- a move turning more than 90° from the vessel's previous move waits for a
  stopped tick first (the leader too), so the plan never asks a unicycle to
  reverse on the spot while moving;
- the target is a free cell and the straight segment between the two cell
  centres touches no obstacle cell, corners included
  (:func:`usvplan.plan.moves.segment_clear_f`), and a two-cell move also splits
  into two legal 8-moves (no corner cutting);
- its length is within the follower's budget, ``ratio`` times the leader's move
  length in the tick (one cell when the leader waits): ``ratio`` is the
  follower's top speed over the fleet's cruise speed, so the move is within its
  top speed once the ticks are timed at the cruise speed;
- the follower keeps at least the minimum separation from every other vessel at
  the tick *and along the straight, constant-speed motion between ticks*: the
  closest approach of two linearly moving points is found in closed form,
  against the leader's move, the moves of the followers already decided in this
  tick, and the current cells of those still to decide.

The followers decide one after another; when one of them finds no safe
choice while the leader moves, the tick is retried with the followers in
reverse order and then farthest-from-the-leader first (the outer ones make
room); after three ticks in which the leader could not move, the followers
move away from its next cells to make way. The leader waits (our choice,
documented): when a follower still cannot keep the separation whatever it does
while the leader moves, and when a follower lags more than ``max_lag`` trail
cells behind the leader, so no follower is stranded. Because the configuration
at each tick is safe, a tick in which the leader waits always has a safe choice
for every follower (staying), so the fleet never deadlocks on a single tick; a
fleet that has not arrived after ``max_ticks`` ticks is reported as a failure.

After the leader reaches its goal the followers go to their goals (their slots
at the leader's goal, or the nearest free cells; chosen by the caller). When
they stall there because one parked on its goal blocks the way of a neighbour,
the two swap goals; when no way in keeps the separation (a goal reachable only
past another vessel), or they have not settled within 100 ticks of the
leader's arrival, the followers end where they stand (the nearest free
reachable cells, which are safe: every tick's configuration is).

The kernel is compiled with numba; the whole procedure is deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.plan.jit import kernel
from usvplan.plan.moves import (
    count_turns,
    is_obstacle,
    path_length_cells,
    segment_clear_f,
    step_allowed,
)

STATUS_OK = 0
STATUS_TOO_MANY_TICKS = 1
STATUS_BAD_START = 2
_STATUS_TEXT = {
    STATUS_OK: "ok",
    STATUS_TOO_MANY_TICKS: "the followers could not reach their goals in time",
    STATUS_BAD_START: "the fleet's start cells break the separation rule",
}
_INF = 1e18
_SETTLE_TICKS = 100  # followers not at their goals this long after the leader's arrival stop
_SEP_TOL = 1e-9


@dataclass(frozen=True, slots=True)
class FollowerRun:
    """The fleet's cells tick by tick.

    Attributes
    ----------
    cells_rc : (T, V, 2) int64
        Cell (row, col) of every vessel (leader first) at every tick.
    leader_index : (T,) int64
        Index into the leader's path at every tick (repeats while it waits).
    budget_cells : (T - 1,) float64
        Length of the tick in cell units of the leader's motion: its move length,
        or 1 when it waits (the tick lasts ``budget * cell_size / cruise speed``).
    status : int
        :data:`STATUS_OK`, or why the run failed.
    """

    cells_rc: NDArray[np.int64]
    leader_index: NDArray[np.int64]
    budget_cells: NDArray[np.float64]
    status: int

    @property
    def ok(self) -> bool:
        """Whether every vessel reached its goal."""
        return self.status == STATUS_OK

    @property
    def reason(self) -> str:
        """What went wrong, in words."""
        return _STATUS_TEXT.get(self.status, f"status {self.status}")


# --- compiled helpers ------------------------------------------------------------------------


@kernel
def _store_tick(out: NDArray[np.int64], t: int, cur: NDArray[np.int64]) -> None:
    """``out[t] = cur`` element by element (a slice store compiles numba's shape errors)."""
    for v in range(cur.shape[0]):
        out[t, v, 0] = cur[v, 0]
        out[t, v, 1] = cur[v, 1]


@kernel
def _stable_argsort(keys: NDArray[np.float64], order: NDArray[np.int64]) -> None:
    """Fill ``order`` with ``np.argsort(keys, kind="mergesort")``: ascending, ties kept in order.

    An insertion sort, as the arrays hold one key a follower; numba's mergesort
    alone costs more than a second of the first run's compile.
    """
    for a in range(keys.shape[0]):
        order[a] = a
        b = a
        while b > 0 and keys[order[b - 1]] > keys[a]:
            order[b] = order[b - 1]
            b -= 1
        order[b] = a


@kernel
def _move_ok(occ: NDArray[np.bool_], r: int, c: int, dr: int, dc: int) -> bool:
    """A straight move of Chebyshev length <= 2: clear segment and legal sub-moves."""
    if dr == 0 and dc == 0:
        return not is_obstacle(occ, r, c)
    if is_obstacle(occ, r + dr, c + dc):
        return False
    if not segment_clear_f(occ, c + 0.5, r + 0.5, c + dc + 0.5, r + dr + 0.5):
        return False
    if abs(dr) <= 1 and abs(dc) <= 1:
        return step_allowed(occ, r, c, dr, dc)
    for mr in range(-1, 2):
        for mc in range(-1, 2):
            if mr == 0 and mc == 0:
                continue
            if abs(dr - mr) > 1 or abs(dc - mc) > 1:
                continue
            if step_allowed(occ, r, c, mr, mc) and step_allowed(
                occ, r + mr, c + mc, dr - mr, dc - mc
            ):
                return True
    return False


@kernel
def _closest(
    a0r: float, a0c: float, a1r: float, a1c: float,
    b0r: float, b0c: float, b1r: float, b1c: float,
) -> float:  # fmt: skip
    """Least distance between two points moving linearly from *0 to *1 over one tick."""
    dr = a0r - b0r
    dc = a0c - b0c
    wr = (a1r - a0r) - (b1r - b0r)
    wc = (a1c - a0c) - (b1c - b0c)
    ww = wr * wr + wc * wc
    t = 0.0
    if ww > 0.0:
        t = -(dr * wr + dc * wc) / ww
        t = min(max(t, 0.0), 1.0)
    er = dr + t * wr
    ec = dc + t * wc
    return math.sqrt(er * er + ec * ec)


@kernel
def trail_field(
    occ: NDArray[np.bool_], path_rc: NDArray[np.int64]
) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Moves to the nearest cell of a path, and that cell's index (multi-source BFS).

    Returns ``(dist, index)``, both ``(rows, cols)`` int32, -1 where no legal
    8-move path leads to the path.
    """
    rows, cols = occ.shape
    dist = np.full((rows, cols), -1, dtype=np.int32)
    index = np.full((rows, cols), -1, dtype=np.int32)
    queue = np.empty(rows * cols, dtype=np.int64)
    head = 0
    tail = 0
    for i in range(path_rc.shape[0]):
        r = path_rc[i, 0]
        c = path_rc[i, 1]
        if dist[r, c] < 0:
            dist[r, c] = 0
            index[r, c] = i
            queue[tail] = r * cols + c
            tail += 1
    while head < tail:
        cell = queue[head]
        head += 1
        r = cell // cols
        c = cell % cols
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                r2 = r + dr
                c2 = c + dc
                if is_obstacle(occ, r2, c2) or dist[r2, c2] >= 0:
                    continue
                if not step_allowed(occ, r, c, dr, dc):
                    continue
                dist[r2, c2] = dist[r, c] + 1
                index[r2, c2] = index[r, c]
                queue[tail] = r2 * cols + c2
                tail += 1
    return dist, index


@kernel
def _box_bfs(
    occ: NDArray[np.bool_], sr: int, sc: int, r0: int, c0: int, r1: int, c1: int
) -> NDArray[np.int32]:
    """Moves from (sr, sc) to every cell of the box [r0, r1] x [c0, c1] (-1 unreached)."""
    h = r1 - r0 + 1
    w = c1 - c0 + 1
    dist = np.full((h, w), -1, dtype=np.int32)
    queue = np.empty(h * w, dtype=np.int64)
    dist[sr - r0, sc - c0] = 0
    queue[0] = (sr - r0) * w + (sc - c0)
    head = 0
    tail = 1
    while head < tail:
        cell = queue[head]
        head += 1
        lr = cell // w
        lc = cell % w
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                nr = lr + dr
                nc = lc + dc
                if nr < 0 or nc < 0 or nr >= h or nc >= w or dist[nr, nc] >= 0:
                    continue
                if not step_allowed(occ, lr + r0, lc + c0, dr, dc):
                    continue
                dist[nr, nc] = dist[lr, lc] + 1
                queue[tail] = nr * w + nc
                tail += 1
    return dist


@kernel
def _safe(
    f: int, r: int, c: int, nr: int, nc: int,
    cur: NDArray[np.int64], nxt: NDArray[np.int64], decided: NDArray[np.bool_], sep: float,
) -> bool:  # fmt: skip
    """Whether vessel ``f`` moving (r, c) -> (nr, nc) keeps ``sep`` from every other vessel."""
    for o in range(cur.shape[0]):
        if o == f:
            continue
        if decided[o]:
            o1r = nxt[o, 0]
            o1c = nxt[o, 1]
        else:
            o1r = cur[o, 0]
            o1c = cur[o, 1]
        d = _closest(r, c, nr, nc, cur[o, 0], cur[o, 1], o1r, o1c)
        if d < sep - _SEP_TOL:
            return False
    return True


@kernel
def _choose(
    occ: NDArray[np.bool_], f: int, cur: NDArray[np.int64], nxt: NDArray[np.int64],
    decided: NDArray[np.bool_], sep: float, budget: float,
    target_r: int, target_c: int, use_slot: bool, slack: int, box_max: int,
    tdist: NDArray[np.int32], tidx: NDArray[np.int32], jstar: int, jr: int, jc: int,
    pr: int, pc: int, yield_mode: bool, ahead: NDArray[np.int64],
) -> tuple[int, int, bool]:  # fmt: skip
    """The best safe move of vessel ``f`` this tick: (row, col, found).

    ``(pr, pc)`` is its move in the previous tick: a move turning by more than
    90° from it is not offered (a unicycle stops for a tick to turn that far).
    In ``yield_mode`` (the leader is blocked) the follower moves as far as it
    can from the leader's next cells ``ahead``, making way.
    """
    r = cur[f, 0]
    c = cur[f, 1]
    slot_mode = False
    box = np.zeros((1, 1), dtype=np.int32)
    br0 = 0
    bc0 = 0
    if use_slot and not is_obstacle(occ, target_r, target_c):
        margin = 3
        br0 = max(min(r, target_r) - margin, 0)
        bc0 = max(min(c, target_c) - margin, 0)
        br1 = min(max(r, target_r) + margin, occ.shape[0] - 1)
        bc1 = min(max(c, target_c) + margin, occ.shape[1] - 1)
        if br1 - br0 <= box_max and bc1 - bc0 <= box_max:
            box = _box_bfs(occ, target_r, target_c, br0, bc0, br1, bc1)
            here = box[r - br0, c - bc0]
            cheb = max(abs(r - target_r), abs(c - target_c))
            if here >= 0 and here <= cheb + slack:
                slot_mode = True
    best_cost = _INF * 10.0
    best_r = r
    best_c = c
    found = False
    for dr in range(-2, 3):
        for dc in range(-2, 3):
            length = math.sqrt(dr * dr + dc * dc)
            if length > budget + 1e-9:
                continue
            nr = r + dr
            nc = c + dc
            if dr * pr + dc * pc < 0:
                continue
            if not _move_ok(occ, r, c, dr, dc):
                continue
            if yield_mode:
                near = 1e9
                for a in range(ahead.shape[0]):
                    d2 = (nr - ahead[a, 0]) ** 2 + (nc - ahead[a, 1]) ** 2
                    if d2 < near:
                        near = d2
                cost = -math.sqrt(near) * 1000.0 + length * 0.01
            elif slot_mode:
                lr = nr - br0
                lc = nc - bc0
                if lr < 0 or lc < 0 or lr >= box.shape[0] or lc >= box.shape[1] or box[lr, lc] < 0:
                    cost = _INF
                else:
                    eu = math.sqrt((nr - target_r) ** 2 + (nc - target_c) ** 2)
                    cost = box[lr, lc] * 1000.0 + eu * 10.0 + length * 0.01
            else:
                if tidx[nr, nc] < 0:
                    cost = _INF
                else:
                    eu = math.sqrt((nr - jr) ** 2 + (nc - jc) ** 2)
                    cost = (tdist[nr, nc] + abs(tidx[nr, nc] - jstar)) * 1000.0 + eu * 10.0
                    cost += length * 0.01
            if cost >= _INF and not (dr == 0 and dc == 0):
                continue
            if cost >= best_cost:
                continue
            if not _safe(f, r, c, nr, nc, cur, nxt, decided, sep):
                continue
            best_cost = cost
            best_r = nr
            best_c = nc
            found = True
    return best_r, best_c, found


@kernel
def _run_followers(
    occ: NDArray[np.bool_],
    leader: NDArray[np.int64],
    slots: NDArray[np.int64],
    starts: NDArray[np.int64],
    goals: NDArray[np.int64],
    ratio: NDArray[np.float64],
    sep: float,
    gap: int,
    max_lag: int,
    slack: int,
    box_max: int,
    max_ticks: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], int]:
    n = leader.shape[0]
    nf = starts.shape[0]
    nv = nf + 1
    tdist, tidx = trail_field(occ, leader)
    out = np.empty((max_ticks + 1, nv, 2), dtype=np.int64)
    lidx = np.empty(max_ticks + 1, dtype=np.int64)
    budgets = np.empty(max_ticks, dtype=np.float64)
    cur = np.empty((nv, 2), dtype=np.int64)
    nxt = np.empty((nv, 2), dtype=np.int64)
    prev = np.zeros((nv, 2), dtype=np.int64)
    order = np.zeros(max(nf, 1), dtype=np.int64)
    dist_o = np.zeros(max(nf, 1), dtype=np.float64)
    decided = np.zeros(nv, dtype=np.bool_)
    cur[0, 0] = leader[0, 0]
    cur[0, 1] = leader[0, 1]
    for f in range(nf):
        cur[f + 1, 0] = starts[f, 0]
        cur[f + 1, 1] = starts[f, 1]
    for a in range(nv):
        for b in range(a + 1, nv):
            d = math.sqrt((cur[a, 0] - cur[b, 0]) ** 2 + (cur[a, 1] - cur[b, 1]) ** 2)
            if d < sep - _SEP_TOL:
                _store_tick(out, 0, cur)
                lidx[0] = 0
                return out[:1].copy(), lidx[:1].copy(), budgets[:0].copy(), 2
    _store_tick(out, 0, cur)
    li = 0
    lidx[0] = 0
    t = 0
    blocked = 0
    stall = 0
    end_ticks = 0
    goals = goals.copy()
    while True:
        done = li == n - 1
        if done:
            for f in range(nf):
                if cur[f + 1, 0] != goals[f, 0] or cur[f + 1, 1] != goals[f, 1]:
                    done = False
                    break
        if done:
            return out[: t + 1].copy(), lidx[: t + 1].copy(), budgets[:t].copy(), 0
        if t >= max_ticks:
            return out[: t + 1].copy(), lidx[: t + 1].copy(), budgets[:t].copy(), 1
        want_move = li < n - 1
        if want_move:
            # a turn of more than 90 degrees needs a stop first
            if (leader[li + 1, 0] - cur[0, 0]) * prev[0, 0] + (
                leader[li + 1, 1] - cur[0, 1]
            ) * prev[0, 1] < 0:
                want_move = False
        if want_move:
            for f in range(nf):
                k = tidx[cur[f + 1, 0], cur[f + 1, 1]]
                if k >= 0 and li - k > max_lag:
                    want_move = False
                    break
        make_way = blocked >= 3 and li < n - 1
        ahead = leader[li + 1 : min(n, li + 2 + 2 * gap + 4)]
        for attempt in range(4):
            # attempts 0-2: the leader moves, followers deciding in formation order, in
            # reverse, and farthest from the leader's next cell first (so the outer ones
            # make room); attempt 3: the leader waits (always has a safe choice)
            if attempt < 3 and not want_move:
                continue
            move = attempt < 3
            lnext = li + 1 if move else li
            nxt[0, 0] = leader[lnext, 0]
            nxt[0, 1] = leader[lnext, 1]
            dlr = nxt[0, 0] - cur[0, 0]
            dlc = nxt[0, 1] - cur[0, 1]
            budget_len = math.sqrt(dlr * dlr + dlc * dlc)
            if budget_len == 0.0:
                budget_len = 1.0
            decided[:] = False
            decided[0] = True
            ok = True
            jstar = max(lnext - gap, 0)
            for k in range(nf):
                order[k] = k if attempt != 1 else nf - 1 - k
            if attempt == 2:
                for k in range(nf):
                    er = cur[k + 1, 0] - nxt[0, 0]
                    ec = cur[k + 1, 1] - nxt[0, 1]
                    dist_o[k] = -(er * er + ec * ec)
                _stable_argsort(dist_o, order)
            for k in range(nf):
                f = order[k]
                v = f + 1
                if lnext == n - 1:
                    tr = goals[f, 0]
                    tc = goals[f, 1]
                    slack_f = 1 << 20
                else:
                    tr = leader[lnext, 0] + slots[lnext, f, 0]
                    tc = leader[lnext, 1] + slots[lnext, f, 1]
                    slack_f = slack
                nr, nc, found = _choose(
                    occ, v, cur, nxt, decided, sep, ratio[f] * budget_len, tr, tc, True,
                    slack_f, box_max, tdist, tidx, jstar, leader[jstar, 0], leader[jstar, 1],
                    prev[v, 0], prev[v, 1], make_way, ahead,
                )
                if not found:
                    ok = False
                    break
                nxt[v, 0] = nr
                nxt[v, 1] = nc
                decided[v] = True
            if ok:
                break
        if want_move and lnext == li:
            blocked += 1
        else:
            blocked = 0
        if li == n - 1:
            moved = False
            for v in range(1, nv):
                if nxt[v, 0] != cur[v, 0] or nxt[v, 1] != cur[v, 1]:
                    moved = True
            stall = 0 if moved else stall + 1
            end_ticks += 1
            if stall >= 12 or end_ticks >= _SETTLE_TICKS:
                # no way in that keeps the separation: the followers stay where they are
                for g in range(nf):
                    goals[g, 0] = nxt[g + 1, 0]
                    goals[g, 1] = nxt[g + 1, 1]
            elif stall % 4 == 3:
                # a follower parked on its goal may block another's way in: swap their goals
                for g in range(nf):
                    if nxt[g + 1, 0] == goals[g, 0] and nxt[g + 1, 1] == goals[g, 1]:
                        continue
                    for f in range(nf):
                        if f == g or nxt[f + 1, 0] != goals[f, 0] or nxt[f + 1, 1] != goals[f, 1]:
                            continue
                        dr = nxt[f + 1, 0] - nxt[g + 1, 0]
                        dc = nxt[f + 1, 1] - nxt[g + 1, 1]
                        if dr * dr + dc * dc <= 2:
                            for q in range(2):
                                tmp = goals[f, q]
                                goals[f, q] = goals[g, q]
                                goals[g, q] = tmp
                            break
        budgets[t] = budget_len
        li = lnext
        for v in range(nv):
            prev[v, 0] = nxt[v, 0] - cur[v, 0]
            prev[v, 1] = nxt[v, 1] - cur[v, 1]
            cur[v, 0] = nxt[v, 0]
            cur[v, 1] = nxt[v, 1]
        t += 1
        _store_tick(out, t, cur)
        lidx[t] = li


# --- public API ------------------------------------------------------------------------------


def run_followers(
    occupancy: NDArray[np.bool_],
    leader_cells_rc: ArrayLike,
    slot_offsets_rc: ArrayLike,
    starts_rc: ArrayLike,
    goals_rc: ArrayLike,
    *,
    speed_ratio: ArrayLike,
    min_separation_cells: float,
    trail_gap: int | None = None,
    max_lag: int | None = None,
    detour_slack: int = 2,
    max_ticks: int | None = None,
) -> FollowerRun:
    """Move the followers tick by tick behind the leader's path (see the module docstring).

    Parameters
    ----------
    occupancy : (rows, cols) bool
        True on obstacle cells.
    leader_cells_rc : (n, 2) int
        The leader's path (row, col), one legal 8-move apart.
    slot_offsets_rc : (n, F, 2) int
        Each follower's slot as a cell offset from the leader at every path index
        (:func:`usvplan.plan.formation.slot_offsets_rc`).
    starts_rc, goals_rc : (F, 2) int
        The followers' start and goal cells (free, in the leader's water region).
    speed_ratio : (F,) float
        Each follower's top speed over the fleet's cruise speed (>= 1): its move in
        a tick may be this many times as long as the leader's.
    min_separation_cells : float
        Least distance between any two vessels, at ticks and in between, cells.
    trail_gap : int, optional
        How many trail cells behind the leader a follower on the trail aims
        (default: ``ceil(min_separation_cells) + 1``).
    max_lag : int, optional
        The leader waits while a follower is more than this many trail cells
        behind it (default: ``4 * trail_gap + 8``).
    detour_slack : int
        A slot counts as reachable when the water path to it is at most this many
        moves longer than the straight Chebyshev distance.
    max_ticks : int, optional
        Give up after this many ticks (default: ``3 n + 300``, beyond the 100
        ticks the followers get to settle after the leader's arrival).

    Returns
    -------
    FollowerRun
        Cells of every vessel at every tick; ``status`` says whether all arrived.
    """
    occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
    leader = np.ascontiguousarray(np.asarray(leader_cells_rc, dtype=np.int64).reshape(-1, 2))
    n = leader.shape[0]
    starts = np.ascontiguousarray(np.asarray(starts_rc, dtype=np.int64).reshape(-1, 2))
    nf = starts.shape[0]
    goals = np.ascontiguousarray(np.asarray(goals_rc, dtype=np.int64).reshape(nf, 2))
    slots = np.ascontiguousarray(np.asarray(slot_offsets_rc, dtype=np.int64).reshape(n, nf, 2))
    ratio = np.ascontiguousarray(np.asarray(speed_ratio, dtype=np.float64).reshape(nf))
    if nf and (ratio < 1.0).any():
        raise ValueError(f"speed ratios must be >= 1, got {ratio.tolist()}")
    if not (math.isfinite(min_separation_cells) and min_separation_cells >= 0):
        raise ValueError(f"min_separation_cells must be >= 0, got {min_separation_cells}")
    gap = int(math.ceil(min_separation_cells)) + 1 if trail_gap is None else int(trail_gap)
    lag = 4 * gap + 8 if max_lag is None else int(max_lag)
    ticks = 3 * n + 300 if max_ticks is None else int(max_ticks)
    cells, lidx, budgets, status = _run_followers(
        occ, leader, slots, starts, goals, ratio, float(min_separation_cells), max(gap, 1),
        lag, int(detour_slack), 64, ticks,
    )  # fmt: skip
    return FollowerRun(cells, lidx, budgets, int(status))


def follower_index_of(run: FollowerRun) -> float:
    """F_k of eq. 14: the followers' summed length (cells, eq. 15) and turns (eq. 16)."""
    total = 0.0
    for v in range(1, run.cells_rc.shape[1]):
        cells = run.cells_rc[:, v, :]
        total += path_length_cells(cells) + count_turns(cells)
    return total


def min_tick_separation(run: FollowerRun) -> float:
    """The least distance (cells) between any two vessels at ticks and along the moves.

    An independent re-check of the run (used by the tests and the fleet planner).
    """
    cells = run.cells_rc.astype(np.float64)
    t, nv, _ = cells.shape
    best = math.inf
    if nv < 2:
        return best
    for a in range(nv):
        for b in range(a + 1, nv):
            d0 = cells[:-1, a] - cells[:-1, b]
            w = (cells[1:, a] - cells[:-1, a]) - (cells[1:, b] - cells[:-1, b])
            ww = (w * w).sum(axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = np.where(ww > 0, -(d0 * w).sum(axis=1) / ww, 0.0)
            tau = np.clip(tau, 0.0, 1.0)
            e = d0 + tau[:, None] * w
            dist = np.hypot(e[:, 0], e[:, 1]) if t > 1 else np.array([math.inf])
            end = cells[-1, a] - cells[-1, b]
            best = min(best, float(dist.min()), float(np.hypot(*end)))
    return best
