import pytest

from usvplan.bench.fleet import run_fleet_bench


@pytest.mark.slow
def test_fleet_bench_report_quick():
    lines = []
    md = run_fleet_bench(seeds=1, quick=True, large=False, progress=lines.append)
    assert "### Table 4" in md and "### Table 5" in md and "### Table 6" in md
    assert "### F_k feedback on vs off" in md
    assert "| formation_4_narrow | follower2 |" in md
    assert "11.6934" in md  # the paper's figure beside ours
    assert "0 failed to plan, 0 simulated violations" in md
    assert any(line.startswith("table 6 3px 5% (161x161)") for line in lines)
