"""Benchmark the whole ``usvplan`` command as a user runs it (issue 12's table).

Every command runs as a subprocess of the installed ``usvplan`` (the one beside
this Python, or ``--usvplan``), in a scratch folder, with the numba cache warm
(one untimed warm-up run first). Each row is the median of ``--runs`` runs, with
the fastest and slowest; plan commands run with ``-v`` and their stage breakdown
(median seconds per stage) comes from its table. ``python -c pass`` is measured
as the baseline in the same run; ``--baseline-src DIR`` also runs every command,
run by run in turn with the installed one,
against another source tree (``PYTHONPATH=DIR``, e.g. an export of the main
branch; run as ``python -m usvplan.cli.main``) for before/after ratios.
``--first-run`` builds a fresh virtual environment, installs the repository
into it and times its first
``usvplan plan --fleet triangle`` (numba compiling).

Rows:

- ``usvplan --help`` and ``usvplan ingest nofile.png`` (a bad-input path, exit 2);
- ``usvplan plan charts/paper_20x20.txt --fleet single``, with all outputs and with
  ``--no-simulate --no-figures --no-log``;
- ``usvplan plan --fleet triangle`` on the bundled chart;
- ``--fleet triangle`` on a real-size chart: ``benchmarks/real_chart.py``'s
  1800x1460 px meandering river, ingested at ``--cell-px 10`` (146x180 cells of
  200 m), default start and goal at either end.

Run from the repository root::

    python benchmarks/bench_cli.py            # 5 runs each, writes docs/bench-cli.md
    python benchmarks/bench_cli.py --quick    # 1 run each
    python benchmarks/bench_cli.py --quick --baseline-src /tmp/main-src
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_chart import NAME as REAL_NAME  # noqa: E402
from real_chart import write_chart  # noqa: E402

_ROW = re.compile(r"^  (.+?)\s+(\d+\.\d{3}) s\s+\d+\.\d %$")


@dataclass(frozen=True, slots=True)
class Command:
    """One row: a label, the ``usvplan`` arguments, and its target if any.

    ``limit_s`` is the target in seconds: of the wall time, or (``after_colony``)
    of the wall time minus the colony's.
    """

    label: str
    args: tuple[str, ...]
    target: str = ""
    plan: bool = True
    limit_s: float | None = None
    after_colony: bool = False
    exit_code: int = 0


@dataclass(slots=True)
class Result:
    """The runs of one command: wall seconds, exit codes, stage seconds per run."""

    walls_s: list[float] = field(default_factory=list)
    cpus_s: list[float] = field(default_factory=list)
    codes: list[int] = field(default_factory=list)
    stages: list[dict[str, float]] = field(default_factory=list)
    failure: str = ""

    def median(self) -> float:
        """Median wall seconds."""
        return statistics.median(self.walls_s)

    def stage_medians(self) -> dict[str, float]:
        """Median seconds of every stage seen (0 in runs that lacked it)."""
        names: list[str] = []
        for run in self.stages:
            names += [n for n in run if n not in names]
        return {n: statistics.median([r.get(n, 0.0) for r in self.stages]) for n in names}


def stage_table(text: str) -> dict[str, float]:
    """The ``-v`` stage table (after ``stages:`` or ``stages (until it stopped):``)."""
    match = re.search(r"^stages[^\n]*:$", text, re.M)
    if match is None:
        return {}
    rows = {}
    for line in text[match.end() :].splitlines():
        m = _ROW.match(line)
        if m:
            rows[m.group(1)] = float(m.group(2))
    return rows


def colony_s(stages: dict[str, float]) -> float | None:
    """The colony's seconds: the planner's ``colony`` stage, else the whole ``plan``."""
    if "colony" in stages:
        return stages["colony"]
    return stages.get("plan")


def commands(real_grid: Path) -> list[Command]:
    """The benchmark's rows."""
    paper = str(REPO / "charts" / "paper_20x20.txt")
    return [
        Command("usvplan --help", ("--help",), "<= 0.5 s", plan=False, limit_s=0.5),
        Command(
            "usvplan ingest nofile.png",
            ("ingest", "nofile.png"),
            "<= 0.5 s",
            plan=False,
            limit_s=0.5,
            exit_code=2,
        ),  # fmt: skip
        Command(
            "plan paper_20x20 --fleet single (all outputs)",
            ("plan", paper, "--fleet", "single"),
            "<= 2 s",
            limit_s=2.0,
        ),  # fmt: skip
        Command(
            "plan paper_20x20 --fleet single --no-simulate --no-figures --no-log",
            ("plan", paper, "--fleet", "single", "--no-simulate", "--no-figures", "--no-log"),
        ),  # fmt: skip
        Command(
            "plan --fleet triangle (bundled chart)",
            ("plan", "--fleet", "triangle"),
            "<= colony + 2 s",
            limit_s=2.0,
            after_colony=True,
        ),  # fmt: skip
        Command(
            "plan --fleet triangle, real chart 1800x1460 px at 10 px (146x180)",
            ("plan", str(real_grid), "--fleet", "triangle"),
            "<= colony + 5 s",
            limit_s=5.0,
            after_colony=True,
        ),  # fmt: skip
    ]


def run_once(usvplan: list[str], cmd: Command, work: Path, env: dict[str, str]) -> tuple[
        float, float, int, dict[str, float], str]:  # fmt: skip
    """Run ``cmd`` once; wall and CPU seconds, exit code, stages, last stderr line.

    CPU is user + system of the command and the processes it waited for (its
    figure processes): on a shared machine it says what the run cost, whatever
    else ran.
    """
    args = list(cmd.args)
    if cmd.plan:
        args = ["-v", *args, "-q", "--force", "--out", str(work / "run")]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([*usvplan, *args], cwd=work, env=env, capture_output=True,
                          text=True, check=False)  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    stages = stage_table(proc.stdout) or stage_table(proc.stderr)
    last = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else ""
    return wall, cpu, proc.returncode, stages, last


@dataclass(frozen=True, slots=True)
class Side:
    """One tree to time: how to call its ``usvplan`` and the environment to run it in."""

    usvplan: list[str]
    env: dict[str, str]


def measure(sides: list[Side], cmds: list[Command], runs: int,
            work: Path) -> list[dict[str, Result]]:  # fmt: skip
    """Warm each command up once per side, then time it ``runs`` times, the sides in turn.

    With a baseline the two trees alternate run by run, so a burst of load from
    elsewhere on a shared machine falls on both and their ratio holds.
    """
    results: list[dict[str, Result]] = [{} for _ in sides]
    for cmd in cmds:
        got = [Result() for _ in sides]
        for side in sides:
            run_once(side.usvplan, cmd, work, side.env)  # warm-up: numba cache, file cache
        for _ in range(runs):
            for side, res in zip(sides, got, strict=True):
                wall, cpu, code, stages, last = run_once(side.usvplan, cmd, work, side.env)
                res.walls_s.append(wall)
                res.cpus_s.append(cpu)
                res.codes.append(code)
                res.stages.append(stages)
                if code != cmd.exit_code:
                    res.failure = last
        for out, res in zip(results, got, strict=True):
            out[cmd.label] = res
        medians = ", ".join(f"{res.median():.2f} s" for res in got)
        print(f"  {cmd.label}: median {medians} (exit {got[-1].codes})", file=sys.stderr)
    return results


def compile_bytecode(usvplan: str, env: dict[str, str]) -> None:
    """Compile the installed usvplan package's bytecode, as ``pip install .`` does.

    An editable install (a development checkout) caches bytecode on its first
    import, unless ``PYTHONDONTWRITEBYTECODE`` is set (this sandbox sets it): then
    every process would compile the package's sources again, about 0.2 s that
    no installed copy pays.
    """
    python = Path(usvplan).parent / "python"
    where = subprocess.run([str(python), "-c", "import usvplan, os; "
                            "print(os.path.dirname(usvplan.__file__))"], env=env,
                           capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    subprocess.run([str(python), "-m", "compileall", "-q", where], env=env, check=True,
                   capture_output=True)  # fmt: skip


def baseline_s(runs: int, env: dict[str, str]) -> float:
    """Median wall seconds of ``python -c pass``: the interpreter start-up."""
    walls = []
    for _ in range(max(runs, 3)):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], env=env, check=True)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def first_run_s(work: Path) -> tuple[float, float, int]:
    """Install the repository into a fresh venv; time the install and the first triangle."""
    venv = work / "fresh-venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    t0 = time.perf_counter()
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", str(REPO)], check=True)
    install = time.perf_counter() - t0
    run_dir = work / "first"
    run_dir.mkdir()
    t0 = time.perf_counter()
    proc = subprocess.run([str(venv / "bin" / "usvplan"), "plan", "--fleet", "triangle", "-q"],
                          cwd=run_dir, capture_output=True, text=True, check=False)  # fmt: skip
    return install, time.perf_counter() - t0, proc.returncode


def _load_text(load: tuple[float, ...]) -> str:
    return ", ".join(f"{x:.2f}" for x in load)


def _stage_text(res: Result) -> str:
    med = res.stage_medians()
    return ", ".join(f"{n} {s:.2f}" for n, s in med.items()) if med else "-"


def met(cmd: Command, res: Result) -> str:
    """``yes``/``no`` against the command's target (median wall, or wall minus colony)."""
    if cmd.limit_s is None:
        return "-"
    value = res.median()
    if cmd.after_colony:
        col = colony_s(res.stage_medians())
        if col is None:
            return "-"
        value -= col
    return "yes" if value <= cmd.limit_s else "no"


def report(cmds: list[Command], now: dict[str, Result], base: dict[str, Result] | None,
           python_s: float, runs: int, first: tuple[float, float, int] | None,
           load: tuple[tuple[float, ...], tuple[float, ...]]) -> str:  # fmt: skip
    """The Markdown report."""
    lines = [
        "# `usvplan` command benchmark",
        "",
        "Generated by `python benchmarks/bench_cli.py"
        + (" --quick" if runs == 1 else f" --runs {runs}")
        + "`; do not edit by hand. "
        "Every command runs as a user runs it (a subprocess of the installed `usvplan`, its "
        "bytecode compiled as `pip install .` compiles it, numba "
        "cache warm after one untimed run); seconds are the median of "
        f"{runs} run(s) (min-max). Post-colony = wall minus the colony (the planner's "
        "`colony` stage from `-v`, or its whole `plan` stage while the planner does not time "
        "its own stages); outside stages = wall minus every `-v` stage (interpreter start-up, "
        "imports, loading cached kernels, argument parsing, reading the grid); cpu = user + "
        "system seconds of the command and its figure processes (median). Stages overlap "
        "(the simulation runs in a thread beside the log and missions, the figures in other "
        "processes): a stage's time is what the run waited for it.",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. "
        f"Baseline `python -c pass`: {python_s:.3f} s. Load average (1, 5, 15 min) at the "
        f"start {_load_text(load[0])}, at the end {_load_text(load[1])}: on 2 cores, a load "
        "above 1 from other work slows what runs beside the colony.",
        "",
        "| command | wall s | min-max | cpu s | × python | colony s | post-colony s "
        "| outside stages s | target | met | exit |"
        + (" before s | after/before |" if base else ""),
        "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if base else ""),
    ]
    for cmd in cmds:
        res = now[cmd.label]
        med = res.stage_medians()
        col = colony_s(med)
        post = "-" if col is None else f"{res.median() - col:.2f}"
        outside = f"{res.median() - sum(med.values()):.2f}" if med else "-"  # start-up, imports
        row = (f"| `{cmd.label}` | {res.median():.2f} | {min(res.walls_s):.2f}-"
               f"{max(res.walls_s):.2f} | {statistics.median(res.cpus_s):.2f} | "
               f"{res.median() / python_s:.1f} | "
               f"{'-' if col is None else f'{col:.2f}'} | {post} | {outside} | "
               f"{cmd.target or '-'} | {met(cmd, res)} | "
               f"{','.join(str(c) for c in sorted(set(res.codes)))} |")  # fmt: skip
        if base:
            old = base[cmd.label]
            row += f" {old.median():.2f} | {res.median() / old.median():.2f} |"
        lines.append(row)
    lines += ["", "## Stages (median seconds, from `usvplan -v plan`)", ""]
    for cmd in cmds:
        if cmd.plan:
            lines.append(f"- `{cmd.label}`: {_stage_text(now[cmd.label])}")
            if base:
                lines.append(f"  - before: {_stage_text(base[cmd.label])}")
    failures = [(c.label, now[c.label].failure) for c in cmds if now[c.label].failure]
    if failures:
        lines += ["", "## Failed runs", ""]
        lines += [f"- `{label}`: {why}" for label, why in failures]
    if first is not None:
        lines += ["", "## First run from a fresh virtual environment", "",
                  f"`pip install .` {first[0]:.1f} s; first `usvplan plan --fleet triangle` "
                  f"{first[1]:.1f} s (exit {first[2]})."]  # fmt: skip
    return "\n".join(lines) + "\n"


def main() -> None:
    """Command line."""
    parser = argparse.ArgumentParser(description="Benchmark the usvplan command (issue 12).")
    parser.add_argument("--runs", type=int, default=5, help="timed runs per command (5)")
    parser.add_argument("--quick", action="store_true", help="one timed run per command")
    parser.add_argument("--first-run", action="store_true",
                        help="also time the first run from a fresh venv")  # fmt: skip
    parser.add_argument(
        "--baseline-src",
        type=Path,
        metavar="DIR",
        help="also run every command with PYTHONPATH=DIR (before/after)",
    )
    parser.add_argument("--usvplan", default=str(Path(sys.executable).parent / "usvplan"),
                        help="the usvplan executable (default: beside this Python)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "bench-cli.md",
                        help="the Markdown report (default docs/bench-cli.md)")  # fmt: skip
    args = parser.parse_args()
    runs = 1 if args.quick else max(1, args.runs)
    with tempfile.TemporaryDirectory(prefix="usvplan-bench-cli-") as tmp:
        work = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        png = write_chart(work / "charts")
        real_grid = work / f"{REAL_NAME}.grid.npz"
        subprocess.run([args.usvplan, "ingest", str(png), "--cell-px", "10", "-o",
                        str(real_grid)], cwd=work, env=env, check=True,
                       capture_output=True)  # fmt: skip
        shutil.rmtree(work / "charts")  # keep plan's "newest charts/*.grid.npz" out of it
        cmds = commands(real_grid)
        compile_bytecode(args.usvplan, env)
        load_start = os.getloadavg()
        python_s = baseline_s(runs, env)
        sides = [Side([args.usvplan], env)]
        if args.baseline_src is not None:
            base_env = env | {"PYTHONPATH": str(args.baseline_src.resolve())}
            subprocess.run([sys.executable, "-m", "compileall", "-q",
                            str(args.baseline_src / "usvplan")], check=True,
                           capture_output=True)  # fmt: skip
            # python -m: the other tree's entry point may not be the installed script's
            sides.insert(0, Side([sys.executable, "-m", "usvplan.cli.main"], base_env))
        *before, now = measure(sides, cmds, runs, work)
        base = before[0] if before else None
        first = first_run_s(work) if args.first_run else None
        load_end = os.getloadavg()
    text = report(cmds, now, base, python_s, runs, first, (load_start, load_end))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
