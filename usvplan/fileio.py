"""Atomic file output: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and an interrupted run leaves either
the old file or nothing.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from usvplan.errors import InputFileError, OutputError


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Open a temporary binary file that replaces ``path`` only when the block succeeds.

    Raises
    ------
    OutputError
        When the folder cannot be written or the disk is full.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise OutputError(f"{target}: cannot write here ({exc.strerror or exc})") from None
    tmp = Path(tmp_name)
    try:
        os.chmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
        with os.fdopen(fd, "wb") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"{target}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_output(path) as handle:
        handle.write(data)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` as UTF-8 with LF line ends to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_with_atomic(path: str | os.PathLike[str], writer: Callable[[BinaryIO], None]) -> None:
    """Call ``writer(handle)`` on a temporary file that then replaces ``path``."""
    with atomic_output(path) as handle:
        writer(handle)


def existing_input(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path, or :class:`InputFileError` when nothing is there.

    Cheap on purpose: a command checks its input with it before importing its
    heavy modules, so a mistyped path is answered at once.
    """
    p = Path(path)
    if not p.exists():
        raise InputFileError(p, "no such file (check the path)")
    return p


def existing_run_folder(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path, or :class:`InputFileError` when it is not a folder (a run's)."""
    p = Path(path)
    if not p.is_dir():
        raise InputFileError(p, "run folder not found (give a missions/RUN folder written by "
                                "usvplan plan)")  # fmt: skip
    return p
