"""MAVLink 2 signing: key files, the accept rules, and uploads to signing sim-boats on localhost."""

from __future__ import annotations

import io
import logging
import signal
import socket

import pytest
from conftest import assert_one_line_error
from export_runs import geo_run
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from sail_runs import NAMES, sim_boats, tiny_triangle_run

from usvplan.errors import InputFileError, SafetyError
from usvplan.export.missions.signing import (
    LinkSigning,
    read_signing_key,
    signing_timestamp,
)
from usvplan.sail.fleet import Fleet
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import RunOptions, run_voyage
from usvplan.simboat.launch import start_fleet_sims

KEY = bytes(range(1, 33))
OTHER_KEY = bytes(range(101, 133))
FAST = ("--timeout", "0.3", "--retries", "1", "--heartbeat-timeout", "5")


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "fleet.key"
    path.write_bytes(KEY)
    return path


# --- key files -------------------------------------------------------------------------------


def test_key_file_is_32_bytes_or_64_hex_digits(tmp_path, key_file):
    assert read_signing_key(key_file) == KEY
    hex_file = tmp_path / "hex.key"
    hex_file.write_text(KEY.hex().upper() + "\n")
    assert read_signing_key(hex_file) == KEY


@pytest.mark.parametrize("data, needle", [
    (b"x" * 31, "holds 31 bytes"), (b"x" * 33, "holds 33 bytes"), (b"", "holds 0 bytes"),
    (b"zz" * 32, "holds 64 bytes"), (bytes(32), "all-zero")])
def test_bad_key_files(tmp_path, data, needle):
    path = tmp_path / "bad.key"
    path.write_bytes(data)
    with pytest.raises(InputFileError, match=needle) as info:
        read_signing_key(path)
    assert str(path) in str(info.value)


# --- the accept rules, on two MAVLink encoders in memory -------------------------------------


class _Wire:
    """A pymavlink 'connection' that keeps what was sent, with a MAVLink 2 encoder."""

    def __init__(self, system: int) -> None:
        self.sent = bytearray()
        self.mav = mavlink2.MAVLink(self, srcSystem=system, srcComponent=1)
        self.mav.robust_parsing = True

    def write(self, data: bytes) -> None:
        self.sent += data

    def setup_signing(self, key, sign_outgoing, allow_unsigned_callback, initial_timestamp,
                      link_id):
        s = self.mav.signing
        s.secret_key, s.sign_outgoing, s.allow_unsigned_callback = key, sign_outgoing, \
            allow_unsigned_callback
        s.timestamp, s.link_id = initial_timestamp, link_id

    def take(self) -> bytes:
        data, self.sent = bytes(self.sent), bytearray()
        return data


def _received(receiver: _Wire, data: bytes) -> list[str]:
    return [m.get_type() for m in receiver.mav.parse_buffer(data) or []]


def test_vessel_rejects_unsigned_but_radio_status():
    vessel, gcs = _Wire(1), _Wire(255)
    rules = LinkSigning(KEY, role="vessel")
    rules.attach(vessel)
    gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    gcs.mav.radio_status_send(200, 180, 50, 10, 10, 0, 0)
    assert _received(vessel, gcs.take()) == ["BAD_DATA", "RADIO_STATUS"]
    c = rules.counts()
    assert (c.unsigned_ignored, c.unsigned_accepted, c.signed) == (1, 1, 0)
    # signed with the key: accepted; with another key, or replayed: ignored
    LinkSigning(KEY, role="station").attach(gcs)
    gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    signed = gcs.take()
    assert _received(vessel, signed) == ["COMMAND_LONG"]
    assert _received(vessel, signed) == ["BAD_DATA"]  # the same timestamp again
    stranger = _Wire(254)
    LinkSigning(OTHER_KEY, role="station").attach(stranger)
    stranger.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    assert _received(vessel, stranger.take()) == ["BAD_DATA"]
    assert rules.counts().bad_signature == 2 and rules.counts().signed == 1


def test_station_takes_unsigned_only_until_the_vessel_signs():
    vessel, gcs = _Wire(1), _Wire(255)
    rules = LinkSigning(KEY, role="station")
    rules.attach(gcs)
    vessel.mav.heartbeat_send(11, 3, 0, 0, 0)
    assert _received(gcs, vessel.take()) == ["HEARTBEAT"]  # a vessel without a key yet
    LinkSigning(KEY, role="vessel").attach(vessel)
    vessel.mav.heartbeat_send(11, 3, 0, 0, 0)
    assert _received(gcs, vessel.take()) == ["HEARTBEAT"]
    vessel.mav.signing.sign_outgoing = False  # someone else, unsigned, as the vessel
    vessel.mav.heartbeat_send(11, 3, 0, 0, 0)
    assert _received(gcs, vessel.take()) == ["BAD_DATA"]
    c = rules.counts()
    assert (c.signed, c.unsigned_accepted, c.unsigned_ignored) == (1, 1, 1)
    assert "1 unsigned ignored" in rules.line("leader")


def test_signing_timestamp_counts_10us_since_2015():
    assert signing_timestamp(1420070400.0) == 0
    assert signing_timestamp(1420070401.5) == 150_000


# --- uploads to sim-boats --------------------------------------------------------------------


def test_signed_upload_to_a_signing_boat(tmp_path, run_cli, key_file):
    run = geo_run(tmp_path)
    with sim_boats([{}], signing_key=key_file) as (connections, boats, _):
        result = run_cli("upload", run, "--connect", f"leader={connections[0]}",
                         "--signing-key", key_file, *FAST)
        view = boats[0].view()
        counts = boats[0].signing.counts()
    assert result.code == 0, result.out + result.err
    assert "leader: OK" in result.out and "signed both ways" in result.out
    assert view.mission_items > 1
    assert counts.signed > 0 and counts.unsigned_ignored == 0


def test_unsigned_upload_is_rejected_and_counted_on_the_boat(tmp_path, run_cli, key_file):
    run = geo_run(tmp_path)
    with start_fleet_sims(1, processes=True, signing_key=key_file) as fleet:
        result = run_cli("upload", run, "--connect", f"leader={fleet[0]}", *FAST)
        process = fleet.processes[0]
        process.send_signal(signal.SIGINT)  # the boat says what it ignored as it stops
        out, _ = process.communicate(timeout=10)
    assert result.code == 1
    assert "leader: FAILED" in result.out
    assert "no answer" in result.out and "give --signing-key FILE" in result.out
    ignored = [ln for ln in out.splitlines() if "unsigned ignored" in ln]
    assert ignored and " 0 unsigned ignored" not in ignored[0], out


def test_upload_with_another_key_says_so(tmp_path, run_cli, key_file):
    run = geo_run(tmp_path)
    other = tmp_path / "other.key"
    other.write_text(OTHER_KEY.hex())
    with sim_boats([{}], signing_key=key_file) as (connections, boats, _):
        result = run_cli("upload", run, "--connect", f"leader={connections[0]}",
                         "--signing-key", other, "--timeout", "0.3", "--retries", "1",
                         "--heartbeat-timeout", "2")
        view = boats[0].view()
    assert result.code == 1
    assert "no vehicle heartbeat" in result.out and "another key" in result.out
    assert view.mission_items == 0


def test_setup_signing_installs_the_key(tmp_path, run_cli, key_file):
    run = geo_run(tmp_path)
    with sim_boats([{}]) as (connections, boats, _):
        connect = f"leader={connections[0]}"
        installed = run_cli("upload", run, "--connect", connect, "--signing-key", key_file,
                            "--setup-signing", *FAST)
        assert boats[0].signing.enabled
        unsigned = run_cli("upload", run, "--connect", connect, *FAST)
        signed = run_cli("upload", run, "--connect", connect, "--signing-key", key_file, *FAST)
    assert installed.code == 0, installed.out
    assert "signing key installed" in installed.out and "signed both ways" in installed.out
    assert unsigned.code == 1 and "give --signing-key" in unsigned.out
    assert signed.code == 0, signed.out


# --- bad input: one line, exit 2, nothing sent -----------------------------------------------


@pytest.fixture
def listener():
    """A UDP socket standing for a vessel: the test checks nothing came to it."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.3)
        yield s, f"udpout:127.0.0.1:{s.getsockname()[1]}"


def _nothing_came(sock: socket.socket) -> bool:
    try:
        sock.recv(4096)
    except TimeoutError:
        return True
    return False


@pytest.mark.parametrize("command", ["upload", "run"])
def test_wrong_length_key_exit_2_nothing_sent(tmp_path, run_cli, listener, command):
    run = geo_run(tmp_path)
    bad = tmp_path / "short.key"
    bad.write_bytes(b"\x01" * 16)
    sock, connection = listener
    connects = ["--connect", f"leader={connection}"]
    if command == "run":
        connects += ["--connect", "f1=udpout:127.0.0.1:9"]
    result = run_cli(command, run, *connects, "--signing-key", bad)
    assert_one_line_error(result, str(bad), "32 bytes", "16 bytes")
    assert _nothing_came(sock)


def test_sim_boat_wrong_length_key_exit_2(tmp_path, run_cli):
    bad = tmp_path / "long.key"
    bad.write_bytes(b"\x01" * 40)
    assert_one_line_error(run_cli("sim-boat", "--connect", "udpin:127.0.0.1:0",
                                  "--signing-key", bad), str(bad), "40 bytes")


def test_setup_signing_needs_a_key(tmp_path, run_cli, listener):
    sock, connection = listener
    result = run_cli("upload", geo_run(tmp_path), "--connect", f"leader={connection}",
                     "--setup-signing")
    assert_one_line_error(result, "--setup-signing needs --signing-key")
    assert _nothing_came(sock)


def test_signed_upload_to_a_boat_without_a_key_says_it_did_not_sign(tmp_path, run_cli,
                                                                      key_file):
    with sim_boats([{}]) as (connections, boats, _):
        result = run_cli("upload", geo_run(tmp_path), "--connect", f"leader={connections[0]}",
                         "--signing-key", key_file, *FAST)
        assert not boats[0].signing.enabled
    assert result.code == 0, result.out
    assert "the vehicle did NOT sign" in result.out


def test_unsigned_run_against_signing_boats_stops_before_the_start(tmp_path, key_file):
    run_dir = tiny_triangle_run(tmp_path)
    plan = load_voyage_plan(run_dir, list(NAMES))
    options = RunOptions(upload=True, mission_timeout_s=0.3, mission_retries=1,
                         heartbeat_timeout_s=5.0)
    with sim_boats([{}, {}, {}], signing_key=key_file) as (connections, boats, _):
        with pytest.raises(SafetyError, match="give --signing-key FILE"):
            run_voyage(plan, dict(zip(NAMES, connections, strict=True)), options,
                       out=io.StringIO())
        views = [b.view() for b in boats]
        ignored = [b.signing.counts().unsigned_ignored for b in boats]
    assert all(v.mission_items == 0 and not v.armed for v in views)
    assert all(n > 0 for n in ignored), ignored


def test_run_warns_of_a_boat_that_does_not_sign(tmp_path, caplog):
    plan = load_voyage_plan(tiny_triangle_run(tmp_path), list(NAMES))
    with sim_boats([{}, {}, {}]) as (connections, _, _):
        fleet = Fleet(plan, dict(zip(NAMES, connections, strict=True)), lambda n, b: None,
                      signing_key=KEY)
        try:
            fleet.reach(5.0)
            with caplog.at_level(logging.WARNING, logger="usvplan"):
                fleet.check_missions(upload=True, timeout_s=0.5, retries=2)
            lines = fleet.signing_lines()
        finally:
            fleet.close()
    warned = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warned) == 3 and all("does not sign its packets" in w for w in warned)
    assert len(lines) == 3 and all("the vessel did NOT" in ln for ln in lines)
