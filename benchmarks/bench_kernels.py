"""Wall times of the kernels whose tests count their work instead of timing them.

The tests (tests/test_plan_prune.py, tests/test_plan_safety.py) assert exact work
counts: sight tests of the pruning, land squares examined by the clearance. This
script times the same cases, each against a baseline measured in the same run:

- ``tpoa_prune`` and ``shortest_prune`` on a 3000-step walk on a 483x483 grid with
  a wall (the size of the bundled chart at 1 px cells), against the unbounded
  shortest scan (``max_misses=None``: every later point tried);
- ``min_clearance_m`` of a 200-vertex track on a 483x483 chart with 2 % specks of
  land, against the brute force over every land square.

Usage::

    python benchmarks/bench_kernels.py [--runs 5]

Prints medians of ``--runs`` runs (after one warm-up run that loads or compiles the
kernels) and the ratio to the baseline.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from usvplan.frames import xy_m_to_grid_f
from usvplan.plan.moves import DIRECTIONS_RC, move_allowed
from usvplan.plan.safety.checks import _segment_square_distance, min_clearance_m
from usvplan.plan.track.prune import shortest_prune, tpoa_prune
from usvplan.types import Grid


def long_walk(steps: int = 3000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The tests' long path: a legal 8-connected random walk beside a wall, 483x483."""
    occ = np.zeros((483, 483), bool)
    occ[100:380, 240] = True
    rng = np.random.default_rng(seed)
    coord = np.zeros_like(occ)
    free = np.argwhere(~occ)
    r, c = free[rng.integers(len(free))]
    cells = [(r, c)]
    for _ in range(steps):
        options = [k for k in range(8) if move_allowed(occ, coord, r, c, k, False)]
        k = options[rng.integers(len(options))]
        r, c = r + DIRECTIONS_RC[k, 0], c + DIRECTIONS_RC[k, 1]
        cells.append((r, c))
    return occ, np.array(cells, dtype=np.int64)


def speckled_chart(seed: int = 1) -> tuple[Grid, np.ndarray]:
    """The tests' clearance case: 2 % land specks, land strips, a sine track."""
    rng = np.random.default_rng(seed)
    land = (rng.random((483, 483)) < 0.02).astype(np.float32)
    land[:, :40] = 1.0
    land[:, 440:] = 1.0
    occ = land >= 0.5
    grid = Grid(occ, land, np.zeros_like(occ), 1.0, None, 0.5, 0.0, None, "bench", "")
    track = np.column_stack(
        [np.linspace(60, 420, 200), 241 + 150 * np.sin(np.linspace(0, 9, 200))]
    )
    return grid, track


def brute_clearance_m(grid: Grid, track_xy_m: np.ndarray) -> float:
    """Least segment-to-square distance (metres) over every land square."""
    rr, cc = np.nonzero(grid.land_fraction >= grid.expansion_rate)
    corners = np.stack([cc, rr], axis=1).astype(np.float64)  # (col, row) of each square
    pts = xy_m_to_grid_f(track_xy_m, grid.rows, grid.cell_size_m)
    least = min(
        float(_segment_square_distance(a, b, corners).min())
        for a, b in zip(pts[:-1], pts[1:], strict=True)
    )
    return least * grid.cell_size_m


def median_s(func: Callable[[], object], runs: int) -> float:
    """Median wall time of ``func`` over ``runs`` calls after one warm-up call."""
    func()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    """Time every case and print medians and ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per case (default 5)")
    runs = parser.parse_args().runs
    occ, path = long_walk()
    grid, track = speckled_chart()
    unbounded = median_s(lambda: shortest_prune(occ, path, max_misses=None), runs)
    brute = median_s(lambda: brute_clearance_m(grid, track), runs)
    rows = [
        ("tpoa_prune, 3000-step walk", median_s(lambda: tpoa_prune(occ, path), runs),
         "shortest, unbounded scan", unbounded),
        ("shortest_prune, 3000-step walk", median_s(lambda: shortest_prune(occ, path), runs),
         "shortest, unbounded scan", unbounded),
        ("min_clearance_m, 483x483, 200 vertices",
         median_s(lambda: min_clearance_m(grid, track), runs), "every land square", brute),
    ]  # fmt: skip
    print(f"{'case':42} {'median s':>9}  {'baseline':26} {'median s':>9} {'ratio':>7}")
    for name, t, base_name, base in rows:
        print(f"{name:42} {t:9.4f}  {base_name:26} {base:9.4f} {t / base:7.3f}")


if __name__ == "__main__":
    main()
