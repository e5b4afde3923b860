"""Faults ``usvplan run`` survives, on localhost: a link lost for 10 s, a GPS jump, a mangled link.

Each boat's link can go through a UDP relay (ground <-> relay <-> boat) that
drops everything for a while, rewrites a GLOBAL_POSITION_INT, or duplicates,
reorders and corrupts packets and adds random bytes.
"""

from __future__ import annotations

import io
import json
import random
import select
import socket
import threading
import time
from contextlib import contextmanager

import pytest
from mcap.reader import make_reader
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from sail_runs import NAMES, sim_boats, tiny_triangle_run

from usvplan.sail.command_socket import send_command
from usvplan.sail.fix_gate import FixGate
from usvplan.sail.link import MODE_AUTO, MODE_LOITER, VesselState
from usvplan.sail.run_folder import load_voyage_plan
from usvplan.sail.supervisor import ResumePolicy, RunOptions, run_voyage

M_PER_DEG = 111320.0


class Relay:
    """A UDP relay between the ground station and one boat; ``mangle(data, up)`` -> datagrams."""

    def __init__(self, boat_connection):
        self.boat = ("127.0.0.1", int(boat_connection.rsplit(":", 1)[1]))
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.ground = None
        self.dropping = threading.Event()
        self.mangle = None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    @property
    def connection(self):
        return f"udpout:127.0.0.1:{self.front.getsockname()[1]}"

    def _run(self):
        while not self.stop.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for sock in ready:
                data, addr = sock.recvfrom(65536)
                up = sock is self.front
                if up:
                    self.ground = addr
                if self.dropping.is_set():
                    continue
                out = [data] if self.mangle is None else self.mangle(data, up)
                target = self.boat if up else self.ground
                for d in out:
                    (self.back if up else self.front).sendto(d, target)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=2)
        self.front.close()
        self.back.close()


@contextmanager
def relayed(connections):
    relays = [Relay(c) for c in connections]
    try:
        yield relays
    finally:
        for r in relays:
            r.close()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("faults"))


def opts(resume, **more):
    return RunOptions(**({"upload": True, "resume": resume, "link_timeout_s": 3.0,
                          "message_rate_hz": 10.0, "control_hz": 20.0} | more))


def read_log(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        msgs = [(c.topic, m.log_time, json.loads(m.data)) for _, c, m in reader.iter_messages()]
    return msgs


def in_thread(plan, links, options):
    result = {}

    def sail():
        try:
            result["outcome"] = run_voyage(plan, links, options, out=io.StringIO())
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            result["error"] = exc

    thread = threading.Thread(target=sail, daemon=True)
    thread.start()
    return thread, result


def wait_for(done, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if done():
            return
        time.sleep(0.05)
    raise AssertionError("timed out")


# --- the GPS gate on its own -------------------------------------------------------------------

def state(x_m, ms, k):
    return VesselState(lat_deg=x_m / M_PER_DEG, lon_deg=0.0, time_boot_ms=ms, position_s=k)


def test_gate_ignores_one_jump_and_takes_a_lasting_one():
    gate = FixGate(lambda lat, lon: (lat * M_PER_DEG, lon * M_PER_DEG), {"b": 1.0}, persist=3)
    seen = []
    for k, x in enumerate([0.0, 0.2, 100.4, 0.6, 0.8]):  # one sample 100 m off
        s, note = gate.gate("b", state(x, 200 * k, k))
        seen.append((round(s.lat_deg * M_PER_DEG, 1), note and note.action))
    assert seen == [(0.0, None), (0.2, None), (0.2, "ignored"), (0.6, None), (0.8, None)]
    seen = []
    for k, x in enumerate([101.0, 101.2, 101.4, 101.6], start=30):  # it stays there
        s, note = gate.gate("b", state(x, 200 * k, k))
        seen.append((round(s.lat_deg * M_PER_DEG, 1), note and note.action))
    assert seen == [(0.8, "ignored"), (0.8, "ignored"), (101.4, "accepted"), (101.6, None)]
    assert gate.gate("b", state(1.6, 6000, 98))[1].action == "ignored"  # late, and far
    assert gate.gate("b", state(500.0, 10, 99))[1] is None  # a reboot: the gate starts again


# --- a link lost for 10 s ----------------------------------------------------------------------

def test_link_lost_10_s_holds_then_resumes_on_the_same_clock(run_dir):
    plan = load_voyage_plan(run_dir, list(NAMES))
    with sim_boats([{}, {}, {}], time_scale=4.0) as (connections, boats, _), \
            relayed(connections) as relays:
        links = dict(zip(NAMES, [r.connection for r in relays], strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("auto-after", 1.0)))
        wait_for(lambda: boats[0].view().mode == MODE_AUTO)
        time.sleep(1.0)  # sailing: 4 s of plan, 20 schedule samples before the hold
        relays[0].dropping.set()  # the leader's link goes: both ways, 10 s
        time.sleep(10.0)
        relays[0].dropping.clear()
        # back: held until the rule holds again, then resumed by itself (AUTO to all)
        wait_for(lambda: [b.view().mode for b in boats] == [MODE_AUTO] * 3, 20.0)
        time.sleep(0.5)  # 10 schedule samples after the resume
        assert send_command(run_dir, "end").startswith("ok")
        thread.join(timeout=30)
        modes = [b.view().mode for b in boats]
    assert "error" not in result, result
    outcome = result["outcome"]
    assert (outcome.holds[0].rule, outcome.holds[0].vessel) == ("link", "leader")
    assert modes == [MODE_LOITER] * 3
    msgs = read_log(outcome.log_path)
    holds = [(t, d) for topic, t, d in msgs if topic == "/voyage/holds"]
    assert [d["action"] for _, d in holds][:2] == ["hold", "resume"]
    held_ns, resumed_ns = holds[0][0], holds[1][0]
    assert (resumed_ns - held_ns) / 1e9 > 5.0  # the hold lasted until the link came back
    # the leader heard again while held, still in AUTO: told LOITER again before the resume
    logs = [d["message"] for topic, _, d in msgs if topic == "/log"]
    assert any("leader in AUTO while the fleet is held: LOITER again" in m for m in logs), logs
    # the plan clock keeps its place: follower1's plan time goes on from where it was held
    sched = [(t, d["plan_time_s"]) for topic, t, d in msgs if topic == "/voyage/follower1/schedule"]
    before = max(p for t, p in sched if t <= held_ns)
    after = min(p for t, p in sched if t > resumed_ns)
    assert abs(after - before) < 2.0, (before, after)  # not the 40+ s of the hold at x4


# --- a GPS jump ---------------------------------------------------------------------------------

def jump_positions(sysid, north_m, count):
    """A mangle that moves ``count`` GLOBAL_POSITION_INT of ``sysid`` ``north_m`` north."""
    parser = mavlink2.MAVLink(None)
    left = {"n": count, "armed": False}

    def mangle(data, up):
        if up or not left["armed"] or left["n"] <= 0:
            return [data]
        msgs = parser.parse_buffer(data) or []
        if len(msgs) != 1 or msgs[0].get_type() != "GLOBAL_POSITION_INT":
            return [data]
        msg = msgs[0]
        left["n"] -= 1
        msg.lat += int(north_m / M_PER_DEG * 1e7)
        mav = mavlink2.MAVLink(None, srcSystem=msg.get_srcSystem(),
                               srcComponent=msg.get_srcComponent())
        mav.seq = msg.get_seq()
        return [msg.pack(mav, force_mavlink1=False)]

    return mangle, left


@pytest.mark.parametrize("count, held", [(1, False), (40, True)])
def test_gps_jump_of_100_m(run_dir, count, held):
    plan = load_voyage_plan(run_dir, list(NAMES))
    # x40: 4 s of plan between samples, so the gate's limit (15 m and the top speed times
    # that) stays far below the 100 m jump
    with sim_boats([{}, {}, {}], time_scale=40.0) as (connections, boats, _), \
            relayed(connections) as relays:
        mangle, left = jump_positions(2, 100.0, count)
        relays[1].mangle = mangle
        links = dict(zip(NAMES, [r.connection for r in relays], strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("end")))
        wait_for(lambda: boats[1].view().mode == MODE_AUTO)
        time.sleep(1.0)
        left["armed"] = True
        if not held:  # a lone jump: 80 s of the voyage past it unheld, then ended from elsewhere
            wait_for(lambda: left["n"] <= 0, 10.0)  # (test_sail_run sails one to completion)
            thread.join(timeout=2.0)
            assert send_command(run_dir, "end").startswith("ok")
        thread.join(timeout=90)
        modes = [b.view().mode for b in boats]
    assert "error" not in result, result
    outcome = result["outcome"]
    assert count - left["n"] >= min(count, 3)  # the jumps went out (a hold may end it sooner)
    logs = [d["message"] for topic, _, d in read_log(outcome.log_path) if topic == "/log"]
    assert any("follower1: GPS jump of 100 m ignored" in m for m in logs), logs
    if held:  # a lasting jump is the boat's position: the rules hold the fleet
        assert outcome.status == "held", outcome
        assert outcome.holds[0].vessel.startswith("follower1") or "follower1" in \
            outcome.holds[0].detail, outcome.holds
        assert any("follower1: GPS position 100 m from its last good fix" in m for m in logs)
    else:
        assert outcome.status == "ended" and not outcome.holds, outcome.holds
    assert modes == [MODE_LOITER] * 3


# --- a mangled link ------------------------------------------------------------------------------

def fuzzer(seed, rate):
    rng = random.Random(seed)
    held_back = {True: [], False: []}

    def mangle(data, up):
        out = []
        if rng.random() < rate:  # corrupted: one byte flipped
            b = bytearray(data)
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            data = bytes(b)
        if rng.random() < rate:  # reordered: sent after the next one
            held_back[up].append(data)
            return out
        out.append(data)
        if rng.random() < rate:  # duplicated
            out.append(data)
        if rng.random() < rate:  # random bytes
            out.append(rng.randbytes(rng.randrange(1, 300)))
        out += held_back[up]
        held_back[up].clear()
        return out

    return mangle


def test_fuzzed_links_never_crash_run_and_leave_the_fleet_in_loiter(run_dir):
    plan = load_voyage_plan(run_dir, list(NAMES))
    with sim_boats([{}, {}, {}], time_scale=40.0) as (connections, boats, _), \
            relayed(connections) as relays:
        links = dict(zip(NAMES, [r.connection for r in relays], strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("auto-after", 0.5)))
        wait_for(lambda: [b.view().mode for b in boats] == [MODE_AUTO] * 3)
        for k, relay in enumerate(relays):  # sailing: from now on every link is mangled
            relay.mangle = fuzzer(k, 0.1)
        # fuzz for a bounded time (200 s of the voyage at x40), then end it from elsewhere
        thread.join(timeout=5.0)
        if thread.is_alive():
            assert send_command(run_dir, "end").startswith("ok")
        thread.join(timeout=60)
        for relay in relays:
            relay.mangle = None  # the last look at the boats is clean
        views = [b.view() for b in boats]
    assert not thread.is_alive()
    assert "error" not in result, repr(result.get("error"))
    assert result["outcome"].status in ("complete", "held", "ended")
    assert [v.mode for v in views] == [MODE_LOITER] * 3


def drop_loiter_commands(count):
    """A mangle that drops the first ``count`` DO_SET_MODE LOITER commands sent to its boat."""
    parser = mavlink2.MAVLink(None)
    left = {"n": count}

    def mangle(data, up):
        if not up or left["n"] <= 0:
            return [data]
        msgs = parser.parse_buffer(data) or []
        if any(m.get_type() == "COMMAND_LONG" and m.command == mavlink2.MAV_CMD_DO_SET_MODE
               and int(m.param2) == MODE_LOITER for m in msgs):
            left["n"] -= 1
            return []
        return [data]

    return mangle, left


def test_an_unanswered_loiter_at_the_end_is_sent_again_until_the_boat_loiters(run_dir):
    plan = load_voyage_plan(run_dir, list(NAMES))
    with sim_boats([{}, {}, {}], time_scale=40.0) as (connections, boats, _), \
            relayed(connections) as relays:
        links = dict(zip(NAMES, [r.connection for r in relays], strict=True))
        thread, result = in_thread(plan, links, opts(ResumePolicy("end")))
        wait_for(lambda: [b.view().mode for b in boats] == [MODE_AUTO] * 3)
        # more LOITERs lost than one command's re-sends (4 tries)
        relays[1].mangle, left = drop_loiter_commands(6)
        wait_for(lambda: send_command(run_dir, "end").startswith("ok"), 10.0)
        thread.join(timeout=60)
        modes = [b.view().mode for b in boats]
    assert "error" not in result, repr(result.get("error"))
    assert left["n"] == 0
    assert modes == [MODE_LOITER] * 3
    logs = [d["message"] for topic, _, d in read_log(result["outcome"].log_path)
            if topic == "/log"]
    assert any("every vessel in LOITER (confirmed after re-sending)" in m for m in logs), logs
