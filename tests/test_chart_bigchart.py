"""Charts in row strips (issue 23 item 3): the same cells as the whole image, in bounded memory."""

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart, enc_chart, grey_chart

from usvplan.chart.binarise import binarise
from usvplan.chart.grid import AreaSums, area_fractions, build_cells, cell_layout
from usvplan.chart.strips import image_cells


def _whole(image, layout, clearance_m, pixel_m=(1.0, 1.0)):
    """The whole-image path: binarise, then build_cells."""
    water = binarise(image).water
    return water, build_cells(~water, layout, expansion_rate=0.05, clearance_m=clearance_m,
                              pixel_w_m=pixel_m[0], pixel_h_m=pixel_m[1])


def _strips(image, layout, clearance_m, rows, pixel_m=(1.0, 1.0), progress=None):
    return image_cells(image, layout, expansion_rate=0.05, clearance_m=clearance_m,
                       pixel_w_m=pixel_m[0], pixel_h_m=pixel_m[1], strip_rows=rows,
                       progress=progress)


def _same(a, b):
    assert np.array_equal(a.occupancy, b.occupancy)
    assert np.array_equal(a.land_fraction, b.land_fraction)  # bit for bit, not close
    assert np.array_equal(a.coordination, b.coordination)


@pytest.mark.parametrize("chart", [atlas_chart, enc_chart, grey_chart])
@pytest.mark.parametrize("rows", [7, 40])
def test_strips_give_the_whole_image_cells(chart, rows):
    # overprint (labels, strokes, graticule), specks, clearance and fractional cells
    image, _ = chart(360)
    layout = cell_layout(360, 360, 2.6, 2.6)
    water, whole = _whole(image, layout, clearance_m=6.0)
    done = []
    stripped = _strips(image, layout, 6.0, rows, progress=lambda d, n: done.append((d, n)))
    _same(stripped.cells, whole)
    assert stripped.water_px == int(water.sum())
    # the histogram pass (rows of 4 Mpx: one step here), then the strips, over 2 x 360 rows
    assert done[0] == (360, 720) and done[-1] == (720, 720) and len(done) == 1 + -(-360 // rows)


def test_strips_with_rectangular_pixels_and_alpha():
    image, _ = atlas_chart(300)
    rgba = np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])
    rgba[200:230, 40:120, 3] = 0  # a transparent patch reads as land
    layout = cell_layout(300, 300, 3.0, 2.0)
    _, whole = _whole(rgba, layout, 9.0, pixel_m=(2.0, 3.0))
    _same(_strips(rgba, layout, 9.0, 11, pixel_m=(2.0, 3.0)).cells, whole)


def test_a_wide_overprint_patch_widens_the_strip():
    # a black band 280 rows tall across the chart: its middle is far from any known pixel,
    # past the first window's room, so the strip is run again wider and fills as the whole
    # image does (a window that saw no known pixel would call the band land)
    image, _ = atlas_chart(360)
    image[40:320, :] = (10, 10, 10)
    layout = cell_layout(360, 360, 4.0, 4.0)
    _, whole = _whole(image, layout, 0.0)
    _same(_strips(image, layout, 0.0, 8).cells, whole)


@pytest.mark.parametrize("pixel_m", [(1.0, 1.0), (2.0, 3.0)])
def test_build_cells_in_strips_equals_one_strip(pixel_m):
    # a GIS raster's or text grid's land mask: the clearance grows in windows past each strip
    rng = np.random.default_rng(8)
    land = cv2.dilate((rng.random((150, 130)) < 0.01).view(np.uint8), np.ones((5, 5), np.uint8))
    land = land.astype(bool)
    layout = cell_layout(130, 150, 3.3, 3.3 * pixel_m[0] / pixel_m[1])
    kw = dict(expansion_rate=0.05, clearance_m=7.0, pixel_w_m=pixel_m[0], pixel_h_m=pixel_m[1])
    _same(build_cells(land, layout, strip_rows=6, **kw), build_cells(land, layout, **kw))


def test_area_sums_in_any_split_equal_the_whole_mask():
    rng = np.random.default_rng(3)
    mask = rng.random((97, 83)) < 0.4
    layout = cell_layout(83, 97, 3.7, 4.1)
    sums = AreaSums(layout, 83, 97)
    for top in range(0, 97, 13):
        sums.add(mask[top : top + 13], top)
    assert np.array_equal(sums.fractions(), area_fractions(mask, layout))
    with pytest.raises(ValueError, match="in order"):
        AreaSums(layout, 83, 97).add(mask[13:26], 13)


def test_ingest_writes_the_same_grid_in_strips(tmp_path, monkeypatch):
    import usvplan.chart.grid as grid
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.store import grid_to_bytes

    image, _ = atlas_chart(400)
    path = tmp_path / "river.png"
    cv2.imwrite(str(path), image[:, :, ::-1])
    whole = ingest_chart(path, cell_px=3.0, clearance_m=4.0)
    monkeypatch.setattr(grid, "STRIP_PIXELS", 400 * 16)  # 64 rows a strip (the floor)
    seen = []
    stripped = ingest_chart(path, cell_px=3.0, clearance_m=4.0,
                            progress=lambda d, n: seen.append(d))
    assert grid_to_bytes(stripped.grid) == grid_to_bytes(whole.grid)
    assert stripped.pixel_water_fraction == whole.pixel_water_fraction
    assert seen == [400, 464, 528, 592, 656, 720, 784, 800]


def _claimed_png(path, width, height, depth=8):
    """A PNG whose header claims ``width`` x ``height`` px (refused before decoding)."""
    import struct
    import zlib

    ok, data = cv2.imencode(".png", np.zeros((4, 4, 3), np.uint8))
    body = struct.pack(">II", width, height) + bytes([depth]) + bytes(data[25:29])
    ihdr = b"IHDR" + body
    raw = bytes(data[:8]) + struct.pack(">I", 13) + ihdr + struct.pack(">I", zlib.crc32(ihdr))
    path.write_bytes(raw + bytes(data[33:]))
    return path


def test_a_chart_over_the_megapixel_limit_is_refused_with_its_size_and_the_fix(tmp_path, capsys):
    from usvplan.cli.main import main

    chart = _claimed_png(tmp_path / "reach.png", 20000, 20000)
    assert main(["ingest", str(chart), "-o", str(tmp_path / "g.grid.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "20000x20000 px = 400 megapixels" in err and "raise --max-megapixels" in err
    assert not (tmp_path / "g.grid.npz").exists()


def test_a_chart_that_would_not_fit_in_memory_is_refused(tmp_path, capsys, monkeypatch):
    import usvplan.chart.read as read
    from usvplan.cli.main import main

    monkeypatch.setattr(read, "physical_memory_bytes", lambda: 2 * 10**9)
    chart = _claimed_png(tmp_path / "reach.png", 20000, 20000, depth=16)  # decoded whole
    argv = ["ingest", str(chart), "--max-megapixels", "500", "-o", str(tmp_path / "g.grid.npz")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "400 megapixels" in err and "3.7 GB" in err and "2.0 GB of memory" in err
    assert "crop or split the chart" in err


def test_strips_of_sixteen_bit_grey_pixels():
    image, _ = grey_chart(300)
    grey = image[:, :, 0] if image.ndim == 3 else image
    grey16 = grey.astype(np.uint16) * 257
    layout = cell_layout(300, 300, 2.0, 2.0)
    _, whole = _whole(grey16, layout, 5.0)
    _same(_strips(grey16, layout, 5.0, 9).cells, whole)
