"""The run log's fast pose messages are the very bytes the dict-and-encoder path writes."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from usvplan.export.log import foxglove_messages as fm
from usvplan.export.log.foxglove_messages import PoseText

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
maybe = st.one_of(st.none(), finite, st.just(math.nan), st.just(math.inf))
t_ns = st.integers(min_value=0, max_value=4 * 10**18)
names = st.text(min_size=1, max_size=12)  # topic-unsafe and non-ASCII names too
rgbs = st.tuples(*[st.floats(min_value=0.0, max_value=1.0)] * 3)


@given(t_ns, names, rgbs, finite, finite, maybe, maybe)
def test_location_fix_text(t, name, rgb, lat, lon, heading, speed):
    text = PoseText.of(name, rgb)
    expected = fm.dumps(fm.location_fix(t, name, lat, lon, heading_rad=heading, speed_mps=speed,
                                        rgb=rgb))  # fmt: skip
    assert text.fix(t, lat, lon, heading, speed) == expected


@given(t_ns, names, finite, finite, st.one_of(finite, st.just(math.nan)))
def test_frame_transform_text(t, name, x, y, yaw):
    text = PoseText.of(name, (0.1, 0.2, 0.3))
    assert text.transform(t, x, y, yaw) == fm.dumps(fm.frame_transform(t, name, x, y, yaw))


# Values where a column-wise formatter could part from repr-per-float and the dict path.
AWKWARD = [0.0, -0.0, 1e-300, -5e-324, 1.7976931348623157e308, -1e308, 0.1, 1 / 3, 2.5e-8,
           123456789.0, 1e16, 1e22, math.pi, -math.tau, 7.0 * math.pi]  # fmt: skip
MISSING = [math.nan, math.inf, -math.inf]


def _expected_fixes(t, lat, lon, heading, speed, rgb):
    def value(v):
        return None if v is None or math.isnan(v) else v

    return [
        fm.dumps(
            fm.location_fix(ti, "usv 2", a, b, heading_rad=value(h), speed_mps=value(s), rgb=rgb)
        )
        for ti, a, b, h, s in zip(t, lat, lon, heading, speed, strict=True)
    ]


def test_column_texts_equal_the_dict_path_on_awkward_values():
    n = len(AWKWARD)
    t = [0, 1, 999_999_999, 1_000_000_000, 2**63 - 1] + [1_700_000_000_123_456_789 + i
                                                          for i in range(n - 5)]  # fmt: skip
    heading = AWKWARD[::-1][:-3] + MISSING
    speed = MISSING + AWKWARD[3:]
    rgb = (0.1, 0.2, 0.3)
    text = PoseText.of("usv 2", rgb)
    assert text.fixes(t, AWKWARD, AWKWARD[::-1], heading, speed) == _expected_fixes(
        t, AWKWARD, AWKWARD[::-1], heading, speed, rgb
    )
    assert text.transforms(t, AWKWARD, AWKWARD[::-1], heading) == [
        fm.dumps(fm.frame_transform(ti, "usv 2", x, y, h))
        for ti, x, y, h in zip(t, AWKWARD, AWKWARD[::-1], heading, strict=True)
    ]
    assert b'"heading"' not in text.fixes([0], [1.0], [2.0], [math.nan], [1.0])[0]
    assert text.fixes([], [], [], [], []) == [] == text.transforms([], [], [], [])


samples = st.tuples(t_ns, finite, finite, maybe, maybe)


@given(st.lists(samples, max_size=12))
def test_fix_columns(rows):
    columns = [list(c) for c in zip(*rows, strict=True)] or [[]] * 5
    t, lat, lon, heading, speed = columns
    nan = ([math.nan if v is None else v for v in column] for column in (heading, speed))
    rgb = (0.9, 0.5, 0.0)
    assert PoseText.of("usv 2", rgb).fixes(t, lat, lon, *nan) == _expected_fixes(
        t, lat, lon, heading, speed, rgb
    )


@given(st.lists(st.tuples(t_ns, finite, finite, st.one_of(finite, st.just(math.nan))),
                max_size=12))  # fmt: skip
def test_transform_columns(rows):
    t, x, y, yaw = [list(c) for c in zip(*rows, strict=True)] or [[]] * 4
    assert PoseText.of("usv1", (0.0, 0.0, 1.0)).transforms(t, x, y, yaw) == [
        fm.dumps(fm.frame_transform(*row[:1], "usv1", *row[1:])) for row in rows
    ]


@pytest.mark.parametrize(
    ("t", "lat", "match"),
    [
        ([-1], [1.0], "before the epoch"),
        ([2**63], [1.0], "below 2\\*\\*63"),
        ([1.5], [1.0], "integer nanoseconds"),
        ([0, 1], [1.0, math.nan], "not JSON compliant: nan"),
        ([0], [math.inf], "not JSON compliant: inf"),
    ],
)
def test_columns_refuse_what_the_dict_path_refuses(t, lat, match):
    text = PoseText.of("leader", (0.0, 0.0, 0.0))
    ones = [1.0] * len(t)
    with pytest.raises(ValueError, match=match):
        text.fixes(t, lat, ones, ones, ones)
    with pytest.raises(ValueError, match=match):
        text.transforms(t, lat, ones, ones)
