"""GeoJSON of the run log: the chart's bounds and obstacle outlines, tracks as [lon, lat].

RFC 7946 rings (exterior counter-clockwise, holes clockwise), coordinates rounded to 1e-8
degrees (about a millimetre), each feature with a ``name`` and Foxglove's style properties.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from usvplan.export.log import foxglove_messages as fm
from usvplan.export.log.chart_outline import obstacle_outlines, signed_areas
from usvplan.export.palette import LAND_RGB, WATER_RGB
from usvplan.frames import GeoFrame, cells_to_xy_m
from usvplan.types import Grid


def hex_rgb(rgb: tuple[float, float, float]) -> str:
    """``#rrggbb`` of ``(r, g, b)`` in [0, 1]."""
    return "#" + "".join(f"{round(c * 255):02x}" for c in rgb)


def feature(geometry: fm.Json, name: str, style: dict[str, Any], **props: Any) -> fm.Json:
    """A GeoJSON Feature labelled ``name`` and styled for Foxglove's Map panel (Leaflet)."""
    properties: dict[str, Any] = {"name": name, **props}
    if style:
        properties["style"] = style
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def chart_features(grid: Grid, geo: GeoFrame) -> list[fm.Json]:
    """GeoJSON features of the chart: its bounds, obstacle outlines, default start/goal."""
    bounds = np.array([[0, 0], [grid.cols, 0], [grid.cols, grid.rows], [0, grid.rows]], float)
    features = [
        feature(
            {"type": "Polygon", "coordinates": [ring_lonlat(geo, bounds, exterior=True)]},
            "chart",
            {
                "color": "#2b6cb0",
                "weight": 1,
                "fillColor": hex_rgb(WATER_RGB),
                "fillOpacity": 0.25,
            },
        )
    ]
    outlines = obstacle_outlines(grid.occupancy)
    rings = rings_lonlat(geo, [r for p in outlines for r in (p.exterior, *p.holes)],
                         [k == 0 for p in outlines for k in range(1 + len(p.holes))])
    polygons = []
    for p in outlines:  # each polygon's exterior, then its holes
        polygons.append(rings[: 1 + len(p.holes)])
        rings = rings[1 + len(p.holes):]
    if polygons:
        features.append(
            feature(
                {"type": "MultiPolygon", "coordinates": polygons},
                "obstacles",
                {
                    "color": hex_rgb(LAND_RGB),
                    "weight": 1,
                    "fillColor": hex_rgb(LAND_RGB),
                    "fillOpacity": 0.6,
                },
            )
        )
    for name, cell in (
        ("default start", grid.default_start),
        ("default goal", grid.default_goal),
    ):
        if cell is not None:
            xy = cells_to_xy_m([[cell.row, cell.col]], grid.rows, grid.cell_size_m)
            features.append(
                feature({"type": "Point", "coordinates": lonlat(geo, xy)[0]}, name, {})
            )
    return features

def ring_lonlat(
    geo: GeoFrame, ring_cr: NDArray[np.float64], *, exterior: bool
) -> list[list[float]]:
    """A closed GeoJSON ring ([lon, lat]) of a ``(col_f, row_f)`` ring; RFC 7946 winding."""
    lat, lon = geo.grid_f_to_latlon(ring_cr[:, 0], ring_cr[:, 1])
    pts = np.round(np.stack([lon, lat], axis=1), 8)
    x, y = pts[:, 0], pts[:, 1]
    area = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if (area < 0) == exterior:  # exterior counter-clockwise, holes clockwise
        pts = pts[::-1]
    coords = pts.tolist()
    return [*coords, coords[0]]

def rings_lonlat(geo: GeoFrame, rings_cr: list[NDArray[np.float64]],
                 exterior: list[bool]) -> list[list[list[float]]]:  # fmt: skip
    """:func:`ring_lonlat` of many rings at once (one projection call for all their vertices)."""
    if not rings_cr:
        return []
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rings_cr])]).astype(np.int64)
    allc = np.concatenate(rings_cr)
    lat, lon = geo.grid_f_to_latlon(allc[:, 0], allc[:, 1])
    pts = np.round(np.stack([lon, lat], axis=1), 8)
    flip = ((signed_areas(pts, offsets) < 0) == np.asarray(exterior)).tolist()
    coords = pts.tolist()
    out = []
    for k, (a, b) in enumerate(zip(offsets[:-1].tolist(), offsets[1:].tolist(), strict=True)):
        ring = coords[a:b][::-1] if flip[k] else coords[a:b]  # exterior counter-clockwise
        out.append([*ring, ring[0]])
    return out


def lonlat(geo: GeoFrame, xy_m: NDArray[np.float64]) -> list[list[float]]:
    """``[[lon, lat], ...]`` of plane points (metres)."""
    ll = geo.xy_m_to_latlon(xy_m)
    coords: list[list[float]] = np.round(ll[:, ::-1], 8).tolist()
    return coords
