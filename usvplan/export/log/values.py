"""Plain values of the run log: topic names, Foxglove log levels, strict JSON, decimation."""

from __future__ import annotations

import json
import logging
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray


def fix_topic(vessel: str) -> str:
    """The LocationFix topic of a vessel: ``/fleet/VESSEL/fix`` (name made topic-safe)."""
    return f"/fleet/{_topic_safe(vessel)}/fix"


def _topic_safe(name: str) -> str:
    """``name`` with every character outside ``[A-Za-z0-9_-]`` replaced by ``_``."""
    return "".join(ch if ch.isascii() and (ch.isalnum() or ch in "_-") else "_" for ch in name)


def foxglove_level(level: int | str) -> int:
    """Foxglove log level (1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL) of ``level``.

    ``level`` is a Foxglove level (an int 0-5, taken as it is), a Python logging
    level (``logging.INFO`` = 20, ...) or a level name.

    Examples
    --------
    >>> foxglove_level(logging.WARNING), foxglove_level("error"), foxglove_level(4)
    (3, 4, 4)
    """
    if isinstance(level, str):
        names = {"debug": 1, "info": 2, "warning": 3, "warn": 3, "error": 4}
        names |= {"fatal": 5, "critical": 5}
        try:
            return names[level.lower()]
        except KeyError:
            raise ValueError(
                f"unknown log level {level!r}; use debug/info/warning/error/fatal"
            ) from None
    if 0 <= level <= 5:
        return int(level)
    for threshold, value in ((logging.CRITICAL, 5), (logging.ERROR, 4), (logging.WARNING, 3)):
        if level >= threshold:
            return value
    return 2 if level >= logging.INFO else 1


def _plain(obj: object) -> Any:
    """``obj`` as strict-JSON-ready values: numpy to Python, non-finite floats to strings."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _plain(obj.item())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)
    if obj is None or isinstance(obj, bool | int | str):
        return obj
    return str(obj)


def strict_json_text(obj: object) -> str:
    """Strict, key-sorted JSON text of ``obj`` (through :func:`_plain`)."""
    return json.dumps(_plain(obj), allow_nan=False, sort_keys=True)


def decimate_indices(t_s: NDArray[np.float64], rate_hz: float) -> NDArray[np.int64]:
    """Indices of the first finite sample in every ``1 / rate_hz`` bin of time, plus the last.

    ``t_s`` must be non-decreasing. With ``rate_hz <= 0`` every finite sample is kept.

    Examples
    --------
    >>> decimate_indices(np.arange(0.0, 2.01, 0.25), 2.0).tolist()
    [0, 2, 4, 6, 8]
    """
    finite = np.flatnonzero(np.isfinite(t_s))
    if finite.size == 0 or rate_hz <= 0:
        return finite.astype(np.int64)
    bins = np.floor(t_s[finite] * rate_hz + 1e-6)  # 1e-6: samples on a bin edge
    _, first = np.unique(bins, return_index=True)
    keep = finite[first]
    if keep[-1] != finite[-1]:
        keep = np.append(keep, finite[-1])
    return keep.astype(np.int64)
