"""Issue 19's run, on demand (``-m slow``, about 2 minutes): a triangle that was held at its start.

Triangle at 14 m spacing, 7 m minimum separation, in a 76 m channel with a 12 m island (4 m
cells), sailed by ``run`` at its defaults on three sim-boats in a 0.12 m/s cross current,
follower1 15 % slow (more than the 0.9 speed margin covers). Before the missions' speeds ran
from where a Rover takes a waypoint as reached, follower2 gained 2 m over a 0.12 m/s crawl
while forming up and the fleet was held at 6-7 m in its first 15 s; with the 5 m along-track
tolerance, at 7.0 m after 16 s; with the 30 s horizon (the slow boat 3 s behind was thought
able to catch up), at 6.9 m after 35 s. Now: the closest pair 8.1 m.

Time scale 4: above about 10 the sim-boats' telemetry, 20 Hz of wall time, is a metre or more
stale and the separation rule trips on the latency alone.
"""

from __future__ import annotations

import io

import pytest
from chart_synth import channel_with_island_grid
from sail_runs import NAMES, sim_boats

from usvplan.cli.main import main
from usvplan.sail.control import SpeedLaw
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

pytestmark = pytest.mark.slow


def test_triangle_with_a_slow_boat_is_not_held_at_its_start(tmp_path):
    run = tmp_path / "tri"
    grid = channel_with_island_grid(tmp_path)
    assert main(["plan", str(grid), "--fleet", "triangle", "--out", str(run), "-q",
                 "--spacing-m", "14", "--min-separation-m", "7", "--start-cell", "17,1",
                 "--goal-cell", "17,103", "--no-figures", "--no-log"]) == 0
    plan = load_voyage_plan(run, list(NAMES))
    options = RunOptions(law=SpeedLaw(), upload=True, resume=ResumePolicy("end"),
                         link_timeout_s=3.0, message_rate_hz=20.0, control_hz=20.0)
    with sim_boats([{}, {"speed_bias": 0.85}, {}], time_scale=4.0, current_mps=0.12,
                   current_deg=0.0) as (connections, _, _):
        out = io.StringIO()
        outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)), options, out=out)
    assert outcome.status == "complete", out.getvalue()[-2000:]
    assert not outcome.holds
