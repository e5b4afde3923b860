import json

import pytest

from tests.conftest import assert_one_line_error
from usvplan.chart.bundled import bundled_map_path
from usvplan.plan.formation import BUNDLED_FORMATIONS


def test_fleets_lists_every_formation(run_cli):
    res = run_cli("fleets")
    assert res.code == 0, res.err
    for name in BUNDLED_FORMATIONS:
        assert f"\n{name}: " in "\n" + res.out
    assert "follower1  φ_d -45°  l_d 1" in res.out
    assert res.out.count("L\n") + res.out.count("L ") >= len(BUNDLED_FORMATIONS)


def test_fleets_one(run_cli):
    res = run_cli("fleets", "vee")
    assert res.code == 0
    assert res.out.startswith("vee: 5 vessels")
    assert "triangle" not in res.out


def test_fleets_unknown(run_cli):
    assert_one_line_error(run_cli("fleets", "wedge"), "unknown formation 'wedge'")


@pytest.fixture(scope="module")
def planned_run(tmp_path_factory):
    from usvplan.cli.main import main

    out = tmp_path_factory.mktemp("runs") / "narrow"
    code = main(["plan", str(bundled_map_path("formation_4_narrow")), "--fleet", "triangle",
                 "--ants", "20", "--iterations", "8", "--out", str(out), "-q", "--no-log",
                 "--no-figures"])  # fmt: skip
    assert code == 0
    return out


def test_simulate_passes(run_cli, planned_run):
    res = run_cli("simulate", planned_run)
    assert res.code == 0, res.err
    assert "simulation passed" in res.out
    assert "min separation" in res.out and "formation error" in res.out
    for name in ("leader", "follower1", "follower2"):
        assert name in res.out


def test_simulate_violation_exits_1_naming_vessel(run_cli, planned_run):
    res = run_cli("simulate", planned_run, "--max-turn-rate", "0.02")
    assert res.code == 1
    lines = [ln for ln in res.err.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert "safety check failed" in lines[0]
    assert "vessel" in lines[0] and " s " in lines[0] and " m" in lines[0]


def test_simulate_missing_run(run_cli, tmp_path):
    assert_one_line_error(run_cli("simulate", tmp_path / "nope"), "not found")


def test_custom_fleet_file(run_cli, tmp_path):
    fleet = tmp_path / "pair.json"
    fleet.write_text(json.dumps({"name": "pair", "followers": [
        {"name": "wing", "angle_deg": 0, "distance": 1}
    ]}))
    out = tmp_path / "run"
    res = run_cli("plan", bundled_map_path("formation_1_open"), "--fleet", fleet, "--ants", "10",
                  "--iterations", "4", "--out", out, "-q", "--no-log", "--no-figures")
    assert res.code == 0, res.err
    doc = json.loads((out / "summary.json").read_text())
    assert [v["name"] for v in doc["vessels"]] == ["leader", "wing"]
    assert doc["parameters"]["formation"]["followers"][0]["angle_deg"] == 0
    bad = tmp_path / "bad.json"
    bad.write_text('{"followers": [{"name": "w", "angle_deg": 0}]}')
    assert_one_line_error(
        run_cli("plan", bundled_map_path("formation_1_open"), "--fleet", bad, "-q",
                "--out", tmp_path / "r2"),
        "bad.json", "distance",
    )
