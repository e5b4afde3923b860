"""Refuse a current field that cannot be right: NaN on water, off the water, implausibly fast."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from usvplan.chart.current.place import cell_place
from usvplan.chart.current.spec import MAX_PLAUSIBLE_MPS
from usvplan.errors import InputFileError
from usvplan.types import Grid


def checked_field(
    uv_mps: NDArray[np.floating], grid: Grid, what: str
) -> NDArray[np.float32]:
    """``uv_mps`` as float32 with 0 on obstacle cells, after the checks.

    Parameters
    ----------
    uv_mps : (rows, cols, 2) float
        The field on the grid's cells, NaN where the source has no data.
    grid : Grid
        The grid it is for.
    what : str
        How messages name the source (the file).

    Raises
    ------
    InputFileError
        When a free cell has no data (the flow does not cover the chart's water), or a speed
        above :data:`~usvplan.chart.current.spec.MAX_PLAUSIBLE_MPS` (wrong units?); the message
        names the first such cell and its position.
    """
    uv = np.asarray(uv_mps, dtype=np.float64)
    if uv.shape != (grid.rows, grid.cols, 2):
        raise InputFileError(what, f"the current is {uv.shape[:2]}, the grid "
                                   f"{grid.rows}x{grid.cols} cells")
    free = ~grid.occupancy
    missing = free & ~np.isfinite(uv).all(axis=2)
    if missing.any():
        row, col = (int(v) for v in np.argwhere(missing)[0])
        raise InputFileError(
            what, f"the current does not cover the chart's water: no data (or NaN) at "
            f"{cell_place(grid, row, col)}, {int(missing.sum())} of {int(free.sum())} water cells "
            "without data; give a flow over the whole reach",
        )
    speed = np.where(free, np.hypot(uv[..., 0], uv[..., 1]), 0.0)
    if float(speed.max(initial=0.0)) > MAX_PLAUSIBLE_MPS:
        at = np.unravel_index(int(np.argmax(speed)), speed.shape)
        raise InputFileError(
            what, f"implausible current {float(speed[at]):.3g} m/s at "
            f"{cell_place(grid, int(at[0]), int(at[1]))} (over {MAX_PLAUSIBLE_MPS:g} m/s); check "
            "the units (m/s) and the bands",
        )
    out = np.where(free[..., None], uv, 0.0).astype(np.float32)
    return out
