"""Draw the bundled default chart: a Yangtze-style atlas e-map with a world file and sidecar.

Paper 6.4 plans on an e-map of a Yangtze reach (green land, blue and white
water, Fig. 15) at 483x483 px. This script draws a chart in that style - it is
not a survey of the real river: a bending river with two islands, a narrow
reach, a shallow (white) bank, a lake, place labels, a graticule, a scale bar
and anti-aliased coasts with a coast stroke - and geo-references it at Wuhan on
the Yangtze (EPSG:4326, 8 m pixels). Deterministic; run from the repository root:

    python scripts/make_default_chart.py

Writes charts/yangtze_wuhan.png, .pgw (world file) and .json (default leader
start and goal as lat/lon, in water, far apart).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
from pyproj import Geod

CHARTS = Path(__file__).resolve().parents[1] / "charts"
NAME = "yangtze_wuhan"
SIZE = 483  # px, as the paper's chart (483 / 3 = 161 cells)
SS = 4  # supersampling for anti-aliased coasts
PIXEL_M = 8.0  # ground size of a pixel, metres
TOP_LAT, LEFT_LON = 30.5950, 114.2650  # north-west corner of the chart

LAND = np.array([178, 214, 152], np.float64)  # atlas green
WATER = np.array([142, 190, 232], np.float64)  # atlas blue
SHALLOW = np.array([236, 244, 250], np.float64)  # white water (shallows)
COAST = (70, 110, 150)  # coast stroke (RGB)


def degree_steps(top_lat: float = TOP_LAT, left_lon: float = LEFT_LON, size: int = SIZE,
                 pixel_m: float = PIXEL_M) -> tuple[float, float]:
    """Degrees of latitude and longitude per pixel: ``pixel_m`` square on the WGS84
    ellipsoid at the chart centre."""
    geod = Geod(ellps="WGS84")
    lat_c = top_lat - size * pixel_m / 111_320.0 / 2
    d = 1e-3
    _, _, m_per_lat = geod.inv(left_lon, lat_c - d / 2, left_lon, lat_c + d / 2)
    _, _, m_per_lon = geod.inv(left_lon, lat_c, left_lon + d, lat_c)
    return pixel_m * d / m_per_lat, pixel_m * d / m_per_lon


def draw_graticule(bgr: np.ndarray, top_lat: float, left_lon: float, steps: tuple[float, float],
                   *, lon_label_y: int, lat_label_x: int) -> None:
    """Grey lines every 0.01 degree, labelled at row ``lon_label_y`` and column ``lat_label_x``."""
    size = bgr.shape[0]
    lat_step, lon_step = steps
    grey = (128, 128, 128)
    lon = math.ceil(left_lon * 100) / 100
    while (lon - left_lon) / lon_step < size:
        x = int(round((lon - left_lon) / lon_step))
        cv2.line(bgr, (x, 0), (x, size - 1), grey, 1, cv2.LINE_AA)
        cv2.putText(bgr, f"{lon:.2f}E", (x + 3, lon_label_y), cv2.FONT_HERSHEY_PLAIN, 0.8,
                    (60, 60, 60), 1, cv2.LINE_AA)
        lon += 0.01
    lat = math.floor(top_lat * 100) / 100
    while (top_lat - lat) / lat_step < size:
        y = int(round((top_lat - lat) / lat_step))
        cv2.line(bgr, (0, y), (size - 1, y), grey, 1, cv2.LINE_AA)
        cv2.putText(bgr, f"{lat:.2f}N", (lat_label_x, y - 4), cv2.FONT_HERSHEY_PLAIN, 0.8,
                    (60, 60, 60), 1, cv2.LINE_AA)
        lat -= 0.01


def draw_scale_bar(bgr: np.ndarray, x0: int, y0: int, pixel_m: float) -> None:
    """A 1 km scale bar with ticks at 0, 500 and 1000 m, its left end at (x0, y0)."""
    bar_px = int(round(1000 / pixel_m))
    cv2.line(bgr, (x0, y0), (x0 + bar_px, y0), (0, 0, 0), 2, cv2.LINE_AA)
    for k in range(3):
        x = x0 + k * bar_px // 2
        cv2.line(bgr, (x, y0 - 5), (x, y0), (0, 0, 0), 2, cv2.LINE_AA)
    cv2.putText(bgr, "0       500     1000 m", (x0 - 3, y0 - 9), cv2.FONT_HERSHEY_PLAIN, 0.8,
                (0, 0, 0), 1, cv2.LINE_AA)


def write_world_file(path: Path, top_lat: float, left_lon: float,
                     steps: tuple[float, float]) -> None:
    """World file (A D B E C F; C/F the centre of the top-left pixel) of a north-up chart."""
    lat_step, lon_step = steps
    world = [lon_step, 0.0, 0.0, -lat_step, left_lon + lon_step / 2, top_lat - lat_step / 2]
    path.write_text("".join(f"{v:.12f}\n" for v in world), encoding="ascii")


def pixel_latlon(px: np.ndarray, top_lat: float, left_lon: float,
                 steps: tuple[float, float]) -> dict[str, float]:
    """The lat/lon (7 decimals) of a pixel position's centre, as a sidecar stores it."""
    lat_step, lon_step = steps
    return {"lat": round(top_lat - (px[1] + 0.5) * lat_step, 7),
            "lon": round(left_lon + (px[0] + 0.5) * lon_step, 7)}


def catmull_rom(points: np.ndarray, per_segment: int = 60) -> np.ndarray:
    """A smooth curve through ``points`` (n, 2)."""
    p = np.vstack([points[0], points, points[-1]])
    out = []
    for i in range(1, len(p) - 2):
        p0, p1, p2, p3 = p[i - 1], p[i], p[i + 1], p[i + 2]
        for t in np.linspace(0, 1, per_segment, endpoint=False):
            t2, t3 = t * t, t * t * t
            out.append(
                0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2
                       + (-p0 + 3 * p1 - 3 * p2 + p3) * t3)
            )
    out.append(p[-2])
    return np.array(out)


def river_polygon(centre: np.ndarray, half_width: np.ndarray) -> np.ndarray:
    """The polygon of a river of varying half width around a centreline."""
    tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    left = centre + normal * half_width[:, None]
    right = centre - normal * half_width[:, None]
    return np.vstack([left, right[::-1]])


def coverage(draw) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Anti-aliased coverage in [0, 1] of shapes drawn on a supersampled canvas."""
    big = np.zeros((SIZE * SS, SIZE * SS), np.uint8)
    draw(big)
    return cv2.resize(big.astype(np.float32) / 255.0, (SIZE, SIZE), interpolation=cv2.INTER_AREA)


def main() -> None:
    # --- shapes, in chart pixels ---
    control = np.array([
        [-30, 70], [60, 60], [150, 110], [205, 190], [235, 260], [300, 300],
        [370, 320], [420, 380], [450, 440], [520, 470],
    ], np.float64)
    centre = catmull_rom(control)
    s = np.linspace(0, 1, len(centre))
    half = 58 + 14 * np.sin(6 * s)  # wide river, gently varying
    narrow = np.exp(-((s - 0.50) / 0.045) ** 2)  # the narrow reach near the middle
    half = half * (1 - 0.72 * narrow)
    river = river_polygon(centre, half)
    lake_centre, lake_axes = (400, 95), (48, 30)
    islands = [((118, 88), (34, 11), 18.0), ((395, 352), (22, 9), 40.0)]

    def draw_water(img: np.ndarray) -> None:
        cv2.fillPoly(img, [np.round(river * SS).astype(np.int32)], 255, cv2.LINE_8)
        cv2.ellipse(img, (lake_centre[0] * SS, lake_centre[1] * SS),
                    (lake_axes[0] * SS, lake_axes[1] * SS), -15, 0, 360, 255, -1)
        # a creek from the lake to the river
        creek = catmull_rom(np.array([[372, 118], [330, 170], [300, 230], [285, 285]], float))
        cv2.polylines(img, [np.round(creek * SS).astype(np.int32)], False, 255, 9 * SS)
        for (cx, cy), (ax, ay), angle in islands:
            cv2.ellipse(img, (cx * SS, cy * SS), (ax * SS, ay * SS), angle, 0, 360, 0, -1)

    water = coverage(draw_water)

    # white water: the shallows within 14 px of the banks along the first bend
    big = np.zeros((SIZE * SS, SIZE * SS), np.uint8)
    draw_water(big)
    deep = cv2.erode(big, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (28 * SS, 28 * SS)))
    deep = cv2.resize(deep.astype(np.float32) / 255.0, (SIZE, SIZE), interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[0:SIZE, 0:SIZE]
    region = np.clip((260 - xx) / 30.0, 0, 1) * np.clip((230 - yy) / 30.0, 0, 1)
    shallow = np.clip(water - deep, 0, 1) * region

    # --- colours ---
    rgb = LAND[None, None, :] * (1 - water[..., None]) + WATER[None, None, :] * water[..., None]
    rgb = rgb * (1 - shallow[..., None]) + SHALLOW[None, None, :] * shallow[..., None]
    img = np.clip(np.round(rgb), 0, 255).astype(np.uint8)
    bgr = np.ascontiguousarray(img[:, :, ::-1])

    # coast stroke along the water's edge
    edge = (water > 0.5).astype(np.uint8)
    contours, _ = cv2.findContours(edge, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(bgr, contours, -1, COAST[::-1], 1, cv2.LINE_AA)

    # graticule every 0.01 degree, with labels
    steps = degree_steps()
    draw_graticule(bgr, TOP_LAT, LEFT_LON, steps, lon_label_y=SIZE - 6, lat_label_x=3)

    # labels: water names in dark blue on the water, places in black on land
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(bgr, "Chang Jiang", (190, 268), font, 0.5, (140, 70, 30), 1, cv2.LINE_AA)
    cv2.putText(bgr, "(Yangtze)", (330, 318), font, 0.4, (140, 70, 30), 1, cv2.LINE_AA)
    cv2.putText(bgr, "HANKOU", (40, 200), font, 0.6, (20, 20, 20), 2, cv2.LINE_AA)
    cv2.putText(bgr, "WUCHANG", (300, 420), font, 0.6, (20, 20, 20), 2, cv2.LINE_AA)
    cv2.putText(bgr, "Sha Hu", (375, 100), font, 0.35, (140, 70, 30), 1, cv2.LINE_AA)

    # scale bar: 1 km with ticks, bottom left, on land
    draw_scale_bar(bgr, 20, 440, PIXEL_M)

    CHARTS.mkdir(exist_ok=True)
    cv2.imwrite(str(CHARTS / f"{NAME}.png"), bgr, [cv2.IMWRITE_PNG_COMPRESSION, 9])

    write_world_file(CHARTS / f"{NAME}.pgw", TOP_LAT, LEFT_LON, steps)

    # default leader start/goal: on the centreline near either end, in open water
    def latlon(px: np.ndarray) -> dict[str, float]:
        return pixel_latlon(px, TOP_LAT, LEFT_LON, steps)

    start_px = centre[np.argmin(np.abs(centre[:, 0] - 30))]
    goal_px = centre[np.argmin(np.abs(centre[:, 0] - 440))]
    for p in (start_px, goal_px):
        assert water[int(p[1]), int(p[0])] > 0.99, p
    sidecar = {
        "name": NAME,
        "description": "Yangtze-style atlas e-map at Wuhan (synthetic; paper 6.4 style)",
        "made_by": "scripts/make_default_chart.py",
        "pixel_m": PIXEL_M,
        "crs": "EPSG:4326",
        "default_cell_px": 3,
        "default_expansion_rate": 0.05,
        "start": latlon(start_px),
        "goal": latlon(goal_px),
    }
    (CHARTS / f"{NAME}.json").write_text(json.dumps(sidecar, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
