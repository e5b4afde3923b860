"""Value types shared by every stage.

Frames never share a type (see DESIGN.md, Coordinates):

- grid: :class:`Cell` ``(row, col)`` integers, row 0 at the top, as in the image;
- plane: :class:`PlaneXY` ``(x_m, y_m)`` metres, x east, y north, origin at the
  grid's bottom-left corner, so a cell centre is
  ``((col + 0.5) * cell_size_m, (rows - row - 0.5) * cell_size_m)`` (paper eq. 1
  with cell size 1);
- geo: :class:`LatLon` degrees WGS84.

Arrays follow the same rule by name: ``cells_rc`` is ``(n, 2)`` int (row, col),
``track_xy_m`` is ``(n, 2)`` float (x, y) metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Role = Literal["leader", "follower"]


def _readonly(array: NDArray[np.generic]) -> NDArray[np.generic]:
    """Return ``array`` (contiguous) with its write flag cleared."""
    out = np.ascontiguousarray(array)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, order=True)
class Cell:
    """A grid cell: ``row`` from the top, ``col`` from the left (both 0-based)."""

    row: int
    col: int

    def __post_init__(self) -> None:
        if not (isinstance(self.row, int | np.integer) and isinstance(self.col, int | np.integer)):
            raise TypeError(f"Cell needs integer row and col, got ({self.row!r}, {self.col!r})")
        object.__setattr__(self, "row", int(self.row))
        object.__setattr__(self, "col", int(self.col))


@dataclass(frozen=True, slots=True)
class PlaneXY:
    """A point in the chart's plane frame: metres east (``x_m``) and north (``y_m``)."""

    x_m: float
    y_m: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x_m) and math.isfinite(self.y_m)):
            raise ValueError(f"PlaneXY needs finite coordinates, got ({self.x_m}, {self.y_m})")


@dataclass(frozen=True, slots=True)
class LatLon:
    """A WGS84 position in degrees."""

    lat_deg: float
    lon_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 <= self.lat_deg <= 90.0):
            raise ValueError(f"latitude {self.lat_deg} is outside [-90, 90] degrees")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"longitude {self.lon_deg} is outside [-180, 180] degrees")


Affine6 = tuple[float, float, float, float, float, float]


@dataclass(frozen=True, slots=True)
class GeoRef:
    """Geo-reference of a grid.

    Attributes
    ----------
    crs : str
        The CRS of ``transform``'s output, e.g. ``"EPSG:4326"`` (x = lon, y = lat)
        or ``"EPSG:3857"``; always x first (east), y second (north).
    transform : tuple of 6 float
        GDAL-order affine ``(x0, dx/dcol, dx/drow, y0, dy/dcol, dy/drow)`` from the
        ``(col, row)`` of a *cell's* top-left corner to CRS coordinates.
    """

    crs: str
    transform: Affine6

    def __post_init__(self) -> None:
        if len(self.transform) != 6 or not all(math.isfinite(v) for v in self.transform):
            raise ValueError(f"GeoRef transform needs 6 finite numbers, got {self.transform!r}")
        a, b, _, d, e = (self.transform[i] for i in (1, 2, 3, 4, 5))
        if a * e - b * d == 0:
            raise ValueError("GeoRef transform is singular (zero pixel size)")


@dataclass(frozen=True, slots=True)
class ChartSource:
    """One input file a grid was made from (recorded in the grid's meta).

    Attributes
    ----------
    role : {"chart", "depth"}
        What the file gave: the water/land chart, or the depth survey.
    kind : str
        ``"image"``, ``"text grid"``, ``"vector"`` or ``"raster"``.
    name : str
        File name (no folders, so the meta does not depend on where it was run).
    sha256 : str
        SHA-256 (hex) of the file's bytes.
    crs : str or None
        The file's own CRS as given in it (None for text grids and plain images).
    layer : str or None
        The vector layer read (None for other kinds).
    """

    role: str
    kind: str
    name: str
    sha256: str
    crs: str | None = None
    layer: str | None = None


@dataclass(frozen=True, slots=True)
class DepthRule:
    """The depth rule a grid honours: water shallower than draft + under-keel is an obstacle.

    A cell is an obstacle when the share of its area shallower than
    :attr:`min_depth_m` (or without survey data) is at least the grid's expansion rate.

    Attributes
    ----------
    draft_m : float
        The deepest hull of the fleet, metres below the waterline.
    under_keel_m : float
        Under-keel clearance in metres kept below the hull.
    """

    draft_m: float
    under_keel_m: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.draft_m) and self.draft_m > 0):
            raise ValueError(f"draft must be > 0 m, got {self.draft_m}")
        if not (math.isfinite(self.under_keel_m) and self.under_keel_m >= 0):
            raise ValueError(f"under-keel clearance must be >= 0 m, got {self.under_keel_m}")

    @property
    def min_depth_m(self) -> float:
        """The least depth (metres below datum) a cell's water needs: draft + under-keel."""
        return self.draft_m + self.under_keel_m


@dataclass(frozen=True, slots=True)
class Grid:
    """An occupancy grid ready for planning (DESIGN.md, ``.grid.npz``).

    Attributes
    ----------
    occupancy : (rows, cols) bool
        True where the cell is an obstacle after the expansion rate and clearance.
    land_fraction : (rows, cols) float32
        Share of each cell's in-chart area that is land, before the rate is
        applied and before clearance (paper 2.1).
    coordination : (rows, cols) bool
        The formation-coordination cells T^h: free cells 4-adjacent to an obstacle.
    cell_size_m : float
        Edge of a (square) cell in metres; 1.0 for text grids.
    cell_px : float or None
        Edge of a cell in source pixels along x (None for text grids).
    expansion_rate : float
        Obstacle expansion rate R in (0, 1].
    clearance_m : float
        Land was grown by this many metres before aggregation.
    georef : GeoRef or None
        Geo-reference, None for text grids.
    source_name, source_sha256 : str
        The chart file this grid was made from.
    default_start, default_goal : Cell or None
        The chart's suggested leader start and goal.
    shallow : (rows, cols) bool or None
        Cells that are obstacles only because of the depth rule (water too shallow
        for the fleet's draft), None when no depth survey was used.
    sources : tuple of ChartSource
        Every input file (chart, depth survey); empty for grids from older files.
    depth_rule : DepthRule or None
        The draft rule applied, None without a depth survey.
    current_mps : (rows, cols, 2) float32 or None
        The water's velocity over the ground at each cell centre, ``[..., 0]`` east (u) and
        ``[..., 1]`` north (v), in m/s, 0 on obstacle cells; None for still water
        (DESIGN.md, Water).
    """

    occupancy: NDArray[np.bool_]
    land_fraction: NDArray[np.float32]
    coordination: NDArray[np.bool_]
    cell_size_m: float
    cell_px: float | None
    expansion_rate: float
    clearance_m: float
    georef: GeoRef | None
    source_name: str
    source_sha256: str
    default_start: Cell | None = None
    default_goal: Cell | None = None
    shallow: NDArray[np.bool_] | None = None
    sources: tuple[ChartSource, ...] = ()
    depth_rule: DepthRule | None = None
    current_mps: NDArray[np.float32] | None = None

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupancy, dtype=bool)
        if occ.ndim != 2 or occ.size == 0:
            raise ValueError(f"occupancy must be a non-empty 2-D array, got shape {occ.shape}")
        land = np.asarray(self.land_fraction, dtype=np.float32)
        coord = np.asarray(self.coordination, dtype=bool)
        if land.shape != occ.shape or coord.shape != occ.shape:
            raise ValueError(
                f"grid arrays disagree in shape: occupancy {occ.shape}, "
                f"land_fraction {land.shape}, coordination {coord.shape}"
            )
        if not (math.isfinite(self.cell_size_m) and self.cell_size_m > 0):
            raise ValueError(f"cell_size_m must be positive, got {self.cell_size_m}")
        if not 0.0 < self.expansion_rate <= 1.0:
            raise ValueError(f"expansion_rate must be in (0, 1], got {self.expansion_rate}")
        if not (math.isfinite(self.clearance_m) and self.clearance_m >= 0):
            raise ValueError(f"clearance_m must be >= 0, got {self.clearance_m}")
        object.__setattr__(self, "occupancy", _readonly(occ))
        object.__setattr__(self, "land_fraction", _readonly(land))
        object.__setattr__(self, "coordination", _readonly(coord))
        if self.shallow is not None:
            shallow = np.asarray(self.shallow, dtype=bool)
            if shallow.shape != occ.shape or bool((shallow & ~occ).any()):
                raise ValueError("shallow must be a mask of obstacle cells of the grid's shape")
            object.__setattr__(self, "shallow", _readonly(shallow))
        if self.current_mps is not None:
            uv = np.asarray(self.current_mps, dtype=np.float32)
            if uv.shape != (*occ.shape, 2):
                raise ValueError(
                    f"current_mps must be (rows, cols, 2) = {(*occ.shape, 2)}, got {uv.shape}"
                )
            if not bool(np.isfinite(uv[~occ]).all()):
                raise ValueError("current_mps must be finite on every free cell")
            uv = np.where(occ[:, :, None], np.float32(0.0), uv)
            object.__setattr__(self, "current_mps", _readonly(uv))
        for name in ("default_start", "default_goal"):
            cell = getattr(self, name)
            if cell is not None and not self.contains(cell):
                raise ValueError(f"{name} {cell} lies outside the {self.rows}x{self.cols} grid")

    @property
    def rows(self) -> int:
        """Number of cell rows."""
        return int(self.occupancy.shape[0])

    @property
    def cols(self) -> int:
        """Number of cell columns."""
        return int(self.occupancy.shape[1])

    def contains(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid."""
        return 0 <= cell.row < self.rows and 0 <= cell.col < self.cols

    def is_free(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid and is not an obstacle."""
        return self.contains(cell) and not bool(self.occupancy[cell.row, cell.col])

    def is_shallow(self, cell: Cell) -> bool:
        """Whether ``cell`` is an obstacle only because its water is too shallow (depth rule)."""
        return (
            self.shallow is not None
            and self.contains(cell)
            and bool(self.shallow[cell.row, cell.col])
        )


@dataclass(frozen=True, slots=True)
class FollowerSlot:
    """A follower's place in a formation (paper eq. 19).

    Attributes
    ----------
    name : str
        Vessel name (used in file names after sanitising).
    angle_rad : float
        Desired angle φ_d from the leader's heading, radians, counter-clockwise.
        The slot is at ``leader - l_d * (cos(φ_d + θ), sin(φ_d + θ))`` (eq. 19).
    distance : float
        Desired distance l_d in units of the formation spacing (1.0 = one spacing).
    max_speed_mps : float
        The vessel's top speed in m/s.
    """

    name: str
    angle_rad: float
    distance: float
    max_speed_mps: float = 1.2

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a follower needs a name")
        if not (math.isfinite(self.angle_rad) and math.isfinite(self.distance)):
            raise ValueError(f"follower {self.name!r}: angle and distance must be finite")
        if self.distance <= 0:
            raise ValueError(f"follower {self.name!r}: distance must be > 0, got {self.distance}")
        if not (math.isfinite(self.max_speed_mps) and self.max_speed_mps > 0):
            raise ValueError(f"follower {self.name!r}: max speed must be > 0 m/s")


@dataclass(frozen=True, slots=True)
class Formation:
    """A fleet shape: a leader and followers at desired angles and distances."""

    name: str
    followers: tuple[FollowerSlot, ...]
    leader_name: str = "leader"
    leader_max_speed_mps: float = 1.2

    def __post_init__(self) -> None:
        names = [self.leader_name, *(f.name for f in self.followers)]
        if len(set(names)) != len(names):
            raise ValueError(f"formation {self.name!r} has duplicate vessel names: {names}")

    @property
    def size(self) -> int:
        """Number of vessels, leader included."""
        return 1 + len(self.followers)


@dataclass(frozen=True, slots=True)
class CellPath:
    """A path of grid cells, one per tick: ``cells_rc`` is ``(n, 2)`` int (row, col)."""

    cells_rc: NDArray[np.int64]

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells_rc, dtype=np.int64)
        if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] == 0:
            raise ValueError(f"cells_rc must have shape (n>0, 2), got {cells.shape}")
        object.__setattr__(self, "cells_rc", _readonly(cells))

    def __len__(self) -> int:
        return int(self.cells_rc.shape[0])

    @property
    def start(self) -> Cell:
        """First cell."""
        return Cell(int(self.cells_rc[0, 0]), int(self.cells_rc[0, 1]))

    @property
    def end(self) -> Cell:
        """Last cell."""
        return Cell(int(self.cells_rc[-1, 0]), int(self.cells_rc[-1, 1]))


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A timed waypoint of a vessel's smoothed track.

    ``speed_mps`` is the speed on the leg that *ends* here (0 for the first).
    """

    xy: PlaneXY
    t_s: float
    speed_mps: float
    latlon: LatLon | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ValueError(f"waypoint time must be finite and >= 0, got {self.t_s}")
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise ValueError(f"waypoint speed must be finite and >= 0, got {self.speed_mps}")


@dataclass(frozen=True, slots=True)
class Track:
    """One vessel's plan: the tick-by-tick cells, the smoothed track and its timing.

    Attributes
    ----------
    name, role : str
        Vessel name and ``"leader"`` or ``"follower"``.
    cells : CellPath
        The grid cell at every tick (tick k at ``times_s[k]``).
    times_s : (n,) float
        Time of every tick, seconds from the start.
    track_xy_m : (m, 2) float
        The smoothed track in the plane frame, metres (arcs discretised).
    waypoints : tuple of Waypoint
        The timed waypoints exported to the vessel (first = start/home).
    length_raw_m, length_m : float
        Length of the raw cell path and of the smoothed track, metres.
    turns_raw, turns : int
        Number of turning points before and after smoothing.
    max_speed_mps : float
        The vessel's top speed.
    """

    name: str
    role: Role
    cells: CellPath
    times_s: NDArray[np.float64]
    track_xy_m: NDArray[np.float64]
    waypoints: tuple[Waypoint, ...]
    length_raw_m: float
    length_m: float
    turns_raw: int
    turns: int
    max_speed_mps: float = 1.2

    def __post_init__(self) -> None:
        times = np.asarray(self.times_s, dtype=np.float64)
        if times.shape != (len(self.cells),):
            raise ValueError(
                f"vessel {self.name!r}: {times.shape[0]} tick times for {len(self.cells)} cells"
            )
        track = np.asarray(self.track_xy_m, dtype=np.float64)
        if track.ndim != 2 or track.shape[1] != 2 or track.shape[0] == 0:
            raise ValueError(f"vessel {self.name!r}: track_xy_m must have shape (m>0, 2)")
        if not np.isfinite(track).all() or not np.isfinite(times).all():
            raise ValueError(f"vessel {self.name!r}: track holds non-finite values")
        object.__setattr__(self, "times_s", _readonly(times))
        object.__setattr__(self, "track_xy_m", _readonly(track))


@dataclass(frozen=True, slots=True)
class IterationRecord:
    """What one colony iteration found (the convergence history, paper Fig. 9).

    ``best_index``/``mean_index`` are the comprehensive index S = a·L + b·T
    (eq. 13) of the iteration's best ant and the mean over ants that arrived;
    ``inf`` never appears: with no arrival they are None.
    """

    iteration: int
    best_index: float | None
    mean_index: float | None
    best_length: float | None
    best_turns: int | None
    arrived: int
    dead: int
    ants: int
    best_cells_rc: NDArray[np.int64] | None = field(default=None, compare=False, repr=False)

    @property
    def arrival_rate(self) -> float:
        """Share of the iteration's ants that reached the goal."""
        return self.arrived / self.ants if self.ants else 0.0


@dataclass(frozen=True, slots=True)
class FleetMetrics:
    """Run-level figures of a fleet plan (DESIGN.md ``summary.json`` ``metrics``)."""

    runtime_s: float
    iterations: int
    best_iteration: int
    arrival_rate: float
    min_separation_m: float | None
    min_clearance_m: float
    formation_error_mean_m: float
    formation_error_max_m: float
    out_of_formation_share: float


@dataclass(frozen=True, slots=True)
class FleetPlan:
    """A planned fleet: one :class:`Track` per vessel (leader first) on one clock."""

    formation: Formation
    tracks: tuple[Track, ...]
    metrics: FleetMetrics
    convergence: tuple[IterationRecord, ...]
    parameters: dict[str, object]
    seed: int
    interrupted: bool = False
    stage_times_s: dict[str, float] = field(default_factory=dict)
    """Wall seconds of the planner's stages (colony, followers, schedule, checks)."""

    def __post_init__(self) -> None:
        if not self.tracks or self.tracks[0].role != "leader":
            raise ValueError("a fleet plan needs the leader's track first")


@dataclass(frozen=True, slots=True)
class VesselTrace:
    """A vessel's simulated motion: ``xy_m`` (n, 2) metres and heading at times ``t_s``."""

    name: str
    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    speed_mps: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """The kinematic check of a fleet plan (unicycle model, paper 6.5).

    ``formation_error_m`` is sampled at ``t_s`` (shared by all traces). Every
    entry of ``violations`` is a sentence naming the vessel, time and place.
    """

    traces: tuple[VesselTrace, ...]
    t_s: NDArray[np.float64]
    formation_error_m: NDArray[np.float64]
    separation_m: NDArray[np.float64]
    min_separation_m: float | None
    min_clearance_m: float
    violations: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """Whether the simulated fleet kept every safety rule."""
        return not self.violations
