"""Run many independent tasks on Dask distributed, in this process's order.

One entry, :func:`run_tasks`, maps a function over items on

- a ``LocalCluster`` of worker processes on this machine (the default: one
  worker a core, one thread a worker, so numba kernels and numpy never share
  a core with a sibling task), or
- an existing cluster, by its scheduler address (``tcp://HOST:8786``), whose
  workers must have usvplan installed and see the same files, or
- this process, serially, with ``workers=0`` (no Dask at all: debugging, and
  timings that no other task disturbs).

Results come back in input order whatever order the tasks finish in;
:func:`iter_completed` gives them as they finish instead. A tqdm bar on stderr
counts finished tasks. On Ctrl-C (or any error in the caller) the pending
tasks are cancelled and the local cluster closed before the exception
propagates; a task already running on a worker of a local cluster dies with
its process, so a task that writes files must write them atomically (as
:func:`usvplan.export.run.execute_run` does) to leave nothing half-written.

Dask is imported only when a task is dispatched, so importing this module
costs nothing (``usvplan --help`` stays fast).
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
from collections.abc import Callable, Generator, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from usvplan.errors import ParameterError

T = TypeVar("T")
R = TypeVar("R")

#: ``mapper(fn, items) -> [fn(item) for item in items]``, wherever the work runs.
Mapper = Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]]

LOG = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class ExecutorSpec:
    """Where tasks run.

    Attributes
    ----------
    scheduler : str or None
        Address of an existing Dask scheduler (``tcp://HOST:8786``); None for a
        local cluster (or in-process, see ``workers``).
    workers : int or None
        Local worker processes; None for one a core; 0 to run in this process
        without Dask. Ignored with ``scheduler``.
    """

    scheduler: str | None = None
    workers: int | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 0:
            raise ParameterError(f"workers {self.workers} must be >= 0")
        if self.scheduler is not None and "://" not in self.scheduler:
            raise ParameterError(
                f"scheduler {self.scheduler!r} needs a protocol, e.g. tcp://HOST:8786"
            )

    @property
    def in_process(self) -> bool:
        """True when tasks run serially in this process."""
        return self.scheduler is None and self.workers == 0

    def local_workers(self) -> int:
        """Worker processes of a local cluster: ``workers``, else the usable cores."""
        if self.workers:
            return self.workers
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # pragma: no cover - not Linux
            return max(1, os.cpu_count() or 1)


def _progress_bar(total: int, desc: str, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=desc,
        unit="task" if desc == "tasks" else desc.rstrip("s"),
        file=sys.stderr,
        disable=not enabled,
        dynamic_ncols=True,
        leave=False,
    )


def _refused_at_once(address: str) -> None:
    """Fail at once when nothing listens at a ``tcp://HOST:PORT`` scheduler address.

    Dask retries a refused connection until its timeout (10 s here), which
    helps a scheduler that is starting but makes a mistyped port a silent
    wait; a refusal is the host's own answer that nothing is there. Other
    addresses and other failures are left to Dask's timeout.
    """
    if not address.startswith("tcp://"):
        return
    host, sep, port = address.removeprefix("tcp://").rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=2.0):
            return
    except ConnectionRefusedError as exc:
        raise ParameterError(
            f"--scheduler {address}: cannot reach the Dask scheduler (connection refused: "
            f"nothing listens there; {exc.strerror})"
        ) from None
    except OSError:
        return  # unresolvable, unroutable or slow: Dask says so after its timeout


@contextlib.contextmanager
def _client(spec: ExecutorSpec) -> Iterator[Any]:
    """A Dask client on ``spec``'s cluster, closed (cluster too) however the block ends."""
    from distributed import Client, LocalCluster

    if spec.scheduler is not None:
        _refused_at_once(spec.scheduler)
        try:
            client = Client(spec.scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError(
                f"--scheduler {spec.scheduler}: cannot reach the Dask scheduler ({exc})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(
        n_workers=spec.local_workers(),
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: never "8787 is already in use"
        silence_logs=logging.CRITICAL,  # no worker tracebacks as the cluster shuts down
    )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def iter_completed(
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    spec: ExecutorSpec | None = None,
    setup: Callable[[], object] | None = None,
    progress: bool = True,
    desc: str = "tasks",
) -> Generator[tuple[int, R], None, None]:
    """Yield ``(index, fn(items[index]))`` as each task finishes.

    Parameters
    ----------
    fn : callable
        A module-level function (workers import it by name) of one item.
    items : sequence
        Its arguments; they and the results must pickle.
    spec : ExecutorSpec, optional
        Where to run (default: a local cluster, one worker process a core).
    setup : callable, optional
        Called once on every worker before any task (e.g. to load compiled
        kernels, so no task's timing includes it).
    progress : bool
        Show a bar counting finished tasks on stderr.
    desc : str
        The bar's label (e.g. ``"missions"``).

    Raises
    ------
    ParameterError
        The scheduler cannot be reached.
    Exception
        Whatever ``fn`` raised, for the first task that raised (the others are cancelled).
    """
    spec = spec or ExecutorSpec()
    bar = _progress_bar(len(items), desc, progress)
    try:
        if not items:
            return
        if spec.in_process:
            if setup is not None:
                setup()
            for index, item in enumerate(items):
                result = fn(item)
                bar.update(1)
                yield index, result
            return
        yield from _iter_distributed(fn, items, spec, setup, bar)
    finally:
        bar.close()


def _iter_distributed(
    fn: Callable[[T], R],
    items: Sequence[T],
    spec: ExecutorSpec,
    setup: Callable[[], object] | None,
    bar: Any,
) -> Generator[tuple[int, R], None, None]:
    from distributed import as_completed

    with _client(spec) as client:
        if setup is not None:
            client.run(setup)
        futures = [client.submit(fn, item, pure=False) for item in items]
        index_of = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures):
                result = future.result()
                bar.update(1)
                yield index_of[future.key], result
        finally:
            client.cancel([f for f in futures if not f.done()], force=True)


def run_tasks(
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    setup: Callable[[], object] | None = None,
    progress: bool = True,
    desc: str = "tasks",
) -> list[R]:
    """``[fn(item) for item in items]``, computed on Dask distributed, in input order.

    Parameters are those of :func:`iter_completed`, with the executor given as
    ``scheduler`` (an address) and ``workers`` (local processes; 0 runs here).

    Examples
    --------
    >>> run_tasks(abs, [-2, 3, -5], workers=0, progress=False)
    [2, 3, 5]
    """
    spec = ExecutorSpec(scheduler=scheduler, workers=workers)
    results: list[R | None] = [None] * len(items)
    for index, result in iter_completed(
        fn, items, spec=spec, setup=setup, progress=progress, desc=desc
    ):
        results[index] = result
    return results  # type: ignore[return-value]  # every slot filled above


def serial_map(fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
    """The in-process :data:`Mapper`: ``[fn(item) for item in items]``."""
    return [fn(item) for item in items]


@contextlib.contextmanager
def task_mapper(
    spec: ExecutorSpec | None = None,
    *,
    setup: Callable[[], object] | None = None,
) -> Iterator[Mapper]:
    """A :data:`Mapper` on one cluster for the whole block (many maps, one start-up).

    ``setup`` runs once in this process (in-process spec) or on every worker,
    before the first task. The cluster closes when the block ends.
    """
    spec = spec or ExecutorSpec()
    if spec.in_process:
        if setup is not None:
            setup()
        yield serial_map
        return
    with _client(spec) as client:
        if setup is not None:
            client.run(setup)

        def mapper(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
            futures = [client.submit(fn, item, pure=False) for item in items]
            try:
                return list(client.gather(futures))
            finally:
                client.cancel([f for f in futures if not f.done()], force=True)

        yield mapper
