"""Read a batch's JOBS.csv: one row a mission, one column an option of ``usvplan plan``.

The columns are the plan command's own: ``grid`` (its positional argument) and
every long option with its dashes as underscores (``fleet``, ``start_cell``,
``seed``, ``out``, ``ants``, ``spacing_m``, ``no_simulate``...). Which columns
exist, and how a value becomes command-line words, is read from the plan
command's :class:`argparse.ArgumentParser` itself (:func:`columns_of`), so a
row is checked by the very parsers and messages ``usvplan plan`` uses: this
module turns a row into the words a user would type and nothing more.

A cell left empty leaves that option at its default. A flag column (``force``,
``no_log``) takes ``true``/``false`` (also ``1``/``0``, ``yes``/``no``); an
on/off option (``closing``) becomes ``--closing`` or ``--no-closing``. Blank
lines and lines starting with ``#`` are skipped.

A file that cannot be used at all (missing, not text, no header, a column the
plan command does not have, no rows) raises :class:`~usvplan.errors.InputFileError`;
a row that cannot become words (wrong number of fields, a flag that is not
true/false) keeps its problem in :attr:`Job.error`, and the other rows go on.
"""

from __future__ import annotations

import argparse
import csv
import io
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from usvplan.errors import InputFileError

_TRUE = frozenset({"1", "true", "yes", "y", "on"})
_FALSE = frozenset({"0", "false", "no", "n", "off"})


class ColumnKind(Enum):
    """How a column's value becomes command-line words."""

    POSITIONAL = "positional"  #: the value itself
    VALUE = "value"  #: ``--name=value``
    FLAG = "flag"  #: ``--name`` when true, nothing when false
    ON_OFF = "on_off"  #: ``--name`` when true, ``--no-name`` when false


@dataclass(frozen=True, slots=True)
class Column:
    """One JOBS.csv column: its kind and the option it stands for (``--spacing-m``)."""

    kind: ColumnKind
    option: str


@dataclass(frozen=True, slots=True)
class Job:
    """One row of JOBS.csv.

    Attributes
    ----------
    row : int
        Data row number, 1 for the first row under the header.
    line : int
        Its line in the file (the header is line 1 when it comes first).
    values : mapping of str to str
        Column name to the cell's text, empty cells left out.
    argv : tuple of str
        The ``usvplan plan`` arguments the row stands for (empty when ``error``).
    error : str or None
        Why the row cannot become arguments, else None.
    """

    row: int
    line: int
    values: Mapping[str, str]
    argv: tuple[str, ...]
    error: str | None = None


def column_name(option: str) -> str:
    """The column of a long option: ``--spacing-m`` -> ``spacing_m``."""
    return option.lstrip("-").replace("-", "_")


def columns_of(
    parser: argparse.ArgumentParser, *, exclude: Collection[str] = ()
) -> dict[str, Column]:
    """The JOBS.csv columns of a command's parser: positionals and long options.

    ``--help`` and the options named in ``exclude`` (column names) are left out.
    """
    columns: dict[str, Column] = {}
    for action in parser._actions:  # argparse's documented-by-use list of arguments
        if isinstance(action, argparse._HelpAction):
            continue
        if not action.option_strings:
            columns[action.dest] = Column(ColumnKind.POSITIONAL, action.dest)
            continue
        long = [s for s in action.option_strings if s.startswith("--")]
        if not long:
            continue
        if isinstance(action, argparse.BooleanOptionalAction):
            kind = ColumnKind.ON_OFF
        elif action.nargs == 0:
            kind = ColumnKind.FLAG
        else:
            kind = ColumnKind.VALUE
        name = column_name(long[0])
        if name not in exclude:
            columns[name] = Column(kind, long[0])
    return columns


def _truth(name: str, text: str) -> bool:
    folded = text.strip().lower()
    if folded in _TRUE:
        return True
    if folded in _FALSE:
        return False
    raise ValueError(f"column {name}: needs true or false, got {text!r}")


def row_argv(values: Mapping[str, str], columns: Mapping[str, Column]) -> tuple[str, ...]:
    """The command-line words of one row (columns in file order).

    Raises
    ------
    ValueError
        A flag column holds something other than true/false.
    """
    words: list[str] = []
    positionals: list[str] = []
    for name, text in values.items():
        column = columns[name]
        if column.kind is ColumnKind.POSITIONAL:
            positionals.append(text)
        elif column.kind is ColumnKind.VALUE:
            words.append(f"{column.option}={text}")  # "=" keeps "-41.2,174.0" a value
        elif _truth(name, text):
            words.append(column.option)
        elif column.kind is ColumnKind.ON_OFF:
            words.append("--no-" + column.option[2:])
    return (*words, *positionals)


def _header(path: Path, fields: list[str], columns: Mapping[str, Column]) -> list[str]:
    names = [column_name(f.strip()) for f in fields]
    if not any(names):
        raise InputFileError(path, "no header row: the first line names the columns")
    for i, name in enumerate(names):
        if not name:
            raise InputFileError(path, f"header column {i + 1} has no name")
        if name not in columns:
            known = ", ".join(sorted(columns))
            raise InputFileError(path, f"unknown column {fields[i].strip()!r}; columns: {known}")
        if names.index(name) != i:
            raise InputFileError(path, f"column {name!r} appears twice in the header")
    return names


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputFileError(path, "no such jobs file") from None
    except IsADirectoryError:
        raise InputFileError(path, "is a folder, not a jobs CSV file") from None
    except UnicodeDecodeError:
        raise InputFileError(path, "not a text CSV file (not UTF-8)") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot read the jobs file ({exc.strerror or exc})") from None


def read_jobs(path: Path, columns: Mapping[str, Column]) -> tuple[Job, ...]:
    """The missions of ``path``, one :class:`Job` a data row.

    Parameters
    ----------
    path : Path
        A CSV file with a header row naming some of ``columns``.
    columns : mapping of str to Column
        The allowed columns (:func:`columns_of` of the plan command's parser).

    Raises
    ------
    InputFileError
        The file is missing or unreadable, has no header, names an unknown or
        repeated column, or holds no rows.
    """
    text = _read_text(path)
    try:
        records = [
            (reader.line_num, fields)
            for reader in [csv.reader(io.StringIO(text, newline=""), strict=True)]
            for fields in reader
        ]
    except csv.Error as exc:
        raise InputFileError(path, f"not a valid CSV file ({exc})") from None
    records = [
        (line, fields)
        for line, fields in records
        if any(f.strip() for f in fields) and not fields[0].lstrip().startswith("#")
    ]
    if not records:
        raise InputFileError(path, "empty: needs a header row and one row a mission")
    names = _header(path, records[0][1], columns)
    if len(records) == 1:
        raise InputFileError(path, "has a header but no missions")
    jobs = []
    for number, (line, fields) in enumerate(records[1:], start=1):
        if len(fields) != len(names):
            jobs.append(Job(number, line, {}, (), f"{len(fields)} fields where the header has "
                            f"{len(names)}"))  # fmt: skip
            continue
        values = {n: f.strip() for n, f in zip(names, fields, strict=True) if f.strip()}
        try:
            jobs.append(Job(number, line, values, row_argv(values, columns)))
        except ValueError as exc:
            jobs.append(Job(number, line, values, (), str(exc)))
    return tuple(jobs)
