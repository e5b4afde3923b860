from __future__ import annotations

from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from usvplan.export.names import safe_vessel_filename


def test_plain_names_are_kept():
    for name in ("leader", "f1", "usv-2", "boat_A.3"):
        assert safe_vessel_filename(name) == name


def test_unsafe_names_are_sanitised_and_tagged():
    for name in ("../../etc/passwd", "a/b", "a\\b", "CON", "..", ".hidden", "a b", "x\x00y", "ü"):
        out = safe_vessel_filename(name)
        assert "/" not in out and "\\" not in out and "\x00" not in out
        assert "~" in out and out.isascii()
        assert not out.startswith(".")


@given(st.text(min_size=1, max_size=80))
def test_never_escapes_the_run_folder(name: str):
    out = safe_vessel_filename(name)
    run = Path("/runs/r1")
    target = (run / f"{out}.waypoints").resolve()
    assert target.parent == run
    assert out and len(out) <= 64
    assert out.isascii() and out.isprintable()


@given(st.text(min_size=1, max_size=30), st.text(min_size=1, max_size=30))
def test_distinct_names_stay_distinct(a: str, b: str):
    if a != b:
        assert safe_vessel_filename(a) != safe_vessel_filename(b)


def test_tricky_collisions():
    names = ["a/b", "a_b", "a b", "a~b", "a_b~" + "0" * 16]
    outs = [safe_vessel_filename(n) for n in names]
    assert len(set(outs)) == len(outs)
