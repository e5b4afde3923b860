"""``usvplan simulate RUN``: fly a planned run's vessels as unicycles and check them (paper 6.5).

Reads ``RUN/summary.json`` and the run's grid copy ``RUN/grid.npz``, rebuilds the
timed tracks, simulates them (:func:`usvplan.plan.safety.simulate.simulate_fleet`) and
prints the simulated minimum separation, clearance to land and formation error.
Exit 1 naming the vessel, time and place on a grounding or separation breach.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from usvplan.cli.options import positive_float
from usvplan.errors import InputFileError, SafetyError
from usvplan.types import (
    Cell,
    CellPath,
    FleetMetrics,
    FleetPlan,
    Formation,
    LatLon,
    PlaneXY,
    Track,
    Waypoint,
)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan simulate``."""
    p = sub.add_parser(
        "simulate",
        help="simulate a run's vessels as unicycles and check grounding and separation",
        description="Fly every vessel of a run as a unicycle (speed and turn-rate limits, "
        "0.01 s steps, paper 6.5) with line-of-sight guidance along its own timed waypoints; "
        "report the simulated minimum separation, clearance to land and formation error. "
        "Exit 1 naming the vessel, time and place on a grounding or separation breach.",
    )
    p.add_argument("run_dir", metavar="RUN", type=Path, help="a missions/RUN folder")
    p.add_argument("--grid", metavar="GRID", type=Path,
                   help="the .grid.npz to simulate on (default: the run's grid.npz)")  # fmt: skip
    p.add_argument("--dt", type=positive_float, default=0.01, metavar="S",
                   help="integration step, seconds (default: 0.01)")  # fmt: skip
    p.add_argument("--max-speed", type=positive_float, default=None, metavar="MPS",
                   help="unicycle top speed through the water, m/s (default: each vessel's "
                   "own, 1.2 for the paper's fleets)")  # fmt: skip
    p.add_argument("--max-turn-rate", type=positive_float, default=1.5, metavar="RAD_S",
                   help="unicycle top turn rate, rad/s (default: 1.5)")  # fmt: skip
    p.add_argument("--lookahead", type=positive_float, default=None, metavar="M",
                   help="line-of-sight lookahead, metres (default: from cell size and speed)")
    p.set_defaults(run=run)


def _formation(params: dict[str, Any], names: list[str]) -> Formation:
    from usvplan.plan.formation import formation_from_json

    doc = params.get("formation")
    if isinstance(doc, dict):
        return formation_from_json(json.dumps(doc), source="summary.json parameters.formation")
    # no formation geometry recorded: keep the names, formation error is then not defined
    from usvplan.types import FollowerSlot

    return Formation("unknown", tuple(FollowerSlot(n, 0.0, 1.0) for n in names[1:]), names[0])


def fleet_plan_from_summary(doc: dict[str, Any], source: Path) -> FleetPlan:
    """Rebuild the :class:`FleetPlan` of a ``summary.json`` document (for simulation)."""
    try:
        vessels = doc["vessels"]
        tracks = []
        for v in vessels:
            wps = tuple(
                Waypoint(
                    PlaneXY(float(w["x_m"]), float(w["y_m"])),
                    float(w["t_s"]),
                    float(w["speed_mps"]),
                    None if w["lat"] is None else LatLon(float(w["lat"]), float(w["lon"])),
                )
                for w in v["waypoints"]
            )
            tracks.append(
                Track(
                    name=v["name"], role=v["role"], cells=CellPath(v["cells"]),
                    times_s=v["times_s"], track_xy_m=v["track_xy_m"], waypoints=wps,
                    length_raw_m=v["length_raw_m"], length_m=v["length_m"],
                    turns_raw=v["turns_raw"], turns=v["turns"], max_speed_mps=v["max_speed_mps"],
                )  # fmt: skip
            )
        m = doc["metrics"]
        metrics = FleetMetrics(**{k: m[k] for k in FleetMetrics.__dataclass_fields__})
        params = dict(doc["parameters"])
        formation = _formation(params, [t.name for t in tracks])
        return FleetPlan(formation, tuple(tracks), metrics, (), params, int(params["seed"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise InputFileError(source, f"cannot rebuild the plan ({exc})") from None


def _m(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.2f} m"


def run(args: argparse.Namespace) -> int:
    """Simulate the run and print the report."""
    import numpy as np

    from usvplan.chart.store import load_grid
    from usvplan.export.summary import read_summary

    run_dir: Path = args.run_dir
    doc = read_summary(run_dir)
    grid = load_grid(args.grid if args.grid is not None else run_dir / "grid.npz")
    plan = fleet_plan_from_summary(doc, run_dir / "summary.json")
    start = plan.tracks[0].cells.start
    if not grid.contains(Cell(start.row, start.col)):
        raise InputFileError(run_dir, "the grid does not match the run (start off the grid)")
    from usvplan.plan.safety.simulate import simulate_fleet  # numba: once the inputs are good

    sim = simulate_fleet(
        grid, plan, dt_s=args.dt, max_speed_mps=args.max_speed,
        max_turn_rate_rad_s=args.max_turn_rate, lookahead_m=args.lookahead,
    )  # fmt: skip
    err = sim.formation_error_m
    cap = max(t.max_speed_mps for t in plan.tracks) if args.max_speed is None else args.max_speed
    print(f"simulated {len(plan.tracks)} vessel(s) for {sim.t_s[-1]:.1f} s in {args.dt:g} s steps "
          f"(unicycle <= {cap:g} m/s, <= {args.max_turn_rate:g} rad/s)")  # fmt: skip
    flowing = grid.current_mps is not None and bool(np.any(grid.current_mps))
    if flowing:
        peak = float(np.hypot(*np.moveaxis(np.asarray(grid.current_mps), -1, 0)).max())
        print(f"  in the grid's current (up to {peak:.2f} m/s): speeds over the ground, each "
              "vessel within its top speed through the water")
    for tr, planned in zip(sim.traces, plan.tracks, strict=True):
        dist = float(np.hypot(*np.diff(tr.xy_m, axis=0).T).sum()) if len(tr.t_s) > 1 else 0.0
        top = float(tr.speed_mps.max())
        line = f"  {tr.name:<14} sailed {dist:9.1f} m, top speed {top:.2f} m/s"
        if flowing:  # the plan's clock against the simulated arrival
            end = planned.waypoints[-1]
            near = np.hypot(*(tr.xy_m - [end.xy.x_m, end.xy.y_m]).T) < 1.0
            got = f"arrived {tr.t_s[np.argmax(near)]:.1f} s" if near.any() else "did not arrive"
            line += f", {got} (planned {end.t_s:.1f} s)"
        print(line)
    print(f"  min separation     {_m(sim.min_separation_m)}")
    print(f"  min clearance      {_m(sim.min_clearance_m)}")
    if len(plan.tracks) > 1:
        print(f"  formation error    mean {err.mean():.2f} m, max {err.max():.2f} m")
    if not sim.ok:
        for line in sim.violations[1:]:
            print(f"  violation: {line}")
        raise SafetyError(sim.violations[0])
    print("simulation passed: no grounding, no separation breach")
    return 0
