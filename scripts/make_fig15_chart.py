"""Draw the bundled default chart: the paper's Fig. 15 Yangtze e-map, redrawn, with world file.

Paper 6.4 (Fig. 15, Table 6) plans on an e-map of a Yangtze watershed: green
land, blue and white water, the leader from the lower left to the upper right
(Table 6 map 4: (30.5, 6.5) to (157.5, 159.5) on a 161x161 grid), a route about
1.1 times the straight line with 19 turns. This script draws a chart after that
figure - not a survey of the river - as the first example a newcomer plans on:
the river enters at the lower left and leaves at the upper right through two
bends, islands lie on the straight line so the route must bend around them, and
two sand spits pinch the river to a narrows the paper's triangle passes single
file (the 20x20 narrow map of 6.2, Fig. 13, in a real river). It is geo-
referenced on the Yangtze's Tianxingzhou reach below Wuhan (EPSG:4326, 8 m
pixels; the reach has a long mid-river island, as here). Deterministic; run from
the repository root:

    python scripts/make_fig15_chart.py

Writes charts/yangtze_fig15.png, .pgw (world file) and .json (default leader
start and goal as lat/lon, default cell size).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from make_default_chart import (
    COAST,
    LAND,
    SHALLOW,
    WATER,
    catmull_rom,
    degree_steps,
    draw_graticule,
    draw_scale_bar,
    pixel_latlon,
    river_polygon,
    write_world_file,
)

CHARTS = Path(__file__).resolve().parents[1] / "charts"
NAME = "yangtze_fig15"
SIZE = 510  # px; 3 px a cell gives 170x170 cells
CELL_PX = 3
SS = 4  # supersampling for anti-aliased coasts
PIXEL_M = 8.0  # ground size of a pixel, metres
TOP_LAT, LEFT_LON = 30.7000, 114.3600  # north-west corner: the Tianxingzhou reach


def coverage(draw) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Anti-aliased coverage in [0, 1] of shapes drawn on a supersampled canvas."""
    big = np.zeros((SIZE * SS, SIZE * SS), np.uint8)
    draw(big)
    return cv2.resize(big.astype(np.float32) / 255.0, (SIZE, SIZE), interpolation=cv2.INTER_AREA)


def _px(points: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(points, np.float64) * SS).astype(np.int32)


# --- the shapes, in chart pixels (x right, y down) -------------------------------------------

CONTROL = np.array([[-30, 425], [60, 432], [150, 420], [222, 382], [258, 315], [255, 245],
                    [275, 180], [335, 140], [410, 122], [462, 82], [500, 32], [540, -10]],
                   np.float64)
#: islands: centre, semi-axes, angle (deg); on the river's centreline, so the route bends
ISLANDS = (((135, 424), (42, 12), 6.0), ((372, 128), (48, 13), -16.0),
           ((251, 280), (9, 22), 8.0))
#: the narrows: two sand spits from the banks leaving a gap of about 1.5 cells
SPIT_T = 0.52  # where along the centreline (0..1)
GAP_PX = 7.0
SPIT_PX = 16.0  # width of a spit


def _narrows(centre: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two sand spits (end points of thick strokes) across the river at SPIT_T."""
    k = int(SPIT_T * (len(centre) - 1))
    tangent = centre[k + 1] - centre[k - 1]
    tangent /= np.linalg.norm(tangent)
    normal = np.array([-tangent[1], tangent[0]])
    inner = GAP_PX / 2 + SPIT_PX / 2  # a stroke's round end reaches SPIT_PX / 2 further
    return tuple(np.array([centre[k] + side * normal * (half[k] + 20),  # type: ignore[return-value]
                           centre[k] + side * normal * inner]) for side in (1.0, -1.0))


def shapes() -> dict[str, object]:
    """Every shape of the chart, in pixels (deterministic)."""
    centre = catmull_rom(CONTROL)
    s = np.linspace(0, 1, len(centre))
    half = 40 + 10 * np.sin(5 * s + 0.6)
    return {"centre": centre, "half": half, "river": river_polygon(centre, half),
            "spits": _narrows(centre, half)}


def main() -> None:
    geo = shapes()
    centre, river = geo["centre"], geo["river"]
    spits = geo["spits"]
    assert isinstance(centre, np.ndarray) and isinstance(river, np.ndarray)
    assert isinstance(spits, tuple)
    lake_centre, lake_axes = (80, 120), (46, 28)

    def draw_water(img: np.ndarray) -> None:
        cv2.fillPoly(img, [_px(river)], 255, cv2.LINE_8)
        cv2.ellipse(img, (lake_centre[0] * SS, lake_centre[1] * SS),
                    (lake_axes[0] * SS, lake_axes[1] * SS), 10, 0, 360, 255, -1)
        creek = catmull_rom(np.array([[110, 140], [160, 205], [222, 262]], float))
        cv2.polylines(img, [_px(creek)], False, 255, 8 * SS)
        for (cx, cy), (ax, ay), angle in ISLANDS:
            cv2.ellipse(img, (cx * SS, cy * SS), (ax * SS, ay * SS), angle, 0, 360, 0, -1)
        for spit in spits:
            a, b = _px(spit)
            cv2.line(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 0,
                     int(SPIT_PX * SS), cv2.LINE_8)

    water = coverage(draw_water)

    # white water: shallows along the banks of the lower reach
    big = np.zeros((SIZE * SS, SIZE * SS), np.uint8)
    draw_water(big)
    deep = cv2.erode(big, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (24 * SS, 24 * SS)))
    deep = cv2.resize(deep.astype(np.float32) / 255.0, (SIZE, SIZE), interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[0:SIZE, 0:SIZE]
    region = np.clip((yy - 300) / 30.0, 0, 1)
    shallow = np.clip(water - deep, 0, 1) * region

    rgb = LAND[None, None, :] * (1 - water[..., None]) + WATER[None, None, :] * water[..., None]
    rgb = rgb * (1 - shallow[..., None]) + SHALLOW[None, None, :] * shallow[..., None]
    bgr = np.ascontiguousarray(np.clip(np.round(rgb), 0, 255).astype(np.uint8)[:, :, ::-1])
    edge = (water > 0.5).astype(np.uint8)
    contours, _ = cv2.findContours(edge, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(bgr, contours, -1, COAST[::-1], 1, cv2.LINE_AA)
    _overprint(bgr)

    CHARTS.mkdir(exist_ok=True)
    cv2.imwrite(str(CHARTS / f"{NAME}.png"), bgr, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    steps = degree_steps(TOP_LAT, LEFT_LON, SIZE, PIXEL_M)
    write_world_file(CHARTS / f"{NAME}.pgw", TOP_LAT, LEFT_LON, steps)

    def latlon(px: np.ndarray) -> dict[str, float]:
        return pixel_latlon(px, TOP_LAT, LEFT_LON, steps)

    start_px = centre[np.argmin(np.abs(centre[:, 0] - 30))]
    goal_px = centre[np.argmin(np.abs(centre[:, 0] - 470))]
    for p in (start_px, goal_px):
        assert water[int(p[1]), int(p[0])] > 0.99, p
    sidecar = {
        "name": NAME,
        "description": "the paper's Fig. 15 Yangtze e-map redrawn: two bends, three islands "
                       "and a narrows (synthetic; geo-referenced at Tianxingzhou, Wuhan)",
        "made_by": "scripts/make_fig15_chart.py",
        "pixel_m": PIXEL_M,
        "crs": "EPSG:4326",
        "default_cell_px": CELL_PX,
        "default_expansion_rate": 0.05,
        "start": latlon(start_px),
        "goal": latlon(goal_px),
    }
    (CHARTS / f"{NAME}.json").write_text(json.dumps(sidecar, indent=2) + "\n", encoding="utf-8")


def _overprint(bgr: np.ndarray) -> None:
    """Graticule every 0.01 degree, labels and a 1 km scale bar, as an atlas prints them."""
    steps = degree_steps(TOP_LAT, LEFT_LON, SIZE, PIXEL_M)
    draw_graticule(bgr, TOP_LAT, LEFT_LON, steps, lon_label_y=12, lat_label_x=SIZE - 58)
    font = cv2.FONT_HERSHEY_SIMPLEX
    river_ink, land_ink = (140, 70, 30), (20, 20, 20)
    cv2.putText(bgr, "Chang Jiang", (205, 300), font, 0.45, river_ink, 1, cv2.LINE_AA)
    cv2.putText(bgr, "Tianxingzhou", (335, 100), font, 0.38, land_ink, 1, cv2.LINE_AA)
    cv2.putText(bgr, "QINGSHAN", (330, 330), font, 0.6, land_ink, 2, cv2.LINE_AA)
    cv2.putText(bgr, "HANKOU", (40, 260), font, 0.6, land_ink, 2, cv2.LINE_AA)
    cv2.putText(bgr, "narrows", (292, 218), font, 0.35, river_ink, 1, cv2.LINE_AA)
    draw_scale_bar(bgr, 330, 480, PIXEL_M)


if __name__ == "__main__":
    main()
