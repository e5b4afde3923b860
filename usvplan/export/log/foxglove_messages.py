"""Foxglove message payloads (JSON-ready dicts) and their schemas.

Every builder returns a dict that validates against the official Foxglove JSON
Schema named in its docstring (vendored in ``foxglove_schemas/``, from
foxglove-sdk ``schemas/jsonschema``) and holds only finite numbers. Times are
``{"sec", "nsec"}`` objects built from integer nanoseconds; ``bytes`` fields are
base64 strings. Geometry is in the chart's plane frame ``chart``: metres, x
east, y north, origin the grid's bottom-left corner (:mod:`usvplan.frames`).
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.export.palette import COORDINATION_RGB, LAND_RGB, RGB, WATER_RGB
from usvplan.frames import cells_to_xy_m
from usvplan.types import Grid, IterationRecord

Json = dict[str, Any]

CHART_FRAME = "chart"
AcoIterationSchemaName = "usvplan.AcoIteration"

# Foxglove enum values (official schemas).
LINE_STRIP = 0
DELETE_MATCHING_ID = 0
UINT8 = 1
FLOAT32 = 7


def official_schema(name: str) -> bytes:
    """The vendored official schema text of ``foxglove.<name>`` (e.g. ``"Grid"``), as bytes."""
    files = resources.files("usvplan.export.log").joinpath("foxglove_schemas")
    return files.joinpath(f"{name}.json").read_bytes()


def aco_iteration_schema() -> Json:
    """JSON Schema of ``usvplan.AcoIteration``, one colony iteration for the Plot panel.

    Kept inside what Foxglove's schema parser turns into field lists: an object
    of single-typed properties. Index fields are absent when no ant arrived.
    """
    number = {"type": "number"}
    integer = {"type": "integer"}
    return {
        "title": AcoIterationSchemaName,
        "description": "One LF-ACO colony iteration (paper Fig. 9): comprehensive index "
        "S = a*L + b*T (eq. 13) of the best ant and the mean over arrived ants",
        "type": "object",
        "properties": {
            "timestamp": {
                "type": "object",
                "title": "time",
                "properties": {
                    "sec": {"type": "integer", "minimum": 0},
                    "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
                },
                "description": "Synthetic clock: run start + iteration step",
            },
            "iteration": integer | {"description": "Iteration number as the planner counts it"},
            "best_index": number | {"description": "S of the iteration's best ant (eq. 13)"},
            "mean_index": number | {"description": "Mean S over the ants that arrived"},
            "best_length": number | {"description": "Length L of the best path, cell units"},
            "best_turns": integer | {"description": "Turns T of the best path"},
            "arrival_rate": number | {"description": "Share of ants that reached the goal"},
            "arrived": integer | {"description": "Ants that reached the goal"},
            "dead": integer | {"description": "Ants that died in a dead end"},
            "ants": integer | {"description": "Ants in the iteration"},
        },
        "required": ["timestamp", "iteration", "arrival_rate", "arrived", "dead", "ants"],
    }


def dumps(obj: object) -> bytes:
    """Strict JSON bytes (no NaN/Infinity: raises ``ValueError`` on a non-finite number)."""
    return json.dumps(obj, allow_nan=False, separators=(",", ":")).encode("utf-8")


def stamp(t_ns: int) -> Json:
    """A Foxglove time ``{sec, nsec}`` of integer nanoseconds since the Unix epoch."""
    if t_ns < 0:
        raise ValueError(f"time {t_ns} ns is before the epoch")
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def color(rgb: RGB, alpha: float = 1.0) -> Json:
    """A ``foxglove.Color`` from ``(r, g, b)`` in [0, 1]."""
    return {"r": float(rgb[0]), "g": float(rgb[1]), "b": float(rgb[2]), "a": float(alpha)}


def yaw_quaternion(yaw_rad: float) -> Json:
    """Rotation by ``yaw_rad`` about +z (counter-clockwise from +x, east) as a quaternion."""
    half = 0.5 * yaw_rad
    return {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}


def identity_pose(z_m: float = 0.0) -> Json:
    """A ``foxglove.Pose`` at ``(0, 0, z_m)`` with no rotation."""
    return {"position": {"x": 0.0, "y": 0.0, "z": float(z_m)}, "orientation": yaw_quaternion(0.0)}


def turning_points(cells_rc: ArrayLike) -> NDArray[np.int64]:
    """The cells of a path where its direction changes, plus both ends.

    A straight run of cells draws the same line as its two ends, so this thins
    a path for drawing without changing its shape.

    Examples
    --------
    >>> turning_points([[0, 0], [0, 1], [0, 2], [1, 3], [2, 4], [2, 5]]).tolist()
    [[0, 0], [0, 2], [2, 4], [2, 5]]
    """
    cells = np.asarray(cells_rc, dtype=np.int64).reshape(-1, 2)
    if len(cells) <= 2:
        return cells
    step = np.diff(cells, axis=0)
    keep = np.ones(len(cells), dtype=bool)
    keep[1:-1] = np.any(step[1:] != step[:-1], axis=1)
    return cells[keep]


def _points3(xy_m: NDArray[np.float64], z_m: float) -> list[Json]:
    """``foxglove.Point3`` list of finite plane points, rounded to the millimetre."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    xy = np.round(xy[np.isfinite(xy).all(axis=1)], 3)
    return [{"x": x, "y": y, "z": z_m} for x, y in xy.tolist()]


def line_strip(
    xy_m: NDArray[np.float64], rgb: RGB, *, thickness_px: float, z_m: float, alpha: float = 1.0
) -> Json:
    """A ``LinePrimitive`` LINE_STRIP through plane points, ``thickness_px`` screen pixels wide."""
    return {
        "type": LINE_STRIP,
        "pose": identity_pose(),
        "thickness": float(thickness_px),
        "scale_invariant": True,
        "points": _points3(xy_m, z_m),
        "color": color(rgb, alpha),
        "colors": [],
        "indices": [],
    }


def text_label(xy_m: Sequence[float], text: str, rgb: RGB, *, z_m: float) -> Json:
    """A ``TextPrimitive`` billboard label at a plane point, 14 px high."""
    pose = identity_pose(z_m)
    pose["position"]["x"] = round(float(xy_m[0]), 3)
    pose["position"]["y"] = round(float(xy_m[1]), 3)
    return {
        "pose": pose,
        "billboard": True,
        "font_size": 14.0,
        "scale_invariant": True,
        "color": color(rgb),
        "text": text,
    }


def scene_entity(
    entity_id: str,
    t_ns: int,
    *,
    lines: Iterable[Json] = (),
    texts: Iterable[Json] = (),
    metadata: Mapping[str, str] | None = None,
) -> Json:
    """A ``SceneEntity`` in frame ``chart`` that lives until replaced (same ``id``)."""
    return {
        "timestamp": stamp(t_ns),
        "frame_id": CHART_FRAME,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": k, "value": v} for k, v in (metadata or {}).items()],
        "arrows": [],
        "cubes": [],
        "spheres": [],
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": list(texts),
        "models": [],
    }


def scene_update(
    t_ns: int, *, entities: Iterable[Json] = (), delete_ids: Iterable[str] = ()
) -> Json:
    """A ``foxglove.SceneUpdate`` adding ``entities`` and deleting entities by id."""
    deletions = [
        {"timestamp": stamp(t_ns), "type": DELETE_MATCHING_ID, "id": i} for i in delete_ids
    ]
    return {"deletions": deletions, "entities": list(entities)}


_GRID_CELL = np.dtype(
    [
        ("land_fraction", "<f4"),
        ("occupancy", "u1"),
        ("coordination", "u1"),
        ("red", "u1"),
        ("green", "u1"),
        ("blue", "u1"),
        ("alpha", "u1"),
    ]
)


def grid_message(grid: Grid, t_ns: int, *, with_data: bool = True) -> Json:
    """The chart as a ``foxglove.Grid`` in frame ``chart``.

    The grid's corner (pose origin) is the plane frame's origin, the bottom-left
    corner of the chart; Foxglove's data rows run from y = 0 northwards, so the
    grid's rows (row 0 at the top) are written bottom row first.

    Each cell holds, little-endian, 10 bytes: ``land_fraction`` float32 (share
    of land before the expansion rate), ``occupancy`` uint8 (1 = obstacle),
    ``coordination`` uint8 (1 = T^h cell), and ``red``/``green``/``blue``/
    ``alpha`` uint8 chart colours (water, obstacle, T^h) for the 3D panel's
    RGBA colour mode. ``with_data=False`` leaves ``data`` empty
    (:func:`grid_message_json` adds it as bytes).
    """
    layout = _GRID_CELL.fields
    assert layout is not None
    fields = [
        {
            "name": name,
            "offset": int(layout[name][1]),
            "type": FLOAT32 if name == "land_fraction" else UINT8,
        }
        for name in _GRID_CELL.names or ()
    ]
    s = float(grid.cell_size_m)
    return {
        "timestamp": stamp(t_ns),
        "frame_id": CHART_FRAME,
        "pose": identity_pose(),
        "column_count": grid.cols,
        "cell_size": {"x": s, "y": s},
        "row_stride": grid.cols * _GRID_CELL.itemsize,
        "cell_stride": _GRID_CELL.itemsize,
        "fields": fields,
        "data": base64.b64encode(_grid_cells(grid)).decode("ascii") if with_data else "",
    }


def grid_message_json(grid: Grid, t_ns: int, encode: Callable[[Json], str]) -> bytes:
    """:func:`grid_message` as JSON text ``encode`` writes it, as UTF-8 bytes.

    The base64 data (no character of which JSON escapes) goes in as bytes, not
    through the encoder: on a chart of ten million cells it is a 130 MB string.
    """
    text = encode(grid_message(grid, t_ns, with_data=False))
    tail = '"data":""}'
    if not text.endswith(tail):
        raise ValueError(f"grid message ends {text[-20:]!r}, not with its data")  # a bug here
    data = base64.b64encode(_grid_cells(grid))
    return b"".join([text[:-2].encode("utf-8"), data, b'"}'])


def _grid_cells(grid: Grid) -> bytes:
    """The cells of :func:`grid_message`, bottom row first, as bytes."""
    occ = grid.occupancy[::-1]
    coord = grid.coordination[::-1] & ~occ
    land = np.nan_to_num(grid.land_fraction[::-1], nan=0.0, posinf=1.0, neginf=0.0)
    kind = occ.astype(np.uint8) * 2  # 0 water, 1 T^h cell, 2 obstacle
    kind[coord] = 1
    # occupancy, coordination, red, green, blue, alpha of each kind
    palette = np.array(
        [[0, 0, *_bytes(WATER_RGB), 255], [0, 1, *_bytes(COORDINATION_RGB), 255],
         [1, 0, *_bytes(LAND_RGB), 255]], dtype=np.uint8,
    )  # fmt: skip
    cells = np.empty((*occ.shape, _GRID_CELL.itemsize), dtype=np.uint8)
    cells[..., :4] = np.ascontiguousarray(land, dtype="<f4").view(np.uint8).reshape(*occ.shape, 4)
    cells[..., 4:] = palette[kind]
    return cells.tobytes()


def _bytes(rgb: RGB) -> list[int]:
    """A colour's channels as the bytes the chart is drawn in."""
    return [round(c * 255) for c in rgb]


def path_xy_m(cells_rc: ArrayLike, grid: Grid) -> NDArray[np.float64]:
    """Plane points (metres) of the turning points of a cell path (cell centres)."""
    return cells_to_xy_m(turning_points(cells_rc), grid.rows, grid.cell_size_m)


def aco_iteration(record: IterationRecord, t_ns: int) -> Json:
    """A ``usvplan.AcoIteration`` message; non-finite or missing values are left out."""
    msg: Json = {
        "timestamp": stamp(t_ns),
        "iteration": int(record.iteration),
        "arrival_rate": float(record.arrival_rate),
        "arrived": int(record.arrived),
        "dead": int(record.dead),
        "ants": int(record.ants),
    }
    for key in ("best_index", "mean_index", "best_length"):
        value = getattr(record, key)
        if value is not None and math.isfinite(value):
            msg[key] = float(value)
    if record.best_turns is not None:
        msg["best_turns"] = int(record.best_turns)
    return msg


def location_fix(
    t_ns: int,
    frame_id: str,
    lat_deg: float,
    lon_deg: float,
    *,
    heading_rad: float | None,
    speed_mps: float | None,
    rgb: RGB,
) -> Json:
    """A ``foxglove.LocationFix`` (covariance unknown).

    Parameters
    ----------
    heading_rad : float or None
        Course in the plane frame, radians counter-clockwise from east; written
        as Foxglove's heading, clockwise from north, in [0, 2π). The chart's y
        axis is taken as north (true for north-up charts).
    speed_mps : float or None
        Speed over ground, m/s; with the heading it gives the ENU velocity.
    """
    msg: Json = {
        "timestamp": stamp(t_ns),
        "frame_id": frame_id,
        "latitude": float(lat_deg),
        "longitude": float(lon_deg),
        "altitude": 0.0,
        "position_covariance": [0.0] * 9,
        "position_covariance_type": 0,
        "color": color(rgb),
    }
    if heading_rad is not None and math.isfinite(heading_rad):
        msg["heading"] = (0.5 * math.pi - heading_rad) % (2.0 * math.pi)
        if speed_mps is not None and math.isfinite(speed_mps):
            msg["velocity"] = {
                "x": speed_mps * math.cos(heading_rad),
                "y": speed_mps * math.sin(heading_rad),
                "z": 0.0,
            }
    return msg


def frame_transform(t_ns: int, child: str, x_m: float, y_m: float, yaw_rad: float) -> Json:
    """A ``foxglove.FrameTransform`` from ``chart`` to ``child`` at a plane pose."""
    return {
        "timestamp": stamp(t_ns),
        "parent_frame_id": CHART_FRAME,
        "child_frame_id": child,
        "translation": {"x": float(x_m), "y": float(y_m), "z": 0.0},
        "rotation": yaw_quaternion(yaw_rad if math.isfinite(yaw_rad) else 0.0),
    }


def log_message(t_ns: int, level: int, message: str, *, name: str = "usvplan") -> Json:
    """A ``foxglove.Log`` (``level`` 1 DEBUG ... 5 FATAL)."""
    return {
        "timestamp": stamp(t_ns),
        "level": int(level),
        "message": message,
        "name": name,
        "file": "",
        "line": 0,
    }


def geojson_message(features: Sequence[Json]) -> Json:
    """A ``foxglove.GeoJSON``: the FeatureCollection serialised to a string."""
    collection = {"type": "FeatureCollection", "features": list(features)}
    return {"geojson": dumps(collection).decode("utf-8")}


#: The encoder of :func:`dumps`, built once (``json.dumps`` with options builds one a call).
_TEXT = json.JSONEncoder(allow_nan=False, separators=(",", ":"))


class PoseText:
    """The JSON text of one vessel's LocationFix and FrameTransform messages, fast.

    A simulation logs tens of thousands of them; building each as a dict and
    encoding it took most of the log's time. These write the very bytes that
    ``dumps(location_fix(...))`` and ``dumps(frame_transform(...))`` give (same
    keys in the same order, numbers as ``repr``, as :mod:`json` writes finite
    floats and ints), a whole trace's columns at once: :meth:`fixes` and
    :meth:`transforms` format each column with one call, then join each message
    with one format; :meth:`fix` and :meth:`transform` are their one-message
    forms. ``tests/test_export_mcap_text.py`` holds them equal to the dict path.
    """

    __slots__ = ("_fix_head", "_fix_color", "_tf_head")

    def __init__(self, fix_head: str, fix_color: str, tf_head: str) -> None:
        self._fix_head = fix_head
        self._fix_color = fix_color
        self._tf_head = tf_head

    @classmethod
    def of(cls, name: str, rgb: tuple[float, float, float]) -> PoseText:
        """The fixed parts for vessel ``name`` drawn in ``rgb``."""
        frame = _TEXT.encode(name)
        return cls(
            f',"frame_id":{frame},"latitude":',
            ',"altitude":0.0,"position_covariance":[' + ",".join(["0.0"] * 9)
            + '],"position_covariance_type":0,"color":' + _TEXT.encode(color(rgb)),
            f',"parent_frame_id":{_TEXT.encode(CHART_FRAME)},"child_frame_id":{frame},'
            '"translation":{"x":',
        )  # fmt: skip

    def fix(self, t_ns: int, lat: float, lon: float, heading: float | None,
            speed: float | None) -> bytes:  # fmt: skip
        """The text of ``location_fix(t_ns, name, lat, lon, ...)`` for this vessel."""
        missing = math.nan
        return self.fixes([t_ns], [lat], [lon], [missing if heading is None else heading],
                          [missing if speed is None else speed])[0]  # fmt: skip

    def fixes(self, t_ns: ArrayLike, lat: ArrayLike, lon: ArrayLike, heading: ArrayLike,
              speed: ArrayLike) -> list[bytes]:  # fmt: skip
        """The texts of :meth:`fix` for columns of samples (non-finite heading/speed: none).

        Raises
        ------
        ValueError
            When a time is negative or a latitude/longitude is not finite.
        """
        h = np.asarray(heading, dtype=np.float64)
        v = np.asarray(speed, dtype=np.float64)
        tails = [""] * h.size
        has_heading = np.flatnonzero(np.isfinite(h))
        for i, text in zip(
            has_heading.tolist(),
            _reprs(np.remainder(0.5 * math.pi - h[has_heading], 2.0 * math.pi)),
            strict=True,
        ):
            tails[i] = f',"heading":{text}'
        moving = np.flatnonzero(np.isfinite(h) & np.isfinite(v))
        course = h[moving].tolist()
        vx = _reprs(v[moving] * np.array(list(map(math.cos, course)), dtype=np.float64))
        vy = _reprs(v[moving] * np.array(list(map(math.sin, course)), dtype=np.float64))
        for i, x, y in zip(moving.tolist(), vx, vy, strict=True):
            tails[i] += f',"velocity":{{"x":{x},"y":{y},"z":0.0}}'
        head, tail = self._fix_head, self._fix_color
        return [f'{stamp}{head}{a},"longitude":{b}{tail}{extra}}}'.encode("ascii")
                for stamp, a, b, extra in zip(_stamp_texts(t_ns), _reprs(lat), _reprs(lon),
                                              tails, strict=True)]  # fmt: skip

    def transform(self, t_ns: int, x_m: float, y_m: float, yaw_rad: float) -> bytes:
        """``dumps(frame_transform(t_ns, name, x_m, y_m, yaw_rad))``."""
        return self.transforms([t_ns], [x_m], [y_m], [yaw_rad])[0]

    def transforms(self, t_ns: ArrayLike, x_m: ArrayLike, y_m: ArrayLike,
                   yaw_rad: ArrayLike) -> list[bytes]:  # fmt: skip
        """The texts of :meth:`transform` for columns of poses (a non-finite yaw is 0).

        Raises
        ------
        ValueError
            When a time is negative or a position is not finite.
        """
        yaw = np.asarray(yaw_rad, dtype=np.float64)
        half = (0.5 * np.where(np.isfinite(yaw), yaw, 0.0)).tolist()
        qz = _reprs(np.array(list(map(math.sin, half)), dtype=np.float64))
        qw = _reprs(np.array(list(map(math.cos, half)), dtype=np.float64))
        head = self._tf_head
        return [(f'{stamp}{head}{x},"y":{y},"z":0.0}},"rotation":{{"x":0.0,"y":0.0,'
                 f'"z":{z},"w":{w}}}}}').encode("ascii")
                for stamp, x, y, z, w in zip(_stamp_texts(t_ns), _reprs(x_m), _reprs(y_m),
                                             qz, qw, strict=True)]  # fmt: skip


_INT64_MAX = 2**63 - 1


def _stamp_texts(t_ns: ArrayLike) -> list[str]:
    """``{"timestamp":{"sec":S,"nsec":N}`` of each time (integer ns), as :func:`stamp` gives.

    Raises
    ------
    ValueError
        When a time is negative (or not an integer below 2**63).
    """
    t = np.asarray(t_ns)
    if t.size and (t.dtype.kind not in "iu" or int(t.max()) > _INT64_MAX):
        raise ValueError(f"times must be integer nanoseconds below 2**63, got {t.max()!r}")
    t = t.astype(np.int64, copy=False)
    if t.size and int(t.min()) < 0:
        raise ValueError(f"time {int(t.min())} ns is before the epoch")
    sec, nsec = np.divmod(t, 1_000_000_000)
    return [f'{{"timestamp":{{"sec":{s},"nsec":{n}}}'
            for s, n in zip(sec.tolist(), nsec.tolist(), strict=True)]  # fmt: skip


def _reprs(values: ArrayLike) -> list[str]:
    """Finite floats as :mod:`json` writes them (``repr``); ValueError if one is not finite.

    Examples
    --------
    >>> _reprs([-0.0, 1e-300, 0.1])
    ['-0.0', '1e-300', '0.1']
    """
    column = np.asarray(values, dtype=np.float64).ravel()
    if not np.isfinite(column).all():
        bad = column[~np.isfinite(column)][0]
        raise ValueError(f"Out of range float values are not JSON compliant: {float(bad)!r}")
    return list(map(float.__repr__, column.tolist()))
