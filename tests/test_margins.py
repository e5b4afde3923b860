"""The margins sailing needs (issue 19 item 4): the shared benchmark maps plan at default options.

A lone vessel planned at default options must sail its own plan in the
simulation (:func:`usvplan.plan.safety.simulate.simulate_fleet`) without
grounding: at the full turn rate and top speed the simulated boat ran wide of
the classic 20x20 ACO map's track onto an obstacle corner (issue 19).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from usvplan.chart.ingest import ingest_chart
from usvplan.plan.fleet.orchestrate import plan_fleet
from usvplan.plan.formation import formation_by_name
from usvplan.plan.params import AcoParams, FleetParams
from usvplan.plan.safety.simulate import simulate_fleet
from usvplan.types import Cell

_HERE = Path(__file__).resolve()
SHARED = [_HERE.parents[k] / "shared" / "benchmarks" for k in (1, 2, 3)]
"""``../shared/benchmarks`` beside the checkout (or beside a worktree's parent)."""

MAPS = [
    # map, start (row, col), goal: the README's problem for the ACO map, the brief's for
    # arena, a bucket-30 .scen problem (about 120 cells) for the two large maps
    ("aco/aco20_classic.txt", (0, 0), (19, 19)),
    ("movingai/arena.map", (7, 1), (46, 47)),
    ("movingai/Berlin_0_256.map", (90, 219), (9, 136)),
    ("movingai/maze512-32-9.map", (454, 329), (417, 369)),
]


def _shared() -> Path:
    for d in SHARED:
        if (d / "aco" / "aco20_classic.txt").is_file():
            return d
    pytest.skip("../shared/benchmarks not found")


def test_every_shared_map_is_listed() -> None:
    """A map added to ../shared/benchmarks is planned here too."""
    root = _shared()
    found = {p.relative_to(root).as_posix() for p in root.rglob("*")
             if p.suffix in (".map", ".txt")}  # fmt: skip
    assert found == {m for m, _, _ in MAPS}


@pytest.mark.parametrize(("name", "start", "goal"), MAPS, ids=[m for m, _, _ in MAPS])
def test_lone_vessel_sails_its_plan_on_benchmark_maps(
    name: str, start: tuple[int, int], goal: tuple[int, int]
) -> None:
    grid = ingest_chart(_shared() / name).grid
    plan = plan_fleet(grid, formation_by_name("single"), Cell(*start), Cell(*goal),
                      aco=AcoParams(), fleet=FleetParams(), rng=0)  # fmt: skip
    sim = simulate_fleet(grid, plan)
    assert sim.violations == ()
    assert sim.min_clearance_m > 0.0
    lead = plan.tracks[0]
    top = lead.max_speed_mps
    speeds = [w.speed_mps for w in lead.waypoints]
    assert max(speeds) <= FleetParams().speed_margin * top * (1 + 1e-9)
