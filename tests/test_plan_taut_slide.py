"""The compiled slide of :mod:`usvplan.plan.track.taut` against the array version it replaced.

The taut leader route is part of every exported mission, so the kernel must move a
vertex to the very same bits as the NumPy bisection did (same inputs, same
missions, byte for byte).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from usvplan.plan.moves import band_clear
from usvplan.plan.track.taut import _slide_all


def _array_slide(occ: NDArray[np.bool_], rows: int, s: float, half: float,
                 a: NDArray[np.float64], v: NDArray[np.float64], b: NDArray[np.float64],
                 target: NDArray[np.float64], steps: int) -> NDArray[np.float64]:  # fmt: skip
    """The slide as the planner wrote it before the kernel: NumPy points, Python loop."""

    def seg(p: NDArray[np.float64], q: NDArray[np.float64]) -> bool:
        return bool(band_clear(occ, p[0] / s, rows - p[1] / s, q[0] / s, rows - q[1] / s, half))

    if seg(a, target) and seg(target, b):
        return target
    lo, hi, best = 0.0, 1.0, v
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        trial = v + mid * (target - v)
        if seg(a, trial) and seg(trial, b):
            lo, best = mid, trial
        else:
            hi = mid
    return best


@pytest.mark.parametrize("half", [0.0, 0.3, 0.55])
def test_the_kernel_slides_to_the_same_bits_as_the_array_version(half: float) -> None:
    rng = np.random.default_rng(7)
    rows, cols, s = 14, 17, 37.5
    moved = 0
    for _ in range(300):
        occ = rng.random((rows, cols)) < 0.08
        a, v, b = (rng.random(2) * (cols * s, rows * s) for _ in range(3))
        ab = b - a
        t = float(np.clip((v - a) @ ab / (ab @ ab), 0.0, 1.0))
        targets = np.array([a + t * ab, a, b])
        want = v
        for target in targets:
            want = _array_slide(occ, rows, s, half, a, want, b, target, 24)
        got = _slide_all(occ, rows, s, half, a, v, b, targets, 24)
        assert got.tobytes() == np.asarray(want, dtype=np.float64).tobytes()
        moved += not np.array_equal(got, v)
    assert moved > 60  # the cases exercise real slides, not only blocked vertices


def test_a_clear_target_is_taken_as_it_is() -> None:
    occ = np.zeros((4, 4), dtype=bool)
    a, v, b = np.array([0.5, 0.5]), np.array([2.0, 3.5]), np.array([3.5, 0.5])
    got = _slide_all(occ, 4, 1.0, 0.0, a, v, b, np.array([[1.9, 0.6]]), 24)
    assert got.tolist() == [1.9, 0.6]
