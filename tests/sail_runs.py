"""Tiny geo-referenced runs and sim-boat fleets for the ``usvplan run`` tests.

The chart is the paper's 10 x 10 special map (charts/paper_10x10.txt) drawn as a
PNG (blue water, green land, 10 px a cell) with a world file putting 20 m cells
near 30.5 N, so ``usvplan plan`` writes real missions and fences for it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from usvplan.cli.main import main
from usvplan.simboat.launch import SimBoat, SimBoatConfig, run_current_grid

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("leader", "follower1", "follower2")


def draw_chart(text_map: Path, out_png: Path, *, px: int = 10, cell_m: float = 20.0) -> Path:
    rows = [ln.rstrip("\n") for ln in text_map.read_text().splitlines() if ln.strip()]
    land = np.array([[ch == "@" for ch in r] for r in rows])
    bgr = np.where(land[..., None], np.array([60, 160, 60], np.uint8),
                   np.array([200, 120, 40], np.uint8))
    cv2.imwrite(str(out_png), np.repeat(np.repeat(bgr, px, 0), px, 1))
    m = cell_m / px
    lat0, lon0 = 30.5, 114.3
    dlat, dlon = m / 111320.0, m / (111320.0 * np.cos(np.radians(lat0)))
    out_png.with_suffix(".pgw").write_text(f"{dlon:.12f}\n0\n0\n{-dlat:.12f}\n{lon0:.12f}\n"
                                           f"{lat0:.12f}\n")
    return out_png


def tiny_triangle_run(base: Path) -> Path:
    """``usvplan plan --fleet triangle --followers paper`` on the 10 x 10 map: ~455 s.

    The paper's followers on the tick clock (half the top speed), with an 8 m minimum
    separation (the default is half the 20 m spacing): the sim-boats' turns on this 10-cell
    map (2 m acceptance radius, a cross current, one boat 10 % slow) bring the two followers
    to 9.7-9.9 m at times, within 0.3 m of a 10 m rule, so about one voyage in three was held.
    The paper's followers keep no separation allowance (they reproduce Tables 4-6; the track
    followers keep twice the sim-boat's tracking error, issue 19), so the run tests test the
    supervisor on a plan with room to correct.
    """
    chart = draw_chart(ROOT / "charts" / "paper_10x10.txt", base / "p10.png")
    grid = base / "p10.grid.npz"
    assert main(["ingest", str(chart), "--cell-px", "10", "-o", str(grid)]) == 0
    run = base / "tri"
    assert main(["plan", str(grid), "--fleet", "triangle", "--out", str(run), "-q",
                 "--ants", "10", "--iterations", "10", "--start-cell", "8,1",
                 "--goal-cell", "0,9", "--no-figures", "--no-log", "--followers", "paper",
                 "--min-separation-m", "8"]) == 0
    return run


@contextlib.contextmanager
def sim_boats(configs: Sequence[dict[str, Any]], *, run_dir: Path | None = None, **common: Any
              ) -> Iterator[tuple[list[str], list[SimBoat], list[threading.Event]]]:
    """Start one SimBoat thread per config (each with its own stop event).

    With ``run_dir``, the boats sail in that run's current (if it was planned in one).
    """
    if run_dir is not None and "current_grid" not in common:
        common = {**common, "current_grid": run_current_grid(run_dir)}
    boats, stops, threads = [], [], []
    for k, cfg in enumerate(configs):
        boat = SimBoat(SimBoatConfig(**({"connect": "udpin:127.0.0.1:0", "sysid": k + 1,
                                         "name": f"sim{k + 1}", "fix_delay_s": 0.2}
                                        | common | cfg)))
        stop = threading.Event()
        thread = threading.Thread(target=boat.serve, args=(stop,), daemon=True)
        thread.start()
        boats.append(boat)
        stops.append(stop)
        threads.append(thread)
    try:
        yield [b.wait_ready(20.0) for b in boats], boats, stops
    finally:
        for stop in stops:
            stop.set()
        for thread in threads:
            thread.join(timeout=5.0)


def connect_args(connections: Sequence[str], names: Sequence[str] = NAMES) -> list[str]:
    out: list[str] = []
    for name, connection in zip(names, connections, strict=True):
        out += ["--connect", f"{name}={connection}"]
    return out


def _ctrl_c_default() -> None:
    """In the child before exec: SIGINT as at a terminal (Python raises KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def started_run_process(run_dir: Path, connections: Sequence[str], *args: str
                        ) -> subprocess.Popen[str]:
    """``usvplan run RUN --upload ARGS`` as a process, returned once it says the fleet started.

    Its SIGINT is as at a terminal even where pytest runs as a shell's background job (which
    inherits SIGINT ignored), so a test can stop it as Ctrl-C would.
    """
    proc = subprocess.Popen(
        [sys.executable, "-m", "usvplan.cli.main", "run", str(run_dir), "--upload", *args,
         *connect_args(connections)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL, text=True, env=os.environ | {"PYTHONUNBUFFERED": "1"},
        preexec_fn=_ctrl_c_default)  # fmt: skip
    deadline = time.monotonic() + 60
    assert proc.stdout is not None
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if "fleet started" in line or not line:
            break
    return proc
