"""The planner's compiled kernels: one decorator, an on-disk cache, one note on a first run.

Every numba kernel of the planner is declared with :func:`kernel`, which is
``numba.njit(cache=True, nogil=True)``: lazily compiled for the argument types
it is first called with (no explicit signatures, so no variant is compiled that
a run does not call), and cached on disk beside the module (or under
``NUMBA_CACHE_DIR``), so only the first run on a machine compiles.

Compiling takes tens of seconds, and a user who sees a first run sit silent
may think it hung. The first time a kernel made here actually compiles in a
process (a cache miss: numba fires its ``numba:compile`` event only then, not
when it loads a kernel from the cache), :func:`kernel` logs one warning on the
``usvplan`` logger, which the command line prints on stderr::

    usvplan: compiling the planner's kernels for this machine (first run only, about 20 s)

Later misses in the same process stay quiet.

A kernel called from another with a counter that starts as the constant ``0``
(``size = 0`` then ``size = heap_push(..., size, ...)`` in a loop) compiles
twice: numba's type inference first sees ``Literal[int](0)``, then ``int64``
once the loop is typed. Kernels start such counters as ``int(0)``, typed
``int64`` from the first pass, so each compiles once.

References
----------
numba documentation, "Notes on caching" and "Event API" (``numba.core.event``).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import numba
from numba.core import event

F = TypeVar("F", bound=Callable[..., Any])

#: Seconds a first run of ``usvplan plan --fleet triangle`` spends compiling on
#: the 2-core reference machine, quoted in the note: cold cache 25.3 s wall
#: against 5.5 s warm (23.4 s against 5.1 s CPU), so about 20 s, after the
#: kernels stopped compiling numba's string formatting of shape errors.
FIRST_RUN_COMPILE_S = 20

_log = logging.getLogger("usvplan")


class _FirstCompileNote(event.Listener):
    """Logs the compile note at the first cache miss of one of :func:`kernel`'s kernels."""

    def __init__(self) -> None:
        self.kernels: set[int] = set()
        self.said = False
        self._lock = threading.Lock()

    def on_start(self, ev: event.Event) -> None:
        data = ev.data if isinstance(ev.data, dict) else {}
        if id(data.get("dispatcher")) not in self.kernels:
            return
        with self._lock:
            if self.said:
                return
            self.said = True
        _log.warning(
            "compiling the planner's kernels for this machine (first run only, about %d s)",
            FIRST_RUN_COMPILE_S,
        )

    def on_end(self, ev: event.Event) -> None:
        """Nothing to do when a compile ends."""


# The one piece of process state: which dispatchers are ours and whether the note was given
# ("once per process" needs it). Registered with numba the first time a kernel is declared.
_note = _FirstCompileNote()
_registered = False


def kernel(func: F) -> F:
    """Compile ``func`` with numba on first call (cached on disk; notes a first-run compile).

    Parameters
    ----------
    func : callable
        A function numba's ``nopython`` mode can compile.

    Returns
    -------
    callable
        The numba dispatcher; other kernels call it as compiled code.
    """
    global _registered
    if not _registered:
        event.register("numba:compile", _note)  # type: ignore[no-untyped-call]
        _registered = True
    dispatcher = numba.njit(cache=True, nogil=True)(func)
    _note.kernels.add(id(dispatcher))
    return dispatcher  # type: ignore[return-value]  # a Dispatcher calls as func does


def compiled_this_process() -> bool:
    """Whether one of the planner's kernels has compiled (missed the cache) in this process."""
    return _note.said
