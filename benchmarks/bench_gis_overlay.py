"""Benchmark: exact per-cell land shares of a river polygon (chart/overlay.py) against the
straightforward exact method, one shapely intersection per cell, measured in the same run.

A meandering river 8 km long with 40 islands (about 14000 vertices) on 5 m cells (1600 x 800
= 1.28 million cells). The baseline is timed on a band of rows (it is too slow for the
whole grid) and scaled by cells; both methods' shares are compared on that band. Run from the
repository root:

    python benchmarks/bench_gis_overlay.py [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import shapely

from usvplan.chart.gis.cellframe import CellFrame
from usvplan.chart.gis.overlay import area_share


def river(length_m: float = 8000.0, width_m: float = 300.0) -> shapely.Geometry:
    """A meandering river band with islands (holes), in metres."""
    x = np.linspace(0.0, length_m, 4000)
    y = 2000.0 + 600.0 * np.sin(x / 900.0) + 80.0 * np.sin(x / 170.0)
    centre = shapely.LineString(np.column_stack([x, y]))
    band = centre.buffer(width_m / 2, quad_segs=8)
    islands = [shapely.Point(xi, 2000.0 + 600.0 * np.sin(xi / 900.0) + 80.0 * np.sin(xi / 170.0))
               .buffer(25.0 + (i % 5) * 5.0, quad_segs=16) for i, xi in
               enumerate(np.linspace(300.0, length_m - 300.0, 40))]
    return band.difference(shapely.union_all(islands))


def naive(geometry: shapely.Geometry, frame: CellFrame, rows: range) -> np.ndarray:
    """One exact intersection per cell (prepared geometry), for the rows given."""
    shapely.prepare(geometry)
    s = frame.cell_units
    out = np.zeros((len(rows), frame.cols))
    for i, r in enumerate(rows):
        y1 = frame.north - r * s
        boxes = shapely.box(frame.west + np.arange(frame.cols) * s, y1 - s,
                            frame.west + (np.arange(frame.cols) + 1) * s, y1)
        out[i] = shapely.area(shapely.intersection(boxes, geometry)) / (s * s)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    geometry = river()
    frame = CellFrame("EPSG:32633", 0.0, 4000.0, 5.0, 5.0, 800, 1600)
    times = []
    for _ in range(args.runs):
        t0 = time.perf_counter()
        share = area_share(geometry, frame)
        times.append(time.perf_counter() - t0)
    band = range(388, 392)
    t0 = time.perf_counter()
    slow = naive(geometry, frame, band)
    naive_band_s = time.perf_counter() - t0
    naive_s = naive_band_s * frame.rows / len(band)
    error = float(np.abs(share[band.start:band.stop] - slow).max())
    inside = shapely.intersection(geometry, shapely.box(*frame.bounds)).area
    area_error = abs(share.sum() * 25.0 - inside) / inside
    median = statistics.median(times)
    vertices = shapely.get_num_coordinates(geometry)
    print(f"grid {frame.rows}x{frame.cols} cells of 5 m, river {vertices} vertices")
    print(f"overlay (chart/overlay.py)  median {median:.3f} s over {args.runs} runs")
    print(f"per-cell intersections      {naive_s:.1f} s (scaled from {len(band)} rows: "
          f"{naive_band_s:.2f} s)")
    print(f"speed-up                    {naive_s / median:.1f}x")
    print(f"max share difference        {error:.2e}; total area error {area_error:.2e}")


if __name__ == "__main__":
    main()
