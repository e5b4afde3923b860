"""Benchmark the stages after the colony on long river reaches (issue 23): route length vs area.

A drawn reach (:mod:`reach_chart`: a channel 200 m wide winding over ``L`` cells of 25 m)
is planned with ``usvplan -v plan`` for one vessel and a triangle, in two series:

- **route**: the reach at several lengths in a chart with a thin margin (area ~ length);
- **area**: the shortest reach in charts padded with more and more land and far lakes
  (same route, area grows);
- **river** (``--river``): a 100 km reach in a thin chart and in a chart of 12.4 M cells,
  at the colony's default iterations, against the issue's target for the whole command
  (at most twice the colony + 10 s).

Each run is a child process (``python -m usvplan.cli.main``, ``PYTHONPATH`` = the source
tree); its wall, its stage table (``-v``) and its peak resident memory (``ru_maxrss`` of
that child, from ``os.wait4``; the figure subprocess is not counted) are recorded; every
figure is the median of ``--runs`` runs. ``--baseline-src DIR`` runs the same with another
tree (e.g. ``/work/main``, before) for a before/after table. The colony runs
``--iterations`` (default 10) so the whole bench takes a few minutes; it is not what is
measured here.

Run from the repository root::

    python benchmarks/bench_corridor.py --baseline-src /work/main   # writes docs/bench-corridor.md
    python benchmarks/bench_corridor.py --quick                     # two charts, one fleet
"""

from __future__ import annotations

import argparse
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(REPO))

from reach_chart import reach_grid  # noqa: E402

from usvplan.chart.store import save_grid  # noqa: E402

_ROW = re.compile(r"^  (.+?)\s+(\d+\.\d{3}) s\s+\d+\.\d %$")
CELL_M = 25.0
WIDTH_CELLS = 8.0
ROUTE_SERIES = ((600, 40), (1200, 40), (2400, 40))
AREA_SERIES = ((600, 300), (600, 600))
RIVER_SERIES = ((4000, 40), (4000, 1000))  # 100 km: a thin chart, and 12.4 M cells
NOTES = "<!-- notes: kept when the tables are written again -->"
POST_COLONY = ("smoothing", "followers", "schedule", "checks", "fence", "missions",
               "simulate", "check")  # fmt: skip


@dataclass(frozen=True, slots=True)
class Chart:
    """One drawn reach: its length and padding (cells), the .grid.npz, its size."""

    length: int
    pad: int
    path: Path
    rows: int
    cols: int

    @property
    def cells(self) -> int:
        return self.rows * self.cols

    @property
    def label(self) -> str:
        return f"{self.length * CELL_M / 1000:g} km, {self.rows}x{self.cols}"


@dataclass(frozen=True, slots=True)
class Run:
    """One command's wall (s), stages (s) and peak memory (MB)."""

    wall_s: float
    stages: dict[str, float]
    peak_mb: float


def _chart(folder: Path, length: int, pad: int) -> Chart:
    grid = reach_grid(length, WIDTH_CELLS, cell_m=CELL_M, pad=pad)
    path = folder / f"reach_{length}_pad{pad}.grid.npz"
    save_grid(grid, path)
    return Chart(length, pad, path, grid.rows, grid.cols)


def _run(tree: Path, chart: Chart, fleet: str, iterations: int | None, work: Path) -> Run:
    out = work / "out"
    cmd = [sys.executable, "-m", "usvplan.cli.main", "-v", "plan", str(chart.path),
           "--fleet", fleet, "--seed", "1", "--out", str(out), "--force", "--quiet",
           *([] if iterations is None else ["--iterations", str(iterations)])]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(tree)}
    log = work / "stdout.txt"
    t0 = time.perf_counter()
    with log.open("w") as stdout, (work / "stderr.txt").open("w") as stderr:
        child = subprocess.Popen(cmd, cwd=work, env=env, stdout=stdout, stderr=stderr)
        _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{(work / 'stderr.txt').read_text()}")
    stages = {m.group(1): float(m.group(2)) for line in log.read_text().splitlines()
              if (m := _ROW.match(line))}  # fmt: skip
    return Run(wall, stages, usage.ru_maxrss / 1024.0)


def _median(runs: list[Run]) -> Run:
    names = {k for r in runs for k in r.stages}
    return Run(statistics.median(r.wall_s for r in runs),
               {k: statistics.median(r.stages.get(k, 0.0) for r in runs) for k in names},
               statistics.median(r.peak_mb for r in runs))  # fmt: skip


def _post(run: Run) -> float:
    return sum(run.stages.get(k, 0.0) for k in POST_COLONY)


def _slope(xs: list[float], ys: list[float]) -> float:
    """Log-log slope from the first to the last point (1 = linear, 0 = flat)."""
    if len(xs) < 2 or min(ys[0], ys[-1]) <= 0:
        return math.nan
    return math.log(ys[-1] / ys[0]) / math.log(xs[-1] / xs[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--baseline-src", type=Path, default=None)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--river", action="store_true", help="the 100 km reach too")
    ap.add_argument("--fleets", default="single,triangle")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "bench-corridor.md")
    args = ap.parse_args(argv)
    route = ROUTE_SERIES[:1] if args.quick else ROUTE_SERIES
    area = AREA_SERIES[-1:] if args.quick else AREA_SERIES
    fleets = ["triangle"] if args.quick else args.fleets.split(",")
    trees = {"after": REPO}
    if args.baseline_src is not None:
        trees = {"before": args.baseline_src.resolve(), **trees}
    results: Results = {}
    with tempfile.TemporaryDirectory(prefix="bench-corridor-") as tmp:
        folder = Path(tmp)
        charts = [_chart(folder, n, p) for n, p in (*route, *area)]
        rivers = [_chart(folder, n, p) for n, p in RIVER_SERIES] if args.river else []
        for fleet in fleets:
            for chart in charts + rivers:
                iterations = None if chart in rivers else args.iterations
                for name, tree in trees.items():
                    runs = []
                    for k in range(args.runs):
                        work = folder / f"{name}-{fleet}-{chart.length}-{chart.pad}-{k}"
                        work.mkdir()
                        runs.append(_run(tree, chart, fleet, iterations, work))
                    got = results[(name, fleet, chart.length, chart.pad)] = _median(runs)
                    print(f"{fleet:8s} {chart.label:22s} {name:6s} wall {got.wall_s:6.1f} s  "
                          f"colony {got.stages.get('colony', 0):5.1f} s  post-colony "
                          f"{_post(got):5.1f} s  peak {got.peak_mb:6.0f} MB", flush=True)
    lines = _report(results, charts, fleets, list(trees), args)
    if rivers:
        lines += _river_report(results, rivers, fleets, list(trees))
    notes = ""  # a hand-written part below the marker is kept
    if args.out.exists() and NOTES in args.out.read_text():
        notes = args.out.read_text().split(NOTES, 1)[1]
    args.out.write_text("\n".join(lines) + "\n\n" + NOTES + notes)
    print(f"wrote {args.out}")
    return 0


Results = dict[tuple[str, str, int, int], Run]


def _report(results: Results, charts: list[Chart], fleets: list[str], trees: list[str],
            args: argparse.Namespace) -> list[str]:  # fmt: skip
    lines = [
        "# Corridor benchmark (issue 23): stages after the colony vs route length and chart area",
        "",
        "`python benchmarks/bench_corridor.py"
        + (f" --baseline-src {args.baseline_src}" if args.baseline_src else "")
        + f" --runs {args.runs} --iterations {args.iterations}"
        + (" --river`" if args.river else "`")
        + f" on {os.cpu_count()} cores (shared). A drawn reach 200 m wide, cells of 25 m,"
        " `usvplan -v plan GRID --fleet F --seed 1`; medians of"
        f" {args.runs} run(s). *post-colony* = {', '.join(POST_COLONY)}; *peak* = the"
        " command's ru_maxrss (figure subprocess aside). *before* = the `--baseline-src` tree,"
        " *after* = this tree.",
        "",
        "| fleet | reach | cells | tree | wall s | colony s | smoothing s | fence s |"
        " post-colony s | peak MB | MB per M cells |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for fleet in fleets:
        for chart in charts:
            for tree in trees:
                r = results[(tree, fleet, chart.length, chart.pad)]
                lines.append(
                    f"| {fleet} | {chart.label} | {chart.cells / 1e6:.2f} M | {tree} |"
                    f" {r.wall_s:.1f} | {r.stages.get('colony', 0):.1f} |"
                    f" {r.stages.get('smoothing', 0):.2f} | {r.stages.get('fence', 0):.2f} |"
                    f" {_post(r):.2f} | {r.peak_mb:.0f} | {r.peak_mb / (chart.cells / 1e6):.0f} |")
    lines += ["", "Growth (log-log slope of post-colony seconds, first to last chart of a series;"
              " 1 = linear, 0 = flat):", "",
              "| fleet | tree | with route length (area ~ length) | with chart area (same route) |",
              "|---|---|---|---|"]  # fmt: skip
    route = [c for c in charts if c.pad == charts[0].pad]
    first = charts[0]
    area = [first] + [c for c in charts if c.length == first.length and c.pad != first.pad]
    for fleet in fleets:
        for tree in trees:
            def post(cs: list[Chart], fleet: str = fleet, tree: str = tree) -> list[float]:
                return [_post(results[(tree, fleet, c.length, c.pad)]) for c in cs]
            s_route = _slope([c.length for c in route], post(route))
            s_area = _slope([c.cells for c in area], post(area))
            lines.append(f"| {fleet} | {tree} | {s_route:.2f} | {s_area:.2f} |")
    return lines


def _river_report(results: Results, rivers: list[Chart], fleets: list[str],
                  trees: list[str]) -> list[str]:  # fmt: skip
    lines = ["", "River scale: a 100 km reach at the colony's default iterations (50); target:"
             " the whole command at most 2 x colony + 10 s.", "",
             "| fleet | reach | cells | tree | wall s | colony s | 2 x colony + 10 s | met |"
             " post-colony s | peak MB |", "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for fleet in fleets:
        for chart in rivers:
            for tree in trees:
                r = results[(tree, fleet, chart.length, chart.pad)]
                target = 2 * r.stages.get("colony", 0.0) + 10.0
                lines.append(
                    f"| {fleet} | {chart.label} | {chart.cells / 1e6:.2f} M | {tree} |"
                    f" {r.wall_s:.1f} | {r.stages.get('colony', 0):.1f} | {target:.1f} |"
                    f" {'yes' if r.wall_s <= target else 'no'} | {_post(r):.2f} |"
                    f" {r.peak_mb:.0f} |")
    return lines


if __name__ == "__main__":
    sys.exit(main())
