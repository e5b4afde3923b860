"""Water/land classification on synthetic charts whose truth is known (issue 2, item 2)."""

import cv2
import numpy as np
import pytest
from chart_synth import atlas_chart, enc_chart, grey_chart, iou

from usvplan.chart.binarise import LAND, UNKNOWN, WATER, binarise, colour_class, parse_colour
from usvplan.errors import ParameterError

PALETTES = {"atlas": atlas_chart, "enc": enc_chart, "grey": grey_chart}


@pytest.mark.parametrize("name", sorted(PALETTES))
def test_water_iou_per_palette(name):
    image, truth = PALETTES[name]()
    result = binarise(image)
    assert result.palette == ("greyscale" if name == "grey" else "colour")
    assert iou(result.water, truth) >= 0.98
    # the overprint was really there and was filled, not ignored
    assert result.unknown_share > 0.01


@pytest.mark.parametrize("name", sorted(PALETTES))
def test_water_iou_survives_jpeg(name):
    image, truth = PALETTES[name]()
    bgr = image if image.ndim == 2 else image[:, :, ::-1]
    ok, data = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 92])
    decoded = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    decoded = decoded if decoded.ndim == 2 else np.ascontiguousarray(decoded[:, :, ::-1])
    assert iou(binarise(decoded).water, truth) >= 0.975


def test_sixteen_bit_and_rgba_give_the_same_mask():
    image, truth = atlas_chart()
    base = binarise(image).water
    sixteen = image.astype(np.uint16) * 257
    assert (binarise(sixteen).water == base).all()
    rgba = np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])
    assert (binarise(rgba).water == base).all()


def test_transparent_pixels_are_land():
    image, truth = atlas_chart()
    rgba = np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])
    rgba[:, :100, 3] = 0
    water = binarise(rgba).water
    assert not water[:, :100].any()
    assert iou(water[:, 110:], truth[:, 110:]) >= 0.98


def test_named_colours_override_the_automatic_reading():
    # a chart whose "water" is green and "land" is blue: automatic reading gets it backwards
    image, truth = atlas_chart()
    swapped = image[:, :, [0, 2, 1]].copy()  # swap G and B: water turns greenish
    auto = binarise(swapped).water
    assert iou(auto, truth) < 0.5
    named = binarise(
        swapped, water_colours=[(142, 232, 190), (240, 250, 246)], land_colours=[(178, 152, 214)]
    ).water
    assert iou(named, truth) >= 0.98


def test_colour_rules():
    assert colour_class((142, 190, 232)) == WATER  # atlas blue
    assert colour_class((255, 255, 255)) == WATER  # ENC deep water
    assert colour_class((196, 226, 246)) == WATER  # ENC shallows
    assert colour_class((178, 214, 152)) == LAND  # atlas green
    assert colour_class((246, 226, 172)) == LAND  # ENC buff
    assert colour_class((0, 0, 0)) == UNKNOWN  # ink
    assert colour_class((128, 128, 128)) == UNKNOWN  # graticule grey
    assert colour_class((180, 0, 160)) == UNKNOWN  # magenta


def test_parse_colour():
    assert parse_colour("#8ebee8") == (142, 190, 232)
    assert parse_colour("1,2,3") == (1, 2, 3)
    for bad in ("blue", "#12345", "1,2", "300,0,0"):
        with pytest.raises(ParameterError):
            parse_colour(bad)


def test_specks_are_removed():
    image = np.full((60, 60, 3), (178, 214, 152), np.uint8)
    image[10:50, 10:50] = (142, 190, 232)
    image[30:32, 30:32] = (178, 214, 152)  # a 4-pixel land speck in the water
    water = binarise(image).water
    assert water[30, 30]
    assert water[10:50, 10:50].all() and water.sum() == 1600


def test_web_map_screenshot_with_named_colours():
    # a web-map style screenshot: warm near-white land, wide yellow roads on land, green
    # parks, labels; naming water and land makes roads, parks and labels overprint
    image, truth = atlas_chart()
    water_rgb, land_rgb = (170, 211, 223), (242, 239, 233)
    web = np.where(truth[..., None], water_rgb, land_rgb).astype(np.uint8)
    roads = np.zeros(truth.shape, np.uint8)
    cv2.line(roads, (0, 330), (399, 300), 255, 7, cv2.LINE_AA)
    cv2.line(roads, (300, 0), (399, 150), 255, 9, cv2.LINE_AA)
    alpha = (roads / 255.0 * ~truth)[..., None]
    web = np.round(web * (1 - alpha) + np.array([247, 250, 191]) * alpha).astype(np.uint8)
    bgr = np.ascontiguousarray(web[:, :, ::-1])
    cv2.rectangle(bgr, (20, 300), (60, 340), (200, 250, 204), -1)  # a park
    cv2.putText(bgr, "Riverside", (200, 240), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (90, 90, 90), 1,
                cv2.LINE_AA)
    web = np.ascontiguousarray(bgr[:, :, ::-1])
    assert colour_class(land_rgb) == LAND
    named = binarise(web, water_colours=[water_rgb], land_colours=[land_rgb]).water
    assert iou(named, truth) >= 0.98


def test_overprint_takes_the_nearest_known_class():
    from usvplan.chart.binarise import _fill_unknown

    classes = np.full((5, 9), UNKNOWN, np.uint8)
    classes[:, :2] = WATER
    classes[:, 7:] = LAND
    classes[0, 0] = LAND  # a known land pixel far up-left
    filled = _fill_unknown(classes)
    assert filled[2].tolist() == [WATER] * 4 + [LAND] * 5 or filled[2].tolist() == (
        [WATER] * 5 + [LAND] * 4)
    assert (filled != UNKNOWN).all()
    assert filled[0, 1] == WATER and filled[0, 0] == LAND


def test_speck_removal_matches_a_direct_component_count():
    from usvplan.chart.binarise import _remove_specks

    rng = np.random.default_rng(7)
    water = rng.random((120, 130)) < 0.5
    water = cv2.morphologyEx(water.view(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    water = water.astype(bool) ^ (rng.random((120, 130)) < 0.01)  # sprinkle specks
    got = _remove_specks(water, 8)
    expected = water.copy()
    for value in (True, False):
        n, labels, stats, _ = cv2.connectedComponentsWithStats(
            (expected == value).view(np.uint8), connectivity=8)
        small = stats[:, cv2.CC_STAT_AREA] <= 8
        small[0] = False
        expected[small[labels]] = not value
    assert (got == expected).all()


def test_a_small_island_in_its_own_green_is_kept():
    image, truth = atlas_chart()
    truth = truth.copy()
    # a 12x12 px island (0.09 % of the chart) in a green no dominant colour matches
    cv2.rectangle(image, (150, 130), (161, 141), (110, 190, 90), -1)
    truth[130:142, 150:162] = False
    water = binarise(image).water
    assert not water[131:141, 151:161].any()
    assert iou(water, truth) >= 0.98


def test_greyscale_with_dark_water_needs_and_takes_named_levels():
    image, truth = grey_chart()
    inverted = (255 - image).astype(np.uint8)  # water now dark grey (19), land light (105)
    assert iou(binarise(inverted).water, truth) < 0.5  # automatic: lighter side is water
    named = binarise(inverted, water_colours=[(19, 19, 19)], land_colours=[(105, 105, 105)])
    assert named.palette == "colour"
    assert iou(named.water, truth) >= 0.97


def test_bin_index_is_five_bits_per_channel_across_row_blocks():
    from usvplan.chart.binarise import _bin_index

    rgb = np.random.default_rng(0).integers(0, 256, (2500, 70, 3)).astype(np.uint8)
    q = (rgb >> 3).astype(np.uint16)
    assert (_bin_index(rgb) == (q[:, :, 0] << 10) | (q[:, :, 1] << 5) | q[:, :, 2]).all()
