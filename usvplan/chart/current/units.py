"""Velocity units to m/s: the spellings CF (UDUNITS) and model exports write."""

from __future__ import annotations

import re

#: The units named in messages.
KNOWN = "m s-1, m/s, cm/s, mm/s, knots, km/h"

_LENGTH = {"m": 1.0, "cm": 0.01, "mm": 0.001, "km": 1000.0}
_TIME = {"s": 1.0, "h": 3600.0}
_WORDS = [
    (r"centimet(er|re)s?", "cm"), (r"millimet(er|re)s?", "mm"), (r"kilomet(er|re)s?", "km"),
    (r"met(er|re)s?", "m"), (r"seconds?|sec", "s"), (r"hours?|hr", "h"), (r"per", "/"),
]


def mps_per_unit(units: str) -> float | None:
    """Metres per second in one ``units``, or None when they are not a speed we know.

    Examples
    --------
    >>> mps_per_unit("m s-1"), mps_per_unit("cm/s"), mps_per_unit("m")
    (1.0, 0.01, None)
    >>> mps_per_unit("meters per second"), round(mps_per_unit("knots"), 6)
    (1.0, 0.514444)
    """
    text = units.strip().lower()
    if text in ("knot", "knots", "kn", "kt", "kts"):
        return 0.514444
    for pattern, short in _WORDS:
        text = re.sub(pattern, short, text)
    text = re.sub(r"\s+", " ", text.replace("**", "^")).strip()
    match = re.fullmatch(r"(cm|mm|km|m) ?(?:/ ?|[ .*])?(s|h)(?:\^?-1)?", text)
    if match is None:
        return None
    per = "/" in text or re.search(r"-1$", text) is not None
    if not per:
        return None
    return _LENGTH[match.group(1)] / _TIME[match.group(2)]
