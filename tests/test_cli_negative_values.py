"""Southern and western coordinates and negative numbers as option values, without ``=``."""

import json

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart
from conftest import assert_one_line_error
from scipy import ndimage

from usvplan.chart.store import load_grid
from usvplan.cli.main import build_parser
from usvplan.frames import GeoFrame
from usvplan.types import LatLon

# Wellington harbour and a western twin: both coordinates negative.
BOUNDS_SW = "-41.30,-71.20,-41.28,-71.17"


@pytest.mark.parametrize(
    ("argv", "attribute", "expected"),
    [
        (["plan", "--start", "-41.28,174.01"], "start", LatLon(-41.28, 174.01)),
        (["plan", "--goal", "-41.3,-0.5"], "goal", LatLon(-41.3, -0.5)),
        (["plan", "--start", "-.5,-1e-3"], "start", LatLon(-0.5, -0.001)),
        (["ingest", "c.png", "--bounds", "-41.3,-71.2,-41.2,-71.1"], "bounds",
         (-41.3, -71.2, -41.2, -71.1)),
    ],
)  # fmt: skip
def test_negative_values_parse_without_equals(argv, attribute, expected):
    assert getattr(build_parser().parse_args(argv), attribute) == expected


def test_a_negative_number_reaches_the_option_check(run_cli):
    # the value is parsed and refused by its own check, not taken for an unknown option
    result = run_cli("plan", "--seed", "-3")
    assert_one_line_error(result, "--seed", "'-3'")
    assert "expected one argument" not in result.err


def test_a_value_that_looks_like_an_option_still_needs_equals(run_cli):
    result = run_cli("plan", "--out", "--fleet", "single")
    assert_one_line_error(result, "--out", "expected one argument", "OPTION=VALUE")


def test_plan_from_a_southern_western_start_to_goal(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    image, _ = atlas_chart(160)
    cv2.imwrite(str(tmp_path / "river.png"), np.ascontiguousarray(image[:, :, ::-1]))
    grid_path = tmp_path / "river.grid.npz"
    ingested = run_cli("ingest", "river.png", "--cell-px", "8", "--bounds", BOUNDS_SW,
                       "-o", grid_path)  # fmt: skip
    assert ingested.code == 0, ingested.err
    grid = load_grid(grid_path)
    frame = GeoFrame.for_grid(grid)
    regions, _ = ndimage.label(~grid.occupancy)  # 4-connected: reachable by the 8-moves too
    largest = np.bincount(regions.ravel())[1:].argmax() + 1
    free = np.argwhere(regions == largest)
    ends = []
    for row, col in (free[0], free[-1]):
        lat, lon = frame.grid_f_to_latlon(col + 0.5, row + 0.5)
        assert lat < 0 and lon < 0
        ends.append(f"{float(lat):.7f},{float(lon):.7f}")
    out = tmp_path / "run"
    result = run_cli("plan", grid_path, "--fleet", "single", "--start", ends[0], "--goal", ends[1],
                     "--ants", "8", "--iterations", "3", "--out", out, "--quiet",
                     "--no-simulate", "--no-figures", "--no-log")  # fmt: skip
    assert result.code == 0, result.err
    leader = json.loads((out / "summary.json").read_text())["vessels"][0]
    assert leader["cells"][0] == free[0].tolist() and leader["cells"][-1] == free[-1].tolist()
    assert leader["waypoints"][0]["lat"] < 0 and leader["waypoints"][0]["lon"] < 0
