"""The voyage MCAP outlives a killed ``usvplan run``: readable up to its last second, cut short."""

from __future__ import annotations

import signal
import time

import pytest
from mcap.records import Message
from mcap.stream_reader import StreamReader
from sail_runs import NAMES, sim_boats, started_run_process, tiny_triangle_run

from usvplan.sail.link import MODE_AUTO
from usvplan.sail.voyage_log import FLUSH_S, VoyageLog
from usvplan.sail.voyage_read import CUT_SHORT, read_voyage

SAMPLE = {"plan_time_s": 0.0, "lag_s": 0.5, "progress_m": 1.0, "cross_track_m": 0.1,
          "speed_mps": 1.0, "leg": 1}


def stream_messages(path):
    """Messages as a plain MCAP streaming reader sees them, stopping where the file is cut."""
    out = []
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Message):
                    out.append(record)
        except Exception:  # noqa: BLE001 - the cut: a reader stops at the missing footer
            pass
    return out


def test_a_log_cut_anywhere_reads_up_to_its_last_whole_chunk(tmp_path):
    path = tmp_path / "voyage-cut.mcap"
    with VoyageLog.create(path, metadata={"vessels": "leader"}) as log:
        start = path.stat().st_size  # header and usvplan.voyage, synced at once
        for k in range(40):
            log.sample("leader", SAMPLE | {"plan_time_s": float(k)})
            log.packet("leader", bytes(range(k % 50 + 10)))
            if k % 8 == 7:
                log.flush()  # what the flusher thread does every FLUSH_S
    whole = path.read_bytes()
    assert read_voyage(path).status == "complete"
    seen = []
    for cut in range(start, len(whole), max(len(whole) // 60, 1)):
        part = tmp_path / f"voyage-cut-{cut}.mcap"
        part.write_bytes(whole[:cut])
        record = read_voyage(part)
        assert record.cut_short and record.status == CUT_SHORT
        times = record.vessels[0].plan_time_s
        assert list(times) == [float(k) for k in range(len(times))]  # a prefix, in order
        seen.append(len(times))
    assert seen == sorted(seen) and seen[-1] >= 32  # all the chunks flushed before the cut


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return tiny_triangle_run(tmp_path_factory.mktemp("durable"))


def test_sigkill_mid_voyage_leaves_a_log_read_to_its_last_second(run_dir, run_cli):
    with sim_boats([{}, {}, {}], time_scale=5.0) as (connections, boats, _):
        before = set(run_dir.iterdir())
        proc = started_run_process(run_dir, connections, "--resume", "end")
        try:
            time.sleep(3.0)
            assert [b.view().mode for b in boats] == [MODE_AUTO] * 3  # sailing
            killed_ns = time.time_ns()
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            proc.kill()
            proc.communicate(timeout=30)
    new = set(run_dir.iterdir()) - before
    (log,) = [p for p in new if p.suffix == ".mcap"]
    assert log.name.startswith("voyage-")  # under its final name, no temporary beside it
    assert not [p for p in new if p != log and p.name != ".voyage.sock"]
    # a plain streaming reader gets the messages up to about the last second
    messages = stream_messages(log)
    assert messages
    assert (killed_ns - max(m.log_time for m in messages)) / 1e9 < FLUSH_S + 1.5
    record = read_voyage(log)
    assert record.cut_short and record.status == CUT_SHORT
    for vessel in record.vessels:
        assert len(vessel.plan_time_s) > 10 and vessel.plan_time_s[-1] > 5.0  # 3 s at x5
        assert len(vessel.actual_latlon) > 10
    result = run_cli("report", log, "--out-dir", run_dir / "figures")
    assert result.code == 0, result.err
    assert f"voyage {CUT_SHORT}, 3 vessels" in result.out
    assert "the log was cut short" in result.out
    # the socket the killed voyage left behind answers nobody: --command says so, exit 2
    from conftest import assert_one_line_error

    assert_one_line_error(run_cli("run", run_dir, "--command", "status"), "no voyage",
                          "is running", "nothing was sent")


def test_finished_log_says_how_it_ended(tmp_path):
    path = tmp_path / "voyage-done.mcap"
    with VoyageLog.create(path, metadata={"vessels": ",".join(NAMES)}) as log:
        log.set_status("held", "HOLD (track, follower2): off")
        log.hold("hold", "track", "follower2", "off")
    record = read_voyage(path)
    assert (record.status, record.cut_short, record.holds) == ("held", False,
                                                              ("track (follower2): off",))
    again = VoyageLog.create(path, metadata={"vessels": "leader"})  # same second: a new name
    again.close()
    assert again.path.name == "voyage-done-2.mcap"
    assert read_voyage(again.path).status == "complete"
