"""Plan reference cases with one source tree and compare the missions with another's (issue 23).

    python scripts/same_results.py run TREE OUTDIR      # plan every case with TREE's code
    python scripts/same_results.py compare DIR_A DIR_B  # byte-compare missions and summary.json

Compared: every ``*.waypoints`` and ``*.plan`` byte for byte, and ``summary.json`` with its
``runtime_s`` aside. Files that differ are compared again number by number: the largest
relative difference is printed, so a last-digit difference (a float's rounding) is told
from a different plan. Each run starts in an empty folder, so `plan` with no GRID takes
the bundled default chart.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

PY = "/work/main/.venv/bin/python"
CASES = {
    "bundled-triangle": ["--fleet", "triangle", "--seed", "1"],
    "bundled-single": ["--fleet", "single", "--seed", "1"],
    "wuhan-triangle": ["CHARTS/yangtze_wuhan.png", "--fleet", "triangle", "--seed", "0"],
    "paper20-single": ["CHARTS/paper_20x20.txt", "--fleet", "single", "--seed", "0"],
    "formation4-vee": ["CHARTS/formation_4_narrow.txt", "--fleet", "vee", "--seed", "0"],
    "paper40-triangle": ["CHARTS/paper_40x40.txt", "--fleet", "triangle", "--seed", "0"],
}
_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def run(tree: Path, out: Path) -> None:
    charts = Path("/work/main/charts")
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out.mkdir(parents=True, exist_ok=True)
    for name, args in CASES.items():
        work = out / name
        work.mkdir(exist_ok=True)
        argv = [a.replace("CHARTS", str(charts)) for a in args]
        cmd = [PY, "-m", "usvplan.cli.main", "-v", "plan", *argv,
               "--out", str(work / "run"), "--force", "--quiet"]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, check=False)
        (work / "stderr.txt").write_text(done.stderr)
        (work / "stdout.txt").write_text(done.stdout)
        print(f"{name}: exit {done.returncode}, {time.perf_counter() - t0:.1f} s", flush=True)


def _text(path: Path) -> str:
    if path.name != "summary.json":
        return path.read_text()
    data = json.loads(path.read_text())
    data.get("metrics", {}).pop("runtime_s", None)
    data.pop("runtime_s", None)
    return json.dumps(data, indent=1, sort_keys=True)


def _largest_relative(ta: str, tb: str) -> float | None:
    """Largest relative difference of the numbers of two texts; None if the words differ."""
    if _NUMBER.sub("#", ta) != _NUMBER.sub("#", tb):
        return None
    na, nb = (list(map(float, _NUMBER.findall(t))) for t in (ta, tb))
    worst = 0.0
    for x, y in zip(na, nb, strict=True):
        if x != y:
            worst = max(worst, abs(x - y) / max(abs(x), abs(y), 1e-300))
    return worst


def compare(a: Path, b: Path) -> int:
    bad = 0
    for name in CASES:
        ra, rb = a / name / "run", b / name / "run"
        files = sorted(p.name for p in ra.glob("*") if p.suffix in (".waypoints", ".plan")
                       or p.name == "summary.json")  # fmt: skip
        if not files or not rb.exists():
            print(f"{name}: MISSING")
            bad += 1
            continue
        notes = []
        for f in files:
            if not (rb / f).exists():
                notes.append(f"{f} missing")
                continue
            ta, tb = _text(ra / f), _text(rb / f)
            if ta == tb:
                continue
            rel = _largest_relative(ta, tb)
            notes.append(f"{f} differs " + ("in its words" if rel is None else
                                           f"by at most {rel:.1e} (relative)"))
        bad += bool(notes)
        print(f"{name}: " + ("identical" if not notes else "; ".join(notes)))
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "run":
        run(Path(sys.argv[2]).resolve(), Path(sys.argv[3]).resolve())
    else:
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
