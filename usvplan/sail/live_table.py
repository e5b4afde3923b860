"""The live table of ``usvplan run``: one row a vessel, redrawn in place on a terminal.

On a TTY the rows are redrawn over the previous ones (ANSI cursor-up and
clear-to-end); anywhere else (a pipe, a log file) the table is printed as
plain lines at most every ``plain_every_s`` seconds, so a log stays readable.
Notes (holds, commands refused) are printed once, above the table.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TextIO

__all__ = ["LiveTable", "TableRow", "render_rows"]


@dataclass(frozen=True, slots=True)
class TableRow:
    """One vessel's row: mode, leg, lag (s, + behind), slot error (m), speed and command (m/s)."""

    vessel: str
    mode: str
    leg: str
    lag_s: float | None
    slot_error_m: float | None
    speed_mps: float
    commanded_mps: float | None


def _num(value: float | None, fmt: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, fmt)


def render_rows(rows: Sequence[TableRow], *, plan_time_s: float | None = None) -> list[str]:
    """The table's lines: a header, then one line a vessel."""
    head = ("vessel", "mode", "leg", "lag s", "slot m", "speed m/s", "cmd m/s")
    cells = [head] + [
        (r.vessel, r.mode, r.leg, _num(r.lag_s, "+.1f"), _num(r.slot_error_m, ".1f"),
         _num(r.speed_mps, ".2f"), _num(r.commanded_mps, ".2f"))
        for r in rows
    ]
    widths = [max(len(c[i]) for c in cells) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) if i < 3 else c.rjust(w)
                       for i, (c, w) in enumerate(zip(row, widths, strict=True)))
             for row in cells]
    if plan_time_s is not None:
        lines.insert(0, f"plan time {plan_time_s:.1f} s")
    return lines


class LiveTable:
    """Draws the table on ``out`` (see the module docstring)."""

    def __init__(self, out: TextIO, *, tty: bool, plain_every_s: float = 5.0) -> None:
        self._out = out
        self._tty = tty
        self._every = plain_every_s
        self._drawn = 0
        self._last = -math.inf

    def update(self, rows: Sequence[TableRow], *, plan_time_s: float | None = None,
               force: bool = False) -> None:
        """Redraw (TTY) or print (plain, when due or ``force``) the table."""
        lines = render_rows(rows, plan_time_s=plan_time_s)
        if self._tty:
            up = f"\x1b[{self._drawn}F\x1b[J" if self._drawn else ""
            self._out.write(up + "\n".join(lines) + "\n")
            self._drawn = len(lines)
        else:
            now = time.monotonic()
            if not force and now - self._last < self._every:
                return
            self._last = now
            self._out.write("\n".join(lines) + "\n")
        self._out.flush()

    def note(self, line: str) -> None:
        """Print ``line`` once, above the table."""
        if self._tty and self._drawn:
            self._out.write(f"\x1b[{self._drawn}F\x1b[J")
            self._drawn = 0
        self._out.write(line + "\n")
        self._out.flush()
