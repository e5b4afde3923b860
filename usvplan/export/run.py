"""One planning run, end to end, into a run folder that appears whole or not at all.

The run is built in a hidden sibling folder and renamed into place once every
file is written and checked, so two runs never mix and a reader never sees half
a run. If the run fails on bad input, nothing is left; if it fails a safety check,
is interrupted during export or hits an internal error, the folder that
appears holds only the finished ``run.mcap`` log, for inspection.

Every stage runs on a :class:`~usvplan.stages.StageClock` (``plan`` or the
planner's own stages from ``FleetPlan.stage_times_s``, ``simulate``, ``mcap``,
``grid copy``, ``preview``, ``summary``, ``fence``, ``missions``, ``figures``,
``check``, ``publish``); the outcome carries it for ``usvplan -v plan``.

The simulation runs in a thread (its kernel releases the GIL) while the log's
plan, the grid copy, summary and missions are written; ``simulate`` is the time
the run then still waits for it. The figures are drawn by a second process
(:mod:`usvplan.export.figures.process`) started with the run: it imports
matplotlib while the colony runs, draws the convergence figure once the colony
is done and the route and formation figures once the simulation is (asked for
from its thread), while this process writes the log, summary and missions.
``figures`` is the time spent handing it the data and waiting for it.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import socket
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from usvplan import __version__
from usvplan.chart.store import save_grid
from usvplan.errors import OutputError, SafetyError, UsvplanError
from usvplan.export.figures.process import FigureDrawer, figure_drawer
from usvplan.export.log.mcap_log import RunLog
from usvplan.export.missions.check import check_run
from usvplan.export.missions.fence import MAX_FENCE_ITEMS
from usvplan.export.missions.fence_build import fit_fence
from usvplan.export.missions.write import write_missions
from usvplan.export.summary import write_summary
from usvplan.fileio import write_bytes_atomic
from usvplan.plan.fleet.orchestrate import plan_fleet, validate_endpoints
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.stages import StageClock
from usvplan.types import Cell, FleetPlan, Formation, Grid, IterationRecord, SimulationResult

LOG = logging.getLogger(__name__)

GRID_COPY = "grid.npz"
GRID_PREVIEW = "grid.png"
LOG_FILE = "run.mcap"


@dataclass(frozen=True, slots=True)
class RunRequest:
    """Everything one ``usvplan plan`` run needs."""

    grid: Grid
    formation: Formation
    start: Cell
    goal: Cell
    aco: AcoParams
    fleet: FleetParams
    seed: int
    out_dir: Path
    force: bool = False
    write_log: bool = True
    simulate: bool = True
    figures: bool = True
    chart_path: Path | None = None
    fence_max_items: int = MAX_FENCE_ITEMS


@dataclass(frozen=True, slots=True)
class RunOutcome:
    """What a run produced."""

    plan: FleetPlan
    simulation: SimulationResult | None
    run_dir: Path
    files: tuple[Path, ...]
    clock: StageClock = field(default_factory=StageClock)


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"usvplan": __version__}
    for name in ("numpy", "numba", "opencv-python-headless", "pyproj", "pymavlink", "mcap"):
        with contextlib.suppress(md.PackageNotFoundError):
            out[name] = md.version(name)
    return out


def _parameters(req: RunRequest) -> dict[str, object]:
    return {
        "fleet": req.formation.name,
        "vessels": [req.formation.leader_name, *(f.name for f in req.formation.followers)],
        "start_cell": [req.start.row, req.start.col],
        "goal_cell": [req.goal.row, req.goal.col],
        "seed": req.seed,
        "aco": asdict(req.aco.for_vessels(req.formation.size)),
        "fleet_params": asdict(req.fleet),
    }


def _write_preview(grid: Grid, staging: Path) -> Path:
    """The run's grid preview (once: the log attaches it, the run folder keeps it)."""
    from usvplan.chart.preview import preview_png, render_preview  # OpenCV: only drawn here

    preview = staging / GRID_PREVIEW
    if not preview.exists():
        write_bytes_atomic(preview, preview_png(render_preview(grid, None)))
    return preview


def _claim_run_dir(out_dir: Path, force: bool) -> Path:
    """Check ``out_dir`` may be written and return the hidden folder to build it in."""
    if out_dir.exists() and not force:
        raise OutputError(
            f"{out_dir}: run folder already exists; "
            "choose another --out or pass --force to replace it"
        )
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        _reap_stale(out_dir)
        staging = out_dir.parent / f".{out_dir.name}.partial-{_OWNER}-{os.getpid()}"
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir()
    except OSError as exc:
        raise OutputError(
            f"{out_dir}: cannot create the run folder ({exc.strerror or exc})"
        ) from None
    return staging


#: The host in a staging folder's name: only this machine's dead runs are cleaned up
#: (a folder on a shared disk may belong to a live run elsewhere).
_OWNER = "".join(ch if ch.isalnum() or ch == "-" else "_" for ch in socket.gethostname()) or "host"


def _reap_stale(out_dir: Path) -> None:
    """Remove ``out_dir``'s staging folders left by runs of this host that were killed.

    A run killed outright (SIGKILL, power loss) cannot clean up after itself;
    its ``.NAME.partial-HOST-PID`` (or ``.old-``) folder is removed once no
    process ``PID`` runs here. Folders of live runs and of other hosts stay.
    """
    for kind in ("partial", "old"):
        for folder in out_dir.parent.glob(f".{out_dir.name}.{kind}-{_OWNER}-*"):
            pid_text = folder.name.rsplit("-", 1)[-1]
            if pid_text.isdigit() and not _alive(int(pid_text)):
                shutil.rmtree(folder, ignore_errors=True)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return pid > 0  # exists, another user's (or not a valid pid at all: keep it)
    return True


def _publish(staging: Path, out_dir: Path) -> None:
    """Move the finished staging folder to ``out_dir`` (replacing an old run)."""
    try:
        if out_dir.exists():
            old = out_dir.parent / f".{out_dir.name}.old-{_OWNER}-{os.getpid()}"
            out_dir.rename(old)
            staging.rename(out_dir)
            shutil.rmtree(old, ignore_errors=True)
        else:
            staging.rename(out_dir)
    except OSError as exc:
        raise OutputError(
            f"{out_dir}: cannot finish the run folder ({exc.strerror or exc})"
        ) from None


def _keep_only_log(staging: Path, out_dir: Path) -> None:
    """After a failure: leave ``out_dir`` holding just the finished log, if there is one."""
    log = staging / LOG_FILE
    for path in staging.iterdir():
        if path != log:
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
    if log.exists() and not out_dir.exists():
        with contextlib.suppress(OSError):
            staging.rename(out_dir)
            return
    shutil.rmtree(staging, ignore_errors=True)


@contextlib.contextmanager
def _optional_log(
    req: RunRequest, staging: Path, clock: StageClock, drawer: FigureDrawer | None
) -> Iterator[RunLog | None]:
    """The run's MCAP log (or None with ``--no-log``); opening and closing it count as ``mcap``.

    With a ``drawer`` the grid preview is rendered there (asked for here) and
    attached once the figures are done; else it is rendered now and attached first.
    """
    if drawer is not None:
        with clock.stage("preview"):
            drawer.preview(staging / GRID_PREVIEW, req.grid)
    if not req.write_log:
        yield None
        return
    preview = None
    if drawer is None:
        with clock.stage("preview"):
            preview = _write_preview(req.grid, staging)
    with clock.stage("mcap"):
        log = RunLog.create(
            staging / LOG_FILE,
            grid=req.grid,
            parameters=_parameters(req),
            seed=req.seed,
            versions=_versions(),
            chart_path=req.chart_path,
            preview_png=preview,
        )
    try:
        yield log
    except BaseException as exc:
        log.__exit__(type(exc), exc, exc.__traceback__)
        raise
    with clock.stage("mcap"):
        log.__exit__(None, None, None)


def _timed_plan(
    req: RunRequest, clock: StageClock, on_iteration: Callable[[IterationRecord], None]
) -> FleetPlan:
    """Run the planner; its own stages (``FleetPlan.stage_times_s``) replace ``plan``.

    What the planner does not time itself is kept as ``plan (other)``.
    """
    started = time.perf_counter()
    plan = plan_fleet(
        req.grid,
        req.formation,
        req.start,
        req.goal,
        aco=req.aco,
        fleet=req.fleet,
        rng=np.random.default_rng(req.seed),
        on_iteration=on_iteration,
    )
    elapsed_s = time.perf_counter() - started
    inner = dict(plan.stage_times_s)
    if not inner:
        clock.add({"plan": elapsed_s})
        return plan
    clock.add(inner)
    clock.add({"plan (other)": max(elapsed_s - sum(inner.values()), 0.0)})
    return plan


def execute_run(
    req: RunRequest,
    *,
    on_iteration: Callable[[IterationRecord], None] | None = None,
    clock: StageClock | None = None,
    drawer: FigureDrawer | None = None,
) -> RunOutcome:
    """Plan, simulate, check and export one run into ``req.out_dir``.

    ``clock`` (default a new one) receives the wall time of every stage; the
    outcome carries it. A caller that passes its own sees the stages of a run
    that failed, too. ``drawer`` draws the figures (default: a new
    :func:`~usvplan.export.figures.process.figure_drawer`); one started before
    the run (the CLI starts it as it parses, so matplotlib loads sooner) is
    closed by the run, whatever happens.

    Raises
    ------
    UsvplanError
        Bad input (start on land, unreachable goal, unwritable folder): exit 2.
    SafetyError
        The plan or its simulation breaks a safety rule: nothing is exported.
    FigureError
        A figure could not be drawn: the run folder is not published.
    """
    try:
        validate_endpoints(req.grid, req.start, req.goal)  # bad input fails before any file
        new_parents = [p for p in req.out_dir.parents if not p.exists()]
        staging = _claim_run_dir(req.out_dir, req.force)
    except BaseException:
        if drawer is not None:
            drawer.close()
        raise
    clock = StageClock() if clock is None else clock
    if not req.figures and drawer is not None:
        drawer.close()
        drawer = None
    elif req.figures and drawer is None:
        drawer = figure_drawer()
    try:
        try:
            plan, simulation, files = _run_in(req, staging, clock, drawer, on_iteration)
        finally:
            if drawer is not None:
                drawer.close()  # before the folder is published or cleaned: children write in it
        with clock.stage("publish"):
            _publish(staging, req.out_dir)
    except UsvplanError:
        shutil.rmtree(staging, ignore_errors=True)  # bad input: leave nothing behind
        for folder in new_parents:  # innermost first; only folders this run created
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    except BaseException:
        _keep_only_log(staging, req.out_dir)
        raise
    files = tuple(req.out_dir / p.name for p in files)
    if req.write_log:
        files = (*files, req.out_dir / LOG_FILE)
    return RunOutcome(plan, simulation, req.out_dir, files, clock)


def _run_in(
    req: RunRequest,
    staging: Path,
    clock: StageClock,
    drawer: FigureDrawer | None,
    on_iteration: Callable[[IterationRecord], None] | None,
) -> tuple[FleetPlan, SimulationResult | None, tuple[Path, ...]]:
    """Every stage but publishing, into ``staging``; the plan, simulation and files written."""
    started = time.perf_counter()
    with _optional_log(req, staging, clock, drawer) as log:

        def _iteration(record: IterationRecord) -> None:
            if log is not None:
                log.iteration(record)
            if on_iteration is not None:
                on_iteration(record)

        plan = _timed_plan(req, clock, _iteration)
        if drawer is not None:
            with clock.stage("figures"):
                drawer.convergence(staging / "convergence.png", plan.convergence,
                                   f"{req.formation.name} fleet")  # fmt: skip
        sim = _Simulation(req.grid, plan, _figures_after(req, staging, plan, drawer),
                          enabled=req.simulate)  # fmt: skip
        try:
            if log is not None:
                with clock.stage("mcap"):
                    log.fleet_plan(plan)
                    if plan.interrupted:
                        log.log(3, "colony interrupted: exporting the best path found so far")
            files = _write_outputs(req, staging, plan, clock, preview=drawer is None)
        except Exception:
            sim.settle(log)  # a failed simulation outranks what failed meanwhile
            raise
        with clock.stage("simulate") if req.simulate else contextlib.nullcontext():
            simulation = sim.result()  # the time the run waited for it
        with clock.stage("mcap") if log is not None else contextlib.nullcontext():
            sim.settle(log)
        if drawer is not None:
            with clock.stage("figures"):
                drawer.finish()
            files += _figure_files(staging, plan, simulation)
            if log is not None:
                with clock.stage("mcap"):
                    log.attach(staging / GRID_PREVIEW)
        with clock.stage("check"):
            check_run(staging, req.grid)
        if log is not None:
            log.log(2, f"run finished in {time.perf_counter() - started:.2f} s")
    return plan, simulation, files


class _Simulation:
    """The kinematic check (``req.simulate``) in a thread, or nothing to wait for.

    Its kernel releases the GIL, so the run writes its log, summary and missions
    meanwhile; ``then`` runs in the thread once a simulation without violations
    is done (it hands the figures their data at the earliest).
    """

    def __init__(self, grid: Grid, plan: FleetPlan,
                 then: Callable[[SimulationResult | None], None], *,
                 enabled: bool = True) -> None:  # fmt: skip
        self._result: SimulationResult | None = None
        self._error: BaseException | None = None
        self._logged = False
        self._thread = threading.Thread(target=self._run, args=(grid, plan, then, enabled),
                                        name="usvplan-simulate", daemon=True)  # fmt: skip
        self._thread.start()

    def _run(self, grid: Grid, plan: FleetPlan,
             then: Callable[[SimulationResult | None], None], enabled: bool) -> None:  # fmt: skip
        try:
            self._result = simulate_fleet(grid, plan) if enabled else None
            if self._result is None or self._result.ok:
                then(self._result)
        except BaseException as exc:  # raised where the run waits for it
            self._error = exc

    def result(self) -> SimulationResult | None:
        """Wait for the simulation; its result, or what it raised."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._result

    def settle(self, log: RunLog | None) -> None:
        """Wait, log the simulation once; raise :class:`SafetyError` on its first violation."""
        result = self.result()
        if result is None or self._logged:
            return
        self._logged = True
        _log_simulation(result, log)


def _log_simulation(result: SimulationResult, log: RunLog | None) -> None:
    """The simulation into the log; :class:`SafetyError` on its first violation."""
    if log is not None:
        log.simulation(result)
    if not result.ok:
        if log is not None:
            for line in result.violations:
                log.log(4, line)
        raise SafetyError(result.violations[0])


def _figures_after(
    req: RunRequest, staging: Path, plan: FleetPlan, drawer: FigureDrawer | None
) -> Callable[[SimulationResult | None], None]:
    """What to do once the simulation is done: ask for the route and formation figures."""

    def then(simulation: SimulationResult | None) -> None:
        if drawer is None:
            return
        drawer.route(staging / "route.png", req.grid, plan, simulation)
        if simulation is not None and _has_formation_figure(plan, simulation):
            drawer.formation(staging / "formation.png", simulation)

    return then


def _figure_files(
    staging: Path, plan: FleetPlan, simulation: SimulationResult | None
) -> tuple[Path, ...]:
    """The figures a run writes, in the order the run lists them."""
    files: tuple[Path, ...] = (staging / "route.png", staging / "convergence.png")
    if _has_formation_figure(plan, simulation):
        files += (staging / "formation.png",)
    return files


def _has_formation_figure(plan: FleetPlan, simulation: SimulationResult | None) -> bool:
    """Whether a run draws ``formation.png``: a fleet's simulated formation keeping."""
    return simulation is not None and len(plan.tracks) > 1


def _write_outputs(
    req: RunRequest,
    staging: Path,
    plan: FleetPlan,
    clock: StageClock,
    *,
    preview: bool,
) -> tuple[Path, ...]:
    """Write grid copy, summary, missions and (with ``preview``) the preview into ``staging``.

    The preview is listed either way (a figure process renders it otherwise).
    """
    written: list[Path] = []
    with clock.stage("grid copy"):
        save_grid(req.grid, staging / GRID_COPY)
    written.append(staging / GRID_COPY)
    if preview:
        with clock.stage("preview"):
            _write_preview(req.grid, staging)
    written.append(staging / GRID_PREVIEW)
    if req.grid.georef is not None:
        with clock.stage("fence"):
            fence = fit_fence(req.grid, plan.tracks, max_items=req.fence_max_items)
        with clock.stage("summary"):
            written.append(write_summary(staging, req.grid, plan, fence=fence.record()))
        with clock.stage("missions"):
            written.extend(write_missions(staging, req.grid, plan, fence=fence))
    else:
        with clock.stage("summary"):
            written.append(write_summary(staging, req.grid, plan))
        LOG.info("text grid without geo-reference: no mission files written")
    return tuple(written)
