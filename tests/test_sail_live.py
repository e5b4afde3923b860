"""``usvplan run --live``: the voyage over the Foxglove WebSocket protocol, read by a client here.

The client is a plain WebSocket one (``websockets``) speaking ``foxglove.websocket.v1``:
it reads the server's advertisements, subscribes to a channel and decodes the binary
message frames (opcode 1, subscription id u32, log time u64, then the JSON message).
"""

from __future__ import annotations

import json
import socket
import struct
import threading
import time

import pytest
from conftest import assert_one_line_error
from sail_runs import tiny_triangle_run
from websockets.sync.client import connect

from usvplan.errors import ParameterError
from usvplan.export.log import foxglove_messages as fm
from usvplan.sail.live_view import LiveView, parse_live_address
from usvplan.sail.voyage_log import voyage_schema_data

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
KEY = bytes(range(7, 39))


class FoxgloveClient(threading.Thread):
    """Subscribe to ``topic`` once advertised; keep the decoded messages (bounded in time).

    foxglove-sdk 0.30 serves the protocol as ``foxglove.sdk.v1``, the successor of
    ``foxglove.websocket.v1`` (the same messages); the client offers both.
    """

    def __init__(self, url: str, topic: str, *, want: int = 3, timeout_s: float = 60.0) -> None:
        super().__init__(daemon=True)
        self.url, self.topic, self.want, self.timeout_s = url, topic, want, timeout_s
        self.channel: dict | None = None
        self.messages: list[tuple[int, dict]] = []
        self.connected = threading.Event()
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            self.error = exc

    def _run(self) -> None:
        deadline = time.monotonic() + self.timeout_s
        subscriptions: set[int] = set()
        last_try = 0.0
        with connect(self.url, subprotocols=SUBPROTOCOLS, open_timeout=10) as ws:
            self.subprotocol = ws.subprotocol
            self.connected.set()
            while len(self.messages) < self.want and time.monotonic() < deadline:
                if self.channel is not None and not self.messages and (
                        time.monotonic() - last_try > 1.0):
                    # (again, should the first have crossed the advertisement in the server)
                    subscriptions.add(len(subscriptions) + 1)
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": max(subscriptions), "channelId": self.channel["id"]}]}))
                    last_try = time.monotonic()
                try:
                    frame = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg.get("op") == "advertise" and self.channel is None:
                        self.channel = next((ch for ch in msg["channels"]
                                             if ch["topic"] == self.topic), None)
                    continue
                opcode, sub_id, log_time = struct.unpack_from("<BIQ", frame)
                if opcode == 1 and sub_id in subscriptions:
                    self.messages.append((log_time, json.loads(frame[13:])))


def test_parse_live_address():
    assert parse_live_address("8765") == ("127.0.0.1", 8765)
    assert parse_live_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_live_address("[::1]:0") == ("::1", 0)
    for bad in ("", "x", ":80", "host:", "1:99999"):
        with pytest.raises(ParameterError, match="HOST:"):
            parse_live_address(bad)


def test_a_client_subscribes_and_decodes_a_location_fix():
    fix = fm.dumps(fm.location_fix(1_700_000_000_000_000_000, "leader", 30.5, 114.3,
                                   heading_rad=0.5, speed_mps=1.0, rgb=(0.1, 0.2, 0.3)))
    with LiveView("127.0.0.1", 0) as live:
        live("/voyage/leader/fix", "foxglove.LocationFix", fix, 1)  # advertised, nobody sees
        client = FoxgloveClient(live.url, "/voyage/leader/fix", want=1, timeout_s=20)
        client.start()
        t = 2
        while client.is_alive() and t < 400:  # until the subscription is in
            live("/voyage/leader/fix", "foxglove.LocationFix", fix, t)
            t += 1
            time.sleep(0.05)
        client.join(timeout=5)
    assert client.error is None, client.error
    assert client.channel is not None
    assert client.channel["encoding"] == "json"
    assert client.channel["schemaName"] == "foxglove.LocationFix"
    assert client.channel["schemaEncoding"] == "jsonschema"
    assert json.loads(client.channel["schema"]) == json.loads(
        voyage_schema_data("foxglove.LocationFix"))
    (log_time, msg), = client.messages
    assert log_time >= 2
    assert (msg["latitude"], msg["longitude"]) == (30.5, 114.3)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("live"))


def _connects(first: str) -> list[str]:
    """--connect for the triangle's vessels: the leader at ``first``, the others nowhere."""
    return ["--connect", f"leader={first}", "--connect", "follower1=udpout:127.0.0.1:9",
            "--connect", "follower2=udpout:127.0.0.1:9"]


# A whole signed voyage seen live: test_sail_run.py's voyage (one voyage for both).


# --- bad input ------------------------------------------------------------------------------


def test_live_on_a_port_in_use_exit_2_nothing_sent(run_dir, run_cli):
    with socket.socket() as taken, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vessel:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        vessel.bind(("127.0.0.1", 0))
        vessel.settimeout(0.3)
        port = taken.getsockname()[1]
        connects = _connects(f"udpout:127.0.0.1:{vessel.getsockname()[1]}")
        result = run_cli("run", run_dir, *connects, "--live", f"127.0.0.1:{port}")
        assert_one_line_error(result, "--live", str(port))
        with pytest.raises(TimeoutError):
            vessel.recv(4096)


def test_live_view_is_served_then_closed(run_dir, run_cli):
    """The CLI announces the live view, and frees its port however the run ends."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    result = run_cli("run", run_dir, *_connects("udpout:127.0.0.1:9"), "--heartbeat-timeout",
                     "0.5", "--live", str(port))
    assert f"live view: ws://127.0.0.1:{port}" in result.out
    assert_one_line_error(result, "no heartbeat")
    assert _bindable(port)  # free again (the server stops in the background)


def _bindable(port: int, within_s: float = 5.0) -> bool:
    deadline = time.monotonic() + within_s
    while True:
        with socket.socket() as again:
            try:
                again.bind(("127.0.0.1", port))
                return True
            except OSError:
                if time.monotonic() > deadline:
                    return False
        time.sleep(0.05)
