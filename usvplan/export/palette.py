"""Vessel and chart colours shared by the run log and the figures.

Colours are ``(r, g, b)`` floats in ``[0, 1]``; vessel ``i`` (leader = 0) always
gets the same colour in Foxglove and in the PNG figures.
"""

from __future__ import annotations

RGB = tuple[float, float, float]

# Okabe-Ito colour-blind-safe hues, leader first (vermillion), then blue, green, ...
_VESSEL_HEX: tuple[str, ...] = (
    "#D55E00",
    "#0072B2",
    "#009E73",
    "#CC79A7",
    "#E69F00",
    "#56B4E9",
    "#000000",
    "#F0E442",
)

WATER_RGB: RGB = (0.80, 0.90, 0.97)
LAND_RGB: RGB = (0.55, 0.62, 0.45)
COORDINATION_RGB: RGB = (0.98, 0.80, 0.45)


def hex_to_rgb(code: str) -> RGB:
    """``(r, g, b)`` in [0, 1] of a ``#RRGGBB`` string.

    Examples
    --------
    >>> hex_to_rgb("#FF8000")
    (1.0, 0.5019607843137255, 0.0)
    """
    value = code.lstrip("#")
    return (int(value[0:2], 16) / 255, int(value[2:4], 16) / 255, int(value[4:6], 16) / 255)


def vessel_hex(index: int) -> str:
    """``#RRGGBB`` colour of vessel ``index`` (0 = leader), cycling past eight vessels."""
    return _VESSEL_HEX[index % len(_VESSEL_HEX)]


def vessel_rgb(index: int) -> RGB:
    """``(r, g, b)`` in [0, 1] of vessel ``index`` (0 = leader)."""
    return hex_to_rgb(vessel_hex(index))
