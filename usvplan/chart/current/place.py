"""A cell named for a message: ``cell (row, col)``, with its WGS84 position when geo-referenced."""

from __future__ import annotations

from usvplan.types import Grid


def cell_place(grid: Grid, row: int, col: int) -> str:
    """``"cell (12, 40)"`` or ``"cell (12, 40) at 30.612345,114.301234"``."""
    text = f"cell ({row}, {col})"
    if grid.georef is None:
        return text
    from usvplan.frames import GeoFrame  # pyproj: only for a geo-referenced grid

    lat, lon = GeoFrame.for_grid(grid).grid_f_to_latlon([col + 0.5], [row + 0.5])
    return f"{text} at {float(lat[0]):.6f},{float(lon[0]):.6f}"
