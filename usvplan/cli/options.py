"""Option parsers shared by the commands (argparse ``type=`` callables).

Each raises ``argparse.ArgumentTypeError`` with a message that quotes the value,
which the parser prints as one line and exits 2.
"""

from __future__ import annotations

import argparse
import math

from usvplan.types import Cell, LatLon


def _numbers(text: str, count: int, what: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise argparse.ArgumentTypeError(
            f"{what} needs {count} comma-separated numbers, got {text!r}"
        )
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} needs numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{what} needs finite numbers, got {text!r}")
    return values


def cell_arg(text: str) -> Cell:
    """Parse ``ROW,COL`` (zero-based integers)."""
    row, col = _numbers(text, 2, "a cell ROW,COL")
    if row != int(row) or col != int(col):
        raise argparse.ArgumentTypeError(f"a cell ROW,COL needs integers, got {text!r}")
    return Cell(int(row), int(col))


def latlon_arg(text: str) -> LatLon:
    """Parse ``LAT,LON`` in degrees WGS84."""
    lat, lon = _numbers(text, 2, "a position LAT,LON")
    try:
        return LatLon(lat, lon)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"position {text!r}: {exc}") from None


def bounds_arg(text: str) -> tuple[float, float, float, float]:
    """Parse ``S,W,N,E`` (a chart's extent; checked against the CRS by ingest)."""
    s, w, n, e = _numbers(text, 4, "bounds S,W,N,E")
    return s, w, n, e


def _int_at_least(text: str, lower: int) -> int:
    try:
        value = int(text)
    except ValueError:
        value = lower - 1
    if value < lower:
        raise argparse.ArgumentTypeError(f"needs a whole number >= {lower}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """Parse an integer >= 1."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """Parse an integer >= 0."""
    return _int_at_least(text, 0)


def finite_float(text: str) -> float:
    """Parse a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"needs a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """Parse a finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"needs a number > 0, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """Parse a finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"needs a number >= 0, got {text!r}")
    return value


def connect_arg(text: str) -> tuple[str, str]:
    """``VESSEL=CONNECTION`` of ``--connect`` (``upload``, ``run``) as a pair."""
    name, sep, connection = text.partition("=")
    if not sep or not name or not connection:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not VESSEL=CONNECTION (e.g. leader=udpout:192.168.1.10:14550)")
    return name, connection


def connections_of(pairs: list[tuple[str, str]]) -> dict[str, str]:
    """The ``--connect`` pairs as vessel -> connection.

    Raises
    ------
    ParameterError
        When a vessel is named twice.
    """
    from usvplan.errors import ParameterError

    connections: dict[str, str] = {}
    for name, connection in pairs:
        if name in connections:
            raise ParameterError(f"--connect names vessel {name!r} twice")
        connections[name] = connection
    return connections


def add_executor_options(group: argparse._ArgumentGroup | argparse.ArgumentParser) -> None:
    """``--scheduler ADDRESS`` and ``--workers N``: where the tasks run."""
    group.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://HOST:8786 (its workers need usvplan and "
        "the same files); default: a local cluster of worker processes",
    )  # fmt: skip
    group.add_argument(
        "--workers", type=non_negative_int, metavar="N",
        help="local worker processes (default: one a core; 0 runs in this process)",
    )  # fmt: skip
