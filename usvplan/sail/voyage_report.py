"""``usvplan report``'s work: a voyage MCAP into figures and a few lines of figures.

Writes beside the log (or into ``out_dir``) ``STEM-tracks.png`` (planned vs
actual tracks), ``STEM-lag.png`` (lag over plan time per vessel) and
``STEM-formation.png`` (formation error over the leader's plan time, with the
formation error of the missions themselves sailed exactly on the clock when the
run folder beside the log can be read). A log cut short (its writer killed) is
drawn up to where it ends, and a line says so.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from usvplan.errors import UsvplanError
from usvplan.export.figures.voyage import formation_error_figure, lag_figure, tracks_figure
from usvplan.sail.plan_clock import scheduled_formation_errors_m
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.voyage_read import VoyageRecord, read_voyage

LOG = logging.getLogger(__name__)

__all__ = ["VoyageReport", "report_voyage"]


@dataclass(frozen=True, slots=True)
class VoyageReport:
    """The figures written and the lines to print."""

    record: VoyageRecord
    figures: tuple[Path, ...]
    lines: tuple[str, ...]


def _baseline(record: VoyageRecord) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    try:
        plan = load_voyage_plan(record.path.parent, [v.name for v in record.vessels])
    except UsvplanError as exc:
        LOG.info("no planned formation error beside the voyage: %s", exc)
        return None
    if plan.formation is None:
        return None
    end = max(t.end_t_s for t in plan.tracks)
    t = np.arange(0.0, end + 1.0, 1.0)
    return t, scheduled_formation_errors_m(plan.tracks, plan.formation, t)


def report_voyage(path: str | Path, *, out_dir: str | Path | None = None,
                  tolerance_s: float | None = None) -> VoyageReport:
    """Read a voyage log and write its three figures (see the module docstring).

    Raises
    ------
    InputFileError
        When the log cannot be read.
    """
    record = read_voyage(path)
    folder = record.path.parent if out_dir is None else Path(out_dir)
    stem = record.path.stem
    names = [v.name for v in record.vessels]
    title = f"{record.path.name} ({record.status})"
    figures = [
        tracks_figure(folder / f"{stem}-tracks.png", names,
                      [v.actual_latlon for v in record.vessels],
                      [v.planned_latlon for v in record.vessels], title=title),
        lag_figure(folder / f"{stem}-lag.png", names, [v.plan_time_s for v in record.vessels],
                   [v.lag_s for v in record.vessels], tolerance_s=tolerance_s, title=title),
    ]
    lines = [f"{record.path}: voyage {record.status}, {len(names)} vessels"]
    if record.cut_short:
        lines.append(f"  the log was cut short: it ends {record.log_span_s:.1f} s in, without "
                     "its end record (the run was killed or lost power); read up to its last "
                     "whole chunk (`mcap recover` rewrites it whole)")
    for v in record.vessels:
        if len(v.lag_s):
            lines.append(f"  {v.name:<12} lag mean {np.mean(v.lag_s):+.1f} s, largest "
                         f"{v.lag_s[np.argmax(np.abs(v.lag_s))]:+.1f} s over "
                         f"{v.plan_time_s[-1]:.0f} s of plan time")
    if len(record.formation_error_m):
        base = _baseline(record)
        figures.append(formation_error_figure(
            folder / f"{stem}-formation.png", record.fleet_time_s, record.formation_error_m,
            planned_t_s=None if base is None else base[0],
            planned_error_m=None if base is None else base[1], title=title))
        planned = "" if base is None else f" (the missions on the clock: max {base[1].max():.1f} m)"
        lines.append(f"  formation error mean {np.mean(record.formation_error_m):.1f} m, max "
                     f"{np.max(record.formation_error_m):.1f} m{planned}")
    lines += [f"  hold: {h}" for h in record.holds]
    lines.append("wrote " + ", ".join(str(f) for f in figures))
    return VoyageReport(record, tuple(figures), tuple(lines))


