"""The batch's summary table: one CSV row a mission, its outcome and its figures."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

from usvplan.batch.mission import MissionMetrics, MissionResult
from usvplan.fileio import write_text_atomic

METRIC_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(MissionMetrics))
COLUMNS: tuple[str, ...] = ("row", "status", "reason", "run_dir", *METRIC_COLUMNS)


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def summary_csv(results: Sequence[tuple[int, MissionResult]]) -> str:
    """The table's text: a header, then ``(row number, result)`` in the order given."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row, result in results:
        metrics = result.metrics
        values = [getattr(metrics, name) if metrics else None for name in METRIC_COLUMNS]
        writer.writerow(
            [row, result.status.value, result.reason, result.run_dir, *map(_cell, values)]
        )
    return buffer.getvalue()


def write_summary_csv(path: Path, results: Sequence[tuple[int, MissionResult]]) -> None:
    """Write :func:`summary_csv` to ``path`` atomically."""
    write_text_atomic(path, summary_csv(results))
