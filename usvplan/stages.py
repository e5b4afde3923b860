"""Wall time of a run's named stages, for ``usvplan plan -v`` and the benchmarks.

A :class:`StageClock` is handed down a pipeline; each stage runs inside
``with clock.stage("name"):`` and the clock sums the seconds per name (a stage
entered twice adds up). The library never prints it: the CLI does, with ``-v``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass(slots=True)
class StageClock:
    """Seconds spent in each named stage, in the order stages were first entered."""

    times_s: dict[str, float] = field(default_factory=dict)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the body of the ``with`` block as (part of) stage ``name``."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.times_s[name] = self.times_s.get(name, 0.0) + time.perf_counter() - t0

    def add(self, other: dict[str, float]) -> None:
        """Add another clock's stages (for example the planner's) to this one."""
        for name, t_s in other.items():
            self.times_s[name] = self.times_s.get(name, 0.0) + t_s

    def table(self) -> str:
        """The stages as aligned ``name  seconds  share`` lines, then the total."""
        total = sum(self.times_s.values())
        width = max((len(n) for n in self.times_s), default=5)
        lines = [
            f"  {name:<{width}}  {t_s:8.3f} s  {100 * t_s / total if total else 0:5.1f} %"
            for name, t_s in self.times_s.items()
        ]
        lines.append(f"  {'total':<{width}}  {total:8.3f} s")
        return "\n".join(lines)
