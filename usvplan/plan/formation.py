"""Formations: the followers' desired angle and distance to the leader (paper 4.1, eq. 18-19).

A follower's ideal place (eq. 19) is ``P_f = P_1 - l_d * (cos(φ_d + θ), sin(φ_d + θ))``
with ``P_1`` the leader and θ the formation heading (eq. 18). We keep eq. 19's
minus sign, so ``φ_d = 0`` puts a follower straight *behind* the leader,
``φ_d = -π/4`` behind on its left (port) and ``φ_d = +π/4`` behind on its right
(starboard); ``φ_d = ∓π/2`` is abreast.

The paper's triangle (6.2, 6.5) quotes φ_d = 5/4 π and −1/4 π with l_d = 1. Under
eq. 19 as printed, −π/4 is behind-left but 5/4 π lands *ahead*-left; the
start positions of 6.2 (leader (1.5, 1.5), followers (0.5, 1.5) and (1.5, 0.5),
heading 45°) put both followers behind, at −π/4 and +π/4. 5/4 π is +π/4 read
with the opposite sign of eq. 19 (5/4 π − π). So our ``triangle`` is −π/4, +π/4.

Two frames (DESIGN.md, Formation control):

- ``"chart"``: fixed offsets, eq. 19 with one θ for the whole run (the paper's
  grid planning, its section 4.1 adjustments 1-3; we take θ as the bearing from
  the leader's start to its goal, which for Table 4 gives exactly the paper's
  offsets (−1, 0) and (0, −1) cells);
- ``"heading"``: θ follows the leader (eq. 18), measured over a window of its
  moves so that the zig-zag of a grid path does not swing the formation.

Offsets are in the plane frame (x east, y north), in units of the formation
spacing until scaled; :func:`slot_offsets_rc` turns them into whole-cell
offsets (rows down, columns right).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usvplan.errors import InputFileError, ParameterError
from usvplan.types import FollowerSlot, Formation

FrameName = Literal["heading", "chart"]

MAX_FOLLOWERS = 7
"""At most 8 vessels in a fleet (issue 4: 2-8 vessels)."""

_Q = math.pi / 4.0


def _single() -> Formation:
    return Formation("single", ())


def _triangle() -> Formation:
    return Formation(
        "triangle",
        (FollowerSlot("follower1", -_Q, 1.0), FollowerSlot("follower2", _Q, 1.0)),
    )


def _line() -> Formation:
    return Formation(
        "line",
        (FollowerSlot("port", -2 * _Q, 1.0), FollowerSlot("starboard", 2 * _Q, 1.0)),
    )


def _column() -> Formation:
    return Formation(
        "column",
        (FollowerSlot("follower1", 0.0, 1.0), FollowerSlot("follower2", 0.0, 2.0)),
    )


def _echelon() -> Formation:
    return Formation(
        "echelon",
        (FollowerSlot("follower1", _Q, 1.0), FollowerSlot("follower2", _Q, 2.0)),
    )


def _vee() -> Formation:
    return Formation(
        "vee",
        (
            FollowerSlot("port1", -_Q, 1.0),
            FollowerSlot("starboard1", _Q, 1.0),
            FollowerSlot("port2", -_Q, 2.0),
            FollowerSlot("starboard2", _Q, 2.0),
        ),
    )


def _diamond() -> Formation:
    return Formation(
        "diamond",
        (
            FollowerSlot("port", -_Q, 1.0),
            FollowerSlot("starboard", _Q, 1.0),
            FollowerSlot("tail", 0.0, math.sqrt(2.0)),
        ),
    )


_BUILDERS: dict[str, Callable[[], Formation]] = {
    "single": _single,
    "triangle": _triangle,
    "line": _line,
    "column": _column,
    "echelon": _echelon,
    "vee": _vee,
    "diamond": _diamond,
}

BUNDLED_FORMATIONS: tuple[str, ...] = tuple(_BUILDERS)
"""Names of the bundled formations, in the order ``usvplan fleets`` lists them."""

DESCRIPTIONS: dict[str, str] = {
    "single": "one vessel, no followers",
    "triangle": "the paper's three vessels: two followers behind on both sides (φ_d = ∓45°)",
    "line": "line abreast: one follower on each side of the leader (φ_d = ∓90°)",
    "column": "single file: two followers straight behind (φ_d = 0°, l_d = 1, 2)",
    "echelon": "echelon right: two followers on a diagonal behind-right (φ_d = 45°)",
    "vee": "five vessels in a V: two followers on each side (φ_d = ∓45°, l_d = 1, 2)",
    "diamond": "four vessels: two behind on each side and one astern (l_d = √2)",
}


def formation_by_name(name: str) -> Formation:
    """A bundled formation.

    Raises
    ------
    ParameterError
        When ``name`` is not one of :data:`BUNDLED_FORMATIONS`.

    Examples
    --------
    >>> [f.name for f in formation_by_name("triangle").followers]
    ['follower1', 'follower2']
    """
    try:
        return _BUILDERS[name]()
    except KeyError:
        raise ParameterError(
            f"unknown formation {name!r}: use one of {', '.join(BUNDLED_FORMATIONS)} "
            "or a fleet JSON file"
        ) from None


# --- JSON fleet files ---------------------------------------------------------------------------


def _field(obj: dict[str, Any], key: str, where: str, source: str) -> Any:
    if key not in obj:
        raise InputFileError(source, f"{where} lacks the field {key!r}")
    return obj[key]


def _number(value: Any, where: str, source: str, *, positive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputFileError(source, f"{where} is {value!r}, not a finite number")
    if positive and value <= 0:
        raise InputFileError(source, f"{where} is {value!r}; it must be > 0")
    return float(value)


def _name(value: Any, where: str, source: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InputFileError(source, f"{where} is {value!r}, not a non-empty name")
    return value.strip()


def formation_from_json(text: str, source: str = "<fleet JSON>") -> Formation:
    """A formation read from a fleet JSON document.

    Parameters
    ----------
    text : str
        The document::

            {"name": "wedge",
             "leader": {"name": "lead", "max_speed_mps": 1.2},        (optional)
             "followers": [{"name": "port", "angle_deg": -45, "distance": 1,
                            "max_speed_mps": 1.2}, ...]}

        ``angle_deg`` is φ_d in degrees and ``distance`` l_d in units of the
        formation spacing (paper eq. 19, our sign: 0 is straight behind, negative
        to port); ``max_speed_mps`` is optional (1.2 m/s, paper 6.5).
    source : str
        The file name, for messages.

    Raises
    ------
    InputFileError
        When the text is not JSON or a field is missing or wrong; the message
        names the file and the field.
    """
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        problem = f"is not valid JSON ({exc.msg} at line {exc.lineno})"
        raise InputFileError(source, problem) from None
    if not isinstance(doc, dict):
        raise InputFileError(source, "a fleet file must hold a JSON object")
    name = _name(doc.get("name", "custom"), "name", source)
    leader = doc.get("leader", {})
    if not isinstance(leader, dict):
        raise InputFileError(source, "leader must be an object with name and max_speed_mps")
    leader_name = _name(leader.get("name", "leader"), "leader.name", source)
    leader_speed = _number(
        leader.get("max_speed_mps", 1.2), "leader.max_speed_mps", source, positive=True
    )
    followers = _field(doc, "followers", "the fleet file", source)
    if not isinstance(followers, list):
        raise InputFileError(source, "followers must be a list of objects")
    if len(followers) > MAX_FOLLOWERS:
        raise InputFileError(
            source, f"has {len(followers)} followers; at most {MAX_FOLLOWERS} (8 vessels) allowed"
        )
    slots: list[FollowerSlot] = []
    for k, item in enumerate(followers):
        where = f"followers[{k}]"
        if not isinstance(item, dict):
            raise InputFileError(source, f"{where} is not an object")
        fname = _name(_field(item, "name", where, source), f"{where}.name", source)
        angle = _number(_field(item, "angle_deg", where, source), f"{where}.angle_deg", source,
                        positive=False)
        dist = _number(_field(item, "distance", where, source), f"{where}.distance", source,
                       positive=True)
        speed = _number(item.get("max_speed_mps", 1.2), f"{where}.max_speed_mps", source,
                        positive=True)
        slots.append(FollowerSlot(fname, math.radians(angle), dist, speed))
    names = [leader_name, *(s.name for s in slots)]
    if len(set(names)) != len(names):
        raise InputFileError(source, f"vessel names repeat: {names}")
    offsets = slot_offsets(Formation(name, tuple(slots), leader_name, leader_speed), 0.0)
    for i in range(len(slots)):
        for j in range(i + 1, len(slots)):
            if float(np.hypot(*(offsets[i] - offsets[j]))) < 0.5:
                raise InputFileError(
                    source,
                    f"followers[{i}] ({slots[i].name}) and followers[{j}] ({slots[j].name}) are "
                    "less than half a spacing apart; give them different angle_deg or distance",
                )
    return Formation(name, tuple(slots), leader_name, leader_speed)


def formation_to_dict(formation: Formation) -> dict[str, Any]:
    """The fleet JSON document of ``formation`` (inverse of :func:`formation_from_json`)."""
    return {
        "name": formation.name,
        "leader": {"name": formation.leader_name, "max_speed_mps": formation.leader_max_speed_mps},
        "followers": [
            {
                "name": s.name,
                "angle_deg": math.degrees(s.angle_rad),
                "distance": s.distance,
                "max_speed_mps": s.max_speed_mps,
            }
            for s in formation.followers
        ],
    }


# --- geometry -----------------------------------------------------------------------------------


def slot_offsets(formation: Formation, heading_rad: ArrayLike) -> NDArray[np.float64]:
    """Plane offsets of every follower's slot from the leader (eq. 19), in spacings.

    Parameters
    ----------
    formation : Formation
        The fleet shape.
    heading_rad : float or (n,) float
        Formation heading θ (eq. 18), radians counter-clockwise from east.

    Returns
    -------
    (F, 2) or (n, F, 2) float
        ``-l_d * (cos(φ_d + θ), sin(φ_d + θ))`` as (x east, y north), in units of
        the spacing (multiply by the spacing in metres or cells).

    Examples
    --------
    >>> np.round(slot_offsets(formation_by_name("triangle"), math.pi / 4), 6) + 0.0
    array([[-1.,  0.],
           [ 0., -1.]])
    """
    theta = np.asarray(heading_rad, dtype=np.float64)
    phi = np.array([s.angle_rad for s in formation.followers], dtype=np.float64)
    dist = np.array([s.distance for s in formation.followers], dtype=np.float64)
    ang = theta[..., None] + phi
    return np.stack([-dist * np.cos(ang), -dist * np.sin(ang)], axis=-1)


def formation_error_m(
    formation: Formation, leader_xy_m: NDArray[np.float64], follower_xy_m: NDArray[np.float64],
    headings_rad: NDArray[np.float64], spacing_m: float,
) -> NDArray[np.float64]:  # fmt: skip
    """Distance of each follower from its ideal eq. 19 point, metres.

    Parameters
    ----------
    leader_xy_m : (k, 2) float
        The leader's positions (plane metres) at k instants.
    follower_xy_m : (k, F, 2) float
        The followers' positions at the same instants.
    headings_rad : (k,) float
        The formation heading θ at each instant.
    spacing_m : float
        The formation spacing (l_d = 1), metres.

    Returns
    -------
    (k, F) float
    """
    ideal = leader_xy_m[:, None, :] + slot_offsets(formation, headings_rad) * spacing_m
    d = follower_xy_m - ideal
    return np.hypot(d[..., 0], d[..., 1])


def leader_headings(
    leader_cells_rc: ArrayLike,
    *,
    frame: FrameName,
    window: int,
    chart_heading_rad: float,
) -> NDArray[np.float64]:
    """The formation heading θ at every cell of the leader's path (eq. 18), radians.

    Parameters
    ----------
    leader_cells_rc : (n, 2) int
        The leader's path, one distinct cell per move (row, col).
    frame : {"heading", "chart"}
        ``"chart"`` gives ``chart_heading_rad`` everywhere (fixed offsets).
        ``"heading"`` gives, at path index k, the bearing of the leader's
        displacement from index ``k - window`` to ``k + window`` (clamped to the
        path), so a grid zig-zag does not swing the formation.
    window : int
        Half-width of the window, in moves (>= 1).
    chart_heading_rad : float
        The fixed heading, and the fallback for a path of one cell.

    Returns
    -------
    (n,) float
        θ, counter-clockwise from east (plane frame: rows grow southward).
    """
    cells = np.asarray(leader_cells_rc, dtype=np.float64).reshape(-1, 2)
    n = cells.shape[0]
    if frame == "chart" or n < 2:
        return np.full(n, float(chart_heading_rad))
    if frame != "heading":
        raise ParameterError(f"formation frame {frame!r} is not 'heading' or 'chart'")
    if window < 1:
        raise ParameterError(f"heading window must be >= 1 move, got {window}")
    k = np.arange(n)
    lo = np.clip(k - window, 0, n - 1)
    hi = np.clip(k + window, 0, n - 1)
    d = cells[hi] - cells[lo]
    # plane frame: x = col, y = -row
    return np.arctan2(-d[:, 0], d[:, 1])


#: Cells :func:`_assign_cells` gave, by the exact bytes of its input: a colony asks for the
#: same few headings' slots thousands of times (a triangle on the bundled chart: 2217 calls,
#: 131 distinct inputs, 0.5 s), and the answer depends on those floats alone.
_ASSIGNED: dict[bytes, NDArray[np.int64]] = {}
_ASSIGNED_MAX = 65536


def _assign_cells(ideal_rc: NDArray[np.float64]) -> NDArray[np.int64]:
    """:func:`_nearest_free_cells`, remembered for inputs seen before in this process."""
    key = np.ascontiguousarray(ideal_rc, dtype=np.float64).tobytes()
    cells = _ASSIGNED.get(key)
    if cells is None:
        if len(_ASSIGNED) >= _ASSIGNED_MAX:
            _ASSIGNED.clear()
        cells = _nearest_free_cells(ideal_rc)
        cells.setflags(write=False)
        _ASSIGNED[key] = cells
    return cells


def _nearest_free_cells(ideal_rc: NDArray[np.float64]) -> NDArray[np.int64]:
    """Distinct whole-cell offsets nearest to the ideal fractional ones, in follower order.

    The leader's own cell (0, 0) is never given out; a follower whose nearest cell
    is taken gets the nearest free one (ties broken by row, then column).
    """
    taken = {(0, 0)}
    out = np.zeros(ideal_rc.shape, dtype=np.int64)
    for f in range(ideal_rc.shape[0]):
        r0, c0 = int(np.rint(ideal_rc[f, 0])), int(np.rint(ideal_rc[f, 1]))
        best: tuple[float, int, int] | None = None
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                cell = (r0 + dr, c0 + dc)
                if cell in taken:
                    continue
                d = (cell[0] - ideal_rc[f, 0]) ** 2 + (cell[1] - ideal_rc[f, 1]) ** 2
                key = (round(d, 9), cell[0], cell[1])
                if best is None or key < best:
                    best = key
        assert best is not None
        out[f] = (best[1], best[2])
        taken.add((best[1], best[2]))
    return out


def slot_offsets_rc(
    formation: Formation, heading_rad: ArrayLike, spacing_cells: float
) -> NDArray[np.int64]:
    """Whole-cell offsets (d_row, d_col) of the slots: eq. 19 rounded to distinct cells.

    Each follower gets the cell nearest to its ideal point (eq. 19 times the
    spacing); when that cell is the leader's or an earlier follower's, the
    nearest free one (so a column of l_d = 1, 2 at one-cell spacing on a
    diagonal heading does not stack two vessels on one cell).

    Parameters
    ----------
    formation : Formation
        The fleet shape.
    heading_rad : float or (n,) float
        Formation heading θ, radians counter-clockwise from east.
    spacing_cells : float
        The formation spacing in cells (l_d = 1 is this far).

    Returns
    -------
    (F, 2) or (n, F, 2) int64
        Rows grow southward, columns eastward.

    Examples
    --------
    >>> slot_offsets_rc(formation_by_name("triangle"), math.pi / 4, 1.0).tolist()
    [[0, -1], [1, 0]]
    """
    theta = np.asarray(heading_rad, dtype=np.float64)
    nf = len(formation.followers)
    flat = theta.reshape(-1)
    out = np.zeros((flat.shape[0], nf, 2), dtype=np.int64)
    if nf:
        xy = slot_offsets(formation, flat) * float(spacing_cells)  # (n, F, 2)
        ideal = np.stack([-xy[..., 1], xy[..., 0]], axis=-1)
        cache: dict[float, NDArray[np.int64]] = {}
        for k, th in enumerate(flat):
            key = round(float(th), 9)
            if key not in cache:
                cache[key] = _assign_cells(ideal[k])
            out[k] = cache[key]
    return out.reshape(*theta.shape, nf, 2)


def ascii_sketch(formation: Formation, *, heading_rad: float = math.pi / 2) -> str:
    """A small text picture of the formation: ``L`` the leader, digits the followers.

    The leader heads up the page (north) by default; ``^`` marks the heading.
    """
    offs = slot_offsets(formation, heading_rad)
    scale = 2.0
    pts = [(0, 0)] + [(int(round(x * scale)), int(round(y * scale))) for x, y in offs]
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    x0, x1 = min(xs) - 1, max(xs) + 1
    y0, y1 = min(ys) - 1, max(ys) + 2
    rows = [[" "] * (2 * (x1 - x0) + 1) for _ in range(y1 - y0 + 1)]

    def put(x: int, y: int, ch: str) -> None:
        rows[y1 - y][2 * (x - x0)] = ch

    put(0, 1, "^")
    for k, (x, y) in enumerate(pts):
        put(x, y, "L" if k == 0 else str(k % 10))
    lines = ["".join(r).rstrip() for r in rows]
    while lines and not lines[0].strip():
        lines.pop(0)
    while lines and not lines[-1].strip():
        lines.pop()
    return "\n".join(lines)
