"""A vessel in a current: ground speed along a direction, and the speed through the water it needs.

A vessel that holds speed ``V`` through the water and crabs against the cross-current makes good
a ground track along the unit direction ``d`` at the ground speed (DESIGN.md, Water)

    g = c.d + sqrt(V**2 - |c x d|**2),

where ``c`` is the current (m/s, east and north). There is no such ``g`` when the cross-current
alone exceeds ``V`` (``|c x d| > V``), and the vessel goes backwards when ``g <= 0`` (it cannot
stem the current): both directions are blocked, returned as NaN. Conversely, to make good a
ground velocity ``w`` the vessel needs ``|w - c|`` through the water.

With ``c = 0``, ``g = V`` in every direction: the still-water case, the paper's reading.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def ground_speed_mps(
    current_mps: ArrayLike, direction: ArrayLike, water_speed_mps: ArrayLike
) -> NDArray[np.float64]:
    """Ground speed (m/s) along unit ``direction`` for a vessel making ``water_speed_mps``.

    Parameters
    ----------
    current_mps : (..., 2) array_like
        Current, east and north, m/s.
    direction : (..., 2) array_like
        Unit directions of travel over the ground, east and north (broadcast with the current).
    water_speed_mps : array_like
        The vessel's speed through the water, m/s (broadcast).

    Returns
    -------
    (...) ndarray
        ``g`` in m/s; NaN where the direction cannot be made good (``g <= 0`` or no solution).

    Examples
    --------
    >>> ground_speed_mps([1.0, 0.0], [1.0, 0.0], 2.0).item()  # with a 1 m/s current
    3.0
    >>> ground_speed_mps([1.0, 0.0], [-1.0, 0.0], 2.0).item()  # against it
    1.0
    >>> round(ground_speed_mps([0.0, 1.0], [1.0, 0.0], 2.0).item(), 6)  # across it, crabbing
    1.732051
    >>> bool(np.isnan(ground_speed_mps([3.0, 0.0], [-1.0, 0.0], 2.0)))  # cannot stem it
    True
    """
    c = np.asarray(current_mps, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    v = np.asarray(water_speed_mps, dtype=np.float64)
    along = c[..., 0] * d[..., 0] + c[..., 1] * d[..., 1]
    cross = c[..., 0] * d[..., 1] - c[..., 1] * d[..., 0]
    disc = v * v - cross * cross
    with np.errstate(invalid="ignore"):
        g = along + np.sqrt(disc)
    return np.where((disc >= 0.0) & (g > 0.0), g, np.nan)


def water_speed_needed_mps(
    ground_velocity_mps: ArrayLike, current_mps: ArrayLike
) -> NDArray[np.float64]:
    """Speed through the water (m/s) that makes good ``ground_velocity_mps`` in ``current_mps``.

    Examples
    --------
    >>> water_speed_needed_mps([2.0, 0.0], [1.0, 0.0]).item()  # 2 m/s over the ground, helped
    1.0
    >>> water_speed_needed_mps([0.0, 0.0], [0.0, 1.5]).item()  # holding station
    1.5
    """
    w = np.asarray(ground_velocity_mps, dtype=np.float64)
    c = np.asarray(current_mps, dtype=np.float64)
    return np.asarray(np.hypot(w[..., 0] - c[..., 0], w[..., 1] - c[..., 1]), dtype=np.float64)
