import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.plan.track.clearance import MAX_CLEARANCE_CELLS, prune_with_clearance
from usvplan.plan.track.prune import tpoa_prune


def seg_square_dist(p0, p1, r, c):
    """Distance from segment p0-p1 (col, row) to the square of cell (r, c), by sampling."""
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    pts = p0 + t * (p1 - p0)
    dx = np.maximum.reduce([c - pts[:, 0], np.zeros(len(pts)), pts[:, 0] - (c + 1)])
    dy = np.maximum.reduce([r - pts[:, 1], np.zeros(len(pts)), pts[:, 1] - (r + 1)])
    return float(np.hypot(dx, dy).min())


def staircase(n):
    cells = [(n - 1, 0)]
    while cells[-1] != (0, n - 1):
        r, c = cells[-1]
        cells.append((r - 1, c) if len(cells) % 2 else (r, c + 1))
    return np.array(cells)


@pytest.mark.parametrize("seed", range(5))
def test_zero_clearance_is_the_paper_tpoa(seed):
    occ = np.random.default_rng(seed).random((10, 10)) < 0.2
    path = staircase(10)  # orthogonal moves only
    occ[path[:, 0], path[:, 1]] = False
    assert prune_with_clearance(occ, path, clearance_cells=0.0).tolist() == \
        tpoa_prune(occ, path).tolist()


def test_bad_clearance():
    with pytest.raises(ValueError, match="clearance_cells"):
        prune_with_clearance(np.zeros((2, 2), bool), [[0, 0], [0, 1]], clearance_cells=0.5)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), clearance=st.floats(0.05, MAX_CLEARANCE_CELLS))
def test_pruned_legs_keep_the_clearance(seed, clearance):
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 12)) < 0.15
    path = staircase(12)
    occ[path[:, 0], path[:, 1]] = False
    kept = prune_with_clearance(occ, path, clearance_cells=clearance)
    assert kept[0] == 0 and kept[-1] == len(path) - 1
    assert (np.diff(kept) > 0).all()
    pts = path[:, ::-1] + 0.5
    for a, b in zip(kept[:-1], kept[1:], strict=True):
        if b == a + 1:
            continue  # an input leg, kept as it is
        for r, c in np.argwhere(occ):
            assert seg_square_dist(pts[a], pts[b], r, c) >= clearance - 2e-3
    length = sum(math.dist(pts[a], pts[b]) for a, b in zip(kept[:-1], kept[1:], strict=True))
    raw = sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))
    assert length <= raw + 1e-9
