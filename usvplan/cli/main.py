"""The ``usvplan`` command: parse, dispatch to a command module, map errors to exit codes.

Exit codes: 0 success; 2 bad input (one line on stderr, nothing half-written);
1 internal error or a failed safety check; 130 interrupted by Ctrl-C.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import logging
import os
import re
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from usvplan import __version__
from usvplan.errors import SafetyError, UsvplanError

# Each name is a module usvplan.cli.<name> (hyphens as underscores) with add_parser(subparsers)
# and run(args) -> int.
COMMANDS: tuple[str, ...] = (
    "ingest", "plan", "fleets", "simulate", "check", "upload", "bench", "batch",
    "sim-boat", "run", "report",
)  # fmt: skip

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


#: A token that starts like a negative number ("-41.28,174.01", "-5", "-.5", "-1e3"): a value,
#: never an option (no usvplan option looks like a number).
_NEGATIVE_VALUE = re.compile(r"-\.?\d")


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one stderr line and exit 2.

    A token that starts with ``-`` and a digit is a value, so southern and western coordinates
    and negative numbers need no ``=`` (``--start -41.28,174.01``, ``--bounds -41.3,174.7,...``).
    Plain argparse takes only a bare number (``-5``, ``-0.5``) so; anything else that starts with
    ``-`` it takes for an unknown option and stops with "expected one argument".
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse's one hook for what counts as a negative number (the same attribute name
        # in Python 3.11-3.13); it only consults it while the parser has no option that itself
        # looks like a negative number, which holds for every usvplan parser.
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        if message.endswith("expected one argument"):
            message += " (for a value that starts with '-', write OPTION=VALUE)"
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``usvplan`` argument parser with every command."""
    parser = _OneLineParser(
        prog="usvplan",
        description="Plan formation routes for fleets of uncrewed surface vessels on river "
        "charts (LF-ACO) and export one ground-station mission per vessel.",
    )
    parser.add_argument("--version", action="version", version=f"usvplan {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (repeat for debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f"usvplan.cli.{name.replace('-', '_')}")
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``usvplan`` with ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    return _main(argv)[0]


def console() -> NoReturn:
    """The ``usvplan`` command: :func:`main` on ``sys.argv``, then exit.

    After a ``plan`` the process ends at once: exit handlers run, output is
    flushed, then ``os._exit`` skips the interpreter's teardown of numba, scipy
    and the plan's objects (about 0.2 s a run; every file is already written,
    synced and closed). ``python -m usvplan.cli.main`` (and so a profiler) exits
    the ordinary way.
    """
    code, command = _main(None)
    if command == "plan":
        _exit_now(code)
    sys.exit(code)


def _main(argv: Sequence[str] | None) -> tuple[int, str]:
    """The exit code, and the command that ran (``plan`` only when no Dask cluster was used)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("usvplan: %(message)s"))
    package_log = logging.getLogger("usvplan")
    package_log.addHandler(handler)
    package_log.setLevel(logging.WARNING - 10 * min(args.verbose, 2))
    try:
        code = _dispatch(args)
    finally:
        package_log.removeHandler(handler)
    quick = args.command == "plan" and getattr(args, "seeds", 1) <= 1
    return code, ("plan" if quick else str(args.command))


def _exit_now(code: int) -> NoReturn:
    """Run the exit handlers, flush stdout and stderr, and end the process with ``code``."""
    atexit._run_exitfuncs()  # what sys.exit would run (logging, weakref finalizers, ...)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def _dispatch(args: argparse.Namespace) -> int:
    """Run the chosen command and map what it raises to an exit code."""
    try:
        code: int = args.run(args)
    except UsvplanError as exc:
        print(f"usvplan {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SafetyError as exc:
        print(f"usvplan {args.command}: safety check failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"usvplan {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_FAILED
    except Exception as exc:  # noqa: BLE001 - the edge: report, never a raw traceback
        if args.verbose >= 2:
            raise
        print(
            f"usvplan {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(run with -vv for a traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
