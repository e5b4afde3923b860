"""The indented JSON writer gives json.dumps's very text, or json.dumps's own refusal."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvplan.json_text import dumps_indented

_SCALARS = (
    st.none() | st.booleans() | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8)
    | st.sampled_from([-0.0, 1e-300, 5e-324, 1.7976931348623157e308, 0.1, "é\n\"\\\u2028\x00"])
)  # fmt: skip
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: st.lists(inner, max_size=5) | st.tuples(inner, inner)
    | st.dictionaries(st.text(max_size=5), inner, max_size=5),
    max_leaves=40,
)  # fmt: skip


@settings(max_examples=400, deadline=None)
@given(_VALUES, st.sampled_from([1, 2]), st.booleans())
def test_the_text_is_json_dumps_text(value, indent, ascii_only):
    want = json.dumps(value, allow_nan=False, indent=indent, ensure_ascii=ascii_only)
    assert dumps_indented(value, indent=indent, ensure_ascii=ascii_only) == want


@pytest.mark.parametrize("value", [
    [1.0, math.nan], {"a": [math.inf]}, {"x": -math.inf}, {1: "int key"}, {None: 1},
    [object()], {"s": {1, 2}},
])  # fmt: skip
def test_what_json_refuses_or_converts_is_left_to_json(value):
    try:
        want: object = json.dumps(value, allow_nan=False, indent=1)
    except (TypeError, ValueError) as exc:
        with pytest.raises(type(exc), match="."):
            dumps_indented(value, indent=1)
        return
    assert dumps_indented(value, indent=1) == want


def test_a_circular_document_is_refused_as_json_refuses_it():
    loop: list[object] = []
    loop.append(loop)
    with pytest.raises(ValueError, match="Circular reference"):
        dumps_indented(loop, indent=1)
