"""The run's figures (and grid preview), drawn by another process while the run goes on.

matplotlib takes about 0.6 s to import and the figures 0.15-0.3 s each to draw
(once each: :mod:`usvplan.export.figures.layout`); in a single process both sit
on the run's critical path. A
:class:`FigureProcess` (a fresh interpreter, as multiprocessing's ``spawn``:
safe with threads and portable) is started as the command parses. It imports
matplotlib on the other core while the colony runs, renders the grid preview
(OpenCV), then draws each figure as soon as its data is known: the convergence
history right after the colony, the route and the formation keeping after the
simulation. One child draws them all: drawn once each, the route and formation
figures take about as long as the run's log of the simulation beside them. A
second child for the route figure (as earlier versions had) cost 0.5-0.8 s more
CPU for its own matplotlib and shortened no wait (20 interleaved runs each of the
bundled triangle and paper_20x20 single on 2 cores). The run goes on with its
log, summary and missions meanwhile, and waits for the drawings (``finish``)
before it checks and publishes the folder.

Each file is written by a child into the run's hidden staging folder, through
:func:`usvplan.fileio.write_bytes_atomic` (a temporary file renamed into place),
so it appears whole or not at all. A figure that fails to draw fails the run
with :class:`FigureError` naming it (the run folder is then not published);
Ctrl-C reaches the parent only (the child runs in its own session and ignores
SIGINT), which then ends the child (:meth:`FigureProcess.close`) before the run
folder is cleaned up; a child whose parent dies reads end-of-file on its stdin
and exits.

:class:`InlineFigures` draws in the calling process, for where a child cannot be
started (a daemonic process such as a Dask worker) or is not wanted. Both make
the same files from the same data: the same code draws them.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import queue
import struct
import subprocess
import sys
import threading
import traceback
from pathlib import Path
from typing import IO, Any, Protocol

from usvplan.fileio import write_bytes_atomic
from usvplan.types import FleetPlan, Grid, IterationRecord, SimulationResult

#: Seconds :meth:`FigureProcess.close` waits for the child to end before it kills it.
_JOIN_S = 2.0


class FigureError(RuntimeError):
    """A figure could not be drawn (an internal error: exit 1)."""


class FigureDrawer(Protocol):
    """Where a run sends its figures: drawn at once or in a second process."""

    def convergence(
        self, path: Path, history: tuple[IterationRecord, ...] | list[IterationRecord], title: str
    ) -> None:
        """Draw the convergence history (paper Fig. 9) to ``path``."""

    def route(self, path: Path, grid: Grid, plan: FleetPlan, sim: SimulationResult | None) -> None:
        """Draw the routes on the chart to ``path``."""

    def formation(self, path: Path, sim: SimulationResult) -> None:
        """Draw the formation keeping of ``sim`` to ``path``."""

    def preview(self, path: Path, grid: Grid) -> None:
        """Render the grid preview (``grid.png``, :mod:`usvplan.chart.preview`) to ``path``."""

    def finish(self) -> None:
        """Return once every figure asked for is written; raise :class:`FigureError` if not."""

    def close(self) -> None:
        """Stop drawing (at once, on an error or Ctrl-C); safe to call twice."""


def draw(job: tuple[Any, ...]) -> Path:
    """Draw one figure job ``(kind, path, *data)`` with :mod:`.run_figures`."""
    from usvplan.export.figures import run_figures as figures
    kind, path, *data = job
    if kind == "convergence":
        history, title = data
        return figures.convergence_figure(path, history, title=title)
    if kind == "route":
        grid, plan, sim = data
        return figures.route_figure(path, grid, plan, sim=sim)
    if kind == "formation":
        (sim,) = data
        return figures.formation_figure(path, sim)
    if kind == "preview":
        from usvplan.chart.preview import preview_png, render_preview

        (grid,) = data
        write_bytes_atomic(path, preview_png(render_preview(grid, None)))
        return Path(path)
    raise ValueError(f"unknown figure kind {kind!r}")


class _Jobs:
    """The three figure requests as jobs handed to :meth:`_submit`."""

    def _submit(self, job: tuple[Any, ...]) -> None:
        raise NotImplementedError

    def convergence(
        self, path: Path, history: tuple[IterationRecord, ...] | list[IterationRecord], title: str
    ) -> None:
        """Draw the convergence history (paper Fig. 9) to ``path``."""
        self._submit(("convergence", Path(path), list(history), title))

    def route(self, path: Path, grid: Grid, plan: FleetPlan, sim: SimulationResult | None) -> None:
        """Draw the routes on the chart to ``path``."""
        self._submit(("route", Path(path), grid, plan, sim))

    def formation(self, path: Path, sim: SimulationResult) -> None:
        """Draw the formation keeping of ``sim`` to ``path``."""
        self._submit(("formation", Path(path), sim))

    def preview(self, path: Path, grid: Grid) -> None:
        """Render the grid preview to ``path``."""
        self._submit(("preview", Path(path), grid))


class InlineFigures(_Jobs):
    """Draw every figure at once, in this process."""

    def _submit(self, job: tuple[Any, ...]) -> None:
        draw(job)

    def finish(self) -> None:
        """Nothing is pending: every figure was drawn when asked for."""

    def close(self) -> None:
        """Nothing to stop."""


def _frame(obj: object) -> bytes:
    """One framed message: an 8-byte length, then the pickle."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return struct.pack("<Q", len(data)) + data


def _send(stream: IO[bytes], obj: object) -> None:
    """Write one framed message."""
    stream.write(_frame(obj))
    stream.flush()


def _receive(stream: IO[bytes]) -> Any:
    """Read one framed message; EOFError at the end of the stream."""
    head = stream.read(8)
    if len(head) < 8:
        raise EOFError("end of stream")
    (size,) = struct.unpack("<Q", head)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("end of stream inside a message")
    return pickle.loads(data)


def serve(jobs: IO[bytes], replies: IO[bytes]) -> None:
    """The child's loop: import matplotlib, then draw jobs until ``None`` or end-of-file.

    Every job gets one reply: ``("ok", path)`` or ``("error", what, traceback)``.
    """
    import usvplan.export.figures.run_figures  # noqa: F401  (the slow import, done while the colony runs)

    while True:
        try:
            job = _receive(jobs)
        except EOFError:  # the parent is gone (or done)
            return
        if job is None:
            return
        try:
            reply: tuple[str, ...] = ("ok", str(draw(job)))
        except Exception as exc:  # reported to the parent, which fails the run
            name = Path(job[1]).name if len(job) > 1 else "?"
            reply = ("error", f"{name}: {type(exc).__name__}: {exc}", traceback.format_exc())
        _send(replies, reply)


class FigureProcess(_Jobs):
    """A child interpreter that draws the run's figures; use as a context manager.

    The child is ``python -m usvplan.export.figures.worker`` with pickled jobs on
    its stdin and replies on its stdout (a fresh interpreter, as multiprocessing's
    ``spawn``, without re-importing the caller's main module). A thread writes the
    jobs: a job of a few megabytes does not fit the pipe while the child is still
    drawing the one before, and the run must not wait for that.

    Examples
    --------
    ::

        with FigureProcess.start() as drawer:
            drawer.convergence(staging / "convergence.png", plan.convergence, "run")
            ...  # the run goes on
            drawer.finish()  # every figure written, or FigureError
    """

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self._process = process
        self._pending = 0
        self._finished = False  # finish() returned: every figure written, the child idle
        self._closed = False
        self._outbox: queue.SimpleQueue[bytes | None] = queue.SimpleQueue()
        self._writer = threading.Thread(target=self._write_jobs, name="usvplan-figure-jobs",
                                        daemon=True)  # fmt: skip
        self._writer.start()

    def _write_jobs(self) -> None:
        """The writer thread: framed jobs to the child's stdin; at ``None``, end-of-file."""
        stdin = self._process.stdin
        assert stdin is not None
        while (data := self._outbox.get()) is not None:
            try:
                stdin.write(data)
                stdin.flush()
            except OSError:  # the child is gone: finish() says so
                break
        with contextlib.suppress(OSError):
            stdin.close()

    @classmethod
    def start(cls) -> FigureProcess:
        """Start the child; it begins importing matplotlib at once."""
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[3])  # this usvplan, whatever sys.path says
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        process = subprocess.Popen(
            [sys.executable, "-m", "usvplan.export.figures.worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            start_new_session=os.name == "posix",  # Ctrl-C at the terminal reaches the parent only
        )
        return cls(process)

    def _submit(self, job: tuple[Any, ...]) -> None:
        if self._closed:
            raise FigureError("the figure process is closed")
        if not self._writer.is_alive():
            raise FigureError(f"the figure process is gone ({self._exit_text()})")
        self._outbox.put(_frame(job))
        self._pending += 1

    def finish(self) -> None:
        """Wait for every figure asked for; raise :class:`FigureError` on the first failure."""
        assert self._process.stdout is not None
        errors: list[tuple[str, str]] = []
        try:
            while self._pending:
                reply = _receive(self._process.stdout)
                self._pending -= 1
                if reply[0] != "ok":
                    errors.append((reply[1], reply[2]))
        except EOFError as exc:
            raise FigureError(
                f"the figure process ended before drawing every figure ({self._exit_text()})"
            ) from exc
        finally:
            if errors or self._pending:
                self.close()
        if errors:
            error = FigureError(f"cannot draw figure {errors[0][0]}")
            error.add_note(f"in the figure process:\n{errors[0][1]}")  # shown with -vv
            raise error
        self._finished = True

    def close(self) -> None:
        """End the child: a clean stop after :meth:`finish`, else terminate (then kill).

        Either way the child is reaped before this returns: no orphan is left.
        """
        if self._closed:
            return
        self._closed = True
        process = self._process
        assert process.stdout is not None
        if not self._finished:  # an error, Ctrl-C or bad input: stop it drawing now
            process.terminate()
        self._outbox.put(None)  # then end-of-file: an idle child returns
        self._writer.join(_JOIN_S)
        try:
            process.wait(_JOIN_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()

    def _exit_text(self) -> str:
        with contextlib.suppress(subprocess.TimeoutExpired):
            self._process.wait(0.5)
        code = self._process.returncode
        return "still running" if code is None else f"exit code {code}"

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def figure_drawer(*, in_process: bool = False) -> FigureDrawer:
    """A :class:`FigureProcess`, or :class:`InlineFigures` when asked or when children are out.

    A daemonic process (a Dask worker, say) may not start children: it draws inline.
    """
    if in_process or multiprocessing.current_process().daemon:
        return InlineFigures()
    return FigureProcess.start()
