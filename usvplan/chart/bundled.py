"""The charts shipped with usvplan (package ``usvplan.bundled_charts``, folder ``charts/``).

- the default chart ``yangtze_fig15.png``: the paper's Fig. 15 Yangtze e-map
  redrawn (510x510 px, 170x170 cells at 3 px): two bends, islands on the way and
  a narrows the triangle passes single file, with a world file and a default
  leader start and goal;
- ``yangtze_wuhan.png``: the Yangtze-style e-map at Wuhan of the paper's Table 6
  (483x483 px: 49, 97 and 161 cells a side at 10, 5 and 3 px);
- text grids after the paper's experiments: ``paper_20x20``, ``paper_40x40``
  (Table 3), ``formation_1_open`` ... ``formation_4_narrow`` (Table 4),
  ``paper_10x10`` (Table 5), each with a start/goal sidecar;
- three Moving AI benchmark maps under ``movingai/`` (with their ``.scen`` files);
- ``ingested/yangtze_fig15.grid.npz``: the default chart's grid at its defaults,
  so a run on it need not load OpenCV and re-ingest it each time (used only while
  its recorded SHA-256 is the chart's; ``tests/test_chart_bundled_grid.py`` holds
  it equal to a fresh ingest).
"""

from __future__ import annotations

import hashlib
from importlib.resources import as_file, files
from pathlib import Path

from usvplan.errors import ParameterError
from usvplan.types import Grid

#: File name of the bundled default chart (the paper's Fig. 15 redrawn).
DEFAULT_CHART = "yangtze_fig15.png"
#: File name of the Table 6 chart (paper 6.4), kept for the benchmarks.
YANGTZE_WUHAN_CHART = "yangtze_wuhan.png"
#: The charts' granularity and expansion rate: 3 px a cell at R = 5 % gives 170x170
#: cells of 24 m on the default chart, and 161x161 on the Table 6 chart (its map 4).
DEFAULT_CELL_PX = 3
DEFAULT_EXPANSION_RATE = 0.05

_MAP_SUFFIXES = (".txt", ".map")
#: Folder (beside the charts) of bundled charts' grids ingested at the defaults.
INGESTED_DIR = "ingested"


def bundled_dir() -> Path:
    """The folder holding the bundled charts (a real folder: installs are unzipped)."""
    root = files("usvplan.bundled_charts")
    with as_file(root) as path:
        return Path(path)


def default_chart_path() -> Path:
    """Path of the bundled default chart image (its ``.pgw`` and ``.json`` lie beside it)."""
    return bundled_dir() / DEFAULT_CHART


def default_grid() -> Grid:
    """The bundled default chart ingested with its defaults (3 px cells, R = 0.05): 170x170."""
    return bundled_chart_grid(DEFAULT_CHART)


def bundled_chart_path(name: str) -> Path:
    """Path of a bundled chart image by file name, e.g. ``YANGTZE_WUHAN_CHART``.

    Raises
    ------
    ParameterError
        When no such chart image is bundled (the message lists them).
    """
    root = bundled_dir()
    path = root / name
    if path.suffix.lower() == ".png" and path.is_file():
        return path
    images = sorted(p.name for p in root.glob("*.png") if not p.name.endswith(".grid.png"))
    raise ParameterError(f"no bundled chart {name!r}; bundled charts: {', '.join(images)}")


def bundled_chart_grid(name: str) -> Grid:
    """A bundled chart ingested at 3 px a cell and R = 0.05 (its sidecar's start and goal).

    The grid shipped in :data:`INGESTED_DIR` when there is one for this very
    chart image (same SHA-256), else a fresh ingest.
    """
    path = bundled_chart_path(name)
    shipped = shipped_grid_path(name)
    if shipped.is_file():
        from usvplan.chart.store import load_grid

        grid = load_grid(shipped)
        if grid.source_sha256 == hashlib.sha256(path.read_bytes()).hexdigest():
            return grid
    return ingest_bundled_chart(name)


def ingest_bundled_chart(name: str) -> Grid:
    """A bundled chart ingested afresh at its defaults (what :data:`INGESTED_DIR` ships)."""
    from usvplan.chart.ingest import ingest_chart  # loads OpenCV and scikit-image

    return ingest_chart(
        bundled_chart_path(name), cell_px=DEFAULT_CELL_PX, expansion_rate=DEFAULT_EXPANSION_RATE
    ).grid


def shipped_grid_path(name: str) -> Path:
    """Where the ingested grid of bundled chart ``name`` ships (it may be absent)."""
    return bundled_dir() / INGESTED_DIR / f"{Path(name).stem}.grid.npz"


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
    raise ParameterError(f"no bundled map {name!r}; bundled maps: {', '.join(bundled_map_names())}")
