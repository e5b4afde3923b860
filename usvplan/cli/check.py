"""``usvplan check RUN [--grid GRID]``: re-verify a run's missions against the chart.

Exit 0 when every leg of every vessel is clear of land and clearance, on the
common clock and within its top speed, and the vessels keep their separation;
1 naming the vessel and leg on a violation; 2 for a missing or corrupt run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from usvplan.fileio import existing_run_folder


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan check``."""
    p = sub.add_parser(
        "check",
        help="re-verify a run's mission files against the chart and each other",
        description="Re-read every VESSEL.waypoints (with pymavlink) and summary.json of a run "
        "folder and verify each leg against the chart grid (no land, clearance kept, corners "
        "included), each leg's speed, the common clock, and the separation between vessels. "
        "Exit 1 naming the vessel and leg on a violation.",
    )
    p.add_argument("run_dir", metavar="RUN", type=Path, help="a missions/RUN folder")
    p.add_argument(
        "--grid",
        metavar="GRID",
        type=Path,
        help="the .grid.npz to check against (default: the run's own grid.npz copy)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Check the run and print what was verified."""
    existing_run_folder(args.run_dir)  # a mistyped folder is answered before numba loads
    from usvplan.chart.store import load_grid
    from usvplan.export.missions.check import check_run

    grid = load_grid(args.grid) if args.grid is not None else None
    report = check_run(args.run_dir, grid)
    for line in report.lines():
        print(line)
    print(f"check passed: {report.run_dir} ({len(report.vessels)} vessels, chart "
          f"{report.grid_source})")
    return 0
