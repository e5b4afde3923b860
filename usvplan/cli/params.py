"""Expose a parameter dataclass's fields as ``--options`` and build it back from them.

Every field of :class:`~usvplan.plan.colony.lfaco.AcoParams` and
:class:`~usvplan.plan.params.FleetParams` is settable from the command line
without listing it twice: the option name is the field name with dashes, its
type and default come from the field, and its help (with the unit) from the
class docstring's numpydoc ``Attributes`` section.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import re
import types
import typing
from typing import Any, TypeVar

from usvplan.cli.options import finite_float

T = TypeVar("T")
_ENTRY = re.compile(r"^(?P<names>[A-Za-z_][\w, ]*?)\s*:\s*(?P<kind>.+)$")


def attribute_docs(cls: type[Any]) -> dict[str, str]:
    """Field descriptions from a numpydoc ``Attributes`` section (grouped names share one)."""
    doc = inspect.getdoc(cls) or ""
    lines = doc.splitlines()
    try:
        start = lines.index("Attributes") + 2
    except ValueError:
        return {}
    out: dict[str, str] = {}
    names: list[str] = []
    text: list[str] = []

    def flush() -> None:
        for name in names:
            out[name] = " ".join(text).strip()

    for line in lines[start:]:
        if line and not line.startswith(" "):
            match = _ENTRY.match(line)
            if match is None:  # the next section
                break
            flush()
            names = [n.strip() for n in match["names"].split(",")]
            text = []
        elif line.strip():
            text.append(line.strip())
    flush()
    return {name: _plain_text(text) for name, text in out.items()}


def _plain_text(rst: str) -> str:
    """Drop reST roles and literal quotes for terminal help."""
    return re.sub(r":\w+:`~?([^`]*)`", r"\1", rst).replace("``", "")


def _base_types(annotation: Any) -> tuple[Any, ...]:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return tuple(a for a in typing.get_args(annotation) if a is not type(None))
    return (annotation,)


def add_dataclass_options(
    group: argparse._ArgumentGroup | argparse.ArgumentParser,
    cls: type[Any],
    *,
    prefix: str,
) -> None:
    """Add one option per field of dataclass ``cls`` (unset options keep the field default)."""
    hints = typing.get_type_hints(cls)
    docs = attribute_docs(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        flag = "--" + f.name.replace("_", "-")
        shown = "automatic" if default is None else default
        text = f"{docs.get(f.name, f.name.replace('_', ' '))} (default: {shown})"
        text = text.replace("%", "%%")
        kinds = _base_types(hints.get(f.name, Any))
        dest = f"{prefix}{f.name}"
        if bool in kinds:
            group.add_argument(
                flag, dest=dest, action=argparse.BooleanOptionalAction, default=None, help=text
            )
        elif typing.get_origin(kinds[0]) is typing.Literal:
            choices = [str(a) for a in typing.get_args(kinds[0])]
            group.add_argument(flag, dest=dest, choices=choices, default=None, help=text)
        elif int in kinds:
            group.add_argument(flag, dest=dest, type=int, default=None, metavar="N", help=text)
        elif float in kinds:
            group.add_argument(
                flag, dest=dest, type=finite_float, default=None, metavar="X", help=text
            )
        else:
            group.add_argument(flag, dest=dest, default=None, help=text)


def dataclass_from_args(cls: type[T], args: argparse.Namespace, *, prefix: str) -> T:
    """Build ``cls`` from the options :func:`add_dataclass_options` added."""
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        value = getattr(args, f"{prefix}{f.name}", None)
        if value is not None:
            values[f.name] = value
    return cls(**values)
