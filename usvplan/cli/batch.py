"""``usvplan batch JOBS.csv``: many ``usvplan plan`` runs on Dask distributed, one a CSV row.

Each row is turned into the words of a ``usvplan plan`` command line
(:mod:`usvplan.batch.jobs`) and parsed by the plan command's own parser, then
planned on a worker through :func:`usvplan.cli.plan.request_from_args` and
:func:`usvplan.batch.mission.run_mission`: what the same words do on their own,
they do here, with the same error line when they fail.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from usvplan.cli.options import add_executor_options

if TYPE_CHECKING:
    from usvplan.batch.mission import MissionResult

#: Plan options that make no sense inside one row (a row is one run on one worker).
_NOT_COLUMNS = frozenset({"seeds", "keep", "scheduler", "workers", "quiet"})


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan batch``."""
    p = sub.add_parser(
        "batch",
        help="plan many missions from a CSV (one row a mission) on Dask distributed",
        description="Plan every row of JOBS.csv as `usvplan plan` would (columns: grid and the "
        "plan options with underscores, e.g. fleet, start_cell, goal_cell, seed, out, ants, "
        "spacing_m), on a local cluster or an existing Dask cluster, and write a summary "
        "table. Exit 0 when every row succeeded, 1 when some failed, 2 when the CSV is unusable.",
    )
    p.add_argument("jobs", metavar="JOBS.csv", type=Path, help="one row a mission, with a header")
    p.add_argument(
        "--out-dir", type=Path, metavar="DIR",
        help="where rows without an `out` column go, as ROW-STEM-FLEET-seedN "
        "(default: missions/batch-JOBSNAME)",
    )  # fmt: skip
    p.add_argument(
        "--summary", type=Path, metavar="PATH",
        help="summary table CSV (default: OUT_DIR/summary.csv)",
    )  # fmt: skip
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    add_executor_options(p)
    p.set_defaults(run=run)


class _RowError(Exception):
    """A row's words do not parse: the message ``usvplan plan`` prints for them."""


class _RowParser(argparse.ArgumentParser):
    """The plan parser, raising instead of exiting (a bad row must not end the batch)."""

    def error(self, message: str) -> NoReturn:
        raise _RowError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def plan_parser() -> argparse.ArgumentParser:
    """``usvplan plan``'s own argument parser, raising :class:`_RowError` on bad words."""
    from usvplan.cli import plan

    root = _RowParser(prog="usvplan")
    sub = root.add_subparsers(parser_class=_RowParser)
    plan.add_parser(sub)
    parser: argparse.ArgumentParser = sub.choices["plan"]
    return parser


@dataclass(frozen=True, slots=True)
class RowTask:
    """One row to plan on a worker: its ``usvplan plan`` words and the folder they run in."""

    argv: tuple[str, ...]
    out_dir: str
    cwd: str


def plan_row(task: RowTask) -> MissionResult:
    """Plan one row on a worker, as ``usvplan plan ARGV`` run in ``task.cwd`` would."""
    from usvplan.batch.mission import failure, run_mission
    from usvplan.cli.plan import request_from_args

    if os.getcwd() != task.cwd:  # a remote worker: relative paths mean the client's folder
        os.chdir(task.cwd)
    try:
        args = plan_parser().parse_args(task.argv)
        request, _ = request_from_args(args)
    except _RowError as exc:  # the client parsed it already; a remote worker may differ
        return failure(task.out_dir, exc, line=str(exc))
    except Exception as exc:  # noqa: BLE001 - reported as plan reports it, the batch goes on
        return failure(task.out_dir, exc)
    return run_mission(request)


def _default_out(values: dict[str, str], row: int, out_dir: Path) -> Path:
    """``OUT_DIR/ROW-STEM-FLEET-seedN`` for a row without an ``out`` column."""
    grid = values.get("grid", "default")
    stem = grid[: -len(".grid.npz")] if grid.endswith(".grid.npz") else grid
    name = f"{row:03d}-{Path(stem).stem}-{Path(values.get('fleet', 'single')).stem}-seed" + (
        values.get("seed", "0")
    )
    return out_dir / "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)


def _tasks(
    args: argparse.Namespace, parser: argparse.ArgumentParser, out_dir: Path
) -> tuple[dict[int, RowTask], dict[int, MissionResult]]:
    """Each row as a task to run, or as its failure when its words do not parse."""
    from usvplan.batch.jobs import columns_of, read_jobs
    from usvplan.batch.mission import MissionResult, Status

    jobs = read_jobs(args.jobs, columns_of(parser, exclude=_NOT_COLUMNS))
    tasks: dict[int, RowTask] = {}
    failed: dict[int, MissionResult] = {}
    taken: dict[Path, int] = {}
    for job in jobs:
        given = job.values.get("out")
        out = Path(given) if given else _default_out(dict(job.values), job.row, out_dir)
        argv = job.argv if given else (f"--out={out}", *job.argv)
        reason = None if job.error is None else f"line {job.line}: {job.error}"
        if reason is None:
            try:
                parser.parse_args(argv)
            except _RowError as exc:
                reason = str(exc)
        if reason is None and out in taken:
            reason = f"{out}: also the run folder of row {taken[out]}; give each row its own out"
        if reason is not None:
            failed[job.row] = MissionResult(Status.FAILED, reason, str(out))
            continue
        taken[out] = job.row
        tasks[job.row] = RowTask(argv, str(out), os.getcwd())
    return tasks, failed


def _run_rows(
    tasks: dict[int, RowTask],
    done: dict[int, MissionResult],
    args: argparse.Namespace,
    summary_path: Path,
) -> list[tuple[int, MissionResult]]:
    """Plan every task; on Ctrl-C, clean up the unfinished ones and write the summary first."""
    from usvplan.batch.executor import ExecutorSpec, iter_completed
    from usvplan.batch.mission import settle_interrupted
    from usvplan.batch.summary import write_summary_csv

    rows = list(tasks)
    existed = {row: Path(tasks[row].out_dir).exists() for row in rows}
    spec = ExecutorSpec(scheduler=args.scheduler, workers=args.workers)
    finished = iter_completed(
        plan_row, [tasks[r] for r in rows], spec=spec, progress=not args.quiet, desc="missions"
    )
    try:
        with contextlib.closing(finished):
            for index, result in finished:
                done[rows[index]] = result
    except BaseException as exc:
        for row in rows:
            if row not in done:
                out = Path(tasks[row].out_dir)
                done[row] = settle_interrupted(out, existed_before=existed[row])
        if isinstance(exc, KeyboardInterrupt):  # else the error is the one line to print
            write_summary_csv(summary_path, sorted(done.items()))
            print(f"usvplan batch: wrote {summary_path}", file=sys.stderr)
        raise
    results = sorted(done.items())
    write_summary_csv(summary_path, results)
    return results


def _report(results: Sequence[tuple[int, MissionResult]], summary_path: Path) -> int:
    """One line a row on stdout, each failure's reason on stderr; exit 1 if any failed."""
    from usvplan.batch.mission import Status

    failures = 0
    for row, result in results:
        if result.status is Status.OK and result.metrics is not None:
            m = result.metrics
            print(f"row {row:>3}  ok      {result.run_dir}  fleet length {m.fleet_length_m:.2f} m, "
                  f"arrival {m.fleet_arrival_s:.1f} s")  # fmt: skip
        else:
            failures += 1
            print(f"row {row:>3}  {result.status.value:<7} {result.run_dir}")
            print(f"usvplan batch: row {row}: {result.reason}", file=sys.stderr)
    print(f"{len(results) - failures} of {len(results)} missions planned; wrote {summary_path}")
    return 1 if failures else 0


def run(args: argparse.Namespace) -> int:
    """Run ``usvplan batch``."""
    parser = plan_parser()
    out_dir = args.out_dir or Path("missions") / f"batch-{args.jobs.stem}"
    summary_path = args.summary or out_dir / "summary.csv"
    tasks, failed = _tasks(args, parser, out_dir)
    return _report(_run_rows(tasks, failed, args, summary_path), summary_path)
