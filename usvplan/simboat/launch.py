"""Simulated ArduPilot Rover boats over real MAVLink: one :class:`SimBoat`, or a fleet of them.

A sim-boat (``usvplan sim-boat``) answers the mission protocol, arms, flies
AUTO with the unicycle of ``usvplan simulate`` plus a current and a speed bias,
obeys DO_CHANGE_SPEED, HOLD and LOITER, and streams its position, so that
``usvplan upload`` and ``usvplan run`` can be shown and tested without boats.
It says it is a simulator (STATUSTEXT "usvplan sim-boat: SIMULATOR ...").

In process::

    stop = threading.Event()
    boat = SimBoat(SimBoatConfig(connect="udpin:127.0.0.1:0", current_mps=0.3))
    threading.Thread(target=boat.serve, args=(stop,), daemon=True).start()
    connection = boat.wait_ready()      # "udpout:127.0.0.1:PORT" for the ground station

A fleet on free localhost ports, as threads or as ``usvplan sim-boat``
processes (the same boats; processes also exercise the command line)::

    with start_fleet_sims(3, time_scale=10, per_boat=[{}, {"speed_bias": 0.9}, {}]) as fleet:
        fleet[0]                         # "udpout:127.0.0.1:PORT" of system 1
        fleet.boats[0].view()            # (threads only) the boat as it is now

The modules behind it: :mod:`~usvplan.simboat.boat_model` (the hull),
:mod:`~usvplan.simboat.pilot` (modes and AUTO), :mod:`~usvplan.simboat.missions`
(mission protocol), :mod:`~usvplan.simboat.telemetry` (what it sends),
:mod:`~usvplan.simboat.vehicle` (the real-time loop), :mod:`~usvplan.simboat.config`.
"""

from __future__ import annotations

import contextlib
import os
import re
import selectors
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import replace
from typing import Any

from usvplan.simboat.config import SimBoatConfig, config_to_args
from usvplan.simboat.telemetry import BoatView
from usvplan.simboat.vehicle import SimBoat

__all__ = ["BoatView", "SimBoat", "SimBoatConfig", "SimFleet", "config_to_args",
           "run_current_grid", "start_fleet_sims"]

#: The line a ``usvplan sim-boat`` process prints first (and flushes) once its link is open.
READY_PATTERN = re.compile(r"ground station: (\S+)")


class SimFleet(tuple[str, ...]):
    """The connection strings of a fleet of sim-boats (a tuple), and the boats themselves.

    ``boats`` holds the :class:`SimBoat` objects of a thread fleet (empty for
    processes); ``processes`` the ``usvplan sim-boat`` processes.
    """

    boats: tuple[SimBoat, ...]
    processes: tuple[subprocess.Popen[str], ...]

    def __new__(cls, connections: Sequence[str], boats: Sequence[SimBoat] = (),
                processes: Sequence[subprocess.Popen[str]] = ()) -> SimFleet:
        """A fleet of ``connections`` (and its boats or processes)."""
        fleet = super().__new__(cls, tuple(connections))
        fleet.boats = tuple(boats)
        fleet.processes = tuple(processes)
        return fleet


def run_current_grid(run_dir: str | os.PathLike[str]) -> str | None:
    """The run folder's ``grid.npz`` when it carries a current (None for still water).

    A plan made in a current (``usvplan plan --current``) is timed for it: sim-boats
    sailing that run are given it (``--current-grid``), so they sail the water the plan
    was made for.

    Raises
    ------
    InputFileError
        ``RUN/grid.npz`` is missing or not a grid.
    """
    from usvplan.chart.store import load_grid
    from usvplan.plan.safety.flow_field import grid_current

    path = os.path.join(os.fspath(run_dir), "grid.npz")
    grid = load_grid(path)
    return path if grid.georef is not None and grid_current(grid) is not None else None


def _configs(n: int, per_boat: Sequence[Mapping[str, Any]] | None, config: Mapping[str, Any]
             ) -> list[SimBoatConfig]:
    if n < 1:
        raise ValueError(f"a fleet needs at least one boat, got {n}")
    extra = list(per_boat or [])
    if len(extra) > n:
        raise ValueError(f"per_boat has {len(extra)} entries for {n} boats")
    extra += [{}] * (n - len(extra))
    stem = config.get("name", "sim")
    base = SimBoatConfig(**config)
    return [replace(base, **{"sysid": k + 1, "name": f"{stem}{k + 1}",
                             "connect": "udpin:127.0.0.1:0", **extra[k]}) for k in range(n)]


@contextlib.contextmanager
def start_fleet_sims(n: int, *, processes: bool = False,
                     per_boat: Sequence[Mapping[str, Any]] | None = None,
                     ready_timeout_s: float = 20.0,
                     run_dir: str | os.PathLike[str] | None = None,
                     **config: Any) -> Iterator[SimFleet]:
    """Start ``n`` sim-boats on free localhost UDP ports; stop them on leaving the block.

    Parameters
    ----------
    n : int
        Number of boats; boat k (from 0) is system k + 1 named ``{name}{k+1}``
        (``name`` from ``config``, default "sim").
    processes : bool, optional
        Run each as a ``usvplan sim-boat`` process instead of a thread.
    per_boat : sequence of mappings, optional
        :class:`SimBoatConfig` fields for boat k (override ``config``).
    ready_timeout_s : float, optional
        Wall seconds to wait for every boat's link to open.
    run_dir : path, optional
        The run the boats will sail: its current, if it was planned in one, flows
        for every boat (:func:`run_current_grid`; ``current_grid`` overrides).
    **config
        :class:`SimBoatConfig` fields for every boat (``time_scale``, ``current_mps``...).

    Yields
    ------
    SimFleet
        The ground-station connection strings (``udpout:127.0.0.1:PORT``), in order.
    """
    if run_dir is not None and "current_grid" not in config:
        config = {**config, "current_grid": run_current_grid(run_dir)}
    configs = _configs(n, per_boat, config)
    if processes:
        with _process_fleet(configs, ready_timeout_s) as fleet:
            yield fleet
        return
    stop = threading.Event()
    boats = [SimBoat(c) for c in configs]
    threads = [threading.Thread(target=_serve_quietly, args=(b, stop),
                                name=f"sim-boat-{b.config.name}", daemon=True) for b in boats]
    for thread in threads:
        thread.start()
    try:
        yield SimFleet([b.wait_ready(ready_timeout_s) for b in boats], boats)
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=5.0)


def _serve_quietly(boat: SimBoat, stop: threading.Event) -> None:
    """Serve ``boat``; a link that cannot open is reported by ``wait_ready``."""
    with contextlib.suppress(OSError):
        boat.serve(stop)


@contextlib.contextmanager
def _process_fleet(configs: Sequence[SimBoatConfig], ready_timeout_s: float
                   ) -> Iterator[SimFleet]:
    procs: list[subprocess.Popen[str]] = []
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    try:
        for c in configs:
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "usvplan.cli.main", "sim-boat", *config_to_args(c)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env))
        deadline = time.monotonic() + ready_timeout_s
        yield SimFleet([_ready_line(p, deadline) for p in procs], processes=procs)
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            for stream in (p.stdout, p.stderr):
                if stream is not None:
                    stream.close()


def _ready_line(proc: subprocess.Popen[str], deadline: float) -> str:
    """The connection string from a sim-boat process's first stdout line."""
    assert proc.stdout is not None
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        left = deadline - time.monotonic()
        if left > 0 and sel.select(timeout=left):
            line = proc.stdout.readline()
            found = READY_PATTERN.search(line)
            if found:
                return found.group(1)
    err = "" if proc.poll() is None or proc.stderr is None else proc.stderr.read().strip()
    raise RuntimeError(f"usvplan sim-boat did not say it was ready: {err or 'no answer'}")
