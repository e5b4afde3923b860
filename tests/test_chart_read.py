"""Reading charts: image headers before decoding, formats and depths, text grids, world files."""

import io
import struct

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart, iou
from PIL import Image

from usvplan.chart.ingest import ingest_chart
from usvplan.chart.read import (
    ChartFile,
    decode_image,
    find_world_file,
    parse_text_grid,
    probe_image_size,
    read_world_file,
)
from usvplan.errors import InputFileError


def _chart(path, data):
    return ChartFile(path, data, "0" * 64)


@pytest.mark.parametrize("ext", [".png", ".jpg", ".tif"])
def test_header_size_matches_the_pixels(tmp_path, ext):
    image = np.zeros((37, 53, 3), np.uint8)
    ok, data = cv2.imencode(ext, image)
    header = probe_image_size(tmp_path / f"x{ext}", data.tobytes())
    assert (header.width_px, header.height_px) == (53, 37)


def test_big_tiff_dimensions_in_long_tags(tmp_path):
    # a minimal little-endian TIFF directory claiming 70000 x 70000 (LONG tags)
    entries = [(256, 4, 1, 70000), (257, 4, 1, 70000)]
    ifd = struct.pack("<H", len(entries)) + b"".join(
        struct.pack("<HHII", *e) for e in entries) + b"\0\0\0\0"
    data = b"II*\0" + struct.pack("<I", 8) + ifd
    header = probe_image_size(tmp_path / "big.tif", data)
    assert header.megapixels == pytest.approx(4900)


def _encode_all_kinds(image_rgb):
    """The same chart as PNG/TIFF in 8 and 16 bit, grey+alpha excluded, plus RGBA and palette."""
    bgr = image_rgb[:, :, ::-1]
    out = {}
    for ext in (".png", ".tif"):
        out[f"rgb8{ext}"] = cv2.imencode(ext, bgr)[1].tobytes()
        out[f"rgb16{ext}"] = cv2.imencode(ext, bgr.astype(np.uint16) * 257)[1].tobytes()
    rgba = np.dstack([bgr, np.full(bgr.shape[:2], 255, np.uint8)])
    out["rgba.png"] = cv2.imencode(".png", rgba)[1].tobytes()
    buffer = io.BytesIO()
    Image.fromarray(image_rgb).quantize(colors=64, method=Image.Quantize.MEDIANCUT).save(
        buffer, format="PNG")
    out["palette.png"] = buffer.getvalue()
    out["q95.jpg"] = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes()
    return out


def test_every_format_and_depth_reads_as_the_same_chart(tmp_path):
    image, truth = atlas_chart(200)
    base = None
    for name, data in _encode_all_kinds(image).items():
        path = tmp_path / name
        path.write_bytes(data)
        pixels, header = decode_image(_chart(path, data))
        assert pixels.shape[:2] == (200, 200), name
        water = ~ingest_chart(path, cell_px=1).grid.occupancy
        base = water if base is None else base
        lossless = name.startswith(("rgb", "rgba"))
        assert iou(water, base) >= (0.999 if lossless else 0.97), name
        assert iou(water, truth) >= 0.95, name


def test_grey_16_bit_and_grey_alpha(tmp_path):
    grey = np.full((50, 60), 200, np.uint16) * 257
    data = cv2.imencode(".png", grey)[1].tobytes()
    pixels, _ = decode_image(_chart(tmp_path / "g.png", data))
    assert pixels.dtype == np.uint16 and pixels.ndim == 2
    buffer = io.BytesIO()
    Image.fromarray(np.full((50, 60), 200, np.uint8)).convert("LA").save(buffer, format="PNG")
    pixels, _ = decode_image(_chart(tmp_path / "la.png", buffer.getvalue()))
    assert pixels.ndim == 2 or pixels.shape[2] in (3, 4)


def test_size_limit_is_checked_before_decoding(tmp_path):
    # a PNG header that claims 100000 x 100000 px, with no pixel data at all
    ihdr = struct.pack(">IIBBBBB", 100_000, 100_000, 8, 2, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr + b"\0\0\0\0"
    with pytest.raises(InputFileError, match="10000 megapixels"):
        decode_image(_chart(tmp_path / "huge.png", data))


def test_text_grids_01_dots_and_movingai(tmp_path):
    grid01 = parse_text_grid(_chart(tmp_path / "a.txt", b"0010\n0110\n"))
    dots = parse_text_grid(_chart(tmp_path / "b.txt", b"..@.\r\n.@@.\r\n"))
    spaced = parse_text_grid(_chart(tmp_path / "c.txt", b"0 0 1 0\n0 1 1 0\n\n"))
    assert grid01.tolist() == dots.tolist() == spaced.tolist() == [
        [False, False, True, False], [False, True, True, False]]
    movingai = b"type octile\nheight 2\nwidth 3\nmap\n.T@\nSGW\n"
    assert parse_text_grid(_chart(tmp_path / "m.map", movingai)).tolist() == [
        [False, True, True], [False, False, True]]


@pytest.mark.parametrize("text, needle", [
    (b"001\n01\n", "row 2 has 2 cells"),
    (b"0x1\n", "characters 'x'"),
    (b"type octile\nheight 3\nwidth 3\nmap\n...\n", "header says 3x3"),
    (b"\n\n", "no rows"),
    (b"\xff\xfe\x00", "not UTF-8"),
])
def test_bad_text_grids(tmp_path, text, needle):
    with pytest.raises(InputFileError, match=needle):
        parse_text_grid(_chart(tmp_path / "bad.txt", text))


def test_world_file_found_beside_the_image(tmp_path):
    image = tmp_path / "chart.jpg"
    image.write_bytes(b"")
    assert find_world_file(image) is None
    (tmp_path / "chart.jgw").write_text("1\n0\n0\n-1\n10\n20\n")
    assert find_world_file(image) == tmp_path / "chart.jgw"
    (tmp_path / "chart.wld").write_text("1\n0\n0\n-1\n10\n20\n")
    assert find_world_file(image) == tmp_path / "chart.jgw"  # .jgw wins over .wld


def test_world_file_values(tmp_path):
    path = tmp_path / "a.pgw"
    path.write_text("2.0\n0.0\n0.0\n-3.0\n101.0\n203.0\n")
    assert read_world_file(path) == (100.0, 2.0, 0.0, 204.5, 0.0, -3.0)


@pytest.mark.parametrize("text", ["1\n0\n0\n-1\n10\n", "1\n0\n0\n-1\n10\nabc\n",
                                  "0\n0\n0\n0\n10\n20\n", "1\n0\n0\n-1\n10\nnan\n"])
def test_malformed_world_files(tmp_path, text):
    path = tmp_path / "a.pgw"
    path.write_text(text)
    with pytest.raises(InputFileError, match="malformed world file"):
        read_world_file(path)
