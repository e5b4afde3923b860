"""A current field on a grid's cells, where it came from, and putting it into the grid."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from usvplan.types import ChartSource, Grid

#: The ``ChartSource.role`` of a grid's current (DESIGN.md, Water; chart/store.py).
ROLE = "current"


@dataclass(frozen=True, slots=True)
class CurrentField:
    """A current on a grid's cells.

    Attributes
    ----------
    uv_mps : (rows, cols, 2) float32
        East (u) and north (v) velocity in m/s at each cell centre, 0 on obstacle cells.
    source : ChartSource
        Where it came from: role ``"current"``, kind ``"raster"``, ``"netcdf"``,
        ``"uniform"`` or ``"estimate"``, the file's name and SHA-256 (the options' text and
        its hash for a uniform current or an estimate).
    """

    uv_mps: NDArray[np.float32] = field(repr=False)
    source: ChartSource


@dataclass(frozen=True, slots=True)
class CurrentStats:
    """Speeds of a grid's current over its free cells (m/s)."""

    max_mps: float
    mean_mps: float


def with_current(grid: Grid, current: CurrentField) -> Grid:
    """``grid`` with ``current`` as its current (replacing any), zero on obstacle cells."""
    uv = np.array(current.uv_mps, dtype=np.float32, copy=True)
    uv[grid.occupancy] = 0.0
    sources = tuple(s for s in grid.sources if s.role != ROLE) + (current.source,)
    return dataclasses.replace(grid, current_mps=uv, sources=sources)


def current_source(grid: Grid) -> ChartSource | None:
    """The grid's current source entry, None without one."""
    return next((s for s in grid.sources if s.role == ROLE), None)


def current_stats(grid: Grid) -> CurrentStats | None:
    """Max and mean speed of the grid's current over free cells; None for still water."""
    if grid.current_mps is None:
        return None
    free = ~grid.occupancy
    if not free.any():
        return CurrentStats(0.0, 0.0)
    speed = np.hypot(grid.current_mps[..., 0], grid.current_mps[..., 1])[free]
    return CurrentStats(float(speed.max()), float(speed.mean()))
