"""``usvplan plan``: plan a fleet on a grid and export one mission per vessel."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from usvplan.cli.current_options import (
    add_current_options,
    apply_current,
    current_line,
    current_spec,
)
from usvplan.cli.options import cell_arg, latlon_arg, non_negative_int, positive_int

if TYPE_CHECKING:
    from usvplan.cli.resolve import ResolvedGrid
    from usvplan.export.figures.process import FigureDrawer
    from usvplan.export.run import RunRequest
    from usvplan.types import Cell, Formation, Grid


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan plan``."""
    from usvplan.cli.params import add_dataclass_options
    from usvplan.cli.plan_seeds import add_seeds_options
    from usvplan.plan.params import AcoParams, FleetParams

    p = sub.add_parser(
        "plan",
        help="plan a fleet route (LF-ACO) and export missions, log and figures",
        description="Plan the leader's route with LF-ACO, generate the followers' tracks, smooth "
        "and time them, check them, and write missions/RUN/ (summary.json, VESSEL.waypoints, "
        "VESSEL.plan, run.mcap, route.png, convergence.png, formation.png).",
    )
    p.add_argument(
        "grid",
        nargs="?",
        metavar="GRID",
        type=Path,
        help="a .grid.npz from `usvplan ingest`, or a chart or text map (ingested with default "
        "settings); default: the newest charts/*.grid.npz here, else the bundled default chart",
    )
    p.add_argument(
        "--fleet",
        default="single",
        help="bundled formation name (see `usvplan fleets`) or a fleet JSON file (default: single)",
    )
    start = p.add_mutually_exclusive_group()
    start.add_argument(
        "--start",
        type=latlon_arg,
        metavar="LAT,LON",
        help="leader start, degrees WGS84 (geo-referenced grids)",
    )
    start.add_argument(
        "--start-cell",
        type=cell_arg,
        metavar="ROW,COL",
        help="leader start cell (default: the chart's default start)",
    )
    goal = p.add_mutually_exclusive_group()
    goal.add_argument(
        "--goal",
        type=latlon_arg,
        metavar="LAT,LON",
        help="leader goal, degrees WGS84 (geo-referenced grids)",
    )
    goal.add_argument(
        "--goal-cell",
        type=cell_arg,
        metavar="ROW,COL",
        help="leader goal cell (default: the chart's default goal)",
    )
    p.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default: 0)")
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="run folder (default: missions/STEM-FLEET-seedN, numbered if taken)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing --out folder")
    p.add_argument("--no-log", action="store_true", help="do not write run.mcap")
    p.add_argument("--no-simulate", action="store_true", help="skip the kinematic simulation")
    p.add_argument("--no-figures", action="store_true", help="do not draw the PNG figures")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p.add_argument(
        "--fence-max-items",
        type=positive_int,
        default=255,
        metavar="N",
        help="most geofence vertices the boats store, all polygons together (default: 255, "
        "ArduPilot 4.x; when no fence fits, the missions are written without one)",
    )
    p.add_argument(
        "-v",
        "--verbose",
        dest="plan_verbose",
        action="store_true",
        help="print the time of every stage at the end (as `usvplan -v plan`)",
    )
    add_seeds_options(p)  # usvplan.cli.plan_seeds
    add_current_options(p, replaces=True)  # usvplan.cli.current_options
    add_dataclass_options(
        p.add_argument_group("colony (LF-ACO) parameters, paper Table 2"),
        AcoParams,
        prefix="aco_",
    )
    add_dataclass_options(
        p.add_argument_group("formation and smoothing"),
        FleetParams,
        prefix="fleet_",
    )
    p.set_defaults(run=run)


def request_from_args(args: argparse.Namespace) -> tuple[RunRequest, ResolvedGrid]:
    """The run ``usvplan plan ARGS`` makes, and the grid it resolved (for its note and stem).

    ``usvplan batch`` builds its missions through this too, so a row means what
    the same words mean here.
    """
    from usvplan.cli.params import dataclass_from_args
    from usvplan.cli.resolve import (
        default_run_dir,
        load_formation,
        resolve_endpoints,
        resolve_grid,
    )
    from usvplan.errors import ParameterError
    from usvplan.plan.params import AcoParams, FleetParams

    # Bad input is refused before the planner and exporters load (they import numba,
    # scipy and matplotlib, about 3 s): parameters first, then the grid, fleet and endpoints.
    try:
        aco = dataclass_from_args(AcoParams, args, prefix="aco_")
        fleet = dataclass_from_args(FleetParams, args, prefix="fleet_")
    except (TypeError, ValueError) as exc:
        raise ParameterError(str(exc)) from None
    current_spec(args)  # a bad combination of current options is refused before the grid loads
    resolved = resolve_grid(args.grid)
    grid = apply_current(resolved.grid, args)
    if grid is not resolved.grid:
        resolved = dataclasses.replace(resolved, grid=grid)
    formation = load_formation(args.fleet)
    start, goal = resolve_endpoints(grid, args.start, args.start_cell, args.goal, args.goal_cell)
    if grid.current_mps is not None:
        _check_stemmable(grid, formation, start, goal)
    if fleet.followers == "track" and formation.followers:  # issue 19: a Rover's tracking
        from usvplan.simboat.tracking import with_rover_tracking_error

        fleet = with_rover_tracking_error(fleet, formation, grid.cell_size_m)
    from usvplan.export.run import RunRequest

    out_dir = args.out or default_run_dir(
        Path("missions"), resolved.stem, formation.name, args.seed
    )
    request = RunRequest(
        grid=grid,
        formation=formation,
        start=start,
        goal=goal,
        aco=aco,
        fleet=fleet,
        seed=args.seed,
        out_dir=out_dir,
        force=args.force,
        write_log=not args.no_log,
        simulate=not args.no_simulate,
        figures=not args.no_figures,
        chart_path=resolved.chart_path,
        fence_max_items=args.fence_max_items,
    )
    return request, resolved


def _check_stemmable(grid: Grid, formation: Formation, start: Cell, goal: Cell) -> None:
    """Refuse (exit 2) a current that the fleet's slowest vessel cannot stem on the way."""
    from usvplan.chart.current.stem import check_stemmable
    from usvplan.plan.current import ground_speed_mps

    speeds = [(formation.leader_max_speed_mps, formation.leader_name)]
    speeds += [(f.max_speed_mps, f.name) for f in formation.followers]
    speed, name = min(speeds)
    who = f"vessel {name!r}" + (" (the fleet's slowest)" if len(speeds) > 1 else "")
    check_stemmable(grid, start, goal, speed, ground_speed_mps, who=who)


def run(args: argparse.Namespace) -> int:
    """Run ``usvplan plan``."""
    drawer = None
    if not args.no_figures and args.seeds <= 1:
        from usvplan.export.figures.process import figure_drawer

        drawer = figure_drawer()  # matplotlib loads on the other core from now on
    try:
        request, resolved = request_from_args(args)
    except BaseException:
        if drawer is not None:
            drawer.close()
        raise
    if resolved.note:
        print(resolved.note)
    if (line := current_line(request.grid)) is not None:
        print(line)
    if args.seeds > 1:
        from usvplan.cli.plan_seeds import run_seeds

        return run_seeds(args, request, resolved)
    return _run_one(args, request, drawer)


def _run_one(args: argparse.Namespace, request: RunRequest, drawer: FigureDrawer | None) -> int:
    """One run of ``request``, its table and (with ``-v``) its stages."""
    from usvplan.cli.progress import IterationProgress
    from usvplan.export.run import execute_run
    from usvplan.stages import StageClock

    clock = StageClock()
    verbose = bool(getattr(args, "verbose", 0) or args.plan_verbose)
    try:
        with IterationProgress(request.aco.iterations, enabled=not args.quiet) as progress:
            outcome = execute_run(
                request, on_iteration=progress.update, clock=clock, drawer=drawer
            )
    except BaseException:
        if verbose and clock.times_s:  # where a failed run spent its time, before the error
            print(f"stages (until it stopped):\n{clock.table()}", file=sys.stderr)
        raise
    finally:
        if drawer is not None:
            drawer.close()  # the run closes it; this covers a failure before the run began
    from usvplan.cli.tables import plan_table

    print(plan_table(outcome))
    if verbose:
        print(f"stages:\n{clock.table()}")
    return 0
