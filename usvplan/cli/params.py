"""Expose a parameter dataclass's fields as ``--options`` and build it back from them.

Every field of :class:`~usvplan.plan.lfaco.AcoParams` and
:class:`~usvplan.plan.fleet.FleetParams` is settable from the command line
without listing it twice: the option name is the field name with dashes, its
type and default come from the field.
"""

from __future__ import annotations

import argparse
import dataclasses
import typing
from typing import Any, TypeVar

from usvplan.cli.options import finite_float

T = TypeVar("T")


def _dest(prefix: str, name: str) -> str:
    return f"{prefix}{name}"


def _literal_choices(annotation: Any) -> tuple[str, ...] | None:
    if typing.get_origin(annotation) is typing.Literal:
        return tuple(str(a) for a in typing.get_args(annotation))
    return None


def add_dataclass_options(
    group: argparse._ArgumentGroup | argparse.ArgumentParser,
    cls: type[Any],
    *,
    help_by_field: dict[str, str],
    prefix: str,
    skip: frozenset[str] = frozenset(),
) -> None:
    """Add one option per field of dataclass ``cls`` (defaults left to the dataclass)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip or not f.init:
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        flag = "--" + f.name.replace("_", "-")
        text = help_by_field.get(f.name, f.name.replace("_", " "))
        text = f"{text} (default: {default})"
        dest = _dest(prefix, f.name)
        choices = _literal_choices(hints.get(f.name))
        if isinstance(default, bool):
            group.add_argument(
                flag, dest=dest, action=argparse.BooleanOptionalAction, default=None, help=text
            )
        elif choices is not None:
            group.add_argument(flag, dest=dest, choices=choices, default=None, help=text)
        elif isinstance(default, int):
            group.add_argument(flag, dest=dest, type=int, default=None, metavar="N", help=text)
        elif isinstance(default, float) or default is None:
            group.add_argument(
                flag, dest=dest, type=finite_float, default=None, metavar="X", help=text
            )
        else:
            group.add_argument(flag, dest=dest, type=type(default), default=None, help=text)


def dataclass_from_args(cls: type[T], args: argparse.Namespace, *, prefix: str, **fixed: Any) -> T:
    """Build ``cls`` from the options :func:`add_dataclass_options` added, plus ``fixed``."""
    values: dict[str, Any] = dict(fixed)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        value = getattr(args, _dest(prefix, f.name), None)
        if value is not None and f.name not in fixed:
            values[f.name] = value
    return cls(**values)
