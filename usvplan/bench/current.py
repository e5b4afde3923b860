"""The current benchmark (issue 19): plans in a flowing reach against a time-optimal reference.

On the drawn reach of :mod:`usvplan.bench.reach` (1.4 km, an island splitting it
into a wide arm at 1.4 m/s and a narrow one at 0.35 m/s, 1.0 m/s mid-channel
elsewhere, slower near the banks; vessels making 1.8 m/s through the water),
upstream and downstream, one vessel and a triangle:

- **reference**: the fastest route on a fine lattice (points every quarter cell, 32
  moves: the 8 neighbours, the 8 knight moves and the 16 moves by (1, 3) and (2, 3)),
  at the plan's planned speed through the water (:func:`planned_water_mps`), each
  move's time the sum over four pieces of length over the ground speed there
  (:func:`usvplan.plan.current.ground_speed_mps`, the current sampled as the
  planner does, :mod:`usvplan.plan.safety.flow_field`), moves that touch an
  obstacle cell or cannot stem the current left out; Dijkstra
  (:func:`scipy.sparse.csgraph.dijkstra`);
- **shortest**: the shortest route on the same lattice, sailed at the same speed
  through the water in the current (its time from the same move times);
- **plan**: ``plan_fleet`` on the grid with its current, then sailed by the plan's
  check simulation in the same current (:func:`usvplan.plan.safety.simulate.simulate_fleet`);
- **ignores current**: ``plan_fleet`` on the same grid without its current, sailed
  in the current.

Columns: the leader's simulated arrival over the reference's time; the clock
error, planned arrival against simulated (the leader first within 1 m of its
goal); the worst leg's need through the water over the planned speed
(:func:`usvplan.plan.fleet.ground_speed.leg_water_speeds`, every vessel). Targets:
at most 1.05x the reference for one vessel and 1.10x for a fleet's leader, the
clock within 2 % of the simulation, no leg above the planned speed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from usvplan.bench.reach import EAST, VESSEL_MPS, WEST, reach_grid
from usvplan.errors import UsvplanError
from usvplan.plan.current import fleet_water_speed_mps
from usvplan.plan.fleet.ground_speed import Flow, leg_water_speeds
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.jit import kernel
from usvplan.plan.moves import segment_clear_f
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.flow_field import current_at
from usvplan.types import Cell, FleetPlan, Formation, Grid

_F = NDArray[np.float64]
SECTION_TITLE = "## Currents: a reach with an island (issue 19)"
TARGET_SINGLE = 1.05
TARGET_LEADER = 1.10
TARGET_CLOCK = 0.02
LATTICE_PER_CELL = 4
PIECES = 4
SPACING_M = 20.0
_MOVES = np.array([(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
                   (1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1)]
                  + [(a * i, b * j) for a, b in ((1, 3), (3, 1), (2, 3), (3, 2))
                     for i in (1, -1) for j in (1, -1)],
                  dtype=np.int64)  # fmt: skip


@kernel
def _lattice_edges(
    occ: NDArray[np.bool_], cur: NDArray[np.float64], cell: float, per: int,
    moves: NDArray[np.int64], speed: float, pieces: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], _F, _F]:  # fmt: skip
    """Every clear, stemmable lattice move: source, target, time (s), length (m)."""
    rows, cols = occ.shape[0], occ.shape[1]
    nr, nc = rows * per, cols * per
    cap = nr * nc * moves.shape[0]
    src = np.empty(cap, dtype=np.int64)
    dst = np.empty(cap, dtype=np.int64)
    tim = np.empty(cap)
    lng = np.empty(cap)
    m = 0
    for i in range(nr):
        for j in range(nc):
            r0 = (i + 0.5) / per
            c0 = (j + 0.5) / per
            if occ[int(r0), int(c0)]:
                continue
            for k in range(moves.shape[0]):
                i1 = i + moves[k, 0]
                j1 = j + moves[k, 1]
                if i1 < 0 or j1 < 0 or i1 >= nr or j1 >= nc:
                    continue
                r1 = (i1 + 0.5) / per
                c1 = (j1 + 0.5) / per
                if not segment_clear_f(occ, c0, r0, c1, r1):
                    continue
                # plane metres: x east = col * cell, y north = (rows - row) * cell
                dx = (c1 - c0) * cell
                dy = -(r1 - r0) * cell
                length = math.sqrt(dx * dx + dy * dy)
                ux, uy = dx / length, dy / length
                t = 0.0
                for p in range(pieces):
                    f = (p + 0.5) / pieces
                    x = (c0 + f * (c1 - c0)) * cell
                    y = (rows - (r0 + f * (r1 - r0))) * cell
                    cu, cv = current_at(cur, x, y, cell)
                    along = cu * ux + cv * uy
                    cross = cu * uy - cv * ux
                    disc = speed * speed - cross * cross
                    g = along + math.sqrt(disc) if disc >= 0.0 else -1.0
                    if g <= 0.0:
                        t = -1.0
                        break
                    t += length / pieces / g
                if t < 0.0:
                    continue
                src[m] = i * nc + j
                dst[m] = i1 * nc + j1
                tim[m] = t
                lng[m] = length
                m += 1
    return src[:m], dst[:m], tim[:m], lng[:m]


@dataclass(frozen=True, slots=True)
class LatticeRoutes:
    """The reference (fastest) and the shortest lattice route's times in the current, seconds."""

    reference_s: float
    shortest_s: float
    shortest_m: float


def lattice_routes(grid: Grid, start: Cell, goal: Cell, speed_mps: float) -> LatticeRoutes:
    """The fastest and the shortest route between two cell centres on the fine lattice."""
    flow = Flow.of_grid(grid)
    if flow is None:
        raise ValueError("the lattice reference needs a grid with a current")
    occ = np.ascontiguousarray(grid.occupancy, dtype=np.bool_)
    per = LATTICE_PER_CELL
    src, dst, tim, lng = _lattice_edges(occ, flow.current_mps, grid.cell_size_m, per, _MOVES,
                                        float(speed_mps), PIECES)  # fmt: skip
    n = grid.rows * per * grid.cols * per
    nc = grid.cols * per

    def node(c: Cell) -> int:  # the lattice point nearest the cell's centre
        return (c.row * per + per // 2) * nc + c.col * per + per // 2

    a, b = node(start), node(goal)
    times = csr_matrix((tim, (src, dst)), shape=(n, n))
    lengths = csr_matrix((lng, (src, dst)), shape=(n, n))
    fastest = dijkstra(times, indices=a)
    dist, pred = dijkstra(lengths, indices=a, return_predecessors=True)
    if not math.isfinite(fastest[b]):
        raise UsvplanError("the lattice has no route between the bench's ends")
    shortest_s, k = 0.0, b
    while k != a:
        p = int(pred[k])
        shortest_s += float(times[p, k])
        k = p
    return LatticeRoutes(float(fastest[b]), shortest_s, float(dist[b]))


@dataclass(frozen=True, slots=True)
class CurrentRow:
    """One planner's figures on one case."""

    case: str
    planner: str
    time_s: float
    ratio: float
    planned_s: float | None
    clock_error: float | None
    water_ratio: float | None
    note: str = ""


def _formation(name: str) -> Formation:
    f = formation_by_name(name)
    return dataclasses.replace(
        f, leader_max_speed_mps=VESSEL_MPS,
        followers=tuple(dataclasses.replace(s, max_speed_mps=VESSEL_MPS) for s in f.followers),
    )  # fmt: skip


def planned_water_mps(plan: FleetPlan | None, formation: Formation, fleet: FleetParams) -> float:
    """The speed through the water a plan was made for: its leader's planned speed, m/s.

    The schedule sails every vessel at ``speed_margin`` of its top speed through the
    water (issue 19, item 4), and :func:`usvplan.plan.fleet.margins.with_tracking_clearance`
    may lower that margin; the reference must be timed at the same speed, or a plan at
    0.9 of the top speed is compared with a route sailed flat out.
    """
    resolved = {} if plan is None else plan.parameters.get("resolved", {})
    speeds = resolved.get("planned_speed_mps") if isinstance(resolved, dict) else None
    if isinstance(speeds, dict) and speeds:
        return float(min(speeds.values()))
    margin = resolved.get("speed_margin") if isinstance(resolved, dict) else None
    if isinstance(margin, int | float):
        fleet = dataclasses.replace(fleet, speed_margin=float(margin))
    return fleet_water_speed_mps(formation, fleet)


def _sailed(plan: FleetPlan, grid: Grid) -> tuple[float, float]:
    """The leader's simulated arrival in the grid's current (s) and the worst water need ratio.

    The ratio is each leg's need through the water over its vessel's *planned* speed
    (``resolved.planned_speed_mps``; the top speed times the speed margin).
    """
    from usvplan.plan.safety.simulate import simulate_fleet

    planned = plan.tracks[0].waypoints[-1].t_s
    sim = simulate_fleet(grid, plan, max_speed_mps=VESSEL_MPS, settle_s=2.0 * planned + 60.0)
    end = plan.tracks[0].waypoints[-1]
    d = np.hypot(*(sim.traces[0].xy_m - [end.xy.x_m, end.xy.y_m]).T)
    arrival = float(sim.t_s[np.argmax(d < 1.0)]) if (d < 1.0).any() else math.inf
    flow = Flow.of_grid(grid)
    resolved = plan.parameters.get("resolved", {})
    speeds = resolved.get("planned_speed_mps", {}) if isinstance(resolved, dict) else {}
    margin = resolved.get("speed_margin", 1.0) if isinstance(resolved, dict) else 1.0
    worst = 0.0
    if flow is not None:
        for tr in plan.tracks:
            xy = np.array([[w.xy.x_m, w.xy.y_m] for w in tr.waypoints])
            t = np.array([w.t_s for w in tr.waypoints])
            speed = float(speeds.get(tr.name, float(margin) * tr.max_speed_mps))
            worst = max(worst, float(leg_water_speeds(xy, t, flow).water_mps.max(initial=0.0))
                        / speed)  # fmt: skip
    return arrival, worst


def run_case(fleet_name: str, upstream: bool, seed: int, aco: AcoParams) -> list[CurrentRow]:
    """Every planner's row on one case (picklable task).

    The lattice routes are timed at the plan's planned speed through the water
    (:func:`planned_water_mps`), the speed the plan itself sails at.
    """
    grid = reach_grid()
    still = reach_grid(current=False)
    start, goal = (EAST, WEST) if upstream else (WEST, EAST)
    case = f"{fleet_name}, {'upstream' if upstream else 'downstream'}"
    formation = _formation(fleet_name)
    fleet = FleetParams(spacing_m=SPACING_M) if formation.followers else FleetParams()
    plans: list[tuple[str, FleetPlan | None, str]] = []
    for label, chart in (("plan", grid), ("plan ignoring the current", still)):
        try:
            plans.append((label, plan_fleet(chart, formation, start, goal, aco=aco, fleet=fleet,
                                            rng=seed), ""))  # fmt: skip
        except UsvplanError as exc:
            plans.append((label, None, str(exc)))
    ref = lattice_routes(grid, start, goal, planned_water_mps(plans[0][1], formation, fleet))
    rows = [CurrentRow(case, "reference (lattice, fastest)", ref.reference_s, 1.0, None, None,
                       None),
            CurrentRow(case, "shortest route (lattice)", ref.shortest_s,
                       ref.shortest_s / ref.reference_s, None, None, None)]  # fmt: skip
    for label, plan, note in plans:
        if plan is None:
            rows.append(CurrentRow(case, label, math.nan, math.nan, None, None, None, note))
            continue
        arrival, worst = _sailed(plan, grid)
        planned = plan.tracks[0].waypoints[-1].t_s
        rows.append(CurrentRow(case, label, arrival, arrival / ref.reference_s, planned,
                               (planned - arrival) / arrival, worst))  # fmt: skip
    return rows


def _run_task(task: tuple[str, bool, int, AcoParams]) -> list[CurrentRow]:
    return run_case(*task)


def current_cases(seeds: int) -> list[tuple[str, bool, int]]:
    """The cases: one vessel and a triangle, upstream and downstream, ``seeds`` seeds each."""
    return [(f, up, seed) for f in ("single", "triangle") for up in (True, False)
            for seed in range(1, seeds + 1)]  # fmt: skip


def _fmt(value: float | None, spec: str) -> str:
    if value is None:
        return "-"
    return "n/a" if not math.isfinite(value) else format(value, spec)


def current_table(rows: Sequence[CurrentRow]) -> str:
    """The Markdown table of the rows (means over seeds, worst of the water ratio)."""
    groups: dict[tuple[str, str], list[CurrentRow]] = {}
    for r in rows:
        groups.setdefault((r.case, r.planner), []).append(r)
    lines = ["| case | route | time s | x reference | planned s | clock error | worst leg "
             "water / planned speed |", "|---|---|---:|---:|---:|---:|---:|"]
    for (case, planner), rs in groups.items():
        def mean(vals: list[float | None]) -> float | None:
            got = [v for v in vals if v is not None]
            return None if not got else float(np.mean(got))

        water = [r.water_ratio for r in rs if r.water_ratio is not None]
        clock = mean([r.clock_error for r in rs])
        lines.append(
            f"| {case} | {planner} | {_fmt(mean([r.time_s for r in rs]), '.0f')} | "
            f"{_fmt(mean([r.ratio for r in rs]), '.3f')} | "
            f"{_fmt(mean([r.planned_s for r in rs]), '.0f')} | "
            f"{'-' if clock is None else _fmt(100 * clock, '+.1f') + ' %'} | "
            f"{_fmt(max(water) if water else None, '.3f')} |"
        )
    return "\n".join(lines)


def run_current_bench(*, seeds: int = 1, aco: AcoParams | None = None,
                      progress: Callable[[str], None] | None = None,
                      mapper: Callable[..., object] | None = None) -> str:  # fmt: skip
    """Run every case and return the Markdown section for ``docs/benchmarks.md``."""
    params = aco or AcoParams()
    cases = current_cases(seeds)
    rows: list[CurrentRow] = []
    tasks = [(f, up, s, params) for f, up, s in cases]
    results = mapper(_run_task, tasks) if mapper is not None else [_run_task(t) for t in tasks]
    for (f, up, s), got in zip(cases, results, strict=True):  # type: ignore[call-overload]
        rows.extend(got)
        if progress is not None:
            plan = next((r for r in got if r.planner == "plan"), None)
            ratio = "-" if plan is None else _fmt(plan.ratio, ".3f")
            progress(f"current: {f} {'upstream' if up else 'downstream'} seed {s}: plan {ratio}x")
    return _report(rows, seeds)


def verdicts(rows: Sequence[CurrentRow]) -> list[str]:
    """One line per case: the plan's figures against the targets, met or missed."""
    cases: dict[str, list[CurrentRow]] = {}
    for r in rows:
        if r.planner == "plan" and math.isfinite(r.ratio):
            cases.setdefault(r.case, []).append(r)
    out = []
    for case, rs in cases.items():
        target = TARGET_SINGLE if case.startswith("single") else TARGET_LEADER
        ratio = max(r.ratio for r in rs)
        clock = max(abs(r.clock_error or 0.0) for r in rs) <= TARGET_CLOCK
        water = max(r.water_ratio or 0.0 for r in rs) <= 1.0 + 1e-6
        marks = [f"time {ratio:.3f}x ({'met' if ratio <= target else 'missed'}, <= "
                 f"{target}x)", f"clock {'met' if clock else 'missed'}",
                 f"water speed {'met' if water else 'missed'}"]  # fmt: skip
        out.append(f"- {case}{' (worst seed)' if len(rs) > 1 else ''}: " + ", ".join(marks))
    return out


_READING = (
    "Reading: every plan sails at its planned speed through the water, the speed margin "
    "(`--speed-margin`, default 0.9) of the top speed: 1.62 m/s here, and the lattice "
    "routes are timed at that same speed (timed at the 1.8 m/s top speed instead, the "
    "reference was 13 % faster upstream than any plan could be). The plan's clock is its "
    "ground-speed schedule (`usvplan.plan.fleet.ground_speed`), so the simulated boat "
    "arrives when the plan says, and no leg asks any vessel for more than its planned speed "
    "through the water; a plan that ignores the current is wrong by half its time upstream "
    "and asks for more than the vessel can make. The time against the reference is the "
    "route's: the colony takes the slow arm upstream and the fast one downstream, its path "
    "is refined for time in a corridor round it (`usvplan.plan.colony.refine`) and pulled "
    "off the taut string into the slack water by the banks, where the current tapers "
    "(`usvplan.plan.track.taut.descend_for_time`). A ratio below 1 is the lattice's "
    "coarseness (32 directions, quarter-cell points: it cannot bend as gently as the "
    "plan), not a plan faster than possible. A fleet is timed by its slowest-needed vessel "
    "on every stretch, each in its own current on its own track, so a triangle's leader "
    "arrives later than a lone vessel: upstream its followers stand out from the bank into "
    "faster water; downstream the formation's route runs straight down the wide arm by the "
    "island, and the follower on the island side sails in the slack water there (the "
    "leader's route is chosen for the leader's time, not the fleet's).\n"
)


def _report(rows: Sequence[CurrentRow], seeds: int) -> str:
    failed = [r for r in rows if r.note]
    notes = "".join(f"\n- {r.case}, {r.planner}: {r.note}" for r in failed)
    notes += "\n" + "\n".join(verdicts(rows)) + "\n\n" + _READING
    return (
        f"{SECTION_TITLE}\n\n"
        f"`usvplan bench --suite current --seeds {seeds}`: the drawn 1.4 km reach of "
        "`usvplan.bench.reach` (wide arm 1.4 m/s, narrow arm 0.35 m/s, 1.0 m/s mid-channel, a "
        f"bank profile), vessels making {VESSEL_MPS} m/s through the water (planned at "
        f"{FleetParams().speed_margin:g} of it, {FleetParams().speed_margin * VESSEL_MPS:.2f} "
        "m/s), triangle at 20 m spacing. "
        "Time: the leader's arrival sailed by the plan's check simulation in the current "
        "(the lattice routes: their own time in the current); x reference: over the fastest "
        "route on a quarter-cell lattice with 32 moves at the planned speed through the water "
        "(Dijkstra, time costs); clock error: "
        "planned arrival against simulated; the worst leg's need through the water over the "
        f"planned speed, every vessel. Targets: <= {TARGET_SINGLE}x the reference for one "
        f"vessel, <= {TARGET_LEADER}x for the leader, clock within {100 * TARGET_CLOCK:.0f} %, "
        "no leg above 1.000.\n\n" + current_table(rows) + "\n" + notes + "\n"
    )


def merge_section(document: str, section: str) -> str:
    r"""``document`` with its current-bench section replaced by ``section`` (or it appended).

    Examples
    --------
    >>> merge_section("# B\n\n## Other\nx\n", SECTION_TITLE + "\nnew\n")[-30:]
    'with an island (issue 19)\nnew\n'
    """
    at = document.find(SECTION_TITLE)
    if at < 0:
        return (document.rstrip("\n") + "\n\n" if document.strip() else "") + section
    end = document.find("\n## ", at + len(SECTION_TITLE))
    rest = "" if end < 0 else document[end + 1 :]
    return document[:at] + section.rstrip("\n") + "\n" + ("\n" + rest if rest else "")
