"""``python -m usvplan.export.figures.worker``: the child of a ``FigureProcess``.

Reads pickled figure jobs on stdin, draws them, answers on stdout (see
:func:`usvplan.export.figures.process.serve`). Ctrl-C is left to the parent,
which ends this process itself; end-of-file on stdin (the parent is done or
gone) ends it too, at once (``os._exit``: nothing is left to flush or close).
"""

from __future__ import annotations

import os
import signal
import sys

from usvplan.export.figures.process import serve


def main() -> None:
    """Serve figure jobs until stdin ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a stray print cannot break the replies
    sys.stdout = sys.stderr
    serve(sys.stdin.buffer, replies)
    replies.close()
    sys.stderr.flush()
    os._exit(0)  # every figure is written and synced: skip the interpreter's teardown (0.1 s)


if __name__ == "__main__":
    main()
