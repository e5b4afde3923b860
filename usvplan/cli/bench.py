"""``usvplan bench``: the single-vessel and fleet benchmarks, written to ``docs/benchmarks.md``."""

from __future__ import annotations

import argparse
import logging
import shlex
import sys
from pathlib import Path

from usvplan.bench import MOVINGAI_MAPS, PAPER_MAPS
from usvplan.cli.options import positive_int
from usvplan.cli.params import add_dataclass_options, dataclass_from_args
from usvplan.fileio import write_text_atomic
from usvplan.plan.params import AcoParams

logger = logging.getLogger(__name__)
_MAPS = (*PAPER_MAPS, *MOVINGAI_MAPS, "chart", "chart1000")


def add_parser(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan bench``."""
    parser = subparsers.add_parser(
        "bench",
        help="benchmark LF-ACO against ACA, A*, Theta* and python-motion-planning",
        description="Run LF-ACO, the classic ACA, A*, Theta* and (if installed) "
        "python-motion-planning's ant colony on the bundled Table 3 maps, Moving AI maps "
        "and large chart grids over several seeds, print a summary and write a Markdown "
        "report beside the paper's Table 3.",
    )
    parser.add_argument(
        "--maps", nargs="+", choices=_MAPS, metavar="MAP",
        help=f"maps to run (default: all): {', '.join(_MAPS)}",
    )  # fmt: skip
    parser.add_argument("--seeds", type=positive_int, default=10, help="seeds per problem")
    parser.add_argument(
        "--quick", action="store_true",
        help="1 Moving AI problem per map, at most 3 seeds, 1 seed on large grids",
    )  # fmt: skip
    parser.add_argument(
        "--out", type=Path, default=Path("docs/benchmarks.md"),
        help="Markdown report to write (default: docs/benchmarks.md)",
    )  # fmt: skip
    parser.add_argument("--no-large", action="store_true", help="skip the large chart grids")
    parser.add_argument(
        "--no-pmp", action="store_true", help="skip python-motion-planning's ant colony"
    )
    parser.add_argument(
        "--suite", choices=("all", "single", "fleet", "current"), default="all",
        help="single: Table 3 and the baselines; fleet: Tables 4-6 and F_k on/off; current: "
        "a reach with an island and a current against a time-optimal reference, its section "
        "replaced in (or added to) --out (default: all)",
    )  # fmt: skip
    from usvplan.cli.options import add_executor_options

    add_executor_options(parser.add_argument_group(
        "executor (the single suite's per-seed runs and the fleet suite's crew cases; default "
        "--workers 0: this process, so no two timed runs share a core)"
    ))  # fmt: skip
    parser.set_defaults(workers=0)
    group = parser.add_argument_group("LF-ACO parameters (paper Table 2)")
    add_dataclass_options(group, AcoParams, prefix="aco_")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark, print a summary table, write the report."""
    from usvplan.batch.executor import ExecutorSpec, task_mapper
    from usvplan.bench.baselines import AcaParams
    from usvplan.bench.fleet import run_fleet_bench
    from usvplan.bench.single import run_benchmark
    from usvplan.bench.single_report import render_markdown, summarise

    params = dataclass_from_args(AcoParams, args, prefix="aco_")
    aca = AcaParams(ants=params.ants, iterations=params.iterations)

    def progress(line: str) -> None:
        print(f"bench: {line}", file=sys.stderr, flush=True)

    spec = ExecutorSpec(scheduler=args.scheduler, workers=args.workers)

    def fleet_report() -> str:
        with task_mapper(spec) as mapper:  # the crew table's cases run on the executor
            return run_fleet_bench(seeds=args.seeds, quick=args.quick, aco=params,
                                   large=not args.no_large, progress=progress,
                                   mapper=mapper)  # fmt: skip

    if args.suite == "current":
        from usvplan.bench.current import merge_section, run_current_bench

        with task_mapper(spec) as mapper:
            section = run_current_bench(seeds=args.seeds, aco=params, progress=progress,
                                        mapper=mapper)  # fmt: skip
        old = args.out.read_text(encoding="utf-8") if args.out.is_file() else ""
        write_text_atomic(args.out, merge_section(old, section))
        print(section)
        print(f"wrote {args.out}")
        return 0
    if args.suite == "fleet":
        text = fleet_report()
        write_text_atomic(args.out, text)
        print(f"wrote {args.out}")
        return 0
    report = run_benchmark(
        maps=args.maps, seeds=args.seeds, quick=args.quick, params=params, aca_params=aca,
        large=not args.no_large, with_pmp=not args.no_pmp, progress=progress,
        spec=spec,
    )  # fmt: skip
    command = "usvplan bench " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    text = render_markdown(report, command=command.strip())
    if args.suite == "all":
        text = text.rstrip("\n") + "\n\n" + fleet_report()
    write_text_atomic(args.out, text)
    header = f"{'problem':<22} {'planner':<24} {'found':>6} {'raw':>8} {'smooth':>8} " \
        f"{'turns':>5} {'it':>4} {'arrive':>7} {'time s':>8}"  # fmt: skip
    print(header)
    for pr in report.problems:
        for s in summarise(pr):
            raw = "-" if s.length_raw is None else f"{s.length_raw:.2f}"
            smooth = "-" if s.length_smoothed is None else f"{s.length_smoothed:.2f}"
            turns = "-" if s.turns_raw is None else f"{s.turns_raw:.0f}"
            it = "-" if s.best_iteration is None else f"{s.best_iteration:.0f}"
            arr = "-" if s.arrival_rate is None else f"{100 * s.arrival_rate:.0f}%"
            secs = "-" if s.runtime_s is None else f"{s.runtime_s:.3f}"
            print(f"{pr.problem:<22} {s.planner:<24} {s.found:>3}/{s.runs:<2} {raw:>8} "
                  f"{smooth:>8} {turns:>5} {it:>4} {arr:>7} {secs:>8}")  # fmt: skip
        th = "-" if pr.theta_star_length is None else f"{pr.theta_star_length:.2f}"
        print(f"{pr.problem:<22} {'Theta*':<24} {'':>6} {th:>8}")
    for lg in report.large:
        print(f"{lg.name:<22} {'LF-ACO (large)':<24} {lg.found:>3}/{lg.seeds:<2} "
              f"{'-' if lg.length_raw is None else f'{lg.length_raw:.1f}':>8} "
              f"arrive {100 * lg.arrival_rate_last:.0f}%  {lg.runtime_s:.2f} s  "
              f"peak {'-' if lg.peak_rss_mb is None else f'{lg.peak_rss_mb:.0f}'} MB")  # fmt: skip
    print(f"wrote {args.out}")
    return 0
