"""Property tests for every parser (issue 7 item 1).

Whatever the input, a parser either returns a valid value or raises a
UsvplanError (which the CLI turns into one line and exit 2); never another
exception, never a value that breaks the types' own checks.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from usvplan.chart.bundled import bundled_map_path
from usvplan.chart.ingest import ingest_chart
from usvplan.chart.read import (
    ChartFile,
    bounds_to_affine,
    parse_text_grid,
    read_sidecar,
    read_world_file,
)
from usvplan.chart.store import grid_to_bytes, load_grid
from usvplan.errors import UsvplanError
from usvplan.export.summary import read_summary
from usvplan.plan.formation import formation_from_json
from usvplan.types import Formation

FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])

grid_text = st.lists(
    st.text(alphabet=".@01GSTOW \t#x", min_size=0, max_size=12), min_size=0, max_size=8
).map("\n".join)


def _chart(name: str, data: bytes) -> ChartFile:
    return ChartFile(Path(name), data, hashlib.sha256(data).hexdigest())


@FUZZ
@given(grid_text, st.sampled_from(["g.txt", "g.map"]))
def test_text_grids_parse_or_fail_cleanly(text, name):
    try:
        grid = parse_text_grid(_chart(name, text.encode()))
    except UsvplanError:
        return
    assert grid.dtype == np.bool_ and grid.ndim == 2 and grid.size > 0


@FUZZ
@given(st.integers(1, 6), st.integers(1, 6), st.data())
def test_movingai_header_must_match_rows(height, width, data):
    rows = data.draw(st.lists(st.text(".@", min_size=width, max_size=width),
                              min_size=height, max_size=height))
    claimed_h = data.draw(st.integers(0, 8))
    text = f"type octile\nheight {claimed_h}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n"
    try:
        grid = parse_text_grid(_chart("m.map", text.encode()))
    except UsvplanError:
        assert claimed_h != height
        return
    assert grid.shape == (height, width)


numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6))


@FUZZ
@given(st.lists(st.one_of(numbers.map(repr), st.text(max_size=8)), min_size=0, max_size=8))
def test_world_files_parse_or_fail_cleanly(tmp_path, lines):
    path = tmp_path / "w.pgw"
    path.write_text("\n".join(lines))
    try:
        transform = read_world_file(path)
    except UsvplanError:
        return
    assert len(transform) == 6 and all(math.isfinite(v) for v in transform)
    a, b, d, e = transform[1], transform[2], transform[4], transform[5]
    assert a * e - b * d != 0


@FUZZ
@given(st.tuples(numbers, numbers, numbers, numbers), st.integers(1, 5000), st.integers(1, 5000))
def test_bounds_give_a_valid_transform_or_fail(bounds, w, h):
    try:
        transform = bounds_to_affine(tuple(float(v) for v in bounds), w, h, "EPSG:4326")
    except UsvplanError:
        return
    s, west, n, e = (float(v) for v in bounds)
    assert -90 <= s < n <= 90 and -180 <= west < e <= 180
    assert all(math.isfinite(v) for v in transform)


json_values = st.recursive(
    st.none() | st.booleans() | numbers | st.text(max_size=6),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.sampled_from(["name", "angle_deg", "distance", "max_speed_mps",
                                       "followers", "leader", "x"]), children, max_size=5),
    max_leaves=12,
)


@FUZZ
@given(json_values)
def test_fleet_json_parses_or_fails_cleanly(doc):
    text = json.dumps(doc)
    try:
        formation = formation_from_json(text, source="f.json")
    except UsvplanError as exc:
        assert "f.json" in str(exc)
        return
    assert isinstance(formation, Formation) and 1 <= formation.size <= 8


@FUZZ
@given(st.text(max_size=40))
def test_fleet_text_parses_or_fails_cleanly(text):
    try:
        formation_from_json(text, source="f.json")
    except UsvplanError as exc:
        assert "f.json" in str(exc)


@FUZZ
@given(json_values)
def test_sidecars_parse_or_fail_cleanly(tmp_path, doc):
    (tmp_path / "c.json").write_text(json.dumps(doc))
    try:
        read_sidecar(tmp_path / "c.png")
    except UsvplanError:
        pass


@FUZZ
@given(json_values)
def test_summaries_validate_or_fail_cleanly(tmp_path, doc):
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(UsvplanError):
        read_summary(path)  # random documents are never a valid summary


@pytest.fixture(scope="module")
def npz_bytes() -> bytes:
    return grid_to_bytes(ingest_chart(bundled_map_path("paper_20x20")).grid)


@FUZZ
@given(st.integers(0, 10**6), st.integers(0, 255))
def test_flipped_npz_bytes_load_or_fail_cleanly(tmp_path, npz_bytes, position, value):
    data = bytearray(npz_bytes)
    data[position % len(data)] = value
    path = tmp_path / "g.grid.npz"
    path.write_bytes(bytes(data))
    try:
        grid = load_grid(path)
    except UsvplanError:
        return
    assert grid.rows * grid.cols > 0


@FUZZ
@given(st.sampled_from(["occupancy", "land_fraction", "coordination", "meta"]),
       st.sampled_from(["drop", "shape", "dtype"]))
def test_tampered_npz_arrays_are_refused(tmp_path, npz_bytes, key, how):
    arrays = dict(np.load(io.BytesIO(npz_bytes)))
    if how == "drop":
        del arrays[key]
    elif how == "shape":
        arrays[key] = np.zeros((3, 2)) if key != "meta" else np.array("{}")
    else:
        arrays[key] = np.array(["x"]) if key != "meta" else np.array(42)
    path = tmp_path / "g.grid.npz"
    np.savez(path, **arrays)
    with pytest.raises(UsvplanError):
        load_grid(path)
