"""Benchmark: ingest a 4000x4000 px chart at 4 px a cell (issue 2 item 11: <= 3 s, <= 1.5 GB).

With ``--river SIZE``, the large-chart case of issue 23 item 3 instead: a long winding
river (islands, labels) on a SIZE x SIZE px chart, ingested at 20 px a cell with a
10 m clearance, reporting the peak memory per megapixel (docs/bench-ingest.md).

Draws a synthetic atlas chart (tests/chart_synth.py) with a world file once, then
runs the ingestion in fresh child processes and reports the median wall time
and the peak resident memory of each child (os.wait4's ru_maxrss; the parent
stays small, as Linux carries the high-water mark across exec), so import
time, decoding, binarisation, aggregation and writing the grid and preview all
count. Run from the repository root:

    python benchmarks/bench_ingest.py                 # the CLI: usvplan ingest ...
    python benchmarks/bench_ingest.py --library       # ingest_chart + save, no CLI import
    python benchmarks/bench_ingest.py --river 20000 --runs 1   # 400 megapixels
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LIBRARY_SNIPPET = """
import sys
from usvplan.chart.ingest import ingest_chart
from usvplan.chart.preview import preview_png, render_preview
from usvplan.chart.store import save_grid
r = ingest_chart(sys.argv[1], cell_px=float(sys.argv[2]))
save_grid(r.grid, sys.argv[3])
png = preview_png(render_preview(r.grid, r.thumbnail, chart_size_px=r.image_size_px,
                                 cell_px=(r.cell_px_x, r.cell_px_y)))
open(sys.argv[3].replace('.npz', '.png'), 'wb').write(png)
print(r.rows, r.cols)
"""


def make_chart(folder: Path, size: int) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    import cv2
    from chart_synth import atlas_chart

    image, _ = atlas_chart(size)
    path = folder / f"bench{size}.png"
    cv2.imwrite(str(path), image[:, :, ::-1])
    # ~2 m pixels at Wuhan, EPSG:4326
    path.with_suffix(".pgw").write_text(
        f"{2.0 / 95_900:.12f}\n0\n0\n{-2.0 / 110_850:.12f}\n114.2\n30.6\n"
    )
    return path


def river_chart(folder: Path, size: int) -> Path:
    """A long river winding down a SIZE x SIZE px atlas chart: blue on green, islands, labels."""
    import cv2
    import numpy as np

    rng = np.random.default_rng(5)
    image = np.empty((size, size, 3), np.uint8)
    image[:] = (110, 190, 120)  # BGR: green land
    t = np.linspace(0.0, 1.0, 4000)
    y = size * (0.05 + 0.9 * t)  # five sweeps across the chart, with a smaller wiggle
    x = size * (0.5 + 0.38 * np.sin(2 * np.pi * 5 * t) + 0.05 * np.sin(2 * np.pi * 23 * t))
    width = max(3, size // 120)
    centre = np.round(np.stack([x, y], axis=1) * 16).astype(np.int32)
    cv2.polylines(image, [centre], False, (230, 180, 120), thickness=width,
                  lineType=cv2.LINE_AA, shift=4)
    for _ in range(40):  # islands in the stream
        i = int(rng.integers(0, t.size))
        cv2.ellipse(image, (int(x[i]), int(y[i])), (width // 5, width // 9),
                    float(rng.integers(0, 180)), 0, 360, (110, 190, 120), -1, cv2.LINE_AA)
    for k in range(60):  # black labels on the water: overprint the ingest fills
        i = int(rng.integers(0, t.size))
        cv2.putText(image, f"R{k}", (int(x[i]) - width // 3, int(y[i])),
                    cv2.FONT_HERSHEY_SIMPLEX, size / 4000, (20, 20, 20), max(1, size // 4000),
                    cv2.LINE_AA)
    path = folder / f"river{size}.png"
    cv2.imwrite(str(path), image, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    return path


def run_child(argv: list[str]) -> tuple[float, float, float, str]:
    """Wall seconds, CPU seconds (user + sys), peak RSS in MB and stdout of one child."""
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    out = proc.stdout.read().decode() if proc.stdout else ""
    err = proc.stderr.read().decode() if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"child failed ({proc.returncode}): {err.strip()}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=4000, help="chart side in px (default 4000)")
    parser.add_argument("--cell-px", type=float, default=4.0, help="px a cell (default 4)")
    parser.add_argument("--runs", type=int, default=3, help="child runs (default 3)")
    parser.add_argument("--library", action="store_true", help="time the library, not the CLI")
    parser.add_argument("--river", metavar="SIZE", type=int, default=None,
                        help="the large-chart case: a SIZE x SIZE px river chart, 20 px cells, "
                        "10 m clearance")
    parser.add_argument("--make-chart", metavar="FOLDER", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.make_chart:  # child: draw the chart, so the parent stays small
        if args.river:
            river_chart(Path(args.make_chart), args.river)
        else:
            make_chart(Path(args.make_chart), args.size)
        return
    if args.river:
        river(args)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, __file__, "--size", str(args.size), "--make-chart", tmp],
                       check=True)
        chart = folder / f"bench{args.size}.png"
        print(f"chart {chart.name}: {args.size}x{args.size} px, drawn in "
              f"{time.perf_counter() - t0:.1f} s")
        out = folder / "out.grid.npz"
        if args.library:
            argv = [sys.executable, "-c", LIBRARY_SNIPPET, str(chart), str(args.cell_px), str(out)]
        else:
            argv = [sys.executable, "-m", "usvplan.cli.main", "ingest", str(chart),
                    "--cell-px", str(args.cell_px), "-o", str(out)]
        walls, cpus, peaks = [], [], []
        for k in range(args.runs):
            wall, cpu, peak, stdout = run_child(argv)
            walls.append(wall)
            cpus.append(cpu)
            peaks.append(peak)
            first = stdout.splitlines()[1] if len(stdout.splitlines()) > 1 else stdout.strip()
            print(f"run {k + 1}: {wall:.2f} s wall, {cpu:.2f} s CPU, peak RSS {peak:.0f} MB "
                  f"({first.strip()})")
        what = "library" if args.library else "CLI"
        load = os.getloadavg()[0]
        print(f"{what}: median {statistics.median(walls):.2f} s wall (best "
              f"{min(walls):.2f} s, median CPU {statistics.median(cpus):.2f} s), max peak RSS "
              f"{max(peaks):.0f} MB over {args.runs} runs; load average {load:.1f} on "
              f"{os.cpu_count()} cores (target <= 3 s, <= 1536 MB)")


def river(args: argparse.Namespace) -> None:
    """The large-chart case: wall and peak memory per megapixel of the CLI on a river chart."""
    size = args.river
    megapixels = size * size / 1e6
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, __file__, "--river", str(size), "--make-chart", tmp],
                       check=True)
        chart = Path(tmp) / f"river{size}.png"
        print(f"chart {chart.name}: {size}x{size} px ({megapixels:.0f} megapixels, "
              f"{chart.stat().st_size / 1e6:.0f} MB), drawn in {time.perf_counter() - t0:.1f} s")
        argv = [sys.executable, "-m", "usvplan.cli.main", "ingest", str(chart), "--cell-px", "20",
                "--clearance-m", "10", "--max-megapixels", str(max(200.0, 2 * megapixels)),
                "-q", "-o", str(Path(tmp) / "river.grid.npz")]
        for k in range(args.runs):
            wall, cpu, peak, stdout = run_child(argv)
            grid = stdout.splitlines()[1].strip() if len(stdout.splitlines()) > 1 else ""
            print(f"run {k + 1}: {wall:.1f} s wall, {cpu:.1f} s CPU, peak RSS {peak:.0f} MB = "
                  f"{peak / megapixels:.2f} MB a megapixel ({grid}); load average "
                  f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
