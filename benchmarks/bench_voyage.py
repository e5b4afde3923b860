"""Benchmark: the bundled triangle sailed open loop vs with ``usvplan run`` (issue 14 item 6).

Plans ``usvplan plan --fleet triangle`` (the bundled Yangtze chart), then sails it
twice with three sim-boats on localhost (time-scaled), each time with a cross
current on every boat and follower1 10 % slow (``--speed-bias 0.9``):

- **open loop**: the missions uploaded and started together (arm, AUTO,
  MISSION_START), then flown on their own DO_CHANGE_SPEED items; the supervisor
  only watches and logs (no speed commands, no holds);
- **run**: the same start, with the speed law and the safety rules of ``usvplan run``.

For each: the formation error (eq. 19, largest over the followers) mean and max
over the voyage, the arrival spread (plan times at which the vessels reach their
last waypoint), speed commands, holds and wall time; beside them the formation
error of the missions themselves sailed exactly on the clock (the plan's own).
Writes ``docs/bench-voyage.md``. Run from the repository root:

    python benchmarks/bench_voyage.py                       # ~6 min on 2 cores
    python benchmarks/bench_voyage.py --time-scale 100 --out /tmp/bench-voyage.md
"""

from __future__ import annotations

import argparse
import contextlib
import io
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from usvplan.sail.control import SpeedLaw
from usvplan.sail.plan_clock import scheduled_formation_errors_m
from usvplan.sail.run_folder import VoyagePlan, load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, VoyageOutcome, run_voyage
from usvplan.simboat.launch import start_fleet_sims

ROOT = Path(__file__).resolve().parents[1]


def plan_triangle(folder: Path) -> Path:
    run = folder / "triangle"
    subprocess.run([sys.executable, "-m", "usvplan.cli.main", "plan", "--fleet", "triangle",
                    "--out", str(run), "-q", "--no-figures", "--no-log"], check=True,
                   cwd=folder, stdout=subprocess.DEVNULL)
    return run


def sail(plan: VoyagePlan, *, closed: bool, args: argparse.Namespace
         ) -> tuple[VoyageOutcome, float]:
    options = RunOptions(
        law=SpeedLaw(tolerance_s=args.tolerance_s, tolerance_m=args.tolerance_m,
                     horizon_s=args.horizon_s),
        upload=True, resume=ResumePolicy("end"), link_timeout_s=5.0,
        message_rate_hz=args.rate, control_hz=args.rate,
        correct_speeds=closed, enforce_rules=closed)
    per_boat = [{}, {"speed_bias": 0.9}, {}]
    started = time.monotonic()
    with start_fleet_sims(3, time_scale=args.time_scale, per_boat=per_boat,
                          current_mps=args.current_mps, current_deg=args.current_deg) as fleet:
        outcome = run_voyage(plan, dict(zip(plan.names, fleet, strict=True)), options,
                             out=io.StringIO())
    return outcome, time.monotonic() - started


def markdown(args: argparse.Namespace, plan: VoyagePlan, baseline: np.ndarray,
             results: list[tuple[str, VoyageOutcome, float]]) -> str:
    end = max(t.end_t_s for t in plan.tracks)
    lines = [
        "# Voyage benchmark: open loop vs `usvplan run`",
        "",
        f"Command: `python benchmarks/bench_voyage.py --time-scale {args.time_scale:g} "
        f"--current-mps {args.current_mps:g} --current-deg {args.current_deg:g}`",
        "",
        f"The bundled triangle (`usvplan plan --fleet triangle`, {end:.0f} s of plan time, "
        f"{', '.join(plan.names)}) on three sim-boats at time scale {args.time_scale:g}, "
        f"every boat in a {args.current_mps:g} m/s current setting toward "
        f"{args.current_deg:g} deg, follower1 10 % slow (speed bias 0.9). `run`: tolerance "
        f"{args.tolerance_s:g} s / {args.tolerance_m:g} m, horizon {args.horizon_s:g} s, "
        f"telemetry and control at {args.rate:g} Hz wall. Formation error: eq. 19 slot "
        "error next to the actual leader, largest over the followers, at every control "
        "step; arrival spread: plan times at which the vessels reached their last waypoint. "
        "Open loop's speed commands are the start's: each vessel told its first leg's planned "
        "speed (entering AUTO sets Rover's WP_SPEED), then no correction.",
        "",
        "| sailed | status | formation error mean m | max m | arrival spread s | "
        "speed commands | holds | wall s |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- | ---: |",
        f"| the missions exactly on the clock (plan) | - | {baseline.mean():.2f} | "
        f"{baseline.max():.2f} | 0.0 | - | - | - |",
    ]
    for label, o, wall in results:
        spread = "-" if o.arrival_spread_s is None else f"{o.arrival_spread_s:.1f}"
        holds = "; ".join(f"{h.rule} ({h.vessel})" for h in o.holds) or "none"
        lines.append(f"| {label} | {o.status} | {o.formation_error_mean_m:.2f} | "
                     f"{o.formation_error_max_m:.2f} | {spread} | {o.speed_commands} | "
                     f"{holds} | {wall:.0f} |")
    closed = results[-1][1]
    bound = baseline.max() + args.tolerance_m
    verdict = "within" if closed.formation_error_max_m <= bound else "NOT within"
    lines += [
        "",
        f"With `run` the largest formation error is {closed.formation_error_max_m:.2f} m, "
        f"{verdict} the plan's own {baseline.max():.2f} m plus the {args.tolerance_m:g} m "
        f"tolerance ({bound:.2f} m).",
        "",
    ]
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--time-scale", type=float, default=50.0)
    p.add_argument("--current-mps", type=float, default=0.15)
    p.add_argument("--current-deg", type=float, default=90.0)
    p.add_argument("--tolerance-s", type=float, default=5.0)
    p.add_argument("--tolerance-m", type=float, default=5.0)
    p.add_argument("--horizon-s", type=float, default=30.0)
    p.add_argument("--rate", type=float, default=20.0, help="telemetry/control Hz (wall)")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "bench-voyage.md")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = plan_triangle(Path(tmp))
        plan = load_voyage_plan(run_dir, ["leader", "follower1", "follower2"])
        assert plan.formation is not None
        end = max(t.end_t_s for t in plan.tracks)
        baseline = scheduled_formation_errors_m(plan.tracks, plan.formation,
                                                np.arange(0.0, end, 1.0))
        results = []
        for label, closed in (("open loop", False), ("usvplan run", True)):
            outcome, wall = sail(plan, closed=closed, args=args)
            print(f"{label}: {outcome}", file=sys.stderr)
            results.append((label, outcome, wall))
        text = markdown(args, plan, baseline, results)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        sys.exit(main())
