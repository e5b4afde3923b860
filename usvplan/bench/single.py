"""Single-vessel benchmark behind ``usvplan bench``: LF-ACO against baselines and the paper.

For every benchmark problem (the paper-style Table 3 maps bundled in
``charts/`` and several problems from each bundled Moving AI ``.scen`` file)
and every seed, it runs LF-ACO (:func:`usvplan.plan.colony.lfaco.plan_leader`), the
classic ACA (:func:`usvplan.bench.baselines.plan_aca`) and, where installed and
the map is small, python-motion-planning's ant colony at the same ants x
iterations; and once per problem A* and Theta* (the length reference). Then it
measures LF-ACO on large chart grids: the bundled chart at 1 px a cell and the
same chart resampled to 1000 x 1000 cells.

Lengths are in cell units (cell size 1). "Paper 5" is the paper's section 5 as
written (Algorithm 2 pruning then tangent arcs); "smoothed" is what a single
vessel gets (:func:`usvplan.plan.track.smooth.smooth_cells` with
``pruning="shortest", tighten=True``: the shortest of the paper's track, the
shortest in-sight pruning with the same arcs, and that pruning or the whole
cell path pulled taut round the obstacle corners it wraps, then rounded).
Smoothing keeps the colony's route: it only shortens it within the same
corridor (homotopy class), so it cannot make up for a route that passes the
obstacles on a longer side than Theta*.
Wall times are ``time.perf_counter`` around one plan call, after a warm-up run
that compiles (or loads) the numba kernels.
"""

from __future__ import annotations

import logging
import math
import os
import random
import resource
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.batch.executor import ExecutorSpec, Mapper, serial_map, task_mapper
from usvplan.bench import MOVINGAI_MAPS, PAPER_MAPS
from usvplan.bench.baselines import AcaParams, astar, plan_aca, theta_star
from usvplan.chart.bundled import (
    YANGTZE_WUHAN_CHART,
    bundled_chart_path,
    bundled_dir,
    bundled_map_path,
)
from usvplan.chart.grid import coordination_cells
from usvplan.chart.ingest import ingest_chart
from usvplan.errors import ParameterError
from usvplan.plan.colony.lfaco import AcoResult, plan_leader
from usvplan.plan.moves import count_turns, path_length_cells
from usvplan.plan.params import AcoParams, ConcreteHeuristic
from usvplan.types import Cell

logger = logging.getLogger(__name__)

#: The paper's Table 3 (map, algorithm): (optimal length, iteration, seconds, turns).
PAPER_TABLE3: dict[tuple[str, str], tuple[float, int, float, int]] = {
    ("paper_20x20", "ACA"): (32.6240, 16, 6.86, 11),
    ("paper_20x20", "LF-ACO"): (27.5622, 6, 2.63, 3),
    ("paper_40x40", "ACA"): (60.5269, 29, 75.64, 21),
    ("paper_40x40", "LF-ACO"): (49.1306, 10, 4.89, 7),
}
#: python-motion-planning's ACO is pure Python; beyond this many cells it would take hours.
PMP_MAX_CELLS = 64 * 64
#: ... and it takes seconds a plan even there: its medians use the first seeds only.
PMP_MAX_SEEDS = 3


@dataclass(frozen=True, slots=True)
class Problem:
    """One benchmark problem: a grid, a start and a goal (grid frame, cell size 1)."""

    name: str
    occupancy: NDArray[np.bool_]
    coordination: NDArray[np.bool_]
    start: Cell
    goal: Cell
    optimum_8grid: float | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (int(self.occupancy.shape[0]), int(self.occupancy.shape[1]))


@dataclass(frozen=True, slots=True)
class Run:
    """One planner on one problem with one seed.

    Lengths in cell units; ``None`` when no path was found.
    """

    planner: str
    problem: str
    seed: int
    found: bool
    length_raw: float | None
    length_pruned: float | None
    length_smoothed: float | None
    turns_raw: int | None
    turns_smoothed: int | None
    best_iteration: int | None
    arrival_rate: float
    runtime_s: float
    length_paper_smoothed: float | None = None
    smoothing_s: float | None = None


@dataclass(frozen=True, slots=True)
class ProblemReport:
    """All runs on one problem, with its references."""

    problem: str
    shape: tuple[int, int]
    theta_star_length: float | None
    astar_length: float | None
    optimum_8grid: float | None
    runs: tuple[Run, ...]
    notes: tuple[str, ...] = ()
    closed_cells: int = 0


@dataclass(frozen=True, slots=True)
class LargeReport:
    """LF-ACO on a large chart grid."""

    name: str
    shape: tuple[int, int]
    seeds: int
    arrival_rate_last: float
    runtime_s: float
    peak_rss_mb: float | None
    length_raw: float | None
    theta_star_length: float | None
    found: int


@dataclass(frozen=True, slots=True)
class BenchReport:
    """Everything ``usvplan bench`` measured."""

    problems: tuple[ProblemReport, ...]
    large: tuple[LargeReport, ...]
    seeds: int
    params: AcoParams
    aca_params: AcaParams
    pmp_available: bool
    smoothing_available: bool
    notes: tuple[str, ...] = field(default=())


# ---------------------------------------------------------------- problems


def _with_coordination(occ: NDArray[np.bool_]) -> NDArray[np.bool_]:
    return coordination_cells(occ)


def paper_problems(names: Sequence[str] = PAPER_MAPS) -> list[Problem]:
    """The bundled Table 3-style maps with their sidecar start and goal."""
    out = []
    for name in names:
        grid = ingest_chart(bundled_map_path(name)).grid
        if grid.default_start is None or grid.default_goal is None:
            raise ParameterError(f"bundled map {name!r} has no start/goal sidecar")
        out.append(
            Problem(name, grid.occupancy, grid.coordination, grid.default_start, grid.default_goal)
        )
    return out


def _movingai_folder() -> Path:
    return bundled_dir() / "movingai"


def movingai_problems(
    names: Sequence[str] = MOVINGAI_MAPS, *, per_map: int = 3
) -> list[Problem]:
    """``per_map`` problems from each Moving AI ``.scen``: spread over its longer half.

    The problems are the scenario lines at evenly spaced positions between the
    middle and the end of the file (``.scen`` files are sorted by bucket, i.e.
    by optimal length), so each map contributes medium to long problems.
    """
    out = []
    for name in names:
        map_path = _movingai_folder() / f"{name}.map"
        scen_path = _movingai_folder() / f"{name}.map.scen"
        if not map_path.is_file() or not scen_path.is_file():
            raise ParameterError(f"Moving AI map {name!r} is not bundled in {_movingai_folder()}")
        grid = ingest_chart(map_path).grid
        rows = [ln.split("\t") for ln in scen_path.read_text().splitlines()[1:] if ln.strip()]
        picks = np.linspace(len(rows) // 2, len(rows) - 1, per_map).astype(int)
        for i in picks:
            sx, sy, gx, gy = (int(v) for v in rows[i][4:8])
            out.append(
                Problem(
                    f"{name}#{i}", grid.occupancy, grid.coordination, Cell(sy, sx), Cell(gy, gx),
                    optimum_8grid=float(rows[i][8]),
                )  # fmt: skip
            )
    return out


def chart_problem(cell_px: int = 1) -> Problem:
    """The bundled default chart ingested at ``cell_px`` pixels a cell, default start/goal."""
    grid = ingest_chart(bundled_chart_path(YANGTZE_WUHAN_CHART), cell_px=cell_px).grid
    if grid.default_start is None or grid.default_goal is None:
        raise ParameterError("the bundled default chart has no default start/goal")
    rows, cols = grid.rows, grid.cols
    return Problem(
        f"chart {rows}x{cols}", grid.occupancy, grid.coordination, grid.default_start,
        grid.default_goal,
    )  # fmt: skip


def resampled_problem(base: Problem, rows: int, cols: int) -> Problem:
    """``base`` resampled (nearest cell) to ``rows x cols``, start and goal scaled.

    Start and goal snap to the nearest free cell of the resampled grid.
    """
    r_idx = np.minimum((np.arange(rows) + 0.5) * base.shape[0] / rows, base.shape[0] - 1)
    c_idx = np.minimum((np.arange(cols) + 0.5) * base.shape[1] / cols, base.shape[1] - 1)
    occ = np.ascontiguousarray(base.occupancy[np.ix_(r_idx.astype(int), c_idx.astype(int))])

    def scaled(cell: Cell) -> Cell:
        r = int((cell.row + 0.5) * rows / base.shape[0])
        c = int((cell.col + 0.5) * cols / base.shape[1])
        free_r, free_c = np.nonzero(~occ)
        k = int(np.argmin((free_r - r) ** 2 + (free_c - c) ** 2))
        return Cell(int(free_r[k]), int(free_c[k]))

    return Problem(
        f"chart {rows}x{cols}", occ, _with_coordination(occ), scaled(base.start), scaled(base.goal)
    )


# ---------------------------------------------------------------- planners


@dataclass(frozen=True, slots=True)
class Smoothing:
    """One path smoothed two ways (cell units) and the time the single-vessel way took."""

    pruned: float  # the single-vessel track's waypoint polyline before the arcs
    smoothed: float  # single vessel: shortest pruning, taut, arcs
    turns: int
    paper: float  # paper 5 as written: Algorithm 2 pruning, arcs
    seconds: float


Smoother = Callable[[NDArray[np.bool_], NDArray[np.int64]], Smoothing]


def _smoother() -> Smoother | None:
    """``f(occ, cells) -> Smoothing``, or None if the smoothing stage is not available."""
    try:
        from usvplan.plan.track.smooth import smooth_cells
    except ImportError:  # the smoothing stage is not in this build
        return None

    def run(occ: NDArray[np.bool_], cells: NDArray[np.int64]) -> Smoothing:
        t0 = time.perf_counter()
        _, single = smooth_cells(occ, 1.0, cells, pruning="shortest", tighten=True)
        seconds = time.perf_counter() - t0
        _, paper = smooth_cells(occ, 1.0, cells)
        return Smoothing(single.input_length_m, single.length_m, single.turns, paper.length_m,
                         seconds)  # fmt: skip

    return run


def _run_from_result(
    planner: str, problem: Problem, seed: int, res: AcoResult, runtime_s: float,
    smoother: Smoother | None,
) -> Run:  # fmt: skip
    cells = None if res.cells is None else res.cells.cells_rc
    sm = None
    if cells is not None and smoother is not None:
        try:
            sm = smoother(problem.occupancy, cells)
        except ValueError as exc:  # report, do not hide: a smoothing failure is a finding
            logger.warning("%s on %s seed %d: smoothing failed: %s", planner, problem.name,
                           seed, exc)  # fmt: skip
    return Run(
        planner=planner,
        problem=problem.name,
        seed=seed,
        found=cells is not None,
        length_raw=None if cells is None else path_length_cells(cells),
        length_pruned=None if sm is None else sm.pruned,
        length_smoothed=None if sm is None else sm.smoothed,
        turns_raw=None if cells is None else count_turns(cells),
        turns_smoothed=None if sm is None else sm.turns,
        best_iteration=res.best_iteration,
        arrival_rate=res.arrival_rate,
        runtime_s=runtime_s,
        length_paper_smoothed=None if sm is None else sm.paper,
        smoothing_s=None if sm is None else sm.seconds,
    )


def pmp_available() -> bool:
    """Whether python-motion-planning (1.x, with its ACO) is importable."""
    try:
        from python_motion_planning.global_planner.evolutionary_search.aco import (  # noqa: F401
            ACO,
        )
    except ImportError:
        return False
    return True


def run_pmp_aco(
    problem: Problem, *, ants: int, iterations: int, seed: int
) -> tuple[NDArray[np.int64] | None, float]:
    """python-motion-planning 1.1.1's ant colony on ``problem``; ``(cells or None, seconds)``.

    Its ACO draws from Python's global ``random`` module, so this seeds that
    module with ``seed`` (the library offers no generator argument). Its grid
    adds a wall round the map, so our grid sits inside at offset (1, 1); it
    uses the same 8 moves without corner cutting and no T^h rule. Its other
    parameters keep that library's defaults (α 1, β 5, ρ 0.1, Q 1).
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    from python_motion_planning.global_planner.evolutionary_search.aco import ACO
    from python_motion_planning.utils import Grid as PmpGrid

    rows, cols = problem.shape
    env = PmpGrid(cols + 2, rows + 2)
    obstacles = set(env.obstacles)
    rr, cc = np.nonzero(problem.occupancy)
    obstacles.update((int(c) + 1, int(r) + 1) for r, c in zip(rr, cc, strict=True))
    env.update(obstacles)
    start = (problem.start.col + 1, problem.start.row + 1)
    goal = (problem.goal.col + 1, problem.goal.row + 1)
    planner = ACO(start, goal, env, n_ants=ants, max_iter=iterations)
    random.seed(seed)
    t0 = time.perf_counter()
    _, path, _ = planner.plan()
    elapsed = time.perf_counter() - t0
    if not path:
        return None, elapsed
    cells = np.array([(y - 1, x - 1) for x, y in path], dtype=np.int64)
    if cells[0, 0] != problem.start.row or cells[0, 1] != problem.start.col:
        cells = cells[::-1]
    return cells, elapsed


# ---------------------------------------------------------------- the benchmark


HEURISTICS: tuple[ConcreteHeuristic, ...] = ("index", "geodesic", "paper")


def heuristic_label(kind: ConcreteHeuristic) -> str:
    """The table's name of the LF-ACO variant with d(j, E) = ``kind``."""
    return f"LF-ACO {kind} d(j,E)"


def _warm_up(params: AcoParams, aca: AcaParams) -> None:
    """Compile (or load from the on-disk cache) every kernel before timing anything."""
    occ = np.zeros((6, 6), dtype=bool)
    occ[1:5, 3] = True
    small = replace(params, ants=2, iterations=2)
    for h in HEURISTICS:
        plan_leader(occ, coordination_cells(occ), Cell(0, 0), Cell(5, 5),
                    replace(small, heuristic=h), rng=0)  # fmt: skip
    plan_aca(occ, Cell(0, 0), Cell(5, 5), replace(aca, ants=2, iterations=2), rng=0)
    astar(occ, Cell(0, 0), Cell(5, 5))
    theta_star(occ, Cell(0, 0), Cell(5, 5))
    smoother = _smoother()
    if smoother is not None:
        smoother(occ, np.array([[0, 0], [1, 1], [2, 2]], dtype=np.int64))


@dataclass(frozen=True, slots=True)
class _SeedTask:
    """Every planner variant on one problem with one seed: one task for the executor."""

    problem: Problem
    seed: int
    variants: tuple[tuple[str, AcoParams], ...]
    aca_params: AcaParams


def _seed_runs(task: _SeedTask) -> tuple[tuple[Run, ...], int]:
    """The runs of one seed (LF-ACO variants, then ACA) and LF-ACO's closed-cell count."""
    problem, seed, smoother = task.problem, task.seed, _smoother()
    runs: list[Run] = []
    closed = 0
    for label, p in task.variants:
        t0 = time.perf_counter()
        res = plan_leader(problem.occupancy, problem.coordination, problem.start,
                          problem.goal, p, rng=np.random.default_rng(seed))  # fmt: skip
        if label == "LF-ACO":
            closed = res.closed_cells
        runs.append(_run_from_result(label, problem, seed, res, time.perf_counter() - t0,
                                     smoother))  # fmt: skip
    t0 = time.perf_counter()
    res = plan_aca(problem.occupancy, problem.start, problem.goal, task.aca_params,
                   rng=np.random.default_rng(seed))  # fmt: skip
    runs.append(_run_from_result("ACA", problem, seed, res, time.perf_counter() - t0,
                                 smoother))  # fmt: skip
    return tuple(runs), closed


def bench_problem(
    problem: Problem,
    *,
    seeds: Sequence[int],
    params: AcoParams,
    aca_params: AcaParams,
    with_pmp: bool,
    with_paper_heuristic: bool = True,
    mapper: Mapper = serial_map,
) -> ProblemReport:
    """Run every planner on ``problem`` for every seed.

    ``mapper`` runs the seeds (:func:`usvplan.batch.executor.task_mapper` puts
    them on Dask workers); the runs come back in seed order either way.
    """
    notes: list[str] = []
    th = theta_star(problem.occupancy, problem.start, problem.goal)
    a = astar(problem.occupancy, problem.start, problem.goal)
    variants = [("LF-ACO", params)]
    if with_paper_heuristic:
        for kind in HEURISTICS:
            if params.heuristic_for(1) != kind:
                variants.append((heuristic_label(kind), replace(params, heuristic=kind)))
    tasks = [_SeedTask(problem, seed, tuple(variants), aca_params) for seed in seeds]
    per_seed: list[tuple[tuple[Run, ...], int]] = mapper(_seed_runs, tasks)
    runs = [run for seed_runs, _ in per_seed for run in seed_runs]
    closed = per_seed[-1][1] if per_seed else 0
    pmp_cells = problem.shape[0] * problem.shape[1]
    if with_pmp and pmp_cells <= PMP_MAX_CELLS:
        for seed in list(seeds)[:PMP_MAX_SEEDS]:
            cells, elapsed = run_pmp_aco(problem, ants=params.ants,
                                         iterations=params.iterations, seed=seed)  # fmt: skip
            runs.append(
                Run("pmp ACO", problem.name, seed, cells is not None,
                    None if cells is None else path_length_cells(cells), None, None,
                    None if cells is None else count_turns(cells), None, None, math.nan, elapsed)
            )  # fmt: skip
    elif with_pmp:
        notes.append(f"pmp ACO skipped: {pmp_cells} cells > {PMP_MAX_CELLS} (pure Python)")
    return ProblemReport(
        problem=problem.name,
        shape=problem.shape,
        theta_star_length=None if th is None else th.length_cells,
        astar_length=None if a is None else path_length_cells(a.cells_rc),
        optimum_8grid=problem.optimum_8grid,
        runs=tuple(runs),
        notes=tuple(notes),
        closed_cells=closed,
    )


def _peak_rss_reset() -> bool:
    """Reset the kernel's peak-RSS mark of this process (Linux); False if not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    return True


def _peak_rss_mb() -> float | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def bench_large(problem: Problem, *, seeds: Sequence[int], params: AcoParams) -> LargeReport:
    """LF-ACO on a large grid: medians of last-iteration arrival share and time; peak RSS.

    Peak memory is the process's peak resident set during the plans (reset
    before them where Linux allows), so it includes the interpreter and the
    grid itself: an upper bound on what a plan needs.
    """
    th = theta_star(problem.occupancy, problem.start, problem.goal)
    reset = _peak_rss_reset()
    arrivals, times, lengths = [], [], []
    for seed in seeds:
        t0 = time.perf_counter()
        res = plan_leader(problem.occupancy, problem.coordination, problem.start, problem.goal,
                          params, rng=np.random.default_rng(seed))  # fmt: skip
        times.append(time.perf_counter() - t0)
        arrivals.append(res.arrival_rate)
        if res.length_cells is not None:
            lengths.append(res.length_cells)
    peak = _peak_rss_mb() if reset else None
    return LargeReport(
        name=problem.name,
        shape=problem.shape,
        seeds=len(seeds),
        arrival_rate_last=statistics.median(arrivals),
        runtime_s=statistics.median(times),
        peak_rss_mb=peak,
        length_raw=statistics.median(lengths) if lengths else None,
        theta_star_length=None if th is None else th.length_cells,
        found=len(lengths),
    )


def run_benchmark(
    *,
    maps: Sequence[str] | None = None,
    seeds: int = 10,
    quick: bool = False,
    params: AcoParams | None = None,
    aca_params: AcaParams | None = None,
    large: bool = True,
    with_pmp: bool = True,
    progress: Callable[[str], None] | None = None,
    spec: ExecutorSpec | None = None,
) -> BenchReport:
    """Run the whole single-vessel benchmark.

    Parameters
    ----------
    maps : sequence of str, optional
        Map names: ``paper_20x20``, ``paper_40x40``, the Moving AI names
        (``arena``, ``Berlin_0_256``, ``maze512-32-9``), ``chart`` (483 x 483)
        and ``chart1000``. Default: all.
    seeds : int
        Seeds 0 .. seeds-1 per problem.
    quick : bool
        One Moving AI problem per map, at most 3 seeds, and 1 seed on the large grids.
    params, aca_params : optional
        LF-ACO and ACA parameters (defaults: Table 2).
    large : bool
        Include the large chart grids.
    with_pmp : bool
        Include python-motion-planning's ant colony where installed.
    progress : callable, optional
        Called with a short line before each problem.
    spec : ExecutorSpec, optional
        Where the per-seed runs of each problem go (default: this process, so
        no two timed runs share a core); the large grids always run here, as
        their peak memory is this process's.

    Returns
    -------
    BenchReport
        All measurements.
    """
    if seeds < 1:
        raise ParameterError(f"seeds {seeds} must be >= 1")
    params = params or AcoParams()
    aca_params = aca_params or AcaParams(ants=params.ants, iterations=params.iterations)
    known = (*PAPER_MAPS, *MOVINGAI_MAPS, "chart", "chart1000")
    chosen = list(known) if not maps else list(maps)
    for name in chosen:
        if name not in known:
            raise ParameterError(f"unknown benchmark map {name!r}; choose from {', '.join(known)}")
    if not large:
        chosen = [m for m in chosen if not m.startswith("chart")]
    n_seeds = min(seeds, 3) if quick else seeds
    seed_list = list(range(n_seeds))
    have_pmp = with_pmp and pmp_available()
    notes = []
    if with_pmp and not have_pmp:
        notes.append(
            "python-motion-planning is not installed (pip install 'usvplan[bench]'); "
            "its column is left out"
        )
    _warm_up(params, aca_params)
    problems: list[Problem] = paper_problems([m for m in chosen if m in PAPER_MAPS])
    problems += movingai_problems([m for m in chosen if m in MOVINGAI_MAPS],
                                  per_map=1 if quick else 3)  # fmt: skip
    reports = []
    spec = spec or ExecutorSpec(workers=0)
    setup = None if spec.in_process else partial(_warm_up, params, aca_params)
    with task_mapper(spec, setup=setup) as mapper:
        for problem in problems:
            if progress is not None:
                progress(f"{problem.name} ({problem.shape[0]}x{problem.shape[1]})")
            reports.append(bench_problem(problem, seeds=seed_list, params=params,
                                         aca_params=aca_params, with_pmp=have_pmp,
                                         mapper=mapper))  # fmt: skip
    larges = []
    if "chart" in chosen or "chart1000" in chosen:
        base = chart_problem(cell_px=1)
        large_seeds = list(range(1 if quick else n_seeds))
        if "chart" in chosen:
            if progress is not None:
                progress(f"{base.name} (large)")
            larges.append(bench_large(base, seeds=large_seeds, params=params))
        if "chart1000" in chosen:
            big = resampled_problem(base, 1000, 1000)
            if progress is not None:
                progress(f"{big.name} (large)")
            larges.append(bench_large(big, seeds=large_seeds, params=params))
    return BenchReport(
        problems=tuple(reports),
        large=tuple(larges),
        seeds=n_seeds,
        params=params,
        aca_params=aca_params,
        pmp_available=have_pmp,
        smoothing_available=_smoother() is not None,
        notes=tuple(notes),
    )
