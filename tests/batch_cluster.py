"""A real Dask scheduler and workers on localhost, as subprocesses, for the batch tests."""

from __future__ import annotations

import contextlib
import json
import shutil
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

START_TIMEOUT_S = 120


def dask_command() -> str:
    beside = Path(sys.executable).with_name("dask")
    found = str(beside) if beside.exists() else shutil.which("dask")
    if found is None:
        raise RuntimeError("the dask command is not installed (pip install distributed)")
    return found


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=30)


@contextlib.contextmanager
def local_dask_cluster(folder: Path, workers: int = 2) -> Iterator[str]:
    """``dask scheduler`` and ``workers`` x ``dask worker`` on 127.0.0.1; yields the address."""
    from distributed import Client

    address = f"tcp://127.0.0.1:{free_port()}"
    logs = folder / "dask-logs"
    logs.mkdir(parents=True, exist_ok=True)
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen(
            [dask_command(), "scheduler", "--host", "127.0.0.1",
             "--port", address.rsplit(":", 1)[1], "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=(logs / "scheduler.log").open("wb"),
        ))
        for i in range(workers):
            procs.append(subprocess.Popen(
                [dask_command(), "worker", address, "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard", "--local-directory", str(folder / f"worker{i}")],
                stdout=subprocess.DEVNULL, stderr=(logs / f"worker{i}.log").open("wb"),
                cwd=folder,  # not the client's folder: the batch must say where it runs
            ))
        client = Client(address, timeout=f"{START_TIMEOUT_S}s")
        try:
            client.wait_for_workers(workers, timeout=START_TIMEOUT_S)
        finally:
            client.close()
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


def assert_same_run(a: Path, b: Path) -> None:
    """Two run folders hold the same files, byte for byte.

    ``run.mcap`` is left out (its records carry wall-clock times), and summary.json is
    compared without ``metrics.runtime_s`` (the planning time of that run).
    """
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir()), (a, b)
    for name in names:
        if name == "run.mcap":
            continue
        if name == "summary.json":
            da, db = (json.loads((d / name).read_text()) for d in (a, b))
            da["metrics"].pop("runtime_s")
            db["metrics"].pop("runtime_s")
            assert da == db, f"{a / name} and {b / name} differ"
            without = [(d / name).read_text().splitlines() for d in (a, b)]
            assert [ln for ln in without[0] if "runtime_s" not in ln] == \
                [ln for ln in without[1] if "runtime_s" not in ln]
            continue
        assert (a / name).read_bytes() == (b / name).read_bytes(), f"{a / name} differs"
