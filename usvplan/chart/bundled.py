"""The charts shipped with usvplan (package ``usvplan.bundled_charts``, folder ``charts/``).

- the default chart: a Yangtze-style atlas e-map at Wuhan (paper 6.4), 483x483 px
  with a world file and a default leader start and goal;
- text grids after the paper's experiments: ``paper_20x20``, ``paper_40x40``
  (Table 3), ``formation_1_open`` ... ``formation_4_narrow`` (Table 4),
  ``paper_10x10`` (Table 5), each with a start/goal sidecar;
- three Moving AI benchmark maps under ``movingai/`` (with their ``.scen`` files).
"""

from __future__ import annotations

from importlib.resources import as_file, files
from pathlib import Path

from usvplan.chart.ingest import ingest_chart
from usvplan.errors import ParameterError
from usvplan.types import Grid

#: File name of the bundled default chart.
DEFAULT_CHART = "yangtze_wuhan.png"
#: The default chart's granularity and expansion rate: 3 px a cell at R = 5 % gives
#: 161x161 cells, the paper's Table 6 map 4.
DEFAULT_CELL_PX = 3
DEFAULT_EXPANSION_RATE = 0.05

_MAP_SUFFIXES = (".txt", ".map")


def bundled_dir() -> Path:
    """The folder holding the bundled charts (a real folder: installs are unzipped)."""
    root = files("usvplan.bundled_charts")
    with as_file(root) as path:
        return Path(path)


def default_chart_path() -> Path:
    """Path of the bundled default chart image (its ``.pgw`` and ``.json`` lie beside it)."""
    return bundled_dir() / DEFAULT_CHART


def default_grid() -> Grid:
    """The bundled default chart ingested with its defaults (3 px cells, R = 0.05): 161x161."""
    return ingest_chart(
        default_chart_path(), cell_px=DEFAULT_CELL_PX, expansion_rate=DEFAULT_EXPANSION_RATE
    ).grid


def bundled_map_names() -> list[str]:
    """Names of the bundled text grids (without suffix), Moving AI ones as ``movingai/NAME``."""
    root = bundled_dir()
    names = [p.stem for p in root.iterdir() if p.suffix in _MAP_SUFFIXES]
    movingai = root / "movingai"
    if movingai.is_dir():
        names += [f"movingai/{p.stem}" for p in movingai.iterdir() if p.suffix == ".map"]
    return sorted(names)


def bundled_map_path(name: str) -> Path:
    """Path of a bundled text grid by name, e.g. ``"paper_40x40"`` or ``"movingai/arena"``.

    Raises
    ------
    ParameterError
        When there is no such bundled map (the message lists the names).
    """
    root = bundled_dir()
    stem = name.removesuffix(".txt").removesuffix(".map")
    for suffix in _MAP_SUFFIXES:
        candidate = root / f"{stem}{suffix}"
        if candidate.is_file():
            return candidate
    raise ParameterError(
        f"no bundled map {name!r}; bundled maps: {', '.join(bundled_map_names())}"
    )
