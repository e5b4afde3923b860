"""Synthetic charts whose water mask is known, in the palettes real charts use.

Each chart is drawn from a supersampled water coverage (so coasts are
anti-aliased), then overprinted as real charts are: coast strokes, depth
contours, graticule lines, labels on water and land, soundings and a scale bar.
The truth is the coverage >= 0.5; overprint does not change it.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

SS = 4


def _smooth_curve(points, per=40):
    p = np.vstack([points[0], points, points[-1]]).astype(float)
    out = []
    for i in range(1, len(p) - 2):
        p0, p1, p2, p3 = p[i - 1], p[i], p[i + 1], p[i + 2]
        for t in np.linspace(0, 1, per, endpoint=False):
            out.append(0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t
                              + (-p0 + 3 * p1 - 3 * p2 + p3) * t ** 3))
    out.append(p[-2])
    return np.array(out)


def water_coverage(size: int = 400) -> np.ndarray:
    return _water(size)[0]


def coastline(size: int = 400) -> list[np.ndarray]:
    """The coastline as sub-pixel polylines in pixel coordinates, 16x fixed point (shift 4)."""
    big = _water(size)[1]
    contours, _ = cv2.findContours(big, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    # supersampled pixel k spans [k/SS, (k+1)/SS); cv2 draws pixel centres at integers
    return [np.round(((c.astype(float) + 0.5) / SS - 0.5) * 16).astype(np.int32) for c in contours]


def _water(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Water coverage in [0, 1]: a bending river with an island, a narrow reach and a lake."""
    big = np.zeros((size * SS, size * SS), np.uint8)
    f = size / 400.0
    centre = _smooth_curve(np.array([[-20, 60], [120, 90], [190, 200], [260, 260], [330, 300],
                                     [420, 380]]) * f)
    s = np.linspace(0, 1, len(centre))
    half = (45 + 10 * np.sin(5 * s)) * (1 - 0.7 * np.exp(-((s - 0.55) / 0.05) ** 2)) * f
    tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], 1)
    poly = np.vstack([centre + normal * half[:, None], (centre - normal * half[:, None])[::-1]])
    cv2.fillPoly(big, [np.round(poly * SS).astype(np.int32)], 255)
    cv2.ellipse(big, (int(330 * f * SS), int(90 * f * SS)), (int(40 * f * SS), int(25 * f * SS)),
                20, 0, 360, 255, -1)
    cv2.ellipse(big, (int(115 * f * SS), int(85 * f * SS)), (int(28 * f * SS), int(9 * f * SS)),
                15, 0, 360, 0, -1)
    cov = cv2.resize(big.astype(np.float32) / 255, (size, size), interpolation=cv2.INTER_AREA)
    return cov, big


def _blend(rgb, colour, alpha):
    a = alpha[..., None]
    return rgb * (1 - a) + np.asarray(colour, float)[None, None, :] * a


def _overprint(bgr, truth, ink, water_ink, grid_colour, step=80):
    """Coast stroke, graticule, labels on land and water, a scale bar (all anti-aliased)."""
    size = truth.shape[0]
    cv2.polylines(bgr, coastline(size), True, ink[::-1], 1, cv2.LINE_AA, shift=4)
    for v in range(step // 2, size, step):
        cv2.line(bgr, (v, 0), (v, size - 1), grid_colour[::-1], 1, cv2.LINE_AA)
        cv2.line(bgr, (0, v), (size - 1, v), grid_colour[::-1], 1, cv2.LINE_AA)
    font = cv2.FONT_HERSHEY_SIMPLEX
    f = size / 400
    cv2.putText(bgr, "Great River", (int(150 * f), int(215 * f)), font, 0.45, water_ink[::-1], 1,
                cv2.LINE_AA)
    cv2.putText(bgr, "PORT TOWN", (int(20 * f), int(250 * f)), font, 0.55, ink[::-1], 2,
                cv2.LINE_AA)
    cv2.putText(bgr, "Old Quay", (int(260 * f), int(370 * f)), font, 0.45, ink[::-1], 1,
                cv2.LINE_AA)
    y0 = int(385 * f)
    cv2.line(bgr, (15, y0), (115, y0), ink[::-1], 2, cv2.LINE_AA)
    for x in (15, 65, 115):
        cv2.line(bgr, (x, y0 - 5), (x, y0), ink[::-1], 2, cv2.LINE_AA)
    cv2.putText(bgr, "0   500 m", (12, y0 - 8), cv2.FONT_HERSHEY_PLAIN, 0.8, ink[::-1], 1,
                cv2.LINE_AA)


def atlas_chart(size: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Atlas style (paper Fig. 15): blue water with white shallows, green land. RGB, truth."""
    cov = water_coverage(size)
    truth = cov >= 0.5
    deep = cv2.erode((cov * 255).astype(np.uint8), np.ones((15, 15), np.uint8)) / 255.0
    shallow = np.clip(cov - deep, 0, 1)
    shallow[:, size // 2 :] = 0
    rgb = _blend(np.full((size, size, 3), (178, 214, 152), float), (142, 190, 232), cov)
    rgb = _blend(rgb, (240, 246, 250), shallow)
    bgr = np.ascontiguousarray(np.round(rgb).astype(np.uint8)[:, :, ::-1])
    _overprint(bgr, truth, (20, 20, 20), (30, 70, 140), (128, 128, 128))
    return bgr[:, :, ::-1].copy(), truth


def enc_chart(size: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """ENC style: white deep water, pale-blue shallows, buff land, depth contours, soundings."""
    cov = water_coverage(size)
    truth = cov >= 0.5
    deep = cv2.erode((cov * 255).astype(np.uint8), np.ones((21, 21), np.uint8)) / 255.0
    shallow = np.clip(cov - deep, 0, 1)
    rgb = _blend(np.full((size, size, 3), (246, 226, 172), float), (255, 255, 255), cov)
    rgb = _blend(rgb, (196, 226, 246), shallow)
    bgr = np.ascontiguousarray(np.round(rgb).astype(np.uint8)[:, :, ::-1])
    # depth contour: grey-blue line inside the water
    inner, _ = cv2.findContours((deep > 0.5).astype(np.uint8), cv2.RETR_LIST,
                                cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(bgr, inner, -1, (150, 130, 110), 1, cv2.LINE_AA)
    _overprint(bgr, truth, (0, 0, 0), (180, 0, 160), (90, 90, 90), step=100)
    for k, (x, y) in enumerate([(200, 230), (300, 280), (80, 75), (360, 350)]):
        x, y = int(x * size / 400), int(y * size / 400)
        cv2.putText(bgr, f"{k + 3}{k}", (x, y), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 0, 0), 1,
                    cv2.LINE_AA)
    return bgr[:, :, ::-1].copy(), truth


def grey_chart(size: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Greyscale print: light water, mid-grey land, black overprint. (H, W) uint8, truth."""
    cov = water_coverage(size)
    truth = cov >= 0.5
    grey = 150 * (1 - cov) + 236 * cov
    bgr = np.repeat(np.round(grey).astype(np.uint8)[:, :, None], 3, axis=2)
    _overprint(bgr, truth, (0, 0, 0), (40, 40, 40), (60, 60, 60))
    return np.ascontiguousarray(bgr[:, :, 0]), truth


def iou(pred: np.ndarray, truth: np.ndarray) -> float:
    return float((pred & truth).sum() / (pred | truth).sum())


def channel_with_island_grid(base: Path) -> Path:
    """Issue 19's channel: 420 x 140 m, 76 m of water, a 12 m island; ingested at 4 m cells.

    Geo-referenced (bounds near 30.5 N 114.3 E) so runs on it write missions.
    """
    from usvplan.cli.main import main

    img = np.zeros((140, 420, 3), np.uint8)
    img[:] = (60, 160, 60)  # land, BGR
    img[32:108, :] = (230, 160, 90)  # 76 m of water
    img[64:76, 200:212] = (60, 160, 60)  # the island
    cv2.imwrite(str(base / "channel.png"), img)
    grid = base / "channel.grid.npz"
    assert main(["ingest", str(base / "channel.png"), "--cell-px", "4", "--bounds",
                 "30.5,114.3,30.501258,114.304379", "-o", str(grid), "-q"]) == 0
    return grid
