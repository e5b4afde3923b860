"""File names for vessels: safe on every file system, never outside the run folder.

A vessel name is user input (fleet JSON files name the followers), so it may hold
path separators, ``..``, control characters or names that Windows reserves. The
rule is injective: a name made only of safe characters is kept as it is; any
other name becomes its sanitised stem plus ``~`` and 16 hex digits of its SHA-256,
and ``~`` never appears in a kept name, so two distinct names never share a file.
"""

from __future__ import annotations

import hashlib
import re

__all__ = ["safe_vessel_filename"]

_SAFE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
_UNSAFE_CHAR = re.compile(r"[^A-Za-z0-9_.-]")
_WINDOWS_RESERVED = frozenset(
    {"con", "prn", "aux", "nul"}
    | {f"com{i}" for i in range(1, 10)}
    | {f"lpt{i}" for i in range(1, 10)}
)


def _is_kept(name: str) -> bool:
    """Whether ``name`` is already a safe, portable file stem."""
    return (
        _SAFE.fullmatch(name) is not None
        and not name.endswith(".")
        and ".." not in name
        and name.split(".")[0].lower() not in _WINDOWS_RESERVED
    )


def safe_vessel_filename(name: str) -> str:
    """A file stem for vessel ``name`` (without extension).

    Parameters
    ----------
    name : str
        The vessel's name, any Unicode text.

    Returns
    -------
    str
        ``name`` itself when it is 1-64 characters of ``A-Z a-z 0-9 _ . -``,
        starting with a letter or digit, without ``..``, not ending in ``.`` and
        not a reserved device name; otherwise ``STEM~HASH`` where STEM is
        ``name`` with every other character replaced by ``_`` (at most 40
        characters, leading dots dropped) and HASH the first 16 hex digits of the
        SHA-256 of ``name`` in UTF-8. The result never contains a path separator.

    Raises
    ------
    ValueError
        When ``name`` is empty.

    Examples
    --------
    >>> safe_vessel_filename("follower-1")
    'follower-1'
    >>> safe_vessel_filename("../boat").startswith("boat~")
    True
    """
    if not name:
        raise ValueError("a vessel name must not be empty")
    if _is_kept(name):
        return name
    digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:16]
    stem = _UNSAFE_CHAR.sub("_", name).lstrip("._")[:40].rstrip(".")
    stem = stem.replace("..", "_")
    return f"{stem}~{digest}" if stem else f"vessel~{digest}"
