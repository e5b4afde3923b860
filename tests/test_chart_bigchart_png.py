"""Large PNGs read a strip of rows at a time (issue 23 item 3): the pixels OpenCV decodes."""

import struct
import zlib

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart, grey_chart

import usvplan.chart.read as read
from usvplan.chart.pngrows import open_rows


def _filtered(rows: np.ndarray, bpp: int, kinds: list[int]) -> bytes:
    """Scanlines with the given filter type each (ISO/IEC 15948, 9.2), written out directly."""
    out = bytearray()
    prev = np.zeros(rows.shape[1], np.int32)
    for r, line in enumerate(rows.astype(np.int32)):
        kind = kinds[r % len(kinds)]
        left = np.concatenate([np.zeros(bpp, np.int32), line[:-bpp]])
        upleft = np.concatenate([np.zeros(bpp, np.int32), prev[:-bpp]])
        if kind == 0:
            f = line
        elif kind == 1:
            f = line - left
        elif kind == 2:
            f = line - prev
        elif kind == 3:
            f = line - (left + prev) // 2
        else:
            p = left + prev - upleft
            pa, pb, pc = abs(p - left), abs(p - prev), abs(p - upleft)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, prev, upleft))
            f = line - pred
        out += bytes([kind]) + (f & 255).astype(np.uint8).tobytes()
        prev = line
    return bytes(out)


def _png(image: np.ndarray, kinds: list[int], idat_parts: int = 3) -> bytes:
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    colour = {1: 0, 2: 4, 3: 2, 4: 6}[channels]

    def chunk(name: bytes, body: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(name + body))
        return struct.pack(">I", len(body)) + name + body + crc

    data = zlib.compress(_filtered(image.reshape(height, -1), channels, kinds), 6)
    cut = [len(data) * k // idat_parts for k in range(idat_parts + 1)]
    idat = b"".join(chunk(b"IDAT", data[a:b]) for a, b in zip(cut, cut[1:], strict=False))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, colour, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + idat + chunk(b"IEND", b"")


@pytest.mark.parametrize("channels", [1, 3, 4])
def test_rows_decode_every_filter_type_as_opencv_does(tmp_path, channels):
    rgb, _ = atlas_chart(160)
    rng = np.random.default_rng(2)
    image = rgb[:, :, 0].copy() if channels == 1 else rgb
    if channels == 4:
        image = np.dstack([rgb, rng.integers(0, 256, rgb.shape[:2], dtype=np.uint8)])
    image = image.copy()
    image[::9] = rng.integers(0, 256, image[::9].shape, dtype=np.uint8)  # noise rows
    data = _png(image, kinds=[0, 1, 2, 3, 4, 4, 3, 1])
    decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(decoded[..., ::-1] if channels == 3 else (
        cv2.cvtColor(decoded, cv2.COLOR_BGRA2RGBA) if channels == 4 else decoded), image)
    rows = open_rows(tmp_path / "c.png", data)
    assert rows.shape == image.shape
    assert np.array_equal(np.concatenate([rows[a : a + 11] for a in range(0, 160, 11)]), image)
    assert np.array_equal(rows[3:50], image[3:50])  # rows let go: read again from the top
    assert np.array_equal(rows[::7, ::5], image[::7, ::5])


@pytest.mark.parametrize("chart", [atlas_chart, grey_chart])
def test_a_large_png_is_read_in_rows_and_gives_the_grid_of_the_whole_decode(
    tmp_path, monkeypatch, chart
):
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.store import grid_to_bytes

    image, _ = chart(300)
    path = tmp_path / "river.png"
    cv2.imwrite(str(path), image[:, :, ::-1] if image.ndim == 3 else image)
    whole = ingest_chart(path, cell_px=2.5, clearance_m=4.0)
    monkeypatch.setattr(read, "STREAM_MEGAPIXELS", 0.01)
    import usvplan.chart.grid as grid

    monkeypatch.setattr(grid, "STRIP_PIXELS", 300 * 20)
    opened = []
    real = read.open_rows
    monkeypatch.setattr(read, "open_rows", lambda *a: opened.append(1) or real(*a))
    rows = ingest_chart(path, cell_px=2.5, clearance_m=4.0)
    assert opened and grid_to_bytes(rows.grid) == grid_to_bytes(whole.grid)
    assert rows.thumbnail.shape == whole.thumbnail.shape == (300, 300, 3)


def test_grey_with_alpha_gives_the_rgba_of_the_whole_decode(tmp_path):
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (70, 45, 2), dtype=np.uint8)
    data = _png(image, kinds=[0, 1, 2, 3, 4])
    whole, _ = read.decode_image(read.ChartFile(tmp_path / "ga.png", data, ""))
    rows = open_rows(tmp_path / "ga.png", data)
    assert rows.shape == whole.shape == (70, 45, 4)
    assert np.array_equal(np.concatenate([rows[a : a + 9] for a in range(0, 70, 9)]), whole)


def test_a_palette_png_gives_the_rgb_of_the_whole_decode(tmp_path):
    image = pytest.importorskip("PIL.Image")  # a palette PNG written by Pillow (matplotlib's)
    rng = np.random.default_rng(4)
    index = rng.integers(0, 6, (64, 50), dtype=np.uint8)
    picture = image.fromarray(index, mode="P")
    colours = [0, 0, 255, 0, 160, 0, 255, 255, 255, 10, 20, 30, 200, 100, 0, 7, 7, 7]
    picture.putpalette(colours + [99] * (768 - len(colours)))  # 256 entries: 8 bits
    path = tmp_path / "p.png"
    picture.save(path, bits=8)
    data = path.read_bytes()
    assert data[24:26] == bytes([8, 3])  # 8 bits, colour type 3
    whole, _ = read.decode_image(read.ChartFile(path, data, ""))
    rows = open_rows(path, data)
    assert rows.shape == whole.shape == (64, 50, 3)
    assert np.array_equal(np.concatenate([rows[a : a + 10] for a in range(0, 64, 10)]), whole)


def test_overlapping_strips_read_each_row_from_the_file_once(tmp_path, monkeypatch):
    import usvplan.chart.pngrows as pngrows

    image, _ = atlas_chart(200)
    data = _png(image, kinds=[4])
    rows = open_rows(tmp_path / "o.png", data)
    asked = []
    real = pngrows.PngRows._rows
    monkeypatch.setattr(pngrows.PngRows, "_rows",
                        lambda self, a, b: asked.append((a, b)) or real(self, a, b))
    for top in range(0, 200, 30):  # each strip reaches 12 rows back over the last
        assert np.array_equal(rows[max(0, top - 12) : top + 30], image[max(0, top - 12) : top + 30])
    assert asked == [(a, min(200, a + 30)) for a in range(0, 200, 30)]


def test_pngs_the_row_reader_does_not_take_decode_whole(tmp_path):
    image = np.zeros((20, 30, 3), np.uint8)
    ok, data = cv2.imencode(".png", image.astype(np.uint16))  # 16 bit
    assert open_rows(tmp_path / "a.png", bytes(data)) is None
    ok, data = cv2.imencode(".png", image[:, :, 0], [cv2.IMWRITE_PNG_BILEVEL, 1])  # 1 bit
    assert open_rows(tmp_path / "b.png", bytes(data)) is None


def test_a_corrupt_row_stream_is_one_input_error(tmp_path):
    from usvplan.errors import InputFileError

    data = bytearray(_png(np.zeros((40, 50, 3), np.uint8), kinds=[0]))
    at = data.index(b"IDAT") + 8
    data[at : at + 12] = b"\xff" * 12  # the zlib stream is broken
    rows = open_rows(tmp_path / "bad.png", bytes(data))
    with pytest.raises(InputFileError, match="corrupt PNG") as caught:
        rows[0:40]
    assert "\n" not in str(caught.value)
