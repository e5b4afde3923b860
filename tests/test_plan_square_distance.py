"""The compiled segment-to-square distances against the array version they replaced.

Clearances decide which formation route is kept and what the summary reports,
so the kernels must give the very same numbers as the NumPy geometry did.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from usvplan.plan.safety.checks import point_clearances_cells, segment_clearances_cells
from usvplan.plan.safety.square_distance import segment_square_distances


def _array_distance(p0: NDArray[np.float64], p1: NDArray[np.float64],
                    corners: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """Segment ``p0 p1`` to unit squares at ``corners``, as the planner computed it before."""
    lo, hi = corners, corners + 1.0
    dists = []
    for p in (p0, p1):
        gap = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        dists.append(np.hypot(gap[..., 0], gap[..., 1]))
    d = p1 - p0
    dd = np.sum(d * d, axis=-1)
    for ox, oy in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        q = corners + np.array([ox, oy])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(dd > 0.0, np.sum((q - p0) * d, axis=-1) / dd, 0.0)
        foot = p0 + np.clip(t, 0.0, 1.0)[..., None] * d
        gap = q - foot
        dists.append(np.hypot(gap[..., 0], gap[..., 1]))
    best = np.minimum.reduce(dists)
    seg_lo, seg_hi = np.minimum(p0, p1), np.maximum(p0, p1)
    overlap = (seg_lo[..., 0] <= hi[..., 0]) & (seg_hi[..., 0] >= lo[..., 0])
    overlap &= (seg_lo[..., 1] <= hi[..., 1]) & (seg_hi[..., 1] >= lo[..., 1])
    normal = np.stack([-d[..., 1], d[..., 0]], axis=-1)
    reach = 0.5 * (np.abs(normal[..., 0]) + np.abs(normal[..., 1]))
    overlap &= np.abs(np.sum((corners + 0.5 - p0) * normal, axis=-1)) <= reach
    return np.where(overlap, 0.0, best)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_kernel_distances_are_the_array_distances_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 64
    p0 = rng.uniform(-1.0, 6.0, (n, 2))
    p1 = np.where(rng.random((n, 1)) < 0.2, p0, rng.uniform(-1.0, 6.0, (n, 2)))  # some points
    p1[:4] = np.round(p1[:4])  # ends on square edges and corners
    corners = rng.integers(0, 5, (n, 2)).astype(np.float64)
    got = segment_square_distances(p0, p1, corners)
    want = _array_distance(p0, p1, corners)
    assert got.tobytes() == want.tobytes()
    one = segment_square_distances(p0[0], p1[0], corners)  # one segment, many squares
    assert one.tobytes() == _array_distance(p0[0], p1[0], corners).tobytes()


def test_touching_and_crossing_segments_are_at_distance_zero() -> None:
    corners = np.array([[1.0, 1.0]])
    d = segment_square_distances
    assert d(np.array([0.0, 0.0]), np.array([2.0, 2.0]), corners)[0] == 0.0  # through it
    assert d(np.array([0.0, 2.0]), np.array([2.0, 0.0]), corners)[0] == 0.0  # touches corner
    assert d(np.array([0.0, 0.5]), np.array([3.0, 0.5]), corners)[0] == 0.5


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.5, 1.0, 2.5]))
def test_clearances_are_the_least_array_distance_within_reach(seed: int, reach: float) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.random((12, 15)) < 0.1
    p0 = rng.uniform(0.0, [15.0, 12.0], (40, 2))
    p1 = p0 + rng.uniform(-0.7, 0.7, (40, 2))
    rr, cc = np.nonzero(np.pad(occ, 6, constant_values=True))
    corners = np.stack([cc - 6, rr - 6], axis=1).astype(np.float64)  # the outside is obstacle
    got = segment_clearances_cells(occ, p0, p1, reach_cells=reach)
    for j in range(len(p0)):
        mid = np.floor(0.5 * (p0[j] + p1[j]))
        if not (0 <= mid[0] < 15 and 0 <= mid[1] < 12):
            assert got[j] == 0.0
            continue
        want = min(float(_array_distance(p0[j], p1[j], corners).min()), reach)
        assert got[j] == want
    pts = point_clearances_cells(occ, p0, reach_cells=reach)
    assert np.array_equal(pts, segment_clearances_cells(occ, p0, p0, reach_cells=reach))
