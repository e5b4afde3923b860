"""Turn command-line inputs into library values: which grid, which fleet, which cells."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from usvplan.errors import InputFileError, ParameterError, PlanningError
from usvplan.types import Cell, Formation, Grid, LatLon

GRID_SUFFIX = ".grid.npz"


@dataclass(frozen=True, slots=True)
class ResolvedGrid:
    """The grid to plan on, where it came from, and a note for the user (or "")."""

    grid: Grid
    stem: str
    chart_path: Path | None
    note: str


def _stem(path: Path) -> str:
    name = path.name
    return name[: -len(GRID_SUFFIX)] if name.endswith(GRID_SUFFIX) else path.stem


def resolve_grid(path: Path | None, *, search_dir: Path = Path("charts")) -> ResolvedGrid:
    """The grid named on the command line, else the newest in ``charts/``, else the default.

    A path that is not a ``.grid.npz`` is ingested with default settings.
    """
    # each branch imports only the reader it uses (the chart readers load OpenCV and
    # scikit-image), so a mistyped path is refused at once
    if path is not None:
        if not path.exists():
            raise InputFileError(path, "no such file")
        if path.name.endswith(GRID_SUFFIX):
            from usvplan.chart.store import load_grid

            return ResolvedGrid(load_grid(path), _stem(path), None, "")
        from usvplan.chart.ingest import ingest_chart

        result = ingest_chart(path)
        return ResolvedGrid(result.grid, _stem(path), path, "")
    found = sorted(search_dir.glob(f"*{GRID_SUFFIX}"), key=lambda p: p.stat().st_mtime)
    if found:
        from usvplan.chart.store import load_grid

        newest = found[-1]
        return ResolvedGrid(load_grid(newest), _stem(newest), None, f"using {newest}")
    from usvplan.chart.bundled import default_chart_path, default_grid

    chart = default_chart_path()
    return ResolvedGrid(
        default_grid(),
        _stem(chart),
        chart,
        f"using the bundled default chart {chart.name}",
    )


def load_formation(name_or_path: str) -> Formation:
    """A bundled formation by name, or one read from a fleet JSON file."""
    from usvplan.plan.formation import BUNDLED_FORMATIONS, formation_by_name, formation_from_json

    path = Path(name_or_path)
    if name_or_path.lower().endswith(".json") or (path.exists() and path.is_file()):
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputFileError(path, "no such fleet file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputFileError(path, f"cannot read the fleet file ({exc})") from None
        return formation_from_json(text, source=str(path))
    if name_or_path not in BUNDLED_FORMATIONS:
        names = ", ".join(BUNDLED_FORMATIONS)
        raise ParameterError(f"unknown fleet {name_or_path!r}: use one of {names} or a JSON file")
    return formation_by_name(name_or_path)


def _cell_of(grid: Grid, which: str, pos: LatLon | None, cell: Cell | None) -> Cell:
    if cell is not None:
        return cell
    if pos is not None:
        if grid.georef is None:
            raise ParameterError(
                f"--{which} LAT,LON needs a geo-referenced grid; {grid.source_name} has none, "
                f"use --{which}-cell ROW,COL"
            )
        from usvplan.frames import GeoFrame  # pyproj: only for a LAT,LON

        found = GeoFrame.for_grid(grid).latlon_to_cell(pos)
        if not grid.contains(found):
            raise PlanningError(
                f"{which} {pos.lat_deg:.6f},{pos.lon_deg:.6f} lies off the chart "
                f"{grid.source_name} (cell {found.row},{found.col} of {grid.rows}x{grid.cols})"
            )
        return found
    default = grid.default_start if which == "start" else grid.default_goal
    if default is None:
        raise ParameterError(
            f"{grid.source_name} has no default {which}: give --{which}-cell ROW,COL"
            + (f" or --{which} LAT,LON" if grid.georef is not None else "")
        )
    return default


def resolve_endpoints(
    grid: Grid,
    start: LatLon | None,
    start_cell: Cell | None,
    goal: LatLon | None,
    goal_cell: Cell | None,
) -> tuple[Cell, Cell]:
    """The leader's start and goal cells from the options or the chart's defaults.

    Raises
    ------
    PlanningError
        When the grid's depth rule leaves either in shallow water (the message
        names the nearest deep-enough cell).
    """
    cells = _cell_of(grid, "start", start, start_cell), _cell_of(grid, "goal", goal, goal_cell)
    if any(grid.is_shallow(cell) for cell in cells):  # only a depth survey makes shallow cells
        from usvplan.chart.gis.depth import check_not_shallow  # loads OpenCV and pyproj

        for which, cell in zip(("start", "goal"), cells, strict=True):
            check_not_shallow(grid, cell, which)
    return cells


def default_run_dir(base: Path, stem: str, fleet: str, seed: int) -> Path:
    """``base/STEM-FLEET-seedN``, numbered ``-2``, ``-3``... when taken."""
    safe = "".join(
        ch if ch.isalnum() or ch in "-_." else "_" for ch in f"{stem}-{fleet}-seed{seed}"
    )
    candidate = base / safe
    number = 2
    while candidate.exists():
        candidate = base / f"{safe}-{number}"
        number += 1
    return candidate
