"""``QGC WPL 110`` mission files (``VESSEL.waypoints``), written strictly and verified.

Layout and rules: MISSION_FORMATS.md section 1. Every line is 12 fields joined
by exactly one TAB; integers are plain digits; decimals are formatted by
explicit code (``format(x, ".8f")``, which never consults the locale) with a
``.`` and 8 decimals (about 1 mm in latitude); the file is ASCII, LF line ends,
one final newline, no blank lines. After writing, the file is re-read with
pymavlink's ``mavwp.MAVWPLoader`` (the loader MAVProxy uses) and compared with
the mission to 1e-7 degree.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

from usvplan.errors import InputFileError, OutputError
from usvplan.export.missions.items import MissionItem, mission_items
from usvplan.fileio import write_text_atomic
from usvplan.types import Track

__all__ = [
    "HEADER",
    "format_decimal",
    "item_mismatch",
    "items_text",
    "read_waypoints",
    "verify_waypoints",
    "waypoints_text",
    "write_waypoints",
]

HEADER = "QGC WPL 110"
DECIMALS = 8
#: Largest allowed difference (degrees) between written and re-read lat/lon.
LATLON_TOLERANCE_DEG = 1e-7
#: Largest allowed difference between written and re-read params and altitude.
PARAM_TOLERANCE = 1e-6


def format_decimal(value: float) -> str:
    """``value`` with 8 decimals and a ``.``, whatever the locale; ``-0`` written as ``0``.

    Raises
    ------
    ValueError
        For NaN or infinity (ground stations and ArduPilot reject them).

    Examples
    --------
    >>> format_decimal(30.5)
    '30.50000000'
    >>> format_decimal(-0.0)
    '0.00000000'
    """
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"cannot write the non-finite number {number} to a mission file")
    text = format(number, f".{DECIMALS}f")
    if text.strip("-0.") == "":
        text = text.lstrip("-")
    return text


def _line(item: MissionItem) -> str:
    """The 12 TAB-separated fields of one mission item."""
    fields = [
        str(int(item.seq)),
        str(int(item.current)),
        str(int(item.frame)),
        str(int(item.command)),
        *(format_decimal(p) for p in item.params),
        format_decimal(item.lat_deg),
        format_decimal(item.lon_deg),
        format_decimal(item.alt_m),
        str(int(item.autocontinue)),
    ]
    return "\t".join(fields)


def items_text(items: Sequence[MissionItem]) -> str:
    """The ``QGC WPL 110`` text of ``items`` (seq must run 0, 1, 2, ...)."""
    for expected, item in enumerate(items):
        if item.seq != expected:
            raise ValueError(f"mission item seq {item.seq} at position {expected}")
    text = "\n".join([HEADER, *(_line(item) for item in items)]) + "\n"
    if not text.isascii():  # cannot happen with the formatting above; guards later edits
        raise ValueError("mission text is not ASCII")
    return text


def waypoints_text(track: Track, *, acceptance_radius_m: float = 2.0) -> str:
    """The ``.waypoints`` text of one vessel's mission.

    Parameters
    ----------
    track : Track
        The vessel's plan; its waypoints need lat/lon (geo-referenced chart).
    acceptance_radius_m : float, optional
        Waypoints closer than this (metres) are thinned; written as param2.

    Returns
    -------
    str
        ``QGC WPL 110`` header, item 0 home, mission items from 1 (see
        :func:`usvplan.export.missions.items.mission_items`).

    Raises
    ------
    ChartError
        When the track has no lat/lon.
    ValueError
        When a value is not finite or a leg has no usable speed.
    """
    return items_text(mission_items(track, acceptance_radius_m=acceptance_radius_m))


def read_waypoints(path: str | os.PathLike[str]) -> list[MissionItem]:
    """Load a ``.waypoints`` file with pymavlink's ``MAVWPLoader``.

    Raises
    ------
    InputFileError
        When the file is missing or pymavlink cannot load it.
    """
    from pymavlink import mavwp  # 0.07 s to import: only where a mission is read back

    loader = mavwp.MAVWPLoader()
    try:
        loader.load(os.fspath(path))
    except FileNotFoundError:
        raise InputFileError(path, "mission file not found") from None
    except (OSError, ValueError, UnicodeDecodeError, mavwp.MAVWPError) as exc:
        problem = getattr(exc, "message", None) or str(exc)
        raise InputFileError(path, f"not a valid QGC WPL 110 mission file ({problem})") from None
    items = []
    for seq in range(loader.count()):
        w = loader.wp(seq)
        try:
            items.append(
                MissionItem(seq, int(w.current), int(w.frame), int(w.command),
                            (float(w.param1), float(w.param2), float(w.param3), float(w.param4)),
                            float(w.x), float(w.y), float(w.z), int(w.autocontinue))
            )
        except ValueError as exc:
            raise InputFileError(path, f"item {seq}: {exc}") from None
    return items


def item_mismatch(expected: MissionItem, got: MissionItem) -> str | None:
    """A sentence naming the first difference between two items, or None."""
    for name in ("seq", "current", "frame", "command", "autocontinue"):
        if getattr(expected, name) != getattr(got, name):
            return f"{name} {getattr(got, name)} instead of {getattr(expected, name)}"
    for name in ("lat_deg", "lon_deg"):
        if abs(getattr(expected, name) - getattr(got, name)) > LATLON_TOLERANCE_DEG:
            return f"{name} {getattr(got, name)!r} instead of {getattr(expected, name)!r}"
    pairs = [*zip(expected.params, got.params, strict=True), (expected.alt_m, got.alt_m)]
    for k, (a, b) in enumerate(pairs, start=1):
        if abs(a - b) > PARAM_TOLERANCE:
            return f"param{k} {b!r} instead of {a!r}"
    return None


def verify_waypoints(path: str | os.PathLike[str], items: Sequence[MissionItem]) -> None:
    """Re-read ``path`` with ``MAVWPLoader`` and check the raw text; raise if it is not ``items``.

    Checks, besides the item-by-item comparison (lat/lon to 1e-7 degree): the
    header line, exactly 12 fields per line split on single TABs, no spaces, no
    blank lines, one final newline, ASCII.

    Raises
    ------
    OutputError
        When the file on disk is not exactly the mission.
    """
    raw = Path(path).read_bytes()
    problem = _text_problem(raw)
    if problem is None:
        try:
            got = read_waypoints(path)
        except InputFileError as exc:
            problem = exc.problem
        else:
            if len(got) != len(items):
                problem = f"{len(got)} items re-read instead of {len(items)}"
            else:
                for a, b in zip(items, got, strict=True):
                    mismatch = item_mismatch(a, b)
                    if mismatch:
                        problem = f"item {a.seq} re-reads with {mismatch}"
                        break
    if problem is not None:
        raise OutputError(f"{path}: written mission fails verification: {problem}")


def _text_problem(raw: bytes) -> str | None:
    """What is wrong with the bytes of a ``.waypoints`` file by the strict rules, or None."""
    if not raw.isascii():
        return "not ASCII"
    text = raw.decode("ascii")
    if not text.endswith("\n") or text.endswith("\n\n"):
        return "must end with exactly one newline"
    lines = text[:-1].split("\n")
    if lines[0] != HEADER:
        return f"first line is {lines[0]!r}, not {HEADER!r}"
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split("\t")
        if len(fields) != 12 or any(not f or f != f.strip() or " " in f for f in fields):
            return f"line {number} is not 12 single-TAB-separated fields without spaces"
        if "\r" in line:
            return f"line {number} holds a carriage return"
    return None


def write_waypoints(
    path: str | os.PathLike[str], track: Track, *, acceptance_radius_m: float = 2.0
) -> Path:
    """Write one vessel's ``.waypoints`` atomically and verify it by re-reading.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ChartError
        When the track has no lat/lon (text grid): no file is written.
    OutputError
        When the file cannot be written or fails verification (it is removed).
    """
    items = mission_items(track, acceptance_radius_m=acceptance_radius_m)
    target = Path(path)
    write_text_atomic(target, items_text(items))
    try:
        verify_waypoints(target, items)
    except OutputError:
        target.unlink(missing_ok=True)
        raise
    return target
