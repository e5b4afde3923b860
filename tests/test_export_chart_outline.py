"""Exact obstacle outlines: area, regions and holes agree with the mask."""

from __future__ import annotations

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from usvplan.export.log.chart_outline import obstacle_outlines


def _area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_single_cell_and_corner_touch() -> None:
    mask = np.array([[1, 0], [0, 1]], dtype=bool)
    polygons = obstacle_outlines(mask)
    assert [p.exterior.tolist() for p in polygons] == [
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]],
    ]
    assert all(p.holes == () for p in polygons)


def test_ring_with_a_hole_and_an_island_in_it() -> None:
    mask = np.zeros((7, 7), dtype=bool)
    mask[0:7, 0:7] = True
    mask[1:6, 1:6] = False  # lake
    mask[3, 3] = True  # island in the lake
    polygons = obstacle_outlines(mask)
    assert len(polygons) == 2
    outer = max(polygons, key=lambda p: _area(p.exterior))
    assert _area(outer.exterior) == 49 and [_area(h) for h in outer.holes] == [-25]
    island = min(polygons, key=lambda p: _area(p.exterior))
    assert _area(island.exterior) == 1 and island.holes == ()


def test_empty_mask() -> None:
    assert obstacle_outlines(np.zeros((3, 4), dtype=bool)) == []


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_outlines_cover_exactly_the_obstacle_cells(mask: np.ndarray) -> None:
    polygons = obstacle_outlines(mask)
    regions = cv2.connectedComponents(mask.astype(np.uint8), connectivity=4)[0] - 1
    assert len(polygons) == regions
    total = sum(_area(p.exterior) + sum(_area(h) for h in p.holes) for p in polygons)
    assert total == mask.sum()
    for p in polygons:
        assert _area(p.exterior) > 0 and all(_area(h) < 0 for h in p.holes)
        # Axis-aligned edges only, and every vertex a real corner.
        for ring in (p.exterior, *p.holes):
            d = np.roll(ring, -1, axis=0) - ring
            assert np.all((d[:, 0] == 0) != (d[:, 1] == 0))
