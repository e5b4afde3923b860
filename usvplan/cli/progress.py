"""Progress bars over colony iterations and chart rows, shown only after the first second."""

from __future__ import annotations

import sys
from types import TracebackType

from tqdm import tqdm

from usvplan.types import IterationRecord


class IterationProgress:
    """Context manager whose :meth:`update` advances a bar by one colony iteration."""

    def __init__(self, total: int, *, enabled: bool = True) -> None:
        self._bar = tqdm(
            total=total,
            unit="it",
            desc="LF-ACO",
            delay=1.0,
            file=sys.stderr,
            disable=not enabled,
            leave=False,
            dynamic_ncols=True,
        )

    def __enter__(self) -> IterationProgress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._bar.close()

    def update(self, record: IterationRecord) -> None:
        """Advance by one iteration and show its best length and arrival share."""
        best = "-" if record.best_length is None else f"{record.best_length:.2f}"
        self._bar.set_postfix_str(f"best {best}, arrived {record.arrival_rate:.0%}", refresh=False)
        self._bar.update(1)


class RowProgress:
    """Context manager whose :meth:`update` shows the chart's two passes over its rows."""

    def __init__(self, *, enabled: bool = True) -> None:
        self._bar = tqdm(
            total=0,
            unit="row",
            desc="chart",
            delay=1.0,
            file=sys.stderr,
            disable=not enabled,
            leave=False,
            dynamic_ncols=True,
        )

    def __enter__(self) -> RowProgress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._bar.close()

    def update(self, done: int, total: int) -> None:
        """Move the bar to ``done`` of ``total`` rows."""
        self._bar.total = total
        self._bar.update(done - self._bar.n)
