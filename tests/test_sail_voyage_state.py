"""The supervisor's bookkeeping without sockets: plan clock through a hold, resume policy, table."""

from __future__ import annotations

import io

import pytest
from sail_runs import NAMES, tiny_triangle_run

from usvplan.errors import ParameterError
from usvplan.sail.control import SpeedLaw
from usvplan.sail.link import VesselState
from usvplan.sail.live_table import LiveTable, TableRow, render_rows
from usvplan.sail.rules import RuleLimits
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy
from usvplan.sail.voyage_state import VoyageTracker


def test_vessel_clock_maps_wall_to_boot_time():
    # a sim at time scale 10: 1 s of wall is 10 000 ms of its clock
    s = VesselState(clock=((100.0, 5000), (100.5, 10000), (101.0, 15000)))
    assert s.boot_ms_at(100.25) == pytest.approx(7500.0)
    assert s.boot_ms_at(102.0) == pytest.approx(25000.0)  # extrapolated from the last two


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    return load_voyage_plan(tiny_triangle_run(tmp_path_factory.mktemp("state")), list(NAMES))


def state_at(plan, mono_s, boot_ms, xy):
    lat, lon = plan.geo.xy_m_to_latlon([xy])[0]
    return VesselState(heartbeat_s=mono_s, lat_deg=float(lat), lon_deg=float(lon),
                       time_boot_ms=boot_ms, position_s=mono_s, mission_seq=3,
                       clock=((mono_s - 1.0, boot_ms - 1000), (mono_s, boot_ms)))


def test_a_hold_pauses_the_plan_clock(plan):
    limits = RuleLimits(link_timeout_s=5.0, min_separation_m=0.0, off_track_m=1e6)
    tracker = VoyageTracker(plan, SpeedLaw(), limits)
    start = {n: state_at(plan, 10.0, 1000, plan.track(n).position_at(0.0)) for n in NAMES}
    tracker.started(10.0)
    assert tracker.plan_time_s("leader", start["leader"]) == pytest.approx(0.0)
    held = {n: state_at(plan, 20.0, 11000, plan.track(n).position_at(10.0)) for n in NAMES}
    assert tracker.plan_time_s("leader", held["leader"]) == pytest.approx(10.0)
    tracker.paused(20.0, held)
    back = {n: state_at(plan, 50.0, 41000, plan.track(n).position_at(10.0)) for n in NAMES}
    tracker.resumed(50.0, back)
    # 30 s held: the schedule resumes where it stopped, no lag for the time in LOITER
    assert tracker.plan_time_s("leader", back["leader"]) == pytest.approx(10.0)
    step = tracker.step(back, 50.0)
    assert step.hold is None and abs(step.samples["leader"]["lag_s"]) < 0.5
    # entering AUTO again reset the autopilot's speed: every vessel is told its speed at once
    assert set(step.speed_commands) == set(NAMES)
    assert all(v <= plan.track(n).top_speed_mps for n, v in step.speed_commands.items())


def test_resume_policy_parse():
    assert ResumePolicy.parse("operator").kind == "operator"
    assert ResumePolicy.parse("end").kind == "end"
    assert ResumePolicy.parse("auto-after:12.5") == ResumePolicy("auto-after", 12.5)
    for bad in ("auto-after:", "auto-after:-1", "later", "auto-after:nan"):
        with pytest.raises(ParameterError, match="--resume"):
            ResumePolicy.parse(bad)


def test_live_table_plain_and_tty():
    rows = [TableRow("leader", "AUTO", "3/18", 1.25, None, 0.6, 0.62),
            TableRow("follower1", "AUTO", "4/20", -7.0, 3.5, 0.7, None)]
    lines = render_rows(rows, plan_time_s=12.0)
    assert lines[0] == "plan time 12.0 s"
    assert lines[1].split() == ["vessel", "mode", "leg", "lag", "s", "slot", "m", "speed", "m/s",
                                "cmd", "m/s"]
    assert lines[2].split() == ["leader", "AUTO", "3/18", "+1.2", "-", "0.60", "0.62"]
    plain = io.StringIO()
    table = LiveTable(plain, tty=False, plain_every_s=3600.0)
    table.update(rows)
    table.update(rows)  # not due: printed once
    assert plain.getvalue().count("follower1") == 1
    tty = io.StringIO()
    table = LiveTable(tty, tty=True)
    table.update(rows)
    table.update(rows)
    assert "\x1b[3F\x1b[J" in tty.getvalue()  # redrawn over its 3 lines
