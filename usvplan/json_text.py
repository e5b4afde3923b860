"""Indented JSON text, as ``json.dumps(obj, indent=N, allow_nan=False)`` writes it, faster.

:mod:`json` encodes indented documents with its pure-Python generator encoder
(its C encoder only writes compact text). The run's summary and QGroundControl
plans are indented for people to read and hold thousands of numbers, so this
module writes the very same text with one pass of appends, the numbers of a
list of plain numbers joined at once. Anything it does not handle exactly
(keys that are not strings, values other than str, int, float, bool, None,
list, tuple and dict, non-finite floats) is left to :func:`json.dumps`, which
then writes or refuses it as it always does.
"""

from __future__ import annotations

import json
import math
from json.encoder import encode_basestring, encode_basestring_ascii
from typing import Any


class _Unusual(Exception):
    """A value this writer leaves to :func:`json.dumps`."""


def dumps_indented(obj: Any, *, indent: int, ensure_ascii: bool = True) -> str:
    """``json.dumps(obj, allow_nan=False, indent=indent, ensure_ascii=ensure_ascii)``.

    Examples
    --------
    >>> print(dumps_indented({"a": [1, 2.5], "b": {}}, indent=1))
    {
     "a": [
      1,
      2.5
     ],
     "b": {}
    }
    """
    parts: list[str] = []
    writer = _Writer(" " * indent, encode_basestring_ascii if ensure_ascii else encode_basestring,
                     parts)  # fmt: skip
    try:
        writer.value(obj, 0)
    except (_Unusual, RecursionError):  # json names a circular reference itself
        return json.dumps(obj, allow_nan=False, indent=indent, ensure_ascii=ensure_ascii)
    return "".join(parts)


class _Writer:
    """Appends the text of values to ``parts``, one indent level at a time."""

    __slots__ = ("_indent", "_string", "_parts")

    def __init__(self, indent: str, string: Any, parts: list[str]) -> None:
        self._indent = indent
        self._string = string
        self._parts = parts

    def value(self, obj: Any, level: int) -> None:
        if isinstance(obj, (list, tuple)):
            self._list(obj, level)
        elif isinstance(obj, dict):
            self._dict(obj, level)
        else:
            self._parts.append(self._scalar(obj))

    def _scalar(self, obj: Any) -> str:
        if isinstance(obj, str):
            return str(self._string(obj))
        if obj is None:
            return "null"
        if obj is True:
            return "true"
        if obj is False:
            return "false"
        if isinstance(obj, int):
            return int.__repr__(obj)
        if isinstance(obj, float) and math.isfinite(obj):
            return float.__repr__(obj)
        raise _Unusual

    def _list(self, items: list[Any] | tuple[Any, ...], level: int) -> None:
        if not items:
            self._parts.append("[]")
            return
        inner = "\n" + self._indent * (level + 1)
        if all(type(v) is float or type(v) is int for v in items):  # a row of numbers
            for v in items:
                if type(v) is float and not math.isfinite(v):
                    raise _Unusual
            text = ("," + inner).join(map(repr, items))
            self._parts.append("[" + inner + text + "\n" + self._indent * level + "]")
            return
        self._parts.append("[")
        for i, v in enumerate(items):
            self._parts.append(inner if i == 0 else "," + inner)
            self.value(v, level + 1)
        self._parts.append("\n" + self._indent * level + "]")

    def _dict(self, items: dict[Any, Any], level: int) -> None:
        if not items:
            self._parts.append("{}")
            return
        inner = "\n" + self._indent * (level + 1)
        self._parts.append("{")
        first = True
        for key, v in items.items():
            if not isinstance(key, str):
                raise _Unusual
            self._parts.append((inner if first else "," + inner) + self._string(key) + ": ")
            first = False
            self.value(v, level + 1)
        self._parts.append("\n" + self._indent * level + "}")
