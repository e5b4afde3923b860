"""Benchmark the run figures: ``usvplan/export/figures/run_figures.py`` against another ref's.

"Before" is ``git show REF:usvplan/export/figures/run_figures.py`` (``--before main`` by
default), loaded beside this tree's module; every other module is this tree's.

1. **Per figure, in process.** The figure jobs of two runs are captured (the
   planner runs here with a drawer that records the jobs instead of drawing):
   ``usvplan plan --fleet triangle`` on the bundled chart and
   ``usvplan plan charts/paper_20x20.txt --fleet single``. Each figure is drawn
   once untimed by each module, then ``--runs`` times each, alternating; the
   table gives median CPU and wall seconds, their ratio, and the PNG's pixel size
   and bytes.
2. **The command.** ``usvplan plan charts/paper_20x20.txt --fleet single -q
   --force --out DIR`` (all outputs, figures on their child processes) as a
   subprocess, ``--runs`` times each way, alternating: wall seconds and CPU
   seconds of the command and its children. "Before" runs with a
   ``sitecustomize`` that loads REF's ``figures.py`` as ``usvplan.export.figures.run_figures``
   in every process of the command (the figure children too).

``uptime`` is printed before and after. Run from the repository root::

    python benchmarks/bench_figures.py               # 5 runs each, about 1 min of 2 cores
    python benchmarks/bench_figures.py --runs 3 --before HEAD~1
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import os
import resource
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from usvplan.cli.main import main as usvplan_main
from usvplan.export.figures import process as figure_process
from usvplan.export.figures import run_figures as after_figures

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "triangle": ["--fleet", "triangle"],
    "paper_20x20 single": [str(ROOT / "charts" / "paper_20x20.txt"), "--fleet", "single"],
}
#: Installs REF's figures as ``usvplan.export.figures.run_figures`` ($USVPLAN_BENCH_FIGURES).
SITECUSTOMIZE = '''
import importlib.abc, importlib.util, os, sys

class _BeforeFigures(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name != "usvplan.export.figures.run_figures":
            return None
        return importlib.util.spec_from_file_location(name, os.environ["USVPLAN_BENCH_FIGURES"])

sys.meta_path.insert(0, _BeforeFigures())
'''


class _Recorder(figure_process.InlineFigures):
    """A drawer that keeps the jobs instead of drawing them."""

    def __init__(self) -> None:
        self.jobs: list[tuple[Any, ...]] = []

    def _submit(self, job: tuple[Any, ...]) -> None:
        self.jobs.append(job)


def capture_jobs(args: list[str], out: Path) -> list[tuple[Any, ...]]:
    """Run ``usvplan plan ARGS`` here and return its figure jobs (undrawn)."""
    recorder = _Recorder()
    saved = figure_process.figure_drawer
    figure_process.figure_drawer = lambda **_kw: recorder  # type: ignore[assignment]
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            usvplan_main(["plan", *args, "-q", "--force", "--out", str(out)])
    finally:
        figure_process.figure_drawer = saved
    return [job for job in recorder.jobs if job[0] != "preview"]  # the preview is not figures.py


def load_before(ref: str, folder: Path) -> tuple[ModuleType, Path]:
    """REF's figures.py, written to ``folder`` and imported under another name."""
    where = "usvplan/export/figures/run_figures.py"
    source = subprocess.run(["git", "show", f"{ref}:{where}"], cwd=ROOT,
                            check=True, capture_output=True, text=True).stdout  # fmt: skip
    path = folder / "figures_before.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("figures_before", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, path


def drawer_of(module: ModuleType, job: tuple[Any, ...]) -> Callable[[Path], Path]:
    """Draw ``job`` with ``module``'s figure functions to a given path."""
    kind, _, *data = job
    if kind == "convergence":
        return lambda p: module.convergence_figure(p, data[0], title=data[1])  # type: ignore[no-any-return]
    if kind == "route":
        return lambda p: module.route_figure(p, data[0], data[1], sim=data[2])  # type: ignore[no-any-return]
    return lambda p: module.formation_figure(p, data[0])  # type: ignore[no-any-return]


def png_size(path: Path) -> str:
    """``WxH px, N kB`` of a PNG."""
    data = path.read_bytes()
    w, h = struct.unpack(">II", data[16:24])
    return f"{w}x{h}, {len(data) / 1000:.0f} kB"


def time_figures(before: ModuleType, jobs: list[tuple[Any, ...]], runs: int, folder: Path
                 ) -> list[str]:  # fmt: skip
    """Table rows: per figure kind, median CPU/wall before and after, sizes."""
    rows = []
    for job in jobs:
        draws = {"before": drawer_of(before, job), "after": drawer_of(after_figures, job)}
        paths = {tag: folder / f"{tag}-{job[0]}.png" for tag in draws}
        for tag, draw in draws.items():
            draw(paths[tag])  # untimed: imports, font caches
        cpu: dict[str, list[float]] = {tag: [] for tag in draws}
        wall: dict[str, list[float]] = {tag: [] for tag in draws}
        for _ in range(runs):
            for tag, draw in draws.items():
                c0, w0 = time.process_time(), time.perf_counter()
                draw(paths[tag])
                cpu[tag].append(time.process_time() - c0)
                wall[tag].append(time.perf_counter() - w0)
        c = {tag: statistics.median(v) for tag, v in cpu.items()}
        w = {tag: statistics.median(v) for tag, v in wall.items()}
        rows.append(f"| {job[0]} | {c['before']:.3f} / {w['before']:.3f} | "
                    f"{c['after']:.3f} / {w['after']:.3f} | {c['after'] / c['before']:.2f} | "
                    f"{png_size(paths['before'])} | {png_size(paths['after'])} |")  # fmt: skip
    return rows


def time_command(before_path: Path, runs: int, folder: Path) -> list[str]:
    """Rows: the paper_20x20 single command, wall and CPU (with children), before and after."""
    site = folder / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITECUSTOMIZE)
    env_after = dict(os.environ)
    path = os.pathsep.join(p for p in (str(site), str(ROOT), os.environ.get("PYTHONPATH")) if p)
    env_before = dict(env_after, USVPLAN_BENCH_FIGURES=str(before_path), PYTHONPATH=path)
    command = [sys.executable, "-m", "usvplan.cli.main", "plan", *CASES["paper_20x20 single"],
               "-q", "--force", "--out", str(folder / "r")]  # fmt: skip
    times: dict[str, list[tuple[float, float]]] = {"before": [], "after": []}
    for i in range(runs + 1):
        for tag, env in (("before", env_before), ("after", env_after)):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            w0 = time.perf_counter()
            subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - w0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            if i:  # the first round warms the caches
                times[tag].append((wall, cpu))
    rows = []
    for tag, values in times.items():
        walls = sorted(w for w, _ in values)
        rows.append(f"| {tag} | {statistics.median(walls):.2f} ({walls[0]:.2f}-{walls[-1]:.2f}) | "
                    f"{statistics.median(c for _, c in values):.2f} |")  # fmt: skip
    return rows


def uptime() -> str:
    """The load averages."""
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    """Print the two tables."""
    parser = argparse.ArgumentParser(description="Benchmark the run figures, before vs after.")
    parser.add_argument("--before", default="main", help="git ref of the 'before' figures.py")
    parser.add_argument("--runs", type=int, default=5, help="timed runs each way (median)")
    parser.add_argument("--no-command", action="store_true", help="skip the command timing")
    args = parser.parse_args()
    print(f"uptime before: {uptime()}")
    with tempfile.TemporaryDirectory(prefix="bench-figures-") as tmp:
        folder = Path(tmp)
        before, before_path = load_before(args.before, folder)
        for case, case_args in CASES.items():
            jobs = capture_jobs(case_args, folder / case.replace(" ", "_"))
            print(f"\n{case}: per figure, in process, median of {args.runs} "
                  f"(CPU / wall s; before = {args.before})\n")  # fmt: skip
            print("| figure | before | after | CPU after/before | before PNG | after PNG |")
            print("|---|---|---|---|---|---|")
            print("\n".join(time_figures(before, jobs, args.runs, folder)))
        if not args.no_command:
            print(f"\nusvplan plan charts/paper_20x20.txt --fleet single -q --force --out DIR, "
                  f"median of {args.runs} (one warm-up round)\n")  # fmt: skip
            print("| figures.py | wall s (range) | CPU s, with children |")
            print("|---|---|---|")
            print("\n".join(time_command(before_path, args.runs, folder)))
    print(f"\nuptime after: {uptime()}")


if __name__ == "__main__":
    main()
