"""Voyage figures as PNG: planned vs actual tracks, lag per vessel, formation error over time.

Plain arrays in (see :mod:`usvplan.sail.voyage_read`), figures out, built on
:class:`matplotlib.figure.Figure` with the Agg canvas (no pyplot) and written
atomically. Tracks are drawn in metres east/north of the first planned position
(a local equirectangular view, exact enough for a voyage of a few kilometres).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from usvplan.export.palette import vessel_rgb
from usvplan.fileio import write_bytes_atomic

__all__ = ["formation_error_figure", "lag_figure", "tracks_figure"]

DPI = 150
_EARTH_M = 6_371_008.8


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": "usvplan"})
    write_bytes_atomic(path, buffer.getvalue())
    return path


def _local_m(latlon: NDArray[np.float64], origin: tuple[float, float]) -> NDArray[np.float64]:
    lat0, lon0 = origin
    x = np.radians(latlon[:, 1] - lon0) * _EARTH_M * math.cos(math.radians(lat0))
    y = np.radians(latlon[:, 0] - lat0) * _EARTH_M
    return np.stack([x, y], axis=-1)


def tracks_figure(path: str | Path, names: Sequence[str],
                  actual_latlon: Sequence[NDArray[np.float64]],
                  planned_latlon: Sequence[NDArray[np.float64]], *, title: str) -> Path:
    """Every vessel's planned (dashed) and actual (solid) track, metres, one colour a vessel."""
    fig = Figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot()
    firsts = [p[0] for p in planned_latlon if len(p)] + [a[0] for a in actual_latlon if len(a)]
    origin = (float(firsts[0][0]), float(firsts[0][1])) if firsts else (0.0, 0.0)
    for k, name in enumerate(names):
        rgb = vessel_rgb(k)
        if len(planned_latlon[k]):
            p = _local_m(planned_latlon[k], origin)
            ax.plot(p[:, 0], p[:, 1], "--", color=rgb, lw=1.0, label=f"{name} planned")
        if len(actual_latlon[k]):
            a = _local_m(actual_latlon[k], origin)
            ax.plot(a[:, 0], a[:, 1], "-", color=rgb, lw=1.6, label=f"{name} actual")
            ax.plot(a[-1, 0], a[-1, 1], "o", color=rgb, ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east of the start, m")
    ax.set_ylabel("north of the start, m")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, Path(path))


def lag_figure(path: str | Path, names: Sequence[str], plan_time_s: Sequence[NDArray[np.float64]],
               lag_s: Sequence[NDArray[np.float64]], *, tolerance_s: float | None,
               title: str) -> Path:
    """Each vessel's lag (s, positive behind) over its plan time, with the tolerance band."""
    fig = Figure(figsize=(8.0, 4.0))
    ax = fig.add_subplot()
    for k, name in enumerate(names):
        ax.plot(plan_time_s[k], lag_s[k], color=vessel_rgb(k), lw=1.2, label=name)
    if tolerance_s is not None:
        ax.axhspan(-tolerance_s, tolerance_s, color="0.85", zorder=0, label="tolerance")
    ax.axhline(0.0, color="0.4", lw=0.6)
    ax.set_xlabel("plan time, s")
    ax.set_ylabel("lag, s (+ behind schedule)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, Path(path))


def formation_error_figure(path: str | Path, t_s: NDArray[np.float64],
                           error_m: NDArray[np.float64], *, planned_t_s: NDArray[np.float64] | None,
                           planned_error_m: NDArray[np.float64] | None, title: str) -> Path:
    """The fleet's formation error (eq. 19, largest over the followers) over plan time."""
    fig = Figure(figsize=(8.0, 4.0))
    ax = fig.add_subplot()
    if planned_t_s is not None and planned_error_m is not None:
        ax.plot(planned_t_s, planned_error_m, color="0.55", lw=1.0, ls="--",
                label="the missions on the clock")
    ax.plot(t_s, error_m, color=vessel_rgb(0), lw=1.4, label="voyage")
    ax.set_xlabel("plan time, s")
    ax.set_ylabel("formation error, m")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, Path(path))
