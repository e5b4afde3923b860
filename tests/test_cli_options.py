import argparse
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from usvplan.cli.options import (
    cell_arg,
    latlon_arg,
    non_negative_float,
    positive_float,
    positive_int,
)
from usvplan.cli.resolve import default_run_dir
from usvplan.types import Cell


@given(st.integers(0, 10**6), st.integers(0, 10**6))
def test_cell_round_trip(row, col):
    assert cell_arg(f"{row},{col}") == Cell(row, col)
    assert cell_arg(f" {row} , {col} ") == Cell(row, col)


@given(st.floats(-90, 90), st.floats(-180, 180))
def test_latlon_round_trip(lat, lon):
    pos = latlon_arg(f"{lat!r},{lon!r}")
    assert (pos.lat_deg, pos.lon_deg) == (lat, lon)


@given(st.text(max_size=30))
def test_any_text_parses_or_fails_cleanly(text):
    for parse in (cell_arg, latlon_arg, positive_int, positive_float, non_negative_float):
        try:
            value = parse(text)
        except argparse.ArgumentTypeError as exc:
            assert str(exc)
        else:
            assert value is not None


@pytest.mark.parametrize("text", ["1", "1,2,3", "a,b", "1.5,2", "nan,1", "inf,2", ""])
def test_bad_cells(text):
    with pytest.raises(argparse.ArgumentTypeError):
        cell_arg(text)


@pytest.mark.parametrize("text", ["91,0", "0,181", "nan,0", "0", "x,y"])
def test_bad_positions(text):
    with pytest.raises(argparse.ArgumentTypeError):
        latlon_arg(text)


@pytest.mark.parametrize("text", ["0", "-1", "1.5", "nan", "x"])
def test_bad_counts(text):
    with pytest.raises(argparse.ArgumentTypeError):
        positive_int(text)


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "-0.1", "x"])
def test_bad_non_negative(text):
    with pytest.raises(argparse.ArgumentTypeError):
        non_negative_float(text)
    assert not math.isnan(positive_float("0.5"))


def test_default_run_dir_numbers_taken_folders(tmp_path):
    first = default_run_dir(tmp_path, "yangtze", "triangle", 0)
    assert first.name == "yangtze-triangle-seed0"
    first.mkdir()
    assert default_run_dir(tmp_path, "yangtze", "triangle", 0).name == "yangtze-triangle-seed0-2"
    odd = default_run_dir(tmp_path, "../x", "a/b", 1)
    assert odd.parent == tmp_path and "/" not in odd.name


def test_every_parameter_field_is_an_option_with_help():
    import argparse as ap

    from usvplan.cli.params import add_dataclass_options, dataclass_from_args
    from usvplan.plan.params import AcoParams, FleetParams

    parser = ap.ArgumentParser()
    add_dataclass_options(parser, AcoParams, prefix="aco_")
    add_dataclass_options(parser, FleetParams, prefix="fleet_")
    helps = {a.dest: a.help for a in parser._actions}
    import dataclasses

    for cls, prefix in ((AcoParams, "aco_"), (FleetParams, "fleet_")):
        for f in dataclasses.fields(cls):
            text = helps[prefix + f.name]
            assert "(default:" in text and not text.startswith(f.name.replace("_", " ") + " (")
    args = parser.parse_args(["--ants", "7", "--beta", "2.5", "--no-close-dead-ends"])
    aco = dataclass_from_args(AcoParams, args, prefix="aco_")
    assert (aco.ants, aco.beta, aco.close_dead_ends, aco.alpha) == (7, 2.5, False, 1.0)
