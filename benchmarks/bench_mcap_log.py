"""Wall time of the run log's simulation part, ``RunLog.simulation``, before and after.

Two steps:

``record``
    Runs ``usvplan plan ...`` in this process with the log's clock fixed
    (``t0_ns`` = 1.7e18, so two runs' logs can be compared with ``cmp``) and
    keeps what ``RunLog.simulation`` was given: the grid, the clock and the
    ``SimulationResult``, pickled to ``--to`` (a local cache, not for sharing)::

        python benchmarks/bench_mcap_log.py record --to /tmp/tri.pkl -- \\
            plan --fleet triangle --seed 1 --out /tmp/A

``time``
    Times ``RunLog.simulation`` on recordings (a fresh log with the same fixed
    clock each run, written to a temporary file): the median of ``--runs``. With
    ``--baseline DIR`` (a checkout holding another ``usvplan`` package, e.g.
    ``git archive main usvplan | tar -x -C DIR``) the same runs are timed on that
    code too, alternating with this code's, and the two logs are compared byte
    for byte::

        python benchmarks/bench_mcap_log.py time /tmp/tri.pkl --baseline /tmp/base

Prints, per recording, the messages written, the median wall and CPU (this thread's)
seconds of each code and the ratio of their CPU medians, and, as the floor, the CPU of
mcap's ``Writer.add_message`` alone over the same messages.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from usvplan.export.log.mcap_log import RunLog

#: The fixed start of the log's clock (ns since the epoch) of every log written here.
T0_NS = 1_700_000_000_000_000_000


def record(argv: list[str], to: Path) -> None:
    """Run the CLI with ``argv`` at a fixed log clock; pickle the simulation's input to ``to``."""
    from usvplan.cli.main import main

    create, simulation = RunLog.create.__func__, RunLog.simulation  # type: ignore[attr-defined]

    def fixed_create(cls: type[RunLog], *args: Any, **kwargs: Any) -> RunLog:
        return create(cls, *args, **(kwargs | {"t0_ns": T0_NS}))

    def keep(log: RunLog, sim: Any) -> None:
        state = {"grid": log._grid, "cursor_ns": log._cursor_ns, "sim": sim}
        to.write_bytes(pickle.dumps(state))
        simulation(log, sim)

    RunLog.create = classmethod(fixed_create)  # type: ignore[assignment]
    RunLog.simulation = keep  # type: ignore[method-assign]
    code = main(argv)
    if code != 0 or not to.exists():
        raise SystemExit(f"usvplan {' '.join(argv)} exited {code} without a simulation")
    print(f"recorded {to}")


def time_once(recording: Path) -> dict[str, Any]:
    """One timed ``RunLog.simulation`` of a recording: wall and CPU seconds, messages, digest."""
    state = pickle.loads(recording.read_bytes())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        log = RunLog.create(path, grid=state["grid"], parameters={}, seed=0, versions={},
                            chart_path=None, preview_png=None, t0_ns=T0_NS)  # fmt: skip
        log._cursor_ns = state["cursor_ns"]
        before = log._messages
        start, cpu = time.perf_counter(), time.thread_time()
        log.simulation(state["sim"])
        seconds, cpu = time.perf_counter() - start, time.thread_time() - cpu
        messages = log._messages - before
        log.close()
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        floor = _writer_floor(path, messages)
    return {"seconds": seconds, "cpu": cpu, "messages": messages, "sha256": digest,
            "writer_cpu": floor}  # fmt: skip


def _writer_floor(path: Path, last: int) -> float:
    """CPU seconds of mcap's ``Writer.add_message`` alone over the log's ``last`` messages."""
    with path.open("rb") as f:
        messages = [m for _, _, m in make_reader(f).iter_messages(log_time_order=False)][-last:]
    writer = Writer(io.BytesIO(), compression=CompressionType.ZSTD)
    writer.start()
    channel = writer.register_channel("/x", "json", 0)
    cpu = time.thread_time()
    for m in messages:
        writer.add_message(channel, m.log_time, m.data, m.publish_time, m.sequence)
    return time.thread_time() - cpu


def _child(recording: Path, baseline: Path | None) -> dict[str, Any]:
    """:func:`time_once` in a fresh interpreter, on ``baseline``'s code when given."""
    env = dict(os.environ)
    if baseline is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(baseline), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, __file__, "once", str(recording)], env=env,
                         check=True, capture_output=True, text=True).stdout  # fmt: skip
    result: dict[str, Any] = json.loads(out)
    return result


def time_recordings(recordings: list[Path], runs: int, baseline: Path | None) -> None:
    """Print the median time of each recording (and of ``baseline``'s code, alternating)."""
    for recording in recordings:
        codes: list[Path | None] = [None] if baseline is None else [baseline, None]
        results: dict[Path | None, list[dict[str, Any]]] = {code: [] for code in codes}
        for _ in range(runs):
            for code in codes:
                results[code].append(_child(recording, code))
        after = results[None]
        line = (f"{recording.name}: {after[0]['messages']} messages (mcap's add_message alone "
                f"{_median(after, 'writer_cpu'):.3f} s CPU), after {_medians(after)}")  # fmt: skip
        if baseline is not None:
            before = results[baseline]
            ratio = _median(before, "cpu") / _median(after, "cpu")
            same = {r["sha256"] for r in before + after}
            line += (f", before {_medians(before)}: {ratio:.2f}x less CPU; "
                     f"log {'byte-identical' if len(same) == 1 else 'DIFFERS'}")  # fmt: skip
        print(line, flush=True)


def _median(results: list[dict[str, Any]], key: str) -> float:
    return statistics.median(r[key] for r in results)


def _medians(results: list[dict[str, Any]]) -> str:
    """``W s wall / C s CPU``: the medians of a code's runs."""
    return f"{_median(results, 'seconds'):.3f} s wall / {_median(results, 'cpu'):.3f} s CPU"


def main() -> None:
    """Command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="run usvplan and keep the simulation's input")
    rec.add_argument("--to", type=Path, required=True)
    rec.add_argument("argv", nargs=argparse.REMAINDER, help="usvplan arguments after --")
    tim = sub.add_parser("time", help="time RunLog.simulation on recordings")
    tim.add_argument("recordings", type=Path, nargs="+")
    tim.add_argument("--runs", type=int, default=5)
    tim.add_argument("--baseline", type=Path, default=None)
    once = sub.add_parser("once")
    once.add_argument("recording", type=Path)
    args = parser.parse_args()
    if args.command == "record":
        record(args.argv[1:] if args.argv[:1] == ["--"] else args.argv, args.to)
    elif args.command == "time":
        time_recordings(args.recordings, args.runs, args.baseline)
    else:
        print(json.dumps(time_once(args.recording)))


if __name__ == "__main__":
    main()
