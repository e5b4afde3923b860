"""The usvplan exception tree.

Every error a user can cause derives from :class:`UsvplanError`; the CLI prints
it as one line on stderr and exits 2. Subclasses also derive from the built-in
exception a Python caller would expect (``ValueError``, ``OSError``).
"""

from __future__ import annotations


class UsvplanError(Exception):
    """Root of all errors caused by input: bad files, values or options."""


class InputFileError(UsvplanError, OSError):
    """An input file is missing, unreadable, corrupt or of the wrong kind.

    The message names the file and the problem.
    """

    def __init__(self, path: object, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = path
        self.problem = problem


class OutputError(UsvplanError, OSError):
    """An output cannot be written (folder not writable, disk full, exists)."""


class ParameterError(UsvplanError, ValueError):
    """A parameter value is out of range or inconsistent with the input."""


class ChartError(UsvplanError, ValueError):
    """A chart cannot be used: no water, no geo-reference where one is needed."""


class GridFormatError(InputFileError):
    """A ``.grid.npz`` file is of an incompatible version or is malformed."""


class PlanningError(UsvplanError, ValueError):
    """A plan cannot be made: goal unreachable, start on land, formation too wide."""


class SafetyError(Exception):
    """A plan or mission breaks a safety rule (land, clearance, separation).

    Not a :class:`UsvplanError`: it is a failed check (exit 1), not bad input.
    """
