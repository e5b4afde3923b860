"""The run log's fast pose messages are the very bytes the dict-and-encoder path writes."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from usvplan.export import foxglove_messages as fm
from usvplan.export.foxglove_messages import PoseText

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
