"""Save and load grids as ``.grid.npz`` (DESIGN.md, File contracts).

The file holds ``occupancy`` (uint8, 1 = obstacle after expansion and
clearance), ``land_fraction`` (float32, before the rate and clearance),
``coordination`` (uint8, the T^h cells of paper 2.1) and ``meta``, a JSON string
with :data:`FORMAT_VERSION`, the source file's name and SHA-256, rows, cols,
cell_px, cell_size_m, expansion_rate, clearance_m, crs, transform (the *cell*
transform, GDAL order) and the default start/goal cells (``[row, col]`` or null).

Optional, added without a version bump (older readers ignore them; grids without
them still load): an array ``shallow`` (uint8, 1 = obstacle only because the
water is shallower than the fleet's draft plus under-keel clearance), and in the
meta ``sources`` (every input file: role, kind, name, sha256, crs, layer) and
``depth_rule`` (``draft_m``, ``under_keel_m``, ``min_depth_m``, or null); and an array
``current_mps`` (float32, rows x cols x 2: the water's velocity east and north in m/s at each
cell centre, 0 on obstacles), whose source is a ``sources`` entry of role ``current``.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from usvplan.errors import GridFormatError
from usvplan.fileio import write_bytes_atomic
from usvplan.types import Cell, ChartSource, DepthRule, GeoRef, Grid

#: Name of the file format written into ``meta["format"]``.
FORMAT_NAME = "usvplan.grid"
#: Version of the ``.grid.npz`` layout; bump on any incompatible change.
FORMAT_VERSION = 1

_ARRAYS = ("occupancy", "land_fraction", "coordination", "meta")


def grid_meta(grid: Grid) -> dict[str, Any]:
    """The ``meta`` dictionary of ``grid`` as written to ``.grid.npz`` and ``summary.json``."""
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "source_name": grid.source_name,
        "source_sha256": grid.source_sha256,
        "rows": grid.rows,
        "cols": grid.cols,
        "cell_px": grid.cell_px,
        "cell_size_m": grid.cell_size_m,
        "expansion_rate": grid.expansion_rate,
        "clearance_m": grid.clearance_m,
        "crs": None if grid.georef is None else grid.georef.crs,
        "transform": None if grid.georef is None else list(grid.georef.transform),
        "default_start": _cell_json(grid.default_start),
        "default_goal": _cell_json(grid.default_goal),
        "sources": [_source_json(s) for s in grid.sources],
        "depth_rule": _depth_json(grid.depth_rule),
    }


def grid_to_bytes(grid: Grid) -> bytes:
    """The ``.grid.npz`` file of ``grid`` as bytes (compressed)."""
    buffer = io.BytesIO()
    arrays: dict[str, np.ndarray[Any, Any]] = {
        "occupancy": grid.occupancy.astype(np.uint8),
        "land_fraction": grid.land_fraction.astype(np.float32),
        "coordination": grid.coordination.astype(np.uint8),
        "meta": np.array(json.dumps(grid_meta(grid), sort_keys=True)),
    }
    if grid.shallow is not None:
        arrays["shallow"] = grid.shallow.astype(np.uint8)
    if grid.current_mps is not None:
        arrays["current_mps"] = grid.current_mps.astype(np.float32)
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


def save_grid(grid: Grid, path: str | Path) -> Path:
    """Write ``grid`` to ``path`` atomically (a reader never sees half a file).

    Raises
    ------
    OutputError
        When the folder cannot be written.
    """
    target = Path(path)
    write_bytes_atomic(target, grid_to_bytes(grid))
    return target


def load_grid(path: str | Path) -> Grid:
    """Read a ``.grid.npz`` written by :func:`save_grid`.

    Raises
    ------
    GridFormatError
        When the file is missing, not a grid file, of another format version
        (named in the message), or its arrays disagree with its meta.
    """
    p = Path(path)
    if not p.is_file():
        raise GridFormatError(p, "no such grid file (run `usvplan ingest CHART` first)")
    try:
        with np.load(p, allow_pickle=False) as npz:
            missing = [name for name in _ARRAYS if name not in npz.files]
            if missing:
                raise GridFormatError(
                    p, f"not a usvplan grid file (missing {', '.join(missing)}); re-run ingest"
                )
            meta_text = str(npz["meta"][()])
            occupancy = npz["occupancy"]
            land_fraction = npz["land_fraction"]
            coordination = npz["coordination"]
            shallow = npz["shallow"] if "shallow" in npz.files else None
            current = npz["current_mps"] if "current_mps" in npz.files else None
    except GridFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 - a damaged zip/deflate/npy raises a dozen kinds
        raise GridFormatError(
            p, f"not a readable .npz grid file ({type(exc).__name__}: {exc})"
        ) from None
    try:
        meta = json.loads(meta_text)
    except json.JSONDecodeError as exc:
        raise GridFormatError(p, f"grid meta is not valid JSON ({exc.msg})") from None
    if not isinstance(meta, dict):
        raise GridFormatError(p, "grid meta is not a JSON object")
    version = meta.get("format_version")
    if meta.get("format") != FORMAT_NAME or version != FORMAT_VERSION:
        raise GridFormatError(
            p,
            f"grid format {meta.get('format')!r} version {version!r} is incompatible: this "
            f"usvplan reads {FORMAT_NAME!r} version {FORMAT_VERSION}; re-run `usvplan ingest` "
            "on the chart",
        )
    return _grid_from(p, meta, occupancy, land_fraction, coordination, shallow, current)


def _grid_from(
    path: Path,
    meta: dict[str, Any],
    occupancy: np.ndarray[Any, Any],
    land_fraction: np.ndarray[Any, Any],
    coordination: np.ndarray[Any, Any],
    shallow: np.ndarray[Any, Any] | None,
    current: np.ndarray[Any, Any] | None = None,
) -> Grid:
    """Build the Grid, turning any inconsistency into a GridFormatError naming the file."""
    try:
        rows, cols = int(meta["rows"]), int(meta["cols"])
        if occupancy.shape != (rows, cols):
            raise ValueError(f"occupancy is {occupancy.shape}, meta says {rows}x{cols}")
        georef = None
        if meta.get("crs") is not None:
            transform = tuple(float(v) for v in meta["transform"])
            georef = GeoRef(str(meta["crs"]), transform)  # type: ignore[arg-type]
        cell_px = meta.get("cell_px")
        cell_size_m = float(meta["cell_size_m"])
        if not math.isfinite(cell_size_m):
            raise ValueError("cell_size_m is not finite")
        return Grid(
            occupancy=occupancy.astype(bool),
            land_fraction=land_fraction.astype(np.float32),
            coordination=coordination.astype(bool),
            cell_size_m=cell_size_m,
            cell_px=None if cell_px is None else float(cell_px),
            expansion_rate=float(meta["expansion_rate"]),
            clearance_m=float(meta["clearance_m"]),
            georef=georef,
            source_name=str(meta["source_name"]),
            source_sha256=str(meta["source_sha256"]),
            default_start=_cell_from(meta.get("default_start")),
            default_goal=_cell_from(meta.get("default_goal")),
            shallow=None if shallow is None else shallow.astype(bool),
            sources=tuple(_source_from(s) for s in meta.get("sources") or ()),
            depth_rule=_depth_from(meta.get("depth_rule")),
            current_mps=None if current is None else current.astype(np.float32),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise GridFormatError(path, f"grid file is inconsistent ({exc}); re-run ingest") from None


def _cell_json(cell: Cell | None) -> list[int] | None:
    return None if cell is None else [cell.row, cell.col]


def _cell_from(value: Any) -> Cell | None:
    if value is None:
        return None
    row, col = value
    return Cell(int(row), int(col))


def _source_json(source: ChartSource) -> dict[str, Any]:
    return {
        "role": source.role,
        "kind": source.kind,
        "name": source.name,
        "sha256": source.sha256,
        "crs": source.crs,
        "layer": source.layer,
    }


def _source_from(value: Any) -> ChartSource:
    if not isinstance(value, dict):
        raise ValueError("a source is not an object")
    crs, layer = value.get("crs"), value.get("layer")
    return ChartSource(
        role=str(value["role"]),
        kind=str(value["kind"]),
        name=str(value["name"]),
        sha256=str(value["sha256"]),
        crs=None if crs is None else str(crs),
        layer=None if layer is None else str(layer),
    )


def _depth_json(rule: DepthRule | None) -> dict[str, float] | None:
    if rule is None:
        return None
    return {
        "draft_m": rule.draft_m,
        "under_keel_m": rule.under_keel_m,
        "min_depth_m": rule.min_depth_m,
    }


def _depth_from(value: Any) -> DepthRule | None:
    if value is None:
        return None
    return DepthRule(float(value["draft_m"]), float(value["under_keel_m"]))
