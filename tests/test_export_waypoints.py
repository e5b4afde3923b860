from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from export_fixtures import channel_tracks, make_grid, make_track
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.errors import ChartError, InputFileError, OutputError
from usvplan.export.missions.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_WAYPOINT,
    mission_items,
    mission_legs,
    switch_stations,
    thin_waypoints,
)
from usvplan.export.missions.waypoints import (
    format_decimal,
    read_waypoints,
    verify_waypoints,
    waypoints_text,
    write_waypoints,
)


@pytest.fixture
def grid():
    return make_grid()


@pytest.fixture
def tracks(grid):
    return channel_tracks(grid)


def test_layout_follows_the_rules(tracks):
    text = waypoints_text(tracks[0])
    assert text.endswith("\n") and not text.endswith("\n\n")
    lines = text[:-1].split("\n")
    assert lines[0] == "QGC WPL 110"
    body = text.split("\n", 1)[1]
    assert " " not in body and "\r" not in text and "\t\t" not in text
    for k, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12, line
        assert fields[0] == str(k)
        for f in (*fields[:4], fields[11]):
            assert f.isdigit(), line  # integers as plain digits
        for f in fields[4:11]:
            assert "." in f and len(f.split(".")[1]) == 8, f
            float(f)
            assert "nan" not in f.lower() and "inf" not in f.lower()
    home = lines[1].split("\t")
    assert home[:8] == ["0", "1", "0", "16", "0.00000000", "0.00000000", "0.00000000",
                        "0.00000000"]
    assert home[10:] == ["0.00000000", "1"]
    wp0 = tracks[0].waypoints[0].latlon
    assert float(home[8]) == pytest.approx(wp0.lat_deg, abs=1e-8)
    assert float(home[9]) == pytest.approx(wp0.lon_deg, abs=1e-8)
    for line in lines[2:]:
        f = line.split("\t")
        assert f[1] == "0" and f[2] == "3" and f[10] == "0.00000000" and f[11] == "1"


def test_thinning_keeps_first_and_last_and_spacing(tracks):
    wps = tracks[0].waypoints
    kept = thin_waypoints(wps, 2.0)
    assert kept[0] == 0 and kept[-1] == len(wps) - 1
    for a, b in zip(kept[:-1], kept[1:], strict=True):
        d = math.hypot(wps[b].xy.x_m - wps[a].xy.x_m, wps[b].xy.y_m - wps[a].xy.y_m)
        assert d >= 2.0
    # the five 1 m samples after waypoint 1 become two (at +2 m and +4 m)
    assert kept == [0, 1, 3, 5, 7, 8]


def test_thinning_of_a_tiny_track():
    grid = make_grid()
    t = make_track(grid, "x", "leader", [(55.0, 145.0), (55.5, 145.0)], 0.5)
    assert thin_waypoints(t.waypoints, 2.0) == [0, 1]


def test_speed_changes_only_where_the_speed_differs(tracks):
    items = mission_items(tracks[1])
    commands = [i.command for i in items]
    # home, start, speed 1.0, wp, speed 1.25, wp
    assert commands == [16, 16, 178, 16, 178, 16]
    speeds = [i.params[1] for i in items if i.command == MAV_CMD_DO_CHANGE_SPEED]
    # the second speed runs from 2 m (the acceptance radius) before the middle waypoint, where
    # the boat takes it as reached: those 2 m were planned at 1.0 m/s, the rest at 1.25
    assert speeds[0] == 1.0
    assert 1.0 < speeds[1] < 1.25
    assert _sailed_s(items) == pytest.approx(tracks[1].waypoints[-1].t_s, rel=1e-3)
    for i in items:
        if i.command == MAV_CMD_DO_CHANGE_SPEED:
            assert i.params[0] == 1.0 and i.params[2] in (-1.0, 0.0)
    leader = mission_items(tracks[0])
    assert sum(i.command == MAV_CMD_DO_CHANGE_SPEED for i in leader) == 1


def _leg_m(leg) -> float:
    """A mission leg's length, metres (the chart's latitude: about 30.5 N)."""
    return math.hypot((leg.end_deg[0] - leg.start_deg[0]) * 110_850.0,
                      (leg.end_deg[1] - leg.start_deg[1]) * 111_320.0
                      * math.cos(math.radians(30.5)))


def _sailed_s(items, radius_m: float = 2.0) -> float:
    """When a Rover that takes waypoints within ``radius_m`` as reached ends the mission, s."""
    legs = mission_legs(items)
    ends = switch_stations([_leg_m(leg) for leg in legs], radius_m)
    return sum(leg.hold_s + (ends[g + 1] - ends[g]) / leg.speed_mps
               for g, leg in enumerate(legs))


def test_merged_legs_keep_the_clock(grid):
    # 0.5 m steps at 1 m/s: every 4 merge into a 2 m leg (the first taken as reached at the
    # start, within the 2 m radius), and the boat still arrives on the plan's clock
    pts = [(55.0 + 0.5 * k, 145.0) for k in range(9)]
    t = make_track(grid, "x", "leader", pts, [1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0])
    items = mission_items(t)
    assert _sailed_s(items) == pytest.approx(t.waypoints[-1].t_s, rel=1e-3)
    # sailed waypoint to waypoint at these speeds (radius 0) it would arrive late
    assert _sailed_s(items, 0.0) > t.waypoints[-1].t_s + 0.4


def test_speed_after_a_crawl_starts_at_the_acceptance_radius(grid):
    # 3 m at 0.1 m/s, then 20 m at 1 m/s: the fast speed runs from 2 m before the crawl's
    # end (where a Rover takes the waypoint as reached), so the boat does not gain 2 m over a
    # 0.1 m/s crawl (18 s ahead); it arrives when the plan does
    t = _timed_track(grid, [(55.0, 145.0, 0.0), (58.0, 145.0, 30.0), (78.0, 145.0, 50.0)])
    items = mission_items(t)
    legs = mission_legs(items)
    assert legs[0].speed_mps == pytest.approx(0.1)
    assert legs[1].speed_mps == pytest.approx(22.0 / (2.0 / 0.1 + 20.0 / 1.0))
    assert _sailed_s(items) == pytest.approx(50.0, rel=1e-3)
    assert legs[1].speed_mps < 1.0  # never above the faster planned speed


def test_round_trip_through_mavwp(tmp_path, tracks):
    for track in tracks:
        path = write_waypoints(tmp_path / f"{track.name}.waypoints", track)
        got = read_waypoints(path)
        want = mission_items(track)
        assert len(got) == len(want)
        for a, b in zip(want, got, strict=True):
            assert (a.seq, a.frame, a.command, a.current, a.autocontinue) == (
                b.seq, b.frame, b.command, b.current, b.autocontinue)
            assert abs(a.lat_deg - b.lat_deg) <= 1e-7 and abs(a.lon_deg - b.lon_deg) <= 1e-7
            assert a.params == pytest.approx(b.params, abs=1e-7)
        nav = [i for i in got if i.command == MAV_CMD_NAV_WAYPOINT]
        assert nav[-1].lat_deg == pytest.approx(track.waypoints[-1].latlon.lat_deg, abs=1e-7)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f1.waypoints", "leader.waypoints"]


def test_verification_catches_a_corrupted_file(tmp_path, tracks):
    path = write_waypoints(tmp_path / "l.waypoints", tracks[0])
    items = mission_items(tracks[0])
    good = path.read_text()
    for bad in (good.replace("\t", " ", 3), good + "\n", good.replace("\t30.4", "\t30,4", 1),
                good.replace("QGC WPL 110", "QGC WPL 120"), "\ufeff" + good):
        path.write_text(bad, encoding="utf-8")
        with pytest.raises(OutputError):
            verify_waypoints(path, items)
    lines = good.splitlines(keepends=True)
    lines[3] = lines[3].replace(lines[3].split("\t")[8], "30.60000000")
    path.write_text("".join(lines))
    with pytest.raises(OutputError, match="lat_deg"):
        verify_waypoints(path, items)


def test_non_finite_values_are_refused():
    with pytest.raises(ValueError):
        format_decimal(float("nan"))
    with pytest.raises(ValueError):
        format_decimal(float("inf"))
    assert format_decimal(-0.0) == "0.00000000"
    assert format_decimal(-1e-12) == "0.00000000"
    assert format_decimal(114.123456789) == "114.12345679"


def test_text_grid_gets_no_mission(tmp_path):
    grid = make_grid(geo=False)
    t = make_track(grid, "x", "leader", [(2.5, 14.5), (20.5, 14.5)], 1.0)
    with pytest.raises(ChartError, match="geo-referenced"):
        write_waypoints(tmp_path / "x.waypoints", t)
    assert not (tmp_path / "x.waypoints").exists()


def test_read_missing_or_corrupt(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        read_waypoints(tmp_path / "none.waypoints")
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t2\n")
    with pytest.raises(InputFileError, match="bad.waypoints"):
        read_waypoints(bad)


def _comma_locale(tmp_path: Path) -> dict[str, str] | None:
    """Environment for a subprocess under a comma-decimal locale, built with localedef."""
    for name in ("de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8"):
        probe = subprocess.run(["locale", "-a"], capture_output=True, text=True).stdout
        if name.lower().replace("-", "") in probe.lower().replace("-", ""):
            return {**os.environ, "LC_ALL": name}
    if shutil.which("localedef") is None or not Path("/usr/share/i18n/locales/de_DE").exists():
        return None
    locpath = tmp_path / "locales"
    locpath.mkdir()
    made = subprocess.run(
        ["localedef", "-i", "de_DE", "-f", "UTF-8", str(locpath / "de_DE.UTF-8")],
        capture_output=True,
    )
    if not (locpath / "de_DE.UTF-8").exists():
        return None
    del made
    return {**os.environ, "LOCPATH": str(locpath), "LC_ALL": "de_DE.UTF-8"}


def test_comma_decimal_locale_cannot_leak_into_the_file(tmp_path):
    env = _comma_locale(tmp_path)
    if env is None:
        pytest.skip("no comma-decimal locale available and localedef cannot build one")
    tests_dir = Path(__file__).parent
    script = textwrap.dedent(f"""
        import locale, sys
        sys.path.insert(0, {str(tests_dir)!r})
        locale.setlocale(locale.LC_ALL, "")
        assert locale.localeconv()["decimal_point"] == ",", locale.localeconv()
        assert locale.format_string("%.2f", 1.5) == "1,50"
        from export_fixtures import channel_tracks, make_grid
        from usvplan.export.missions.waypoints import write_waypoints
        grid = make_grid()
        for t in channel_tracks(grid):
            write_waypoints({str(tmp_path)!r} + "/" + t.name + ".waypoints", t)
        print("ok")
    """)
    run = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ok"
    for name in ("leader", "f1"):
        text = (tmp_path / f"{name}.waypoints").read_text()
        assert "," not in text and " " not in text.split("\n", 1)[1]
        assert "\n\n" not in text


def _timed_track(grid, pts_t):
    """A track through (x, y, t) points: speeds from the times."""
    from usvplan.types import LatLon, PlaneXY, Waypoint

    base = make_track(grid, "w", "follower", [(x, y) for x, y, _ in pts_t], 1.0)
    wps = []
    for k, ((x, y, t), w) in enumerate(zip(pts_t, base.waypoints, strict=True)):
        speed = 0.0
        if k:
            px, py, pt = pts_t[k - 1]
            speed = math.hypot(x - px, y - py) / (t - pt)
        wps.append(Waypoint(PlaneXY(x, y), t, speed, LatLon(w.latlon.lat_deg, w.latlon.lon_deg)))
    import dataclasses

    return dataclasses.replace(base, waypoints=tuple(wps))


def test_waits_become_whole_second_holds_and_keep_the_clock(grid):
    # A -> B in 10 s, wait 20.6 s at B, B -> C in 10 s, wait at C
    t = _timed_track(grid, [(55.0, 145.0, 0.0), (75.0, 145.0, 10.0), (75.0, 145.0, 30.6),
                            (95.0, 145.0, 40.6), (95.0, 145.0, 70.0)])
    items = mission_items(t)
    navs = [i for i in items[1:] if i.command == MAV_CMD_NAV_WAYPOINT]
    assert len(navs) == 3  # A, B, C: the repeated points are holds, not waypoints
    assert [n.params[0] for n in navs] == [0.0, 20.0, 29.0]
    legs = mission_legs(items)
    assert legs[0].speed_mps == pytest.approx(2.0)
    assert legs[1].hold_s == 20.0
    # the boat takes B as reached 2 m before it (at 9 s), holds 20 s, then sails the 22 m to C
    # in the 11.6 s left: the 0.6 s over the whole-second hold slows the leg
    assert legs[1].speed_mps == pytest.approx(22.0 / 11.6)
    assert _sailed_s(items) == pytest.approx(40.6)


def test_a_wait_at_the_start_is_a_hold_there(grid):
    t = _timed_track(grid, [(55.0, 145.0, 0.0), (55.0, 145.0, 5.0), (75.0, 145.0, 15.0)])
    items = mission_items(t)
    assert items[1].command == MAV_CMD_NAV_WAYPOINT and items[1].params[0] == 5.0
    assert mission_legs(items)[0].speed_mps == pytest.approx(2.0)


def test_a_vessel_that_never_moves(grid):
    t = _timed_track(grid, [(55.0, 145.0, 0.0), (55.0, 145.0, 30.0)])
    items = mission_items(t)
    assert [i.command for i in items] == [16, 16]
    assert mission_legs(items) == []


@st.composite
def _random_tracks(draw):
    from usvplan.types import CellPath, LatLon, PlaneXY, Track, Waypoint

    n = draw(st.integers(2, 12))
    lat0 = draw(st.floats(-80, 80))
    lon0 = draw(st.floats(-179, 179))
    steps = draw(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(0.5, 100)),
                          min_size=n - 1, max_size=n - 1))
    x, y, t = 0.0, 0.0, 0.0
    wps = [Waypoint(PlaneXY(0.0, 0.0), 0.0, 0.0, LatLon(lat0, lon0))]
    for dx, dy, dt in steps:
        x, y, t = x + dx, y + dy, t + dt
        lat = min(89.9, max(-89.9, lat0 + y * 9e-6))
        lon = min(179.9, max(-179.9, lon0 + x * 9e-6))
        wps.append(Waypoint(PlaneXY(x, y), t, math.hypot(dx, dy) / dt, LatLon(lat, lon)))
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in wps])
    return Track("r", "leader", CellPath(np.zeros((1, 2), dtype=int)), np.zeros(1), xy,
                 tuple(wps), 1.0, 1.0, 0, 0)


@settings(max_examples=60, deadline=None)
@given(_random_tracks())
def test_any_track_gives_a_strict_file_that_round_trips(tmp_path_factory, track):
    text = waypoints_text(track)
    lines = text[:-1].split("\n")
    assert text.endswith("\n") and "" not in lines and lines[0] == "QGC WPL 110"
    for line in lines[1:]:
        fields = line.split("\t")
        assert len(fields) == 12 and all(f and " " not in f and "," not in f for f in fields)
        assert all(f.lstrip("-").replace(".", "", 1).isdigit() for f in fields)
    path = tmp_path_factory.mktemp("wp") / "r.waypoints"
    write_waypoints(path, track)  # raises if the mavwp re-read differs by more than 1e-7 deg
    assert len(read_waypoints(path)) == len(lines) - 1


def test_a_move_below_a_micrometre_is_a_hold_not_a_leg():
    # hypothesis found it: the last waypoint 3e-285 m from the first, 1 s later, was kept
    # as a leg of no length and no moving time, and the export refused it ("no usable speed")
    from usvplan.types import CellPath, LatLon, PlaneXY, Track, Waypoint

    here = LatLon(10.0, 10.0)
    wps = (
        Waypoint(PlaneXY(0.0, 0.0), 0.0, 0.0, here),
        Waypoint(PlaneXY(3e-285, 0.0), 1.0, 0.0, here),
    )
    xy = np.array([[w.xy.x_m, w.xy.y_m] for w in wps])
    track = Track("r", "leader", CellPath(np.zeros((1, 2), dtype=int)), np.zeros(1), xy, wps,
                  1.0, 1.0, 0, 0)  # fmt: skip
    items = [line.split("\t") for line in waypoints_text(track).splitlines()[1:]]
    assert [(it[3], it[4]) for it in items] == [("16", "0.00000000"), ("16", "1.00000000")]
