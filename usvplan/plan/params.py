"""Parameter values of the planner, kept apart from the code that uses them.

:class:`AcoParams` (the colony, paper Tables 1-2) and :class:`FleetParams`
(formation, separation, smoothing, speeds) import nothing heavy, so the command
line can list every field as an option without loading numba or scipy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

import numpy as np

from usvplan.errors import ParameterError

HeuristicKind = Literal["auto", "index", "geodesic", "paper"]
ConcreteHeuristic = Literal["index", "geodesic", "paper"]
FrameName = Literal["heading", "chart"]
FollowerKind = Literal["track", "paper"]
MAX_ANTS = 10_000  # one iteration keeps every ant's walk in memory
MAX_ITERATIONS = 100_000


@dataclass(frozen=True, slots=True)
class AcoParams:
    """Parameters of the improved ant colony (paper Tables 1-2; defaults = Table 2).

    Attributes
    ----------
    ants : int
        m, ants per iteration.
    iterations : int
        N_max, number of iterations.
    alpha, beta : float
        α, β: weights of pheromone and heuristic in the roulette (eq. 4).
    evaporation : float
        ρ in (0, 1], pheromone evaporation ratio (eq. 9).
    deposit : float
        Q > 0, pheromone intensity (eq. 11-12).
    xi, psi : float
        ξ, ψ: distance factor and correction of eq. 7.
    straight_bonus : float
        U, the weight of going straight (eq. 8).
    enhancement : float
        δ, the weight of the enhancement factor q(t) (eq. 9).
    weight_length, weight_turns : float
        a, b of the comprehensive index S = a L + b T (eq. 13).
    tau0, tau_min, tau_max : float or None
        Initial pheromone and MMAS bounds (eq. 17); None = automatic (module docstring).
    heuristic : {"auto", "index", "geodesic", "paper"}
        d(j, E) of eq. 7: ``"paper"`` the Euclidean distance (for reproduction),
        ``"geodesic"`` the 8-grid distance through water, ``"index"`` the least
        remaining ``a L + b T`` through water per heading
        (:func:`usvplan.plan.colony.heuristic.index_to_go`). ``"auto"`` (default) is
        geodesic for one vessel and index for a fleet, the best of each in
        ``docs/benchmarks.md``: geodesic routes take the shortest side of the
        obstacles (smoothed length <= Theta* on every benchmark map), index
        routes have 3-4x fewer raw turns for the followers to track.
    close_dead_ends : bool
        Close cells proven to be dead ends (and cells that cannot reach the goal).
    use_coordination : bool
        Apply the T^h rule (DESIGN.md) to diagonal moves.
    max_steps : int or None
        Moves after which an ant dies; None = the number of open cells (never binding).
    trap_budget : int
        0 (default): off. Otherwise an ant never steps into a region its own tabu
        list has sealed off from the goal, tested by a flood fill of at most this
        many cells per step (:mod:`usvplan.plan.colony.ant`). Measured with budget 2000
        on the Table 3 maps, a Berlin_0_256 problem and the 483 x 483 chart (3
        seeds): every ant arrives from the first iteration (instead of 37-43 of
        50), the final index is the same or 0.2 % better, but plans take 2-10x
        longer; with the Euclidean d(j, E) on maze512 ants roam for minutes.
        Hence off by default.
    """

    ants: int = 50
    iterations: int = 50
    alpha: float = 1.0
    beta: float = 3.0
    evaporation: float = 0.3
    deposit: float = 100.0
    xi: float = 10.0
    psi: float = 1.0
    straight_bonus: float = 5.0
    enhancement: float = 20.0
    weight_length: float = 1.0
    weight_turns: float = 1.0
    tau0: float | None = None
    tau_min: float | None = None
    tau_max: float | None = None
    heuristic: HeuristicKind = "auto"
    close_dead_ends: bool = True
    use_coordination: bool = True
    max_steps: int | None = None
    trap_budget: int = 0

    def __post_init__(self) -> None:
        _check_int("ants", self.ants, 1, upper=MAX_ANTS)
        _check_int("trap_budget", self.trap_budget, 0)
        _check_int("iterations", self.iterations, 1, upper=MAX_ITERATIONS)
        if self.max_steps is not None:
            _check_int("max_steps", self.max_steps, 1)
        for name in ("alpha", "beta", "xi", "psi", "straight_bonus", "enhancement"):
            _check_real(name, getattr(self, name), lower=0.0)
        _check_real("weight_length", self.weight_length, lower=0.0)
        _check_real("weight_turns", self.weight_turns, lower=0.0)
        if self.weight_length + self.weight_turns <= 0:
            raise ParameterError(
                "weight_length and weight_turns are both 0: the index S = aL + bT (eq. 13) "
                "would be 0; make at least one positive (Table 2: a = b = 1)"
            )
        ev = self.evaporation
        if not (isinstance(ev, int | float) and math.isfinite(ev) and 0.0 < ev <= 1.0):
            raise ParameterError(f"evaporation (rho) {ev!r} must be in (0, 1] (Table 2: 0.3)")
        _check_real("deposit", self.deposit, lower=0.0, strict=True)
        if self.psi + self.straight_bonus <= 0:
            raise ParameterError(
                "psi and straight_bonus are both 0: the heuristic eta = phi + r (eq. 6) would "
                "be 0 on some moves; make one positive (Table 2: psi 1, U 5)"
            )
        for name in ("tau0", "tau_min", "tau_max"):
            value = getattr(self, name)
            if value is not None:
                _check_real(name, value, lower=0.0, strict=True)
        if self.tau_min is not None and self.tau_max is not None and self.tau_min >= self.tau_max:
            raise ParameterError(
                f"tau_min {self.tau_min} must be below tau_max {self.tau_max} (eq. 17)"
            )
        if self.heuristic not in ("auto", "index", "geodesic", "paper"):
            raise ParameterError(
                f"heuristic {self.heuristic!r} is not one of 'auto', 'index', 'geodesic', "
                "'paper'"
            )

    def heuristic_for(self, vessels: int) -> ConcreteHeuristic:
        """The d(j, E) used for a fleet of ``vessels`` (``"auto"`` made concrete)."""
        if self.heuristic == "auto":
            return "geodesic" if vessels <= 1 else "index"
        return self.heuristic

    def for_vessels(self, vessels: int) -> AcoParams:
        """These parameters with ``heuristic`` made concrete for a fleet of ``vessels``."""
        return replace(self, heuristic=self.heuristic_for(vessels))

    def as_dict(self) -> dict[str, object]:
        """All parameters by name (for ``summary.json``)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _check_int(name: str, value: object, lower: int, *, upper: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lower:
        raise ParameterError(f"{name} {value!r} must be an integer >= {lower}")
    if upper is not None and value > upper:
        raise ParameterError(
            f"{name} {value!r} is more than {upper}, the most one run takes (memory and time "
            "grow with it); use fewer"
        )


def _check_real(name: str, value: object, *, lower: float, strict: bool = False) -> None:
    ok = isinstance(value, int | float | np.floating) and not isinstance(value, bool)
    if ok:
        v = float(value)  # type: ignore[arg-type]
        ok = math.isfinite(v) and (v > lower if strict else v >= lower)
    if not ok:
        bound = ">" if strict else ">="
        raise ParameterError(f"{name} {value!r} must be a finite number {bound} {lower}")


FORMATION_ROOM_MAX = 1.05
"""Issue 20's allowance: a formation leader's route may be this many times the plain one."""


@dataclass(frozen=True, slots=True)
class FleetParams:
    """Formation, separation, smoothing and speed settings of a fleet plan.

    Attributes
    ----------
    spacing_m : float or None
        Formation spacing (l_d = 1), metres; overrides ``spacing_cells``.
    spacing_cells : float or None
        Formation spacing in cells; default 1 cell (the paper's grids) when
        neither is given.
    frame : {"heading", "chart"}
        Slots turn with the leader (eq. 18, default) or keep fixed chart offsets.
    chart_heading_deg : float or None
        θ for the chart frame, degrees counter-clockwise from east; default the
        bearing from the leader's start to its goal.
    min_separation_m : float or None
        Least distance between any two vessels at any time, metres; default half
        the spacing.
    heading_window : int
        Half-width, in leader moves, of the window the heading is taken over.
    follower_feedback : bool
        Feed the followers' F_k (eq. 14) into the pheromone (eq. 12).
    catch_up_ratio : float
        A follower may move up to this many times the leader's tick length
        (bounded by its top speed over the cruise speed); >= 1.
    cruise_speed_mps : float or None
        The leader's speed while it moves; default the slowest top speed of the
        fleet divided by ``catch_up_ratio`` (the leader's top speed for one vessel),
        capped so that the turning radius at that speed, ``u / max_turn_rate``, is
        at most ``turn_radius_cells`` of a cell (0.15 m/s on the paper's 1 m grids;
        no cap on a real chart), so a unicycle can follow the grid's turns.
    max_turn_rate_rad_s : float
        The vessels' top turn rate (paper 6.5: 1.5 rad/s), for that cap.
    turn_radius_cells : float
        Largest turning radius at the cruise speed, in cells.
    smooth : bool
        Prune and arc-smooth the tracks (paper 5); off keeps the tick motion.
    lam : float
        λ of the tangent-point arcs (eq. 25), in (0, 1).
    arc_spacing_m : float or None
        Longest chord of a discretised arc, metres; default half a cell.
    formation_tolerance_m : float or None
        A follower farther than this from its ideal point is out of formation;
        default the larger of one cell and half the spacing.
    separation_margin_cells : float
        The follower stage and the smoothing keep this much (cells) more than
        ``min_separation_m``, room for the vessels' tracking error (the final
        check and the simulation use ``min_separation_m`` itself).
    track_clearance_cells : float
        A smoothed track passing closer than this (cells) to an obstacle cell is
        stepped back to less smoothing (the raw tick motion keeps half a cell).
        A plan keeps at least the simulated boat's tracking error, up to 0.3
        cells (:func:`usvplan.plan.fleet.margins.with_tracking_clearance`): at
        0.1 cells of a 1 m grid the boat grounded on the classic 20x20 ACO map.
    separation_allowance_m : float or None
        Track followers keep every two vessels this much (metres) farther apart
        than ``min_separation_m``, room for both boats' tracking error; None
        (default): twice the error of the simulated boat measured round the bends
        the schedule plans at the fleet's planned speed
        (:func:`usvplan.plan.fleet.margins.separation_allowance`). Never less
        than ``separation_margin_cells``.
    tracking_error_m : float or None
        The vessels' largest distance from their tracks at the planned speed,
        metres (measure it on your boats, or let ``usvplan plan`` sail its
        sim-boat, an ArduPilot Rover in AUTO with a 2 m WP_RADIUS, round the
        plan's bends: :func:`usvplan.simboat.tracking.rover_tracking_error`);
        the separation allowance is twice it. None (default, library calls):
        the plan's own unicycle measures it.
    speed_margin : float
        In (0, 1]: plans use at most this share of each vessel's top speed
        through the water (track followers and the lone vessel), so a boat
        sailing the plan has speed in hand to regain the clock.
    formation_room_ratio : float or None
        At least 1: the formation leader's route may be up to this many times the
        plain route's length where that buys the formation room (issue 20,
        :func:`usvplan.plan.track.fleet_route.formation_route`; 1.05 the issue's
        allowance); 1: no longer than the plain route allows (1.5 %). None
        (default): the issue's 1.05 (:meth:`room_ratio`). The fleet's arrival
        budget, 1.15 times the route, is over the route at the planned speed
        (the speed the boats can hold), so the speed margin does not eat it.
    followers : {"track", "paper"}
        ``track`` (default): followers hold their heading-relative slot along
        the leader's smoothed track, fall in on its wake where the water is too
        narrow, and the fleet sails on a schedule at the planned speed
        (:mod:`usvplan.plan.fleet.track_followers`, :mod:`usvplan.plan.fleet.schedule`).
        ``paper``: the paper's grid followers, tick by tick, on the tick clock
        (:mod:`usvplan.plan.fleet.grid_fleet`), as Tables 4-6 are reproduced.
    """

    spacing_m: float | None = None
    spacing_cells: float | None = None
    frame: FrameName = "heading"
    chart_heading_deg: float | None = None
    min_separation_m: float | None = None
    heading_window: int = 6
    follower_feedback: bool = True
    catch_up_ratio: float = 2.0
    cruise_speed_mps: float | None = None
    max_turn_rate_rad_s: float = 1.5
    turn_radius_cells: float = 0.1
    smooth: bool = True
    lam: float = 0.95
    arc_spacing_m: float | None = None
    formation_tolerance_m: float | None = None
    separation_margin_cells: float = 0.15
    track_clearance_cells: float = 0.1
    followers: FollowerKind = "track"
    separation_allowance_m: float | None = None
    tracking_error_m: float | None = None
    speed_margin: float = 0.9
    formation_room_ratio: float | None = None

    def room_ratio(self) -> float | None:
        """The longest formation route over the plain one (``formation_room_ratio``), or None.

        None: no longer than the plain route allows.
        """
        ratio = self.formation_room_ratio
        ratio = FORMATION_ROOM_MAX if ratio is None else ratio
        return ratio if ratio > 1.0 else None

    def __post_init__(self) -> None:
        positive = ("spacing_m", "spacing_cells", "cruise_speed_mps", "arc_spacing_m",
                    "formation_tolerance_m", "max_turn_rate_rad_s", "turn_radius_cells")
        for name in positive:
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} {value!r} must be a positive number")
        for name in ("separation_allowance_m", "tracking_error_m"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} {value!r} must be >= 0")
        if self.min_separation_m is not None and not (
            math.isfinite(self.min_separation_m) and self.min_separation_m >= 0
        ):
            raise ParameterError(f"min_separation_m {self.min_separation_m!r} must be >= 0")
        for name in ("separation_margin_cells", "track_clearance_cells"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 <= value <= 0.3):
                raise ParameterError(f"{name} {value!r} must be in [0, 0.3] cells")
        room = self.formation_room_ratio
        if room is not None and not (math.isfinite(room) and room >= 1.0):
            raise ValueError(f"formation_room_ratio {room!r} must be at least 1 (or None)")
        if not (math.isfinite(self.speed_margin) and 0.0 < self.speed_margin <= 1.0):
            raise ParameterError(
                f"speed_margin {self.speed_margin!r} must be in (0, 1] (a share of the top speed)"
            )
        if self.followers not in ("track", "paper"):
            raise ParameterError(f"followers {self.followers!r} is not 'track' or 'paper'")
        if self.frame not in ("heading", "chart"):
            raise ParameterError(f"frame {self.frame!r} is not 'heading' or 'chart'")
        if self.chart_heading_deg is not None and not math.isfinite(self.chart_heading_deg):
            raise ParameterError("chart_heading_deg must be finite")
        if isinstance(self.heading_window, bool) or not (
            isinstance(self.heading_window, int) and self.heading_window >= 1
        ):
            raise ParameterError(f"heading_window {self.heading_window!r} must be an int >= 1")
        if not (math.isfinite(self.catch_up_ratio) and self.catch_up_ratio >= 1.0):
            raise ParameterError(
                f"catch_up_ratio {self.catch_up_ratio!r} must be >= 1 (followers must at least "
                "keep the leader's speed to hold formation)"
            )
        if not 0.0 < self.lam < 1.0:
            raise ParameterError(f"lam {self.lam!r} must be in (0, 1) (Table 2: 0.95)")
