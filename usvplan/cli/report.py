"""``usvplan report RUN/voyage-....mcap``: a voyage log as figures.

Planned vs actual tracks, each vessel's lag over plan time and the fleet's
formation error over time, as PNGs beside the log (``--out-dir`` elsewhere),
and a few lines of figures on stdout. A missing or unreadable log: exit 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from usvplan.cli.options import positive_float


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan report``."""
    p = sub.add_parser(
        "report",
        help="turn a voyage log (voyage-....mcap) into figures",
        description="Draw a voyage logged by usvplan run: planned vs actual tracks, lag over "
        "time per vessel, formation error over time (PNG files beside the log).",
    )
    p.add_argument("voyage", metavar="VOYAGE.mcap", type=Path, help="a RUN/voyage-....mcap")
    p.add_argument("--out-dir", type=Path, default=None, metavar="DIR",
                   help="write the figures here (default: beside the log)")
    p.add_argument("--tolerance-s", type=positive_float, default=None, metavar="S",
                   help="draw this lag tolerance band on the lag figure")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Read the log, write the figures, print the figures' lines."""
    from usvplan.sail.voyage_report import report_voyage

    report = report_voyage(args.voyage, out_dir=args.out_dir, tolerance_s=args.tolerance_s)
    print("\n".join(report.lines))
    return 0
