"""``usvplan run`` against sim-boats on localhost: a whole voyage, its log, and the figures.

One voyage (module fixture) of the tiny triangle at time scale 40 with a cross
current on every boat and follower1 10 % slow, every link signed and the voyage served
live to two Foxglove clients (``test_sail_live``'s); the tests inspect what it did.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from mcap.reader import make_reader
from sail_runs import NAMES, sim_boats, tiny_triangle_run
from test_sail_live import KEY, FoxgloveClient

from usvplan.sail.control import SpeedLaw
from usvplan.sail.link import MODE_LOITER
from usvplan.sail.live_view import LiveView
from usvplan.sail.plan_clock import scheduled_formation_errors_m
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

TOL_S, TOL_M = 3.0, 3.0
SCALE, RATE_HZ = 40.0, 20.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("sail"))


def read_log(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(schema, channel, message) for schema, channel, message in
                    reader.iter_messages()]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return summary, messages, metadata


@pytest.fixture(scope="module")
def signed_live_voyage(run_dir, tmp_path_factory):
    """The voyage on signing sim-boats, signed, with Foxglove clients following it live."""
    key_file = tmp_path_factory.mktemp("key") / "fleet.key"
    key_file.write_text(KEY.hex() + "\n")
    plan = load_voyage_plan(run_dir, list(NAMES))
    with LiveView("127.0.0.1", 0) as live:
        options = RunOptions(law=SpeedLaw(tolerance_s=TOL_S, tolerance_m=TOL_M, horizon_s=30.0),
                             upload=True, resume=ResumePolicy("end"), link_timeout_s=3.0,
                             message_rate_hz=RATE_HZ, control_hz=20.0, signing_key=KEY,
                             tap=live)
        clients = (FoxgloveClient(live.url, "/voyage/leader/fix", want=5),
                   FoxgloveClient(live.url, "/voyage/follower1/schedule", want=5))
        for client in clients:
            client.start()
            assert client.connected.wait(10)
        configs = [{}, {"speed_bias": 0.9}, {}]
        with sim_boats(configs, time_scale=SCALE, current_mps=0.1, current_deg=90.0,
                       signing_key=key_file) as (connections, boats, _):
            out = io.StringIO()
            outcome = run_voyage(plan, dict(zip(NAMES, connections, strict=True)), options,
                                 out=out)
            views = [b.view() for b in boats]
            boat_counts = [b.signing.counts() for b in boats]
        for client in clients:
            client.join(timeout=10)
    return (plan, outcome, out.getvalue(), views), boat_counts, clients


@pytest.fixture(scope="module")
def voyage(signed_live_voyage):
    """The plan, the outcome, what ``run`` printed, and the boats at the end."""
    return signed_live_voyage[0]


def test_signed_voyage_seen_live(signed_live_voyage):
    """A whole voyage on signing sim-boats, signed, and a Foxglove client following it."""
    (plan, outcome, text, _), boat_counts, (fixes, lags) = signed_live_voyage
    assert outcome.status == "complete", text
    for name in NAMES:
        assert f"{name}: signed link:" in text
    assert all(c.signed > 0 and c.unsigned_ignored == 0 and c.bad_signature == 0
               for c in boat_counts), boat_counts
    assert fixes.error is None and lags.error is None, (fixes.error, lags.error)
    assert len(fixes.messages) == 5 and len(lags.messages) == 5
    first = plan.files["leader"].mission[1]  # the leader's first waypoint; the chart is 200 m
    lat0, lon0 = first.lat_deg, first.lon_deg
    for _, msg in fixes.messages:
        assert abs(msg["latitude"] - lat0) < 0.01 and abs(msg["longitude"] - lon0) < 0.01
    assert all(m["vessel"] == "follower1" and "lag_s" in m for _, m in lags.messages)


def test_voyage_completes_in_formation(voyage):
    plan, outcome, text, _ = voyage
    assert outcome.status == "complete", text
    assert not outcome.holds
    end = max(t.end_t_s for t in plan.tracks)
    planned = scheduled_formation_errors_m(plan.tracks, plan.formation, np.arange(0.0, end, 1.0))
    assert outcome.formation_error_max_m <= planned.max() + TOL_M, (outcome, planned.max())
    # each within +-TOL_S of the fleet's clock, arrivals seen to one telemetry sample each
    sample_s = SCALE / RATE_HZ
    assert outcome.arrival_spread_s is not None
    assert outcome.arrival_spread_s < 2 * TOL_S + 2 * sample_s
    assert outcome.speed_commands > 0  # the slow boat needed them


def test_fleet_left_holding_at_the_end(voyage):
    *_, views = voyage
    assert [v.mode for v in views] == [MODE_LOITER] * 3


def test_no_speed_command_above_top_speed(voyage):
    plan, outcome, _, _ = voyage
    _, messages, _ = read_log(outcome.log_path)
    sent = [json.loads(m.data) for _, c, m in messages if c.topic == "/voyage/commands"]
    speeds = [c for c in sent if c["command_name"] == "DO_CHANGE_SPEED"]
    assert len(speeds) == outcome.speed_commands
    top = {t.name: t.top_speed_mps for t in plan.tracks}
    assert all(0 < c["params"][1] <= top[c["vessel"]] for c in speeds)
    # the start: arm, AUTO and MISSION_START, each acknowledged by every vessel
    for name in ("COMPONENT_ARM_DISARM", "DO_SET_MODE", "MISSION_START"):
        acks = {c["vessel"]: c["result_name"] for c in sent if c["command_name"] == name}
        assert acks == {n: "ACCEPTED" for n in NAMES}, name


def test_voyage_mcap_opens_and_validates(voyage):
    from jsonschema import Draft202012Validator
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2

    plan, outcome, _, _ = voyage
    assert outcome.log_path.parent == plan.run_dir
    assert outcome.log_path.name.startswith("voyage-") and outcome.log_path.suffix == ".mcap"
    summary, messages, metadata = read_log(outcome.log_path)
    assert metadata["usvplan.status"]["status"] == "complete"
    topics = {c.topic for c in summary.channels.values()}
    for name in NAMES:
        assert {f"/voyage/{name}/fix", f"/voyage/{name}/planned", f"/voyage/{name}/schedule",
                f"/mavlink/{name}"} <= topics
    validators = {}
    parsed = 0
    for schema, channel, message in messages:
        if schema.name not in validators:
            validators[schema.name] = Draft202012Validator(json.loads(schema.data))
        doc = json.loads(message.data)
        validators[schema.name].validate(doc)
        if channel.topic.startswith("/mavlink/"):
            import base64
            parser = mavlink2.MAVLink(None)
            parser.robust_parsing = True
            msgs = parser.parse_buffer(base64.b64decode(doc["data"])) or []
            parsed += sum(1 for m in msgs if m.get_type() != "BAD_DATA")
    assert {"foxglove.LocationFix", "usvplan.VoyageSample", "usvplan.VoyageCommand",
            "usvplan.MavlinkPacket", "foxglove.Log"} <= set(validators)
    assert parsed > 100  # the raw links replay through a MAVLink parser
    lags = [json.loads(m.data)["lag_s"] for _, c, m in messages
            if c.topic == "/voyage/follower1/schedule"]
    assert len(lags) > 50 and max(abs(v) for v in lags) < 3 * TOL_S


def test_report_writes_the_figures(voyage, run_cli, tmp_path):
    import cv2
    from conftest import assert_one_line_error

    _, outcome, _, _ = voyage
    result = run_cli("report", outcome.log_path, "--out-dir", tmp_path, "--tolerance-s", TOL_S)
    assert result.code == 0, result.err
    stem = outcome.log_path.stem
    for kind in ("tracks", "lag", "formation"):
        image = cv2.imread(str(tmp_path / f"{stem}-{kind}.png"))
        assert image is not None and image.shape[0] > 300
    assert "voyage complete, 3 vessels" in result.out
    assert f"max {outcome.formation_error_max_m:.1f} m (the missions on the clock" in result.out
    assert_one_line_error(run_cli("report", tmp_path / "none.mcap"), "not found")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    assert_one_line_error(run_cli("report", tmp_path / "junk.mcap"), "junk.mcap")
