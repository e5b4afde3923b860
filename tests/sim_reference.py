"""The simulation's stepping loop as it was before issue 12: the reference for its kernel.

A verbatim copy of the 0.01 s Euler loop of ``usvplan.plan.simulate`` before it
was restructured (leg geometry per step, binary-searched clock, every clearance
and separation evaluated at every step). ``tests/test_plan_simulate_equivalence.py``
checks that the package's kernel gives the same traces and verdicts.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

_K_HEADING = 3.0  # 1/s, heading-error gain
_K_SCHEDULE = 0.5  # 1/s, arc-length schedule gain


@numba.njit(cache=True, nogil=True)
def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True, nogil=True)
def _interp_s(t: float, wt: NDArray[np.float64], ws: NDArray[np.float64], n: int) -> float:
    if t <= wt[0]:
        return float(ws[0])
    if t >= wt[n - 1]:
        return float(ws[n - 1])
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if wt[mid] <= t:
            lo = mid
        else:
            hi = mid
    span = wt[hi] - wt[lo]
    if span <= 0.0:
        return float(ws[hi])
    return float(ws[lo] + (t - wt[lo]) / span * (ws[hi] - ws[lo]))


@numba.njit(cache=True, nogil=True)
def _square_dist(x: float, y: float, r: int, c: int, rows: int, cell: float) -> float:
    """Distance (m) from plane point (x, y) to the square of cell (r, c)."""
    x0 = c * cell
    x1 = x0 + cell
    y1 = (rows - r) * cell
    y0 = y1 - cell
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, nogil=True)
def reference_simulate(
    wxy: NDArray[np.float64], wt: NDArray[np.float64], ws: NDArray[np.float64],
    wn: NDArray[np.int64], vmax: NDArray[np.float64], rmax: float, dt: float, look: float,
    t_end: float, occ: NDArray[np.bool_], cell: float, near: NDArray[np.int64], has_land: bool,
    sep: float, every: int,
) -> tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
    NDArray[np.float64], NDArray[np.float64],
]:  # fmt: skip
    nv = wxy.shape[0]
    rows, cols = occ.shape
    steps = int(math.ceil(t_end / dt))
    n_rec = steps // every + 2
    rec = np.zeros((n_rec, nv, 4))
    rec_t = np.zeros(n_rec)
    rec_sep = np.full(n_rec, np.inf)
    # per vessel: grounding time, x, y (nan if none); min clearance
    ground = np.full((nv, 3), np.nan)
    clear = np.full(nv, np.inf)
    # first separation breach: t, a, b, d, ax, ay, bx, by ; and overall min: d, t, a, b
    breach = np.full(8, np.nan)
    best = np.array([np.inf, np.nan, -1.0, -1.0])
    x = np.zeros(nv)
    y = np.zeros(nv)
    psi = np.zeros(nv)
    u = np.zeros(nv)
    leg = np.zeros(nv, dtype=np.int64)
    for v in range(nv):
        x[v] = wxy[v, 0, 0]
        y[v] = wxy[v, 0, 1]
        psi[v] = 0.0
        for k in range(wn[v] - 1):
            dx = wxy[v, k + 1, 0] - wxy[v, k, 0]
            dy = wxy[v, k + 1, 1] - wxy[v, k, 1]
            if dx * dx + dy * dy > 1e-18:
                psi[v] = math.atan2(dy, dx)
                break
    k_rec = 0
    for step in range(steps + 1):
        t = step * dt
        # --- checks at this instant
        min_here = np.inf
        for a in range(nv):
            # grounding
            col = int(math.floor(x[a] / cell))
            row = int(math.floor(rows - y[a] / cell))
            off = row < 0 or col < 0 or row >= rows or col >= cols
            if (off or occ[row, col]) and np.isnan(ground[a, 0]):
                ground[a, 0] = t
                ground[a, 1] = x[a]
                ground[a, 2] = y[a]
            if has_land and not off:
                for dr in range(-1, 2):
                    for dc in range(-1, 2):
                        rr = min(max(row + dr, 0), rows - 1)
                        cc = min(max(col + dc, 0), cols - 1)
                        d = _square_dist(x[a], y[a], near[rr, cc, 0], near[rr, cc, 1], rows, cell)
                        if d < clear[a]:
                            clear[a] = d
            for b in range(a + 1, nv):
                d = math.sqrt((x[a] - x[b]) ** 2 + (y[a] - y[b]) ** 2)
                if d < min_here:
                    min_here = d
                if d < best[0]:
                    best[0] = d
                    best[1] = t
                    best[2] = a
                    best[3] = b
                if d < sep - 1e-9 and np.isnan(breach[0]):
                    breach[0] = t
                    breach[1] = a
                    breach[2] = b
                    breach[3] = d
                    breach[4] = x[a]
                    breach[5] = y[a]
                    breach[6] = x[b]
                    breach[7] = y[b]
        if step % every == 0 or step == steps:
            for v in range(nv):
                rec[k_rec, v, 0] = x[v]
                rec[k_rec, v, 1] = y[v]
                rec[k_rec, v, 2] = psi[v]
                rec[k_rec, v, 3] = u[v]
            rec_t[k_rec] = t
            rec_sep[k_rec] = min_here
            k_rec += 1
        if step == steps:
            break
        # --- guidance and motion
        for v in range(nv):
            n = wn[v]
            # advance past finished legs
            while leg[v] < n - 1:
                i = leg[v]
                lx = wxy[v, i + 1, 0] - wxy[v, i, 0]
                ly = wxy[v, i + 1, 1] - wxy[v, i, 1]
                ll = math.sqrt(lx * lx + ly * ly)
                if ll < 1e-9:
                    leg[v] += 1
                    continue
                along = ((x[v] - wxy[v, i, 0]) * lx + (y[v] - wxy[v, i, 1]) * ly) / ll
                if along >= ll:
                    leg[v] += 1
                    continue
                break
            i = leg[v]
            if i >= n - 1:
                # past the last leg: head for the final point and stop there
                gx = wxy[v, n - 1, 0] - x[v]
                gy = wxy[v, n - 1, 1] - y[v]
                gd = math.sqrt(gx * gx + gy * gy)
                s_act = ws[v, n - 1] - gd
                alpha = math.atan2(gy, gx) if gd > 1e-6 else psi[v]
                psi_d = alpha
                dist_end = gd
                turn_next = 0.0
                l_next = 1e9
            else:
                lx = wxy[v, i + 1, 0] - wxy[v, i, 0]
                ly = wxy[v, i + 1, 1] - wxy[v, i, 1]
                ll = math.sqrt(lx * lx + ly * ly)
                alpha = math.atan2(ly, lx)
                ex = x[v] - wxy[v, i, 0]
                ey = y[v] - wxy[v, i, 1]
                along = (ex * lx + ey * ly) / ll
                e = (-ex * ly + ey * lx) / ll
                psi_d = alpha - math.atan2(e, look)
                s_act = ws[v, i] + max(min(along, ll), 0.0)
                dist_end = max(ll - along, 0.0)
                # the turn at the end of this leg
                turn_next = 0.0
                l_next = ll
                for k in range(i + 1, n - 1):
                    mx = wxy[v, k + 1, 0] - wxy[v, k, 0]
                    my = wxy[v, k + 1, 1] - wxy[v, k, 1]
                    ml = math.sqrt(mx * mx + my * my)
                    if ml > 1e-9:
                        turn_next = abs(_wrap(math.atan2(my, mx) - alpha))
                        l_next = min(ll, ml)
                        break
            # speed on the clock
            s_plan = _interp_s(t, wt[v], ws[v], n)
            s_ahead = _interp_s(t + dt, wt[v], ws[v], n)
            v_plan = (s_ahead - s_plan) / dt
            cmd = v_plan + _K_SCHEDULE * (s_plan - s_act)
            err = _wrap(psi_d - psi[v])
            cmd *= max(math.cos(err), 0.0)
            if turn_next > 1e-6:
                # slow for a sharp turn: arrive no faster than lets the turn be made
                v_turn = max(rmax * l_next / turn_next, 0.05 * vmax[v])
                v_turn = max(v_turn, vmax[v] * max(math.cos(turn_next), 0.0))
                cmd = min(cmd, v_turn + 1.0 * dist_end)
            cmd = min(max(cmd, 0.0), vmax[v])
            if i >= n - 1 and dist_end < 1e-3:
                cmd = 0.0
            r = min(max(_K_HEADING * err, -rmax), rmax)
            u[v] = cmd
            psi[v] = _wrap(psi[v] + r * dt)
            x[v] += cmd * math.cos(psi[v]) * dt
            y[v] += cmd * math.sin(psi[v]) * dt
    info = np.concatenate((breach, best))
    return rec[:k_rec], rec_t[:k_rec], rec_sep[:k_rec], ground, clear, info
