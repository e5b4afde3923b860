"""Draw the benchmarks' "real chart": a long meandering river on an 1800x1460 px atlas e-map.

Issue 12 measures the whole ``usvplan plan`` on a chart the size of a real
screenshot of a navigation chart: 1800x1460 px, ingested at ``--cell-px 10``
(a 146x180 grid of 200 m cells), with a long route (a 20-30 h voyage). This
module draws one in the style of the bundled chart (atlas green land, blue
water, white shallows, islands, coast strokes, a graticule, labels and a scale
bar), geo-references it (EPSG:4326 world file) and writes a sidecar with the
default start and goal near either end of the river. Deterministic; run from
the repository root::

    python benchmarks/real_chart.py OUT_DIR

Writes ``OUT_DIR/meander_1800.png``, ``.pgw`` and ``.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

NAME = "meander_1800"
WIDTH_PX, HEIGHT_PX = 1800, 1460
SS = 2  # supersampling for anti-aliased coasts
PIXEL_M = 20.0  # ground size of a pixel, metres
TOP_LAT, LEFT_LON = 47.90, 16.40  # north-west corner (a Danube-like latitude)

LAND = np.array([178, 214, 152], np.float64)  # atlas green (RGB)
WATER = np.array([142, 190, 232], np.float64)  # atlas blue
SHALLOW = np.array([236, 244, 250], np.float64)  # white water
COAST = (70, 110, 150)


def _catmull_rom(points: NDArray[np.float64], per_segment: int = 80) -> NDArray[np.float64]:
    """A smooth curve through ``points`` (n, 2), pixels."""
    p = np.vstack([points[0], points, points[-1]])
    t = np.linspace(0.0, 1.0, per_segment, endpoint=False)[:, None]
    parts = []
    for i in range(1, len(p) - 2):
        p0, p1, p2, p3 = p[i - 1], p[i], p[i + 1], p[i + 2]
        parts.append(
            0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
                   + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3)
        )  # fmt: skip
    parts.append(p[-2][None, :])
    return np.vstack(parts)


def _river_polygon(centre: NDArray[np.float64], half: NDArray[np.float64]) -> NDArray[np.float64]:
    tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    return np.vstack([centre + normal * half[:, None], (centre - normal * half[:, None])[::-1]])


def _centreline() -> NDArray[np.float64]:
    """The river's centreline: three long loops across the chart, pixels (x, y)."""
    control = np.array([
        [-40, 120], [300, 110], [1350, 150], [1650, 300], [1620, 520], [1200, 600],
        [400, 620], [180, 820], [300, 1020], [900, 1060], [1500, 1120], [1700, 1300],
        [1860, 1380],
    ], np.float64)  # fmt: skip
    return _catmull_rom(control)


def draw_chart() -> tuple[NDArray[np.uint8], NDArray[np.float64], NDArray[np.float64]]:
    """The chart (BGR), its water coverage in [0, 1] and the river's centreline (pixels)."""
    centre = _centreline()
    s = np.linspace(0.0, 1.0, len(centre))
    half = 34 + 10 * np.sin(17 * s)
    half *= 1 - 0.45 * np.exp(-(((s - 0.42) / 0.02) ** 2))  # a narrow reach
    river = _river_polygon(centre, half)
    islands = [((820, 130), (60, 14), 2.0), ((700, 620), (70, 12), -3.0),
               ((1180, 1085), (55, 11), 6.0)]  # fmt: skip
    big = np.zeros((HEIGHT_PX * SS, WIDTH_PX * SS), np.uint8)
    cv2.fillPoly(big, [np.round(river * SS).astype(np.int32)], 255, cv2.LINE_8)
    cv2.ellipse(big, (1000 * SS, 330 * SS), (140 * SS, 80 * SS), 10, 0, 360, 255, -1)  # a lake
    creek = _catmull_rom(np.array([[1000, 400], [1010, 480], [1030, 560]], np.float64))
    cv2.polylines(big, [np.round(creek * SS).astype(np.int32)], False, 255, 14 * SS)
    for (cx, cy), (ax, ay), angle in islands:
        cv2.ellipse(big, (cx * SS, cy * SS), (ax * SS, ay * SS), angle, 0, 360, 0, -1)
    water = cv2.resize(big.astype(np.float32) / 255.0, (WIDTH_PX, HEIGHT_PX),
                       interpolation=cv2.INTER_AREA).astype(np.float64)  # fmt: skip
    deep = cv2.erode(big, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (24 * SS, 24 * SS)))
    deep_f = cv2.resize(deep.astype(np.float32) / 255.0, (WIDTH_PX, HEIGHT_PX),
                        interpolation=cv2.INTER_AREA).astype(np.float64)  # fmt: skip
    yy, _ = np.mgrid[0:HEIGHT_PX, 0:WIDTH_PX]
    shallow = np.clip(water - deep_f, 0, 1) * (yy < 700)
    rgb = LAND * (1 - water[..., None]) + WATER * water[..., None]
    rgb = rgb * (1 - shallow[..., None]) + SHALLOW * shallow[..., None]
    bgr = np.ascontiguousarray(np.clip(np.round(rgb), 0, 255).astype(np.uint8)[:, :, ::-1])
    contours, _ = cv2.findContours((water > 0.5).astype(np.uint8), cv2.RETR_LIST,
                                   cv2.CHAIN_APPROX_NONE)  # fmt: skip
    cv2.drawContours(bgr, contours, -1, COAST[::-1], 1, cv2.LINE_AA)
    _overprint(bgr)
    return bgr, water, centre


def _degree_steps() -> tuple[float, float]:
    """Degrees of latitude and longitude per pixel (spherical Earth, chart centre)."""
    lat_c = math.radians(TOP_LAT - HEIGHT_PX * PIXEL_M / 111_320.0 / 2)
    return PIXEL_M / 111_320.0, PIXEL_M / (111_320.0 * math.cos(lat_c))


def _overprint(bgr: NDArray[np.uint8]) -> None:
    """Graticule, place and water labels, a scale bar: what a chart screenshot carries."""
    grey = (128, 128, 128)
    for x in range(150, WIDTH_PX, 300):
        cv2.line(bgr, (x, 0), (x, HEIGHT_PX - 1), grey, 1, cv2.LINE_AA)
    for y in range(130, HEIGHT_PX, 300):
        cv2.line(bgr, (0, y), (WIDTH_PX - 1, y), grey, 1, cv2.LINE_AA)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for text, (x, y), colour, scale, thick in (
        ("Grosse Donau", (700, 128), (140, 70, 30), 0.7, 1),
        ("Altwasser", (930, 335), (140, 70, 30), 0.6, 1),
        ("NORDHAFEN", (500, 330), (20, 20, 20), 0.9, 2),
        ("SUDSTADT", (800, 880), (20, 20, 20), 0.9, 2),
        ("Kanal", (1000, 1075), (140, 70, 30), 0.6, 1),
    ):
        cv2.putText(bgr, text, (x, y), font, scale, colour, thick, cv2.LINE_AA)
    bar_px = int(round(5000 / PIXEL_M))
    x0, y0 = 40, 1400
    cv2.line(bgr, (x0, y0), (x0 + bar_px, y0), (0, 0, 0), 2, cv2.LINE_AA)
    for k in range(3):
        cv2.line(bgr, (x0 + k * bar_px // 2, y0 - 6), (x0 + k * bar_px // 2, y0), (0, 0, 0), 2,
                 cv2.LINE_AA)  # fmt: skip
    cv2.putText(bgr, "0        2.5        5 km", (x0 - 3, y0 - 10), cv2.FONT_HERSHEY_PLAIN, 1.0,
                (0, 0, 0), 1, cv2.LINE_AA)  # fmt: skip


def write_chart(out_dir: Path) -> Path:
    """Draw the chart into ``out_dir`` (PNG, world file, sidecar) and return the PNG's path."""
    bgr, water, centre = draw_chart()
    out_dir.mkdir(parents=True, exist_ok=True)
    png = out_dir / f"{NAME}.png"
    cv2.imwrite(str(png), bgr, [cv2.IMWRITE_PNG_COMPRESSION, 6])
    lat_step, lon_step = _degree_steps()
    world = [lon_step, 0.0, 0.0, -lat_step, LEFT_LON + lon_step / 2, TOP_LAT - lat_step / 2]
    png.with_suffix(".pgw").write_text("".join(f"{v:.12f}\n" for v in world), encoding="ascii")

    def latlon(px: NDArray[np.float64]) -> dict[str, float]:
        return {"lat": round(TOP_LAT - (px[1] + 0.5) * lat_step, 7),
                "lon": round(LEFT_LON + (px[0] + 0.5) * lon_step, 7)}  # fmt: skip

    start_px = centre[np.argmin(np.abs(centre[:, 0] - 60) + 1e3 * (centre[:, 1] > 400))]
    goal_px = centre[np.argmin(np.abs(centre[:, 0] - 1700) + 1e3 * (centre[:, 1] < 1200))]
    for p in (start_px, goal_px):
        if water[int(p[1]), int(p[0])] < 0.99:
            raise RuntimeError(f"default endpoint {p} is not in open water")
    sidecar = {
        "name": NAME,
        "description": "long meandering river, 1800x1460 px atlas e-map (synthetic benchmark)",
        "made_by": "benchmarks/real_chart.py",
        "pixel_m": PIXEL_M,
        "crs": "EPSG:4326",
        "start": latlon(start_px),
        "goal": latlon(goal_px),
    }
    png.with_suffix(".json").write_text(json.dumps(sidecar, indent=2) + "\n", encoding="utf-8")
    return png


def main() -> None:
    """Command line: ``python benchmarks/real_chart.py OUT_DIR``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=Path)
    print(write_chart(parser.parse_args().out_dir))


if __name__ == "__main__":
    main()
