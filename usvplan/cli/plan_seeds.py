"""``usvplan plan ... --seeds N``: the same mission with N seeds on the executor, best kept."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from usvplan.cli.options import positive_int

if TYPE_CHECKING:
    from usvplan.cli.resolve import ResolvedGrid
    from usvplan.export.run import RunRequest


def add_seeds_options(p: argparse.ArgumentParser) -> None:
    """``--seeds N --keep best|all`` and where those runs go (``--scheduler``, ``--workers``)."""
    from usvplan.cli.options import add_executor_options

    group = p.add_argument_group("best of several seeds (run on Dask distributed)")
    group.add_argument(
        "--seeds", type=positive_int, default=1, metavar="N",
        help="plan with seeds SEED..SEED+N-1 in parallel and keep the best: the earliest "
        "fleet arrival, then the shortest fleet length, then the lowest seed (default: 1)",
    )  # fmt: skip
    group.add_argument(
        "--keep", choices=("best", "all"), default="best",
        help="with --seeds: keep only the best run folder (renamed to --out when given), "
        "or all of them (default: best)",
    )  # fmt: skip
    add_executor_options(group)


def _seed_dirs(args: argparse.Namespace, request: RunRequest, stem: str) -> list[Path]:
    """Each seed's folder: ``OUT-seedK`` with --out, else the one ``plan --seed K`` would use."""
    from usvplan.cli.resolve import default_run_dir

    seeds = range(args.seed, args.seed + args.seeds)
    if args.out is not None:
        return [args.out.parent / f"{args.out.name}-seed{k}" for k in seeds]
    dirs: list[Path] = []
    for k in seeds:
        folder = default_run_dir(Path("missions"), stem, request.formation.name, k)
        while folder in dirs:  # pragma: no cover - distinct seeds give distinct names
            folder = folder.parent / f"{folder.name}-{len(dirs)}"
        dirs.append(folder)
    return dirs


def run_seeds(args: argparse.Namespace, request: RunRequest, resolved: ResolvedGrid) -> int:
    """Run seeds ``SEED..SEED+N-1``, keep the best (or all), print one line a seed."""
    from usvplan.batch.executor import ExecutorSpec
    from usvplan.batch.mission import Status
    from usvplan.batch.seeds import best_of_seeds
    from usvplan.plan.fleet.orchestrate import validate_endpoints

    validate_endpoints(request.grid, request.start, request.goal)  # as plan: bad input first
    dirs = _seed_dirs(args, request, resolved.stem)
    requests = [  # absolute: a remote worker runs in a folder of its own
        replace(request, seed=k, out_dir=d.absolute())
        for k, d in zip(range(args.seed, args.seed + args.seeds), dirs, strict=True)
    ]
    outcome = best_of_seeds(
        requests,
        keep=args.keep,
        final_dir=args.out if args.keep == "best" else None,
        spec=ExecutorSpec(scheduler=args.scheduler, workers=args.workers),
        progress=not args.quiet,
    )
    kept = None
    if outcome.best is not None:
        kept = args.out if args.out is not None and args.keep == "best" else dirs[outcome.best]
    print(f"{'seed':>6}  {'status':<7} {'arrive s':>9} {'fleet length m':>15}  run folder / reason")
    for i, (seed, result) in enumerate(zip(outcome.seeds, outcome.results, strict=True)):
        m = result.metrics
        mark = "*" if i == outcome.best else " "
        where = str(dirs[i]) if result.status is Status.OK else result.reason
        if i == outcome.best:
            where = str(kept)
        elif result.status is Status.OK and args.keep == "best":
            where = "(deleted)"
        arrive = "-" if m is None else f"{m.fleet_arrival_s:.1f}"
        length = "-" if m is None else f"{m.fleet_length_m:.2f}"
        print(f"{seed:>5}{mark}  {result.status.value:<7} {arrive:>9} {length:>15}  {where}")
    if outcome.best is None:
        print("no seed produced a plan")
        return 1
    print(
        f"best: seed {outcome.seeds[outcome.best]} (earliest fleet arrival, then shortest "
        f"fleet length), kept in {kept}"
    )
    return 0
