"""Kinematic check of a fleet plan: unicycles with line-of-sight guidance (paper 6.5).

Every vessel is a unicycle ``x' = u cos ψ, y' = u sin ψ, ψ' = r`` with
``0 <= u <= min(max_speed_mps, its own top speed)`` and ``|r| <= max_turn_rate``,
integrated with explicit Euler steps of ``dt_s`` (paper 6.5: 1.2 m/s, 1.5 rad/s,
0.01 s). It follows its own timed waypoints:

- **heading**: standard line-of-sight guidance on the current leg,
  ``ψ_d = α − atan(e / Δ)`` with α the leg's bearing, e the cross-track error
  and Δ the lookahead distance; ``r = clip(k_ψ · wrap(ψ_d − ψ), ±r_max)``. The
  next leg starts when the vessel's projection passes the end of the current one;
  zero-length legs (waits) are skipped geometrically;
- **speed**: the plan's speed at the current time (the leg speeds on the common
  clock) plus a schedule correction ``k_s (s_plan(t) − s)`` on the arc length
  ``s``, so the vessel keeps to the clock; reduced while the heading error is
  large (``cos`` of it) and before sharp turns (so a unicycle can make them), and
  clipped to the speed limits.

In a current (``Grid.current_mps``, sampled at the vessel's position by
:mod:`usvplan.plan.safety.flow_field`) the vessel sails as ArduPilot Rover does:
``ψ`` is its course over the ground (it crabs), the speed command is its ground
speed, and it makes that good as long as it needs at most its top speed through
the water (:func:`_ground_velocity`); else it makes the most it can along its
course, or drifts where it cannot stem the current. Without a current the steps
are exactly the still-water ones above.

The steps run in blocks of :data:`BLOCK_STEPS`: each vessel's motion depends on
its own state only, so the vessels move through a block side by side in
threads (the kernels release the GIL) while the block before is checked, the
same operations in the same order as one loop (bit-identical traces and
verdicts: ``tests/test_plan_simulate_equivalence.py``).

Checked at every step, in the compiled loop: position inside an obstacle cell
or off the grid (a grounding), distance between every two vessels against the
plan's minimum separation, and clearance to land (to the nearest raw land cell,
exact for the candidate cells of the current and neighbouring cells; the nearest land
is mapped round the vessels' reach only, with the whole chart's results: see
:func:`simulate_fleet`). The
formation error is each follower's distance from its ideal eq. 19 point next to
the *simulated* leader, with the plan's heading at that time.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.plan.formation import slot_offsets
from usvplan.plan.jit import kernel
from usvplan.plan.safety.flow_field import current_at, grid_current
from usvplan.plan.safety.land_window import (
    land_candidates,
    land_window,
    nearest_land,
    square_dist2,
)
from usvplan.types import FleetPlan, Grid, SimulationResult, VesselTrace

_K_HEADING = 3.0  # 1/s, heading-error gain
_K_SCHEDULE = 0.5  # 1/s, arc-length schedule gain


@kernel
def _wrap(a: float) -> float:
    """``a`` wrapped to [-π, π), as ``(a + π) % 2π - π`` (the modulo only when needed)."""
    s = a + math.pi
    if 0.0 <= s < 2.0 * math.pi:
        return s - math.pi
    return s % (2.0 * math.pi) - math.pi


# leg table columns: bearing components and length, bearing, the speed limit for the turn at its end
_LX, _LY, _LL, _ALPHA, _VTURN = 0, 1, 2, 3, 4


@kernel
def _leg_table(
    wxy: NDArray[np.float64], wn: NDArray[np.int64], vmax: NDArray[np.float64], rmax: float
) -> NDArray[np.float64]:
    """Per vessel and leg: ``lx, ly, length, bearing, turn speed`` (turn speed < 0: no turn).

    The turn is the one at the leg's end, to the next leg of non-zero length; its
    speed is the fastest at which a unicycle of turn rate ``rmax`` makes it.
    """
    nv = wxy.shape[0]
    legs = np.zeros((nv, max(wxy.shape[1] - 1, 1), 5))
    for v in range(nv):
        n = wn[v]
        nxt = -1  # the next leg of non-zero length after leg i
        for i in range(n - 2, -1, -1):
            lx = wxy[v, i + 1, 0] - wxy[v, i, 0]
            ly = wxy[v, i + 1, 1] - wxy[v, i, 1]
            ll = math.sqrt(lx * lx + ly * ly)
            alpha = math.atan2(ly, lx)
            legs[v, i, _LX] = lx
            legs[v, i, _LY] = ly
            legs[v, i, _LL] = ll
            legs[v, i, _ALPHA] = alpha
            legs[v, i, _VTURN] = -1.0
            if nxt >= 0:
                turn = abs(_wrap(legs[v, nxt, _ALPHA] - alpha))
                if turn > 1e-6:
                    l_next = min(ll, legs[v, nxt, _LL])
                    v_turn = max(rmax * l_next / turn, 0.05 * vmax[v])
                    legs[v, i, _VTURN] = max(v_turn, vmax[v] * max(math.cos(turn), 0.0))
            if ll > 1e-9:
                nxt = i
    return legs


@kernel
def _clock_s(
    t: float, wt: NDArray[np.float64], ws: NDArray[np.float64], n: int, lo: int
) -> tuple[float, int]:
    """Planned arc length (m) at time ``t``, linear between waypoint times; and the cursor.

    ``lo`` is where the previous call found ``t`` (``wt[lo] <= t < wt[lo + 1]``);
    the times asked for rise, so the cursor moves a step or two, not a search.
    """
    if t <= wt[0]:
        return float(ws[0]), lo
    if t >= wt[n - 1]:
        return float(ws[n - 1]), lo
    while wt[lo + 1] <= t:
        lo += 1
    while wt[lo] > t:
        lo -= 1
    span = wt[lo + 1] - wt[lo]
    if span <= 0.0:
        return float(ws[lo + 1]), lo
    return float(ws[lo] + (t - wt[lo]) / span * (ws[lo + 1] - ws[lo])), lo


@kernel
def _speed_command(
    v_plan: float, s_plan: float, s_act: float, err: float, v_turn: float, dist_end: float,
    vmax: float, stopped: bool,
) -> float:  # fmt: skip
    """Speed (m/s): the clock's plus a correction on the arc length, eased for turns."""
    cmd = v_plan + _K_SCHEDULE * (s_plan - s_act)
    cmd *= max(math.cos(err), 0.0)
    if v_turn >= 0.0:  # slow for a sharp turn: arrive no faster than lets it be made
        cmd = min(cmd, v_turn + 1.0 * dist_end)
    cmd = min(max(cmd, 0.0), vmax)
    return 0.0 if stopped else cmd


@kernel
def _ground_velocity(
    cmd: float, psi: float, cu: float, cv: float, vmax: float, stopped: bool
) -> tuple[float, float]:
    """Ground velocity (m/s) of a vessel asked for ``cmd`` over the ground on course ``psi``.

    As ArduPilot Rover does: it holds the course over the ground (crabbing) and the
    ground speed, through the water at most ``vmax``; where ``cmd`` needs more, it
    makes the most ground speed it can on the course (:func:`usvplan.plan.current.
    ground_speed_mps`), and where the course cannot be made good at all it sails
    flat out towards it and drifts. Stopped at its goal it holds station.
    """
    if stopped:
        return 0.0, 0.0
    dx, dy = math.cos(psi), math.sin(psi)
    wx, wy = cmd * dx - cu, cmd * dy - cv
    need = math.sqrt(wx * wx + wy * wy)
    if need <= vmax:
        return cmd * dx, cmd * dy
    along = cu * dx + cv * dy
    cross = cu * dy - cv * dx
    disc = vmax * vmax - cross * cross
    if disc >= 0.0 and along + math.sqrt(disc) > 0.0:
        g = along + math.sqrt(disc)
        return g * dx, g * dy
    return cu + wx * vmax / need, cv + wy * vmax / need


# per-vessel state: x, y, heading, speed (floats); leg, clock cursor (ints)
_X, _Y, _PSI, _U = 0, 1, 2, 3
_LEG, _CURSOR = 0, 1
#: Steps simulated per block: the vessels' blocks are stepped in parallel threads,
#: then checked together (about 2 MB of positions per vessel and block).
BLOCK_STEPS = 1 << 16


@kernel
def _start_state(
    wxy: NDArray[np.float64], wn: NDArray[np.int64], legs: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Every vessel at its first waypoint, heading along its first leg of non-zero length."""
    nv = wxy.shape[0]
    fstate = np.zeros((nv, 4))
    istate = np.zeros((nv, 2), dtype=np.int64)
    for v in range(nv):
        fstate[v, _X], fstate[v, _Y] = wxy[v, 0, 0], wxy[v, 0, 1]
        for k in range(wn[v] - 1):
            if legs[v, k, _LX] * legs[v, k, _LX] + legs[v, k, _LY] * legs[v, k, _LY] > 1e-18:
                fstate[v, _PSI] = legs[v, k, _ALPHA]
                break
    return fstate, istate


@kernel
def _move_block(
    v: int, wxy: NDArray[np.float64], wt: NDArray[np.float64], ws: NDArray[np.float64],
    wn: NDArray[np.int64], legs: NDArray[np.float64], vmax: float, rmax: float, dt: float,
    look: float, fstate: NDArray[np.float64], istate: NDArray[np.int64], first: int, last: int,
    out: NDArray[np.float64], cur: NDArray[np.float64], has_cur: bool, cell: float,
) -> None:  # fmt: skip
    """Step vessel ``v`` from step ``first`` up to ``last``, its states into ``out``.

    ``out[k]`` is the state at step ``first + k`` (before that step's move). A
    vessel's motion depends on its own state and the clock only, so the vessels'
    blocks can run side by side. One loop body, as it was in a single kernel (the
    same operations in the same order: the same bits).
    """
    n = wn[v]
    x, y, psi, u = fstate[v, _X], fstate[v, _Y], fstate[v, _PSI], fstate[v, _U]
    leg, cursor = istate[v, _LEG], istate[v, _CURSOR]
    for step in range(first, last):
        k = step - first
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = x, y, psi, u
        t = step * dt  # (after the final step a move is made that nothing records)
        while leg < n - 1:  # advance past finished legs (zero-length ones at once)
            i = leg
            ll = legs[v, i, _LL]
            if ll < 1e-9 or ((x - wxy[v, i, 0]) * legs[v, i, _LX]
                             + (y - wxy[v, i, 1]) * legs[v, i, _LY]) / ll >= ll:
                leg += 1
                continue
            break
        i = leg
        v_turn = -1.0
        if i >= n - 1:  # past the last leg: head for the final point and stop there
            gx = wxy[v, n - 1, 0] - x
            gy = wxy[v, n - 1, 1] - y
            dist_end = math.sqrt(gx * gx + gy * gy)
            s_act = ws[v, n - 1] - dist_end
            psi_d = math.atan2(gy, gx) if dist_end > 1e-6 else psi
        else:  # line of sight on leg i
            lx, ly, ll = legs[v, i, _LX], legs[v, i, _LY], legs[v, i, _LL]
            ex = x - wxy[v, i, 0]
            ey = y - wxy[v, i, 1]
            along = (ex * lx + ey * ly) / ll
            psi_d = legs[v, i, _ALPHA] - math.atan2((-ex * ly + ey * lx) / ll, look)
            s_act = ws[v, i] + max(min(along, ll), 0.0)
            dist_end = max(ll - along, 0.0)
            v_turn = legs[v, i, _VTURN]
        s_plan, cursor = _clock_s(t, wt[v], ws[v], n, cursor)
        s_ahead, cursor = _clock_s(t + dt, wt[v], ws[v], n, cursor)
        err = _wrap(psi_d - psi)
        stopped = i >= n - 1 and dist_end < 1e-3
        if has_cur:  # a ground-speed command; the top speed bounds the water speed
            cmd = _speed_command((s_ahead - s_plan) / dt, s_plan, s_act, err, v_turn, dist_end,
                                 math.inf, stopped)  # fmt: skip
            r = min(max(_K_HEADING * err, -rmax), rmax)
            psi = _wrap(psi + r * dt)
            cu, cv = current_at(cur, x, y, cell)
            gx, gy = _ground_velocity(cmd, psi, cu, cv, vmax, stopped)
            u = math.sqrt(gx * gx + gy * gy)
            x += gx * dt
            y += gy * dt
        else:
            cmd = _speed_command((s_ahead - s_plan) / dt, s_plan, s_act, err, v_turn, dist_end,
                                 vmax, stopped)  # fmt: skip
            r = min(max(_K_HEADING * err, -rmax), rmax)
            u = cmd
            psi = _wrap(psi + r * dt)
            x += cmd * math.cos(psi) * dt
            y += cmd * math.sin(psi) * dt
    fstate[v, _X], fstate[v, _Y], fstate[v, _PSI], fstate[v, _U] = x, y, psi, u
    istate[v, _LEG], istate[v, _CURSOR] = leg, cursor


@kernel
def _check_block(
    pos: NDArray[np.float64], first: int, count: int, steps: int, dt: float,
    occ: NDArray[np.bool_], cell: float, lands: NDArray[np.int32], n_lands: NDArray[np.int32],
    floor2: NDArray[np.float64], r0: int, c0: int,
    has_land: bool, sep: float, every: int, rec: NDArray[np.float64],
    rec_t: NDArray[np.float64], rec_sep: NDArray[np.float64], ground: NDArray[np.float64],
    clear2: NDArray[np.float64], breach: NDArray[np.float64], best: NDArray[np.float64],
    scalars: NDArray[np.float64],
) -> None:  # fmt: skip
    """Check steps ``first .. first + count - 1`` of every vessel (``pos[v, k]``), record samples.

    Grounding, clearance to land, separation at every instant, as the single
    loop did; squared minima, one root where a minimum can change (sqrt is
    monotone and correctly rounded: ``sqrt(min(a, b)) == min(sqrt(a), sqrt(b))``).
    ``scalars`` carries ``[k_rec, best2, left]`` (samples recorded, squared ``best[0]``,
    1 once a vessel is in a chart cell whose land list the window lacks: the check stops
    there, the run is to be made on the whole chart). ``lands``, ``n_lands`` and
    ``floor2`` cover the window whose top-left chart cell is ``(r0, c0)``.
    """
    nv = pos.shape[0]
    rows, cols = occ.shape
    h, w = n_lands.shape
    k_rec = int(scalars[0])
    best2 = scalars[1]
    for k in range(count):
        step = first + k
        t = step * dt
        min_here2 = np.inf
        for a in range(nv):
            xa, ya = pos[a, k, 0], pos[a, k, 1]
            col = int(math.floor(xa / cell))
            row = int(math.floor(rows - ya / cell))
            off = row < 0 or col < 0 or row >= rows or col >= cols
            if (off or occ[row, col]) and np.isnan(ground[a, 0]):
                ground[a, 0], ground[a, 1], ground[a, 2] = t, xa, ya
            if has_land and not off:
                wr, wc = row - r0, col - c0
                if wr < 0 or wc < 0 or wr >= h or wc >= w or n_lands[wr, wc] < 0:
                    scalars[0], scalars[1], scalars[2] = k_rec, best2, 1.0
                    return
                if floor2[wr, wc] < clear2[a]:
                    for j in range(n_lands[wr, wc]):
                        lr, lc = lands[wr, wc, j, 0], lands[wr, wc, j, 1]
                        clear2[a] = min(clear2[a], square_dist2(xa, ya, lr, lc, rows, cell))
            for b in range(a + 1, nv):
                d2 = (xa - pos[b, k, 0]) ** 2 + (ya - pos[b, k, 1]) ** 2
                min_here2 = min(min_here2, d2)
                # d < best[0] needs d2 <= best2; so does a first breach, since every
                # distance before it was >= sep - 1e-9 > d: the root only then
                if d2 <= best2:
                    d = math.sqrt(d2)
                    if d < best[0]:
                        best[0], best[1], best[2], best[3] = d, t, a, b
                        best2 = d2
                    if d < sep - 1e-9 and np.isnan(breach[0]):
                        breach[0], breach[1], breach[2], breach[3] = t, a, b, d
                        breach[4], breach[5], breach[6], breach[7] = xa, ya, pos[b, k, 0], pos[
                            b, k, 1]  # fmt: skip
        if step % every == 0 or step == steps:
            for v in range(nv):
                for c in range(4):
                    rec[k_rec, v, c] = pos[v, k, c]
            rec_t[k_rec] = t
            rec_sep[k_rec] = math.sqrt(min_here2)
            k_rec += 1
    scalars[0] = k_rec
    scalars[1] = best2


def _simulate(
    wxy: NDArray[np.float64], wt: NDArray[np.float64], ws: NDArray[np.float64],
    wn: NDArray[np.int64], vmax: NDArray[np.float64], rmax: float, dt: float, look: float,
    t_end: float, occ: NDArray[np.bool_], cell: float, near: NDArray[np.int64], has_land: bool,
    sep: float, every: int, cur: NDArray[np.float64] | None = None,
    origin: tuple[int, int] = (0, 0),
) -> tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
    NDArray[np.float64], NDArray[np.float64],
]:  # fmt: skip
    """Step every vessel ``dt`` at a time to ``t_end``, checking at every step.

    Blocks of :data:`BLOCK_STEPS` steps: the vessels' moves through a block run
    in parallel threads (the kernels release the GIL), and the block before is
    checked meanwhile. Returns the recorded samples (every ``every``-th step and
    the last) as ``(x, y, heading, speed)`` per vessel, their times and least
    separation; per vessel the first grounding ``(t, x, y)`` (nan if none) and
    the least clearance; and ``info``: the first separation breach
    ``(t, a, b, d, ax, ay, bx, by)`` then the least separation ``(d, t, a, b)``.

    ``near`` (chart cells) covers the window of the chart whose top-left cell is
    ``origin`` (default: the whole chart, ``occ``'s shape); :class:`LeftWindow` is
    raised, at the step it happens, once a vessel is in a chart cell whose land
    candidates it does not hold exactly (:func:`~usvplan.plan.safety.land_window.land_candidates`).
    """
    nv = wxy.shape[0]
    steps = int(math.ceil(t_end / dt))
    n_rec = steps // every + 2
    rec = np.zeros((n_rec, nv, 4))
    rec_t = np.zeros(n_rec)
    rec_sep = np.full(n_rec, np.inf)
    ground = np.full((nv, 3), np.nan)
    clear2 = np.full(nv, np.inf)  # squared least clearance per vessel
    breach = np.full(8, np.nan)
    best = np.array([np.inf, np.nan, -1.0, -1.0])
    scalars = np.array([0.0, np.inf, 0.0])  # samples recorded, squared best[0], left
    legs = _leg_table(wxy, wn, vmax, rmax)
    r0, c0 = origin
    lands, n_lands, floor2 = land_candidates(near, cell, r0, c0, occ.shape[0], occ.shape[1])
    fstate, istate = _start_state(wxy, wn, legs)
    has_cur = cur is not None
    water = np.zeros((1, 1, 2)) if cur is None else cur
    buffers = [np.empty((nv, min(BLOCK_STEPS, steps + 1), 4)) for _ in range(2)]

    def move(v: int, first: int, count: int, out: NDArray[np.float64]) -> None:
        _move_block(v, wxy, wt, ws, wn, legs, float(vmax[v]), rmax, dt, look, fstate, istate,
                    first, first + count, out[v], water, has_cur, cell)  # fmt: skip

    def check(first: int, count: int, pos: NDArray[np.float64]) -> bool:
        _check_block(pos, first, count, steps, dt, occ, cell, lands, n_lands, floor2, r0, c0,
                     has_land, sep, every, rec, rec_t, rec_sep, ground, clear2, breach, best,
                     scalars)  # fmt: skip
        return bool(scalars[2] == 0.0)

    _pipeline(steps + 1, buffers, move, check)
    if scalars[2] != 0.0:
        raise LeftWindow
    k_rec = int(scalars[0])
    info = np.concatenate((breach, best))
    return rec[:k_rec], rec_t[:k_rec], rec_sep[:k_rec], ground, np.sqrt(clear2), info


def _pipeline(
    total: int,
    buffers: list[NDArray[np.float64]],
    move: Callable[[int, int, int, NDArray[np.float64]], None],
    check: Callable[[int, int, NDArray[np.float64]], bool],
) -> None:
    """Move every vessel through block ``b + 1`` while block ``b`` is checked here.

    ``check`` returns False to stop (no block after it is checked).

    A task a vessel, on as many threads as cores (at most one a vessel); each
    vessel's blocks run in order, so its state carries over from one to the next.
    """
    nv, size = buffers[0].shape[0], buffers[0].shape[1]
    blocks = [(first, min(size, total - first)) for first in range(0, total, size)]
    workers = max(1, min(nv, (os.cpu_count() or 1)))
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="usvplan-sim") as pool:

        def submit(b: int) -> list[Future[None]]:
            first, count = blocks[b]
            return [pool.submit(move, v, first, count, buffers[b % 2]) for v in range(nv)]

        pending = submit(0)
        for b, (first, count) in enumerate(blocks):
            for task in pending:
                task.result()
            if b + 1 < len(blocks):
                pending = submit(b + 1)
            if not check(first, count, buffers[b % 2]):
                break


class LeftWindow(Exception):
    """A simulated vessel reached a cell whose land candidates the window does not hold."""


@dataclass
class SimulationWork:
    """What :func:`simulate_fleet` made: cells of nearest-land maps, whole-chart reruns."""

    land_cells: int = 0
    fallbacks: int = 0


def _heading_at(plan: FleetPlan, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The plan's formation heading at times ``t`` (held from tick to tick)."""
    lead = plan.tracks[0]
    resolved = plan.parameters.get("resolved", {})
    raw = resolved.get("heading_rad") if isinstance(resolved, dict) else None
    if raw is None or len(raw) != len(lead.times_s):
        return np.zeros(t.shape)
    heads = np.asarray(raw, dtype=np.float64)
    k = np.clip(np.searchsorted(lead.times_s, t, side="right") - 1, 0, len(heads) - 1)
    return heads[k]


def _spacing_m(plan: FleetPlan) -> float:
    resolved = plan.parameters.get("resolved", {})
    if isinstance(resolved, dict) and "spacing_m" in resolved:
        return float(resolved["spacing_m"])
    return 1.0


def _min_separation_m(plan: FleetPlan) -> float:
    resolved = plan.parameters.get("resolved", {})
    if isinstance(resolved, dict) and resolved.get("min_separation_m") is not None:
        return float(resolved["min_separation_m"])
    return 0.0


def simulate_fleet(
    grid: Grid,
    plan: FleetPlan,
    *,
    dt_s: float = 0.01,
    max_speed_mps: float | None = None,
    max_turn_rate_rad_s: float = 1.5,
    lookahead_m: float | None = None,
    min_separation_m: float | None = None,
    settle_s: float = 20.0,
    max_samples: int = 20000,
    work: SimulationWork | None = None,
) -> SimulationResult:
    """Fly the plan's vessels as unicycles and check grounding and separation (paper 6.5).

    Parameters
    ----------
    grid : Grid
        The chart grid the plan was made on (obstacles, raw land, cell size).
    plan : FleetPlan
        The plan; each vessel follows its own ``waypoints`` on the common clock.
    dt_s : float
        Integration step, seconds (paper: 0.01 s).
    max_speed_mps, max_turn_rate_rad_s : float
        Unicycle limits (paper: 1.2 m/s, 1.5 rad/s); each vessel is further
        limited to its own top speed (through the water), which alone bounds it
        when ``max_speed_mps`` is None (the default; the paper's fleets make 1.2 m/s).
    lookahead_m : float, optional
        Line-of-sight lookahead Δ, metres; default the larger of half a cell
        and twice the turning radius at the cruise speed.
    min_separation_m : float, optional
        The separation rule; default the plan's.
    settle_s : float
        Seconds simulated after the last waypoint time.
    max_samples : int
        At most this many instants are kept in the traces (every step is checked).
    work : SimulationWork, optional
        Counts the nearest-land cells allocated and the whole-chart reruns.

    Returns
    -------
    SimulationResult
        Traces, formation error and separation over time, the minima, and one
        violation sentence per grounding or first separation breach.

    Notes
    -----
    The nearest-land map and the land candidates (a feature transform and some 90
    bytes a cell) are made on a window of the chart
    (:func:`~usvplan.plan.safety.land_window.land_window`), not on the whole of it
    (issue 23); the results are the whole chart's, to the bit:

    - a cell's nearest land found in the window at distance ``d`` is the chart's if
      ``d`` is below the cell's least axis gap to a window side inside the chart
      (:func:`~usvplan.plan.safety.land_window.nearest_holds`): every cell outside is at
      least that far. Among land cells at the same distance scipy's transform (Maurer's:
      a pass down each column, then along each row) keeps the first in the row of the
      first in the column; the cells at distance ``d`` are the same in both (all
      inside), the column winners farther than ``d`` cannot be picked, so the same one
      is kept;
    - a cell's candidates (its 3x3 cells', clamped to the chart) are the chart's when
      every one of those cells is in the window and holds; others are marked, and the
      run is stopped at the first step a vessel enters one (or leaves the window while
      on the chart) and made again on the whole chart, as before (``work.fallbacks``);
    - the kernel's positions, cells and distances are in the chart's frame (the window
      only offsets its arrays), the occupancy is the whole chart's (groundings and
      "off the chart" as before), so the same operations give the same bits.

    ``tests/test_simulate_window.py`` checks it.
    """
    if max_speed_mps is None:
        max_speed_mps = math.inf
    if not (dt_s > 0 and max_speed_mps > 0 and max_turn_rate_rad_s > 0):
        raise ValueError("dt_s, max_speed_mps and max_turn_rate_rad_s must be > 0")
    tracks = plan.tracks
    nv = len(tracks)
    wmax = max(len(tr.waypoints) for tr in tracks)
    wxy = np.zeros((nv, wmax, 2))
    wt = np.zeros((nv, wmax))
    ws = np.zeros((nv, wmax))
    wn = np.zeros(nv, dtype=np.int64)
    vmax = np.zeros(nv)
    t_last = 0.0
    cruise = 0.0
    for v, tr in enumerate(tracks):
        pts = np.array([[w.xy.x_m, w.xy.y_m] for w in tr.waypoints])
        ts = np.array([w.t_s for w in tr.waypoints])
        n = len(pts)
        wxy[v, :n] = pts
        wxy[v, n:] = pts[-1]
        wt[v, :n] = ts
        wt[v, n:] = ts[-1]
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        ws[v, :n] = s
        ws[v, n:] = s[-1]
        wn[v] = n
        vmax[v] = min(max_speed_mps, tr.max_speed_mps)
        t_last = max(t_last, float(ts[-1]))
        cruise = max(cruise, max((w.speed_mps for w in tr.waypoints), default=0.0))
    cell = float(grid.cell_size_m)
    if lookahead_m is None:
        lookahead_m = max(0.5 * cell, 2.0 * min(cruise, max_speed_mps) / max_turn_rate_rad_s)
    work = SimulationWork() if work is None else work
    occ = np.ascontiguousarray(grid.occupancy, dtype=np.bool_)
    threshold = np.float32(grid.expansion_rate)
    r0, r1, c0, c1 = land_window(grid, wxy, float(lookahead_m))
    land = np.asarray(grid.land_fraction[r0:r1, c0:c1] >= threshold, dtype=bool)
    whole = land.shape == occ.shape
    has_land = bool(land.any())
    sep = _min_separation_m(plan) if min_separation_m is None else float(min_separation_m)
    t_end = t_last + settle_s
    steps = int(math.ceil(t_end / dt_s))
    every = max(1, int(math.ceil(steps / max_samples)))
    cur = grid_current(grid)
    args = (wxy, wt, ws, wn, vmax, float(max_turn_rate_rad_s), float(dt_s), float(lookahead_m),
            float(t_end), occ, cell)  # fmt: skip
    tail: tuple[float, int] = (sep if nv > 1 else -1.0, every)
    flow: dict[str, Any] = {} if cur is None else {"cur": cur}  # a test reference takes none
    out = None
    if has_land and not whole:  # the nearest land round the vessels' reach
        work.land_cells += land.size
        try:
            out = _simulate(*args, nearest_land(land, r0, c0), True, *tail, **flow,
                            origin=(r0, c0))  # fmt: skip
        except LeftWindow:
            pass
    if out is None:  # the whole chart, as before windows (a chart of no land needs no map)
        if not whole:  # the window had no land, or a vessel left where it is exact
            land = np.asarray(grid.land_fraction >= threshold, dtype=bool)
            has_land = bool(land.any())
            work.fallbacks += has_land
        near = np.zeros((1, 1, 2), dtype=np.int64)
        if has_land:
            work.land_cells += land.size
            near = nearest_land(land, 0, 0)
        out = _simulate(*args, near, has_land, *tail, **flow)
    rec, rec_t, rec_sep, ground, clear, info = out
    names = [tr.name for tr in tracks]
    traces = tuple(
        VesselTrace(
            names[v], rec_t.copy(), rec[:, v, :2].copy(), rec[:, v, 2].copy(), rec[:, v, 3].copy()
        )  # fmt: skip
        for v in range(nv)
    )
    violations: list[str] = []
    for v in range(nv):
        if not math.isnan(ground[v, 0]):
            gx, gy = ground[v, 1], ground[v, 2]
            row = int(math.floor(grid.rows - gy / cell))
            col = int(math.floor(gx / cell))
            where = (
                f"obstacle cell (row {row}, col {col})"
                if 0 <= row < grid.rows and 0 <= col < grid.cols
                else "off the chart"
            )
            violations.append(
                f"vessel {names[v]!r} runs aground at t = {ground[v, 0]:.2f} s at "
                f"({gx:.2f}, {gy:.2f}) m, entering {where}"
            )
    breach, best = info[:8], info[8:]
    if nv > 1 and not math.isnan(breach[0]):
        a, b = int(breach[1]), int(breach[2])
        violations.append(
            f"vessels {names[a]!r} and {names[b]!r} come {breach[3]:.2f} m apart at "
            f"t = {breach[0]:.2f} s ({names[a]} at ({breach[4]:.2f}, {breach[5]:.2f}) m, "
            f"{names[b]} at ({breach[6]:.2f}, {breach[7]:.2f}) m), closer than the minimum "
            f"separation {sep:g} m"
        )
    if nv > 1:
        lead = rec[:, 0, :2]
        foll = rec[:, 1:, :2]
        ideal = lead[:, None, :] + slot_offsets(plan.formation, _heading_at(plan, rec_t)) * (
            _spacing_m(plan)
        )
        d = foll - ideal
        ferr = np.hypot(d[..., 0], d[..., 1]).max(axis=1)
        min_sep: float | None = float(best[0])
    else:
        ferr = np.zeros(rec_t.shape)
        rec_sep = np.full(rec_t.shape, np.inf)
        min_sep = None
    if has_land:
        min_clear = float(clear.min())
    else:  # no land on the chart: the grid's edge is the only boundary
        w, h = grid.cols * cell, grid.rows * cell
        xs, ys = rec[..., 0], rec[..., 1]
        min_clear = float(np.min(np.minimum.reduce([xs, ys, w - xs, h - ys])))
    return SimulationResult(
        traces=traces,
        t_s=rec_t,
        formation_error_m=ferr,
        separation_m=rec_sep,
        min_separation_m=min_sep,
        min_clearance_m=min_clear,
        violations=tuple(violations),
    )
