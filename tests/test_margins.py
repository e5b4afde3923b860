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


def test_on_fine_cells_the_lone_vessel_slows_to_keep_its_clearance():
    # the classic map at 0.25 m cells: 0.3 cells is 7.5 cm, less than the boat's tracking error
    # at 0.9 of its top speed, so the plan slows (the simulated boat grounded at 1.08 m/s)
    import dataclasses

    grid = ingest_chart(_shared() / "aco" / "aco20_classic.txt").grid
    grid = dataclasses.replace(grid, cell_size_m=0.25)
    plan = plan_fleet(grid, formation_by_name("single"), Cell(0, 0), Cell(19, 19),
                      aco=AcoParams(), fleet=FleetParams(), rng=0)  # fmt: skip
    resolved = plan.parameters["resolved"]
    assert resolved["speed_margin"] < FleetParams().speed_margin
    assert resolved["track_clearance_cells"] == pytest.approx(0.3)
    assert plan.parameters["fleet_params"]["speed_margin"] == FleetParams().speed_margin
    sim = simulate_fleet(grid, plan)
    assert sim.violations == ()


# --- speed margin -------------------------------------------------------------------------------


def _summary(run_dir: Path) -> dict:
    import json

    return json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))


def test_speed_margin_option_sets_the_planned_speed_and_is_in_the_summary(tmp_path, run_cli):
    from usvplan.chart.bundled import bundled_map_path

    grid = bundled_map_path("paper_20x20")
    for margin in ("0.5", "0.9"):
        out = tmp_path / f"run{margin}"
        res = run_cli("plan", grid, "--ants", "10", "--iterations", "5", "--speed-margin", margin,
                      "--no-figures", "--no-log", "-q", "--out", out)  # fmt: skip
        assert res.code == 0, res.err
        doc = _summary(out)
        assert doc["parameters"]["fleet_params"]["speed_margin"] == float(margin)
        (vessel,) = doc["vessels"]
        speeds = [w["speed_mps"] for w in vessel["waypoints"][1:]]
        assert max(speeds) == pytest.approx(float(margin) * vessel["max_speed_mps"], rel=1e-9)
        planned = doc["parameters"]["resolved"]["planned_speed_mps"][vessel["name"]]
        assert planned == pytest.approx(float(margin) * vessel["max_speed_mps"])
    slow, fast = (_summary(tmp_path / f"run{m}")["vessels"][0] for m in ("0.5", "0.9"))
    assert slow["arrival_s"] > 1.5 * fast["arrival_s"]  # t_s follow the planned speed


@pytest.mark.parametrize("value", ["0", "1.5", "-0.2"])
def test_speed_margin_out_of_range_is_one_line_exit_2(tmp_path, run_cli, value):
    from conftest import assert_one_line_error

    from usvplan.chart.bundled import bundled_map_path

    res = run_cli("plan", bundled_map_path("paper_20x20"), "--speed-margin", value,
                  "--out", tmp_path / "run")  # fmt: skip
    assert_one_line_error(res, "speed_margin")
    assert not (tmp_path / "run").exists()


# --- separation allowance -----------------------------------------------------------------------


def _narrows(cell_m: float):
    """A channel 17 cells wide, a narrows one cell wide in its middle (followers single file)."""
    import hashlib

    import numpy as np

    from usvplan.chart.grid import coordination_cells
    from usvplan.types import Grid

    water = np.zeros((25, 90), dtype=bool)
    water[4:21, 2:88] = True
    water[4:12, 40:50] = False
    water[13:21, 40:50] = False
    occ = ~water
    return Grid(occ, occ.astype(np.float32), coordination_cells(occ), cell_m, None, 0.5, 0.0,
                None, "narrows", hashlib.sha256(occ.tobytes()).hexdigest(), Cell(12, 4),
                Cell(12, 85))  # fmt: skip


def test_tracking_error_grows_with_speed_and_is_what_the_boat_shows():
    from usvplan.plan.fleet.margins import tracking_error

    slow = tracking_error(0.4, 1.5, 2.0, 1.2)
    fast = tracking_error(1.08, 1.5, 2.0, 1.2)
    assert 0.0 < slow.error_m < fast.error_m < 2.0  # metres on 2 m cells: real, not zero
    assert fast.lookahead_m == pytest.approx(max(1.0, 2 * 1.08 / 1.5))


def test_fleet_keeps_the_separation_allowance_through_a_narrows():
    # 2 m cells, 6 m spacing: the boats' tracking error (about 0.35 m each at 1.08 m/s) is more
    # than the old margin (0.15 cells = 0.3 m for the pair); single file through the narrows is
    # where the planned separation binds
    grid = _narrows(2.0)
    tri = formation_by_name("triangle")
    aco = AcoParams(ants=20, iterations=15)
    plan = plan_fleet(grid, tri, grid.default_start, grid.default_goal, aco=aco,
                      fleet=FleetParams(spacing_m=6.0), rng=0)  # fmt: skip
    resolved = plan.parameters["resolved"]
    got = resolved["separation_allowance"]
    sep = resolved["min_separation_m"]
    assert got["relaxed"] is None
    assert got["tracking_error_m"] > 0 and got["derived"]
    assert got["allowance_m"] == pytest.approx(2 * got["tracking_error_m"])
    assert got["allowance_m"] > 0.15 * grid.cell_size_m
    assert resolved["planned_separation_m"] == pytest.approx(sep + got["allowance_m"])
    assert plan.metrics.min_separation_m >= sep + got["allowance_m"] - 1e-9
    sim = simulate_fleet(grid, plan)
    assert sim.violations == ()
    # without the allowance the plan brings two vessels nearer than that
    bare_fleet = FleetParams(spacing_m=6.0, separation_allowance_m=0.0)
    bare = plan_fleet(grid, tri, grid.default_start, grid.default_goal, aco=aco,
                      fleet=bare_fleet, rng=0)  # fmt: skip
    assert bare.metrics.min_separation_m < sep + got["allowance_m"]


# --- turns --------------------------------------------------------------------------------------


def test_schedule_plans_turns_at_the_turn_rate_share():
    # an arc of radius 2 m at a planned 1.08 m/s: at the full 1.5 rad/s it could be sailed at
    # 3 m/s, at the planned share at most 0.5 * 1.5 * 2 = 1.5 m/s; on a 0.5 m radius 0.375 m/s
    import numpy as np

    from usvplan.plan.fleet.schedule import TURN_RATE_SHARE, schedule_stations

    for radius, expect in ((2.0, 1.08), (0.5, TURN_RATE_SHARE * 1.5 * 0.5)):
        ang = np.linspace(0.0, np.pi / 2, 40)
        arc = np.stack([radius * np.cos(ang), radius * np.sin(ang)], axis=1)
        t = schedule_stations(arc[None], [1.08], 1.5)
        speed = np.hypot(*np.diff(arc, axis=0).T) / np.diff(t)
        assert speed[1:-1] == pytest.approx(expect, rel=2e-2)  # the ends carry half a turn
