"""``usvplan bench --suite current``: the reach, its lattice reference and the report."""

from __future__ import annotations

import numpy as np
import pytest

from usvplan.bench.current import (
    SECTION_TITLE,
    CurrentRow,
    lattice_routes,
    merge_section,
    verdicts,
)
from usvplan.bench.reach import EAST, NARROW_ARM_MPS, VESSEL_MPS, WEST, WIDE_ARM_MPS, reach_grid
from usvplan.cli.main import build_parser


def test_the_reach_has_its_arms_and_bank_profile() -> None:
    grid = reach_grid()
    u = np.asarray(grid.current_mps)[..., 0]
    wide = u[5:21, 75].max()
    narrow = u[31:38, 75].max()
    assert wide == pytest.approx(WIDE_ARM_MPS, rel=0.02)
    assert narrow == pytest.approx(NARROW_ARM_MPS, rel=0.02)
    assert u[20, 20] == pytest.approx(1.0, rel=0.02)
    assert u[5, 20] < 0.5 * u[20, 20]  # slower by the bank
    assert reach_grid(current=False).current_mps is None


def test_upstream_reference_beats_the_shortest_route_through_the_slow_arm() -> None:
    up = lattice_routes(reach_grid(), EAST, WEST, VESSEL_MPS)
    down = lattice_routes(reach_grid(), WEST, EAST, VESSEL_MPS)
    assert up.reference_s < 0.85 * up.shortest_s
    assert down.reference_s <= down.shortest_s
    assert down.reference_s < up.reference_s
    # the reference never beats the whole length at the best ground speed on offer
    assert down.reference_s > down.shortest_m / (VESSEL_MPS + WIDE_ARM_MPS)


def test_merge_section_replaces_only_its_own_section() -> None:
    doc = f"# Bench\n\n## A\na\n\n{SECTION_TITLE}\nold\n\n## B\nb\n"
    got = merge_section(doc, f"{SECTION_TITLE}\nnew\n")
    assert "old" not in got and "new" in got and "## A\na" in got and got.endswith("## B\nb\n")
    assert merge_section("", f"{SECTION_TITLE}\nx\n") == f"{SECTION_TITLE}\nx\n"
    assert merge_section("# T\n", "S\n") == "# T\n\nS\n"


def test_verdicts_name_met_and_missed_targets() -> None:
    rows = [CurrentRow("single, upstream", "plan", 1100.0, 1.2, 1100.0, 0.001, 1.0),
            CurrentRow("triangle, downstream", "plan", 500.0, 1.05, 480.0, -0.04, 1.0)]
    lines = verdicts(rows)
    assert "time 1.200x (missed" in lines[0] and "clock met" in lines[0]
    assert "time 1.050x (met" in lines[1] and "clock missed" in lines[1]


def test_cli_knows_the_current_suite() -> None:
    args = build_parser().parse_args(["bench", "--suite", "current", "--seeds", "1"])
    assert args.suite == "current"
