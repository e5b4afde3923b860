"""``usvplan ingest`` end to end: outputs, summary, and every bad input (exit 2, one line)."""

import struct
import zlib

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart
from conftest import assert_one_line_error

from usvplan.chart.bundled import YANGTZE_WUHAN_CHART, bundled_chart_path, bundled_map_path
from usvplan.chart.store import load_grid


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _png(path, image_rgb):
    cv2.imwrite(str(path), np.ascontiguousarray(image_rgb[:, :, ::-1]))
    return path


@pytest.fixture
def chart(workdir):
    image, _ = atlas_chart(200)
    path = _png(workdir / "river.png", image)
    path.with_suffix(".pgw").write_text("0.00005\n0\n0\n-0.00004\n114.3\n30.5\n")
    return path


def _written(workdir):
    out = workdir / "charts"
    return sorted(p.name for p in out.iterdir()) if out.exists() else []


def test_ingest_writes_grid_and_preview_and_prints_the_summary(run_cli, workdir, chart):
    result = run_cli("ingest", chart, "--cell-px", "4")
    assert result.code == 0, result.err
    assert _written(workdir) == ["river.grid.npz", "river.grid.png"]
    grid = load_grid(workdir / "charts" / "river.grid.npz")
    assert grid.cols == 50  # 200 px at 4 px a cell; rows follow the metre size along y
    out = result.out
    assert f"{grid.rows} rows x 50 cols" in out
    assert "4 x " in out and " m square" in out
    assert "% of cells free" in out
    assert "water regions" in out and "largest holds" in out
    assert grid.georef is not None and grid.georef.crs == "EPSG:4326"
    preview = cv2.imread(str(workdir / "charts" / "river.grid.png"))
    assert preview is not None and preview.shape[0] > 100


def test_ingest_table6_chart_matches_the_paper_map_4(run_cli, workdir):
    chart = bundled_chart_path(YANGTZE_WUHAN_CHART)
    result = run_cli("ingest", chart, "-o", workdir / "d.grid.npz")
    assert result.code == 0, result.err
    grid = load_grid(workdir / "d.grid.npz")
    assert (grid.rows, grid.cols) == (161, 161)
    assert grid.is_free(grid.default_start) and grid.is_free(grid.default_goal)
    assert (workdir / "d.grid.png").is_file()


def test_ingest_text_grid(run_cli, workdir):
    result = run_cli("ingest", bundled_map_path("paper_40x40"), "--clearance-m", "1")
    assert result.code == 0, result.err
    grid = load_grid(workdir / "charts" / "paper_40x40.grid.npz")
    assert grid.cell_size_m == 1.0 and grid.georef is None
    assert grid.occupancy.sum() > (grid.land_fraction > 0).sum()  # clearance grew the land


def test_help_gives_units_and_defaults(run_cli):
    result = run_cli("ingest", "--help")
    assert result.code == 0
    text = " ".join(result.out.split())
    for needle in ("--cell-px", "--cell-m", "metres", "(default: 0.05)", "(default: 0)",
                   "(default: EPSG:4326)", "S,W,N,E", "(default: 200)"):
        assert needle in text, needle


def _png_bytes(width, height):
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk
            + struct.pack(">I", zlib.crc32(chunk)) + b"\0\0\0\0IEND\xaeB`\x82")


def _bad_inputs(workdir, chart):
    """(name, argv, needle) for every bad input of issue 2 item 10."""
    d = workdir
    (d / "notimage.png").write_text("hello, I am text")
    good = chart.read_bytes()
    (d / "trunc.png").write_bytes(good[: len(good) // 2])
    jpg = cv2.imencode(".jpg", np.full((64, 64, 3), 200, np.uint8))[1].tobytes()
    (d / "trunc.jpg").write_bytes(jpg[: len(jpg) // 2])
    corrupt = bytearray(good)
    start = good.index(b"IDAT") + 8
    corrupt[start : start + 200] = bytes(200)
    (d / "corrupt.png").write_bytes(bytes(corrupt))
    (d / "zero.png").write_bytes(_png_bytes(0, 10))
    (d / "huge.png").write_bytes(_png_bytes(100_000, 100_000))
    (d / "empty.png").write_bytes(b"")
    bad_world = _png(d / "badworld.png", atlas_chart(64)[0])
    (d / "badworld.pgw").write_text("1\n0\n0\n")
    (d / "w.txt").write_text("not\na\nworld\nfile\nat\nall\n")
    _png(d / "land.png", np.full((64, 64, 3), (178, 214, 152), np.uint8))
    (d / "blocked.txt").write_text("@@@\n@@@\n")
    (d / "afile").write_text("x")
    return [
        ("missing", ["ingest", d / "nope.png"], "nope.png"),
        ("not an image", ["ingest", d / "notimage.png"], "not an image"),
        ("truncated png", ["ingest", d / "trunc.png"], "trunc.png"),
        ("truncated jpeg", ["ingest", d / "trunc.jpg"], "truncated JPEG"),
        ("corrupt", ["ingest", d / "corrupt.png"], "corrupt"),
        ("zero size", ["ingest", d / "zero.png"], "zero-size"),
        ("empty file", ["ingest", d / "empty.png"], "empty"),
        ("over the limit", ["ingest", d / "huge.png"], "megapixel limit"),
        ("over a set limit", ["ingest", chart, "--max-megapixels", "0.01"], "megapixel limit"),
        ("malformed world file beside", ["ingest", bad_world], "badworld.pgw"),
        ("malformed --world-file", ["ingest", chart, "--world-file", d / "w.txt"], "w.txt"),
        ("inverted bounds", ["ingest", chart, "--bounds", "30.6,114.2,30.5,114.3"], "inverted"),
        ("bounds out of range", ["ingest", chart, "--bounds", "80,114,95,115"], "out of range"),
        ("bounds off the globe in 3857",
         ["ingest", chart, "--bounds", "0,0,1e9,1e9", "--crs", "EPSG:3857"], "out of range"),
        ("unknown crs", ["ingest", chart, "--crs", "EPSG:999999"], "EPSG:999999"),
        ("cell bigger than chart", ["ingest", chart, "--cell-px", "500"], "bigger than"),
        ("cell-m bigger than chart", ["ingest", chart, "--cell-m", "1e6"], "bigger than"),
        ("rate zero", ["ingest", chart, "--expansion-rate", "0"], "(0, 1]"),
        ("rate above one", ["ingest", chart, "--expansion-rate", "1.5"], "(0, 1]"),
        ("negative clearance", ["ingest", chart, "--clearance-m", "-2"], ">= 0"),
        ("no water", ["ingest", d / "land.png"], "no water"),
        ("text grid all blocked", ["ingest", d / "blocked.txt"], "no water"),
        ("clearance fills all", ["ingest", chart, "--clearance-m", "1e5"], "no navigable water"),
        ("output not writable", ["ingest", chart, "-o", d / "afile" / "x.grid.npz"],
         "cannot write"),
        ("bad colour", ["ingest", chart, "--water-colour", "bluish"], "bluish"),
    ]


def test_every_bad_input_is_one_line_exit_2_and_writes_nothing(run_cli, workdir, chart):
    for name, argv, needle in _bad_inputs(workdir, chart):
        result = run_cli(*argv)
        try:
            assert_one_line_error(result, needle)
        except AssertionError as exc:
            raise AssertionError(f"{name}: {exc}") from None
        assert _written(workdir) == [], name
        leftovers = [p.name for p in workdir.rglob("*.tmp")] + [
            p.name for p in workdir.rglob("*.grid.*")]
        assert leftovers == [], (name, leftovers)
