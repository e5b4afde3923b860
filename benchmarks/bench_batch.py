"""Throughput of ``usvplan batch`` against a serial loop of ``usvplan plan`` on the same jobs.

Both sides are what a user runs: the serial side starts one ``usvplan plan`` process a
mission (each pays Python start-up, imports and loading the cached numba kernels), the
batch side one ``usvplan batch JOBS.csv --workers N`` (a local Dask cluster whose worker
processes pay that once each). The words of each serial run are the batch's own rows
(usvplan.batch.jobs), so both plan the same missions. Runs alternate serial / batch;
the report gives the median wall time of each, missions per minute and their ratio.

    .venv/bin/python benchmarks/bench_batch.py [--repeats 3] [--workers 2] [--missions 12]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from usvplan.batch.jobs import columns_of, read_jobs
from usvplan.cli.batch import plan_parser
from usvplan.fileio import write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
USVPLAN = str(Path(sys.executable).with_name("usvplan"))
MAPS = ("paper_20x20.txt", "paper_10x10.txt")
FLEETS = ("single", "triangle")
COLONY = ("20", "20")  # ants, iterations: small maps, so start-up is a real share of a run


def write_jobs(folder: Path, missions: int) -> Path:
    rows = []
    for i in range(missions):
        chart = ROOT / "charts" / MAPS[i % len(MAPS)]
        fleet = FLEETS[(i // len(MAPS)) % len(FLEETS)]
        rows.append(f"{chart},{fleet},{i},{COLONY[0]},{COLONY[1]},b/{i:02d}")
    path = folder / "jobs.csv"
    path.write_text("grid,fleet,seed,ants,iterations,out\n" + "\n".join(rows) + "\n")
    return path


def _clean(folder: Path) -> None:
    for name in ("b", "missions"):
        shutil.rmtree(folder / name, ignore_errors=True)


def serial_s(folder: Path, jobs: Path) -> float:
    _clean(folder)
    words = [j.argv for j in read_jobs(jobs, columns_of(plan_parser()))]
    t0 = time.perf_counter()
    for argv in words:
        subprocess.run([USVPLAN, "plan", *argv, "--quiet"], cwd=folder, check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip
    return time.perf_counter() - t0


def batch_s(folder: Path, jobs: Path, workers: int) -> float:
    _clean(folder)
    t0 = time.perf_counter()
    subprocess.run([USVPLAN, "batch", str(jobs), "--workers", str(workers), "--quiet"],
                   cwd=folder, check=True, stdout=subprocess.DEVNULL)  # fmt: skip
    return time.perf_counter() - t0


def report(args: argparse.Namespace, serial: list[float], batch: list[float]) -> None:
    s_med, b_med = statistics.median(serial), statistics.median(batch)
    n = args.missions
    command = "benchmarks/bench_batch.py " + " ".join(sys.argv[1:])
    lines = [
        "# `usvplan batch` throughput",
        "",
        f"Measured with `.venv/bin/python {command.strip()}` on {platform.node()} "
        f"({os.cpu_count()} cores, Python {platform.python_version()}); the machine was "
        "shared with other work, so compare the two columns of one run, not runs.",
        "",
        f"{n} missions ({', '.join(MAPS)} x fleets {', '.join(FLEETS)}, seeds 0..{n - 1}, "
        f"ants {COLONY[0]}, iterations {COLONY[1]}, every output written); a serial loop of "
        f"`usvplan plan` processes against one `usvplan batch --workers {args.workers}` "
        f"(local Dask cluster, one thread a worker). Median of {len(serial)} alternating "
        f"runs (of {args.repeats} asked); 1-minute load average at the end: "
        f"{os.getloadavg()[0]:.1f}.",
        "",
        "| | median wall s | missions / min | runs (s) |",
        "|---|---:|---:|---|",
        f"| serial `usvplan plan` loop | {s_med:.1f} | {60 * n / s_med:.1f} | "
        f"{', '.join(f'{v:.1f}' for v in serial)} |",
        f"| `usvplan batch --workers {args.workers}` | {b_med:.1f} | {60 * n / b_med:.1f} | "
        f"{', '.join(f'{v:.1f}' for v in batch)} |",
        "",
        f"Throughput ratio batch / serial: **{s_med / b_med:.2f}x**.",
        "",
    ]
    write_text_atomic(args.out, "\n".join(lines))
    print("\n".join(lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--missions", type=int, default=12)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "bench-batch.md")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        folder = Path(tmp)
        jobs = write_jobs(folder, args.missions)
        subprocess.run([USVPLAN, "plan", str(ROOT / "charts" / MAPS[0]), "--fleet", "triangle",
                        "--quiet", "--out", "warm"], cwd=folder, check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip  (kernels compiled and cached)
        serial, batch = [], []
        for i in range(args.repeats):
            serial.append(serial_s(folder, jobs))
            batch.append(batch_s(folder, jobs, args.workers))
            print(f"repeat {i + 1}: serial {serial[-1]:.1f} s, batch {batch[-1]:.1f} s",
                  file=sys.stderr)  # fmt: skip
            report(args, serial, batch)  # after every repeat: a cut run keeps what it measured
    return 0


if __name__ == "__main__":
    sys.exit(main())
