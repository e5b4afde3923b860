import json
import math

import numpy as np
import pytest

from usvplan.errors import InputFileError, ParameterError
from usvplan.plan.formation import (
    BUNDLED_FORMATIONS,
    ascii_sketch,
    formation_by_name,
    formation_from_json,
    formation_to_dict,
    leader_headings,
    slot_offsets,
    slot_offsets_rc,
)


def test_bundled_names():
    assert BUNDLED_FORMATIONS == (
        "single", "triangle", "line", "column", "echelon", "vee", "diamond"
    )
    assert formation_by_name("single").followers == ()
    assert formation_by_name("vee").size == 5


def test_unknown_name_is_parameter_error():
    with pytest.raises(ParameterError, match="unknown formation 'wedge'"):
        formation_by_name("wedge")


def test_triangle_matches_paper_start_positions():
    # paper 6.2: leader (1.5, 1.5), followers (0.5, 1.5) and (1.5, 0.5), heading 45 deg
    off = slot_offsets(formation_by_name("triangle"), math.pi / 4)
    assert np.allclose(off, [[-1.0, 0.0], [0.0, -1.0]])
    # as cells (rows grow southward): west of the leader, and south of it
    assert slot_offsets_rc(formation_by_name("triangle"), math.pi / 4, 1.0).tolist() == [
        [0, -1], [1, 0]
    ]


@pytest.mark.parametrize("heading", np.linspace(-math.pi, math.pi, 17))
def test_triangle_followers_behind_on_both_sides(heading):
    off = slot_offsets(formation_by_name("triangle"), heading)
    fwd = np.array([math.cos(heading), math.sin(heading)])
    left = np.array([-fwd[1], fwd[0]])
    assert (off @ fwd < -0.5).all()  # behind
    assert off[0] @ left > 0.5 and off[1] @ left < -0.5  # port, starboard


@pytest.mark.parametrize("name", BUNDLED_FORMATIONS)
@pytest.mark.parametrize("spacing", [1.0, 1.5, 2.0, 3.0])
def test_cell_slots_are_distinct_and_off_the_leader(name, spacing):
    f = formation_by_name(name)
    headings = np.linspace(-math.pi, math.pi, 33)
    rc = slot_offsets_rc(f, headings, spacing)
    assert rc.shape == (33, len(f.followers), 2)
    for k in range(33):
        cells = [tuple(c) for c in rc[k]]
        assert (0, 0) not in cells
        assert len(set(cells)) == len(cells)


def test_leader_heading_window_ignores_zigzag():
    # a staircase east-north-east: E, NE, E, NE, ... single moves swing by 45 deg
    cells = [(20, 0)]
    for k in range(20):
        r, c = cells[-1]
        cells.append((r, c + 1) if k % 2 == 0 else (r - 1, c + 1))
    cells = np.array(cells)
    step = np.diff(cells, axis=0)
    per_move = np.arctan2(-step[:, 0], step[:, 1])
    assert np.ptp(per_move) == pytest.approx(math.pi / 4)  # single moves swing by 45 deg
    smooth = leader_headings(cells, frame="heading", window=6, chart_heading_rad=0.0)
    assert np.ptp(smooth) < 0.25
    assert np.allclose(smooth[6:-6], math.atan2(1, 2), atol=1e-9)
    chart = leader_headings(cells, frame="chart", window=6, chart_heading_rad=0.3)
    assert np.allclose(chart, 0.3)


def test_heading_is_counter_clockwise_from_east():
    north = np.array([[5, 0], [4, 0], [3, 0]])
    assert np.allclose(leader_headings(north, frame="heading", window=1,
                                       chart_heading_rad=0.0), math.pi / 2)


def test_json_round_trip():
    f = formation_by_name("diamond")
    g = formation_from_json(json.dumps(formation_to_dict(f)), "x.json")
    assert g.name == f.name
    assert [s.name for s in g.followers] == [s.name for s in f.followers]
    assert np.allclose([s.angle_rad for s in g.followers], [s.angle_rad for s in f.followers])


def test_json_custom_degrees_and_defaults():
    text = json.dumps({"name": "pair", "followers": [
        {"name": "wing", "angle_deg": -90, "distance": 2}
    ]})
    f = formation_from_json(text, "pair.json")
    assert f.leader_name == "leader"
    assert f.followers[0].angle_rad == pytest.approx(-math.pi / 2)
    assert f.followers[0].distance == 2
    assert f.followers[0].max_speed_mps == 1.2


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ("not json", "is not valid JSON"),
        ("[]", "JSON object"),
        ("{}", "'followers'"),
        ('{"followers": [{"angle_deg": 1, "distance": 1}]}', "followers[0] lacks the field 'name'"),
        ('{"followers": [{"name": "a", "angle_deg": "x", "distance": 1}]}',
         "followers[0].angle_deg"),
        ('{"followers": [{"name": "a", "angle_deg": 0, "distance": -1}]}',
         "followers[0].distance"),
        ('{"followers": [{"name": "a", "angle_deg": 0, "distance": 1, "max_speed_mps": 0}]}',
         "followers[0].max_speed_mps"),
        ('{"followers": [{"name": "a", "angle_deg": 0, "distance": 1},'
         ' {"name": "a", "angle_deg": 90, "distance": 1}]}', "names repeat"),
        ('{"followers": [{"name": "a", "angle_deg": 0, "distance": 1},'
         ' {"name": "b", "angle_deg": 1, "distance": 1}]}', "half a spacing apart"),
    ],
)
def test_json_errors_name_file_and_field(doc, needle):
    with pytest.raises(InputFileError) as info:
        formation_from_json(doc, "fleet.json")
    assert "fleet.json" in str(info.value)
    assert needle in str(info.value)


def test_too_many_followers():
    doc = {"followers": [{"name": f"f{k}", "angle_deg": 10 * k, "distance": 1 + k}
                         for k in range(8)]}
    with pytest.raises(InputFileError, match="at most 7"):
        formation_from_json(json.dumps(doc), "big.json")


def test_sketch_marks_leader_and_followers():
    art = ascii_sketch(formation_by_name("triangle"))
    lines = art.splitlines()
    assert lines[0].strip() == "^"
    assert "L" in lines[1]
    assert "1" in lines[2] and "2" in lines[2]
    assert lines[2].index("1") < lines[1].index("L") < lines[2].index("2")
