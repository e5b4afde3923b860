"""Water versus land from a chart image (paper 6.4, Fig. 15: e-map to binarisation).

Colour charts (atlas style: blue water, green land; ENC style: white deep water,
pale-blue shallows, buff land) are read through their *dominant colours*: the
most frequent colours of the image (found on a 5-bit-per-channel histogram)
are each called water, land or ink by hue, saturation and value, and every
pixel takes the class of the nearest dominant colour in CIE L*a*b*. Pixels far
from every dominant colour are land when their hue says land (a small island in
its own green); the others (anti-aliased blends with text, coast strokes, depth
contours, graticule lines, scale bars, labels) and ink pixels are *unknown*;
each takes the class of the nearest known pixel (one distance
transform with labels), so thin overprint vanishes and a coast stroke splits down its
middle. Greyscale charts are split by Otsu's threshold, lighter side water, with
dark overprint treated as ink when the rest of the image holds two grey levels.
Water structures narrower than a few pixels (label halos, white scale-bar
segments) are overprint too. Last, specks (connected components of a few
pixels) are flipped.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import ParameterError

log = logging.getLogger(__name__)

RGB = tuple[int, int, int]
Palette = Literal["colour", "greyscale"]

LAND, WATER, UNKNOWN = 0, 1, 2

_BITS = 5  # histogram bits per channel: 32768 colour bins
_LEVELS = 1 << _BITS


@dataclass(frozen=True, slots=True)
class Binarisation:
    """A water mask and how it was found.

    Attributes
    ----------
    water : (H, W) bool
        True where the pixel is water (image frame, row 0 at the top).
    palette : {"colour", "greyscale"}
        Which classifier ran.
    water_colours, land_colours : tuple of RGB
        The dominant colours (or grey levels as RGB) called water and land.
    unknown_share : float
        Share of pixels that were overprint (ink or far from every dominant
        colour) and were filled from their surroundings.
    """

    water: NDArray[np.bool_] = field(repr=False)
    palette: Palette
    water_colours: tuple[RGB, ...]
    land_colours: tuple[RGB, ...]
    unknown_share: float


def parse_colour(text: str) -> RGB:
    """Parse ``"#rrggbb"``, ``"rrggbb"`` or ``"r,g,b"`` (0-255) into an RGB triple.

    Raises
    ------
    ParameterError
        When the text is none of these.

    Examples
    --------
    >>> parse_colour("#aad3df")
    (170, 211, 223)
    >>> parse_colour("245,222,179")
    (245, 222, 179)
    """
    value = text.strip()
    match = re.fullmatch(r"#?([0-9a-fA-F]{6})", value)
    if match:
        h = match.group(1)
        return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)
    parts = value.split(",")
    if len(parts) == 3:
        try:
            rgb = tuple(int(p) for p in parts)
        except ValueError:
            rgb = ()
        if len(rgb) == 3 and all(0 <= c <= 255 for c in rgb):
            return rgb[0], rgb[1], rgb[2]
    raise ParameterError(f"colour {text!r}: give #rrggbb or r,g,b with 0-255 values")


def binarise(
    image: NDArray[np.uint8] | NDArray[np.uint16],
    *,
    water_colours: Sequence[RGB] | None = None,
    land_colours: Sequence[RGB] | None = None,
    speck_px: int = 8,
    thin_water_px: int = 3,
) -> Binarisation:
    """Classify every pixel of a chart image as water or land.

    Parameters
    ----------
    image : (H, W) or (H, W, 3|4) uint8 or uint16
        Grey, RGB or RGBA pixels (image frame). Transparent pixels (alpha < 50 %)
        are land: nothing is known there.
    water_colours, land_colours : sequence of RGB, optional
        Colours to call water / land, overriding the automatic reading. When
        both are given, every other colour is overprint.
    speck_px : int
        Connected water or land components of at most this many pixels are
        flipped to the surrounding class (8-connected).
    thin_water_px : int
        Water-coloured structures narrower than this many pixels (label halos,
        white scale-bar segments, hairlines) are overprint: a morphological
        opening with a square of this size keeps only water that a square fits in.
        On colour charts land is never thinned, so dikes and bridges stay; on
        greyscale charts thin land is overprint too (grey ink blended over
        water has the land's grey).

    Returns
    -------
    Binarisation

    Notes
    -----
    The whole image at once; :mod:`usvplan.chart.strips` runs the same steps
    (:func:`pixel_rule`, then :func:`water_window`) in row strips for large charts.
    """
    rule = pixel_rule(image, water_colours=water_colours, land_colours=land_colours)
    window = water_window(image, rule, speck_px=speck_px, thin_water_px=thin_water_px)
    assert window is not None  # without a room limit the fill always succeeds
    water, unknown = window
    unknown_share = float(unknown.mean())
    log.debug(
        "binarised as %s: water colours %s, land colours %s, %.1f %% overprint",
        rule.palette, rule.water_colours, rule.land_colours, 100 * unknown_share,
    )
    return Binarisation(water, rule.palette, rule.water_colours, rule.land_colours, unknown_share)


@dataclass(frozen=True, slots=True)
class PixelRule:
    """What the whole image's colours decide: the class of every colour bin or grey level.

    Attributes
    ----------
    palette : {"colour", "greyscale"}
        Which classifier ran.
    lut : (32768,) or (256,) uint8
        LAND, WATER or UNKNOWN for each 15-bit colour bin (colour) or grey level (greyscale).
    water_colours, land_colours : tuple of RGB
        The dominant colours (or grey levels as RGB) called water and land.
    """

    palette: Palette
    lut: NDArray[np.uint8] = field(repr=False)
    water_colours: tuple[RGB, ...]
    land_colours: tuple[RGB, ...]


#: Pixels a strip of the colour-histogram pass covers (its uint16 bin index stays small).
_PASS_PX = 1 << 22


def pixel_rule(
    image: NDArray[np.uint8] | NDArray[np.uint16],
    *,
    water_colours: Sequence[RGB] | None = None,
    land_colours: Sequence[RGB] | None = None,
    progress: Callable[[int], None] | None = None,
) -> PixelRule:
    """The colour (or grey-level) classes of a chart, from histograms built strip by strip.

    ``progress``, when given, is called with the rows counted so far after each strip.

    ``image`` may also be rows decoded on demand (:class:`~usvplan.chart.pngrows.PngRows`):
    then the grey test's sample and both histograms come from one pass over the rows.
    """
    named = bool(water_colours) or bool(land_colours)
    height, width = image.shape[:2]
    step = max(1, _PASS_PX // max(1, width))
    one_pass = not isinstance(image, np.ndarray)
    grey: bool | None = None if one_pass else _is_grey(image) and not named
    every = _grey_step(height, width)
    sample: list[Any] = []
    levels = np.zeros(256, dtype=np.float64)
    counts = np.zeros(_LEVELS**3, dtype=np.int64)
    for r0 in range(0, height, step):
        rows = image[r0 : r0 + step]
        if one_pass:
            sample.append(rows[(-r0) % every :: every, ::every].copy())  # not a view: frees rows
        if grey is not False:
            levels += np.bincount(_grey_channel(rows).ravel(), minlength=256)
        if grey is not True:
            rgb, _ = _to_rgb8(rows)
            # OpenCV's histogram is ~2x faster than bincount; a strip's float32 counts are exact
            hist: Any = cv2.calcHist([_bin_index(rgb)], [0], None, [_LEVELS**3], [0, _LEVELS**3])
            counts += np.rint(np.asarray(hist, dtype=np.float64).ravel()).astype(np.int64)
        if progress is not None:
            progress(min(height, r0 + step))
    if grey is None:
        pixels: Any = np.concatenate(sample, axis=0)
        grey = _is_grey_sample(pixels) and not named
    if grey:
        lut, water_c, land_c = _grey_lut(levels)
        return PixelRule("greyscale", lut, tuple(water_c), tuple(land_c))
    lut, water_c, land_c = _colour_lut(counts, water_colours or (), land_colours or ())
    return PixelRule("colour", lut, tuple(water_c), tuple(land_c))


def classify(rows: NDArray[np.uint8] | NDArray[np.uint16], rule: PixelRule) -> NDArray[np.uint8]:
    """LAND, WATER or UNKNOWN for each pixel of ``rows`` (any run of image rows) by ``rule``."""
    if rule.palette == "greyscale":
        classes: NDArray[np.uint8] = rule.lut.take(_grey_channel(rows))
        opaque = _opaque(rows)
    else:
        rgb, opaque = _to_rgb8(rows)
        classes = rule.lut.take(_bin_index(rgb))
    if opaque is not None:
        classes[~opaque] = LAND
    return classes


def thin_reach_px(rule: PixelRule, thin_water_px: int = 3) -> int:
    """Rows beyond which the overprint opening of :func:`water_window` cannot see."""
    if thin_water_px <= 0:
        return 0
    return (2 if rule.palette == "greyscale" else 1) * 2 * (thin_water_px - 1)


def speck_reach_px(speck_px: int = 8) -> int:
    """Rows beyond which the speck removal of :func:`water_window` cannot see.

    Per class: a speck spans at most ``speck_px`` rows, its touch test one more,
    and the opening that finds it ``2 (k - 1)``; water then land.
    """
    if speck_px <= 0:
        return 0
    size = math.isqrt(speck_px) + 1
    return 2 * (speck_px + 2 + 2 * (size - 1))


def water_window(
    rows: NDArray[np.uint8] | NDArray[np.uint16],
    rule: PixelRule,
    *,
    speck_px: int = 8,
    thin_water_px: int = 3,
    room: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]] | None:
    """Water and overprint (unknown) masks of a run of image rows classified by ``rule``.

    ``room`` (one value a row) bounds how far an overprint pixel of that row may lie from
    its nearest known pixel for the fill to be the one the whole image would give (a
    strip's cut edges); None when any distance would break it, so the caller widens
    the strip. Without ``room`` the rows are the whole image.
    """
    classes = classify(rows, rule)
    if thin_water_px > 0:
        classes = _drop_thin(classes, WATER, thin_water_px)
        if rule.palette == "greyscale":
            # grey ink blended over water reads as land grey: thin "land" is overprint too
            classes = _drop_thin(classes, LAND, thin_water_px)
    unknown = classes == UNKNOWN
    if unknown.any():
        filled = _fill_unknown(classes, room)
        if filled is None:
            return None
        classes = filled
    water = classes == WATER
    if speck_px > 0:
        water = _remove_specks(water, speck_px)
    return water, unknown


# --- preparation --------------------------------------------------------------------------------


def _to_rgb8(
    image: NDArray[np.uint8] | NDArray[np.uint16],
) -> tuple[NDArray[np.uint8], NDArray[np.bool_] | None]:
    """8-bit RGB pixels and the opaque mask (None when there is no alpha)."""
    if image.dtype == np.uint16:
        image8 = (image >> 8).astype(np.uint8)
    else:
        image8 = np.asarray(image, dtype=np.uint8)
    opaque = None
    if image8.ndim == 2:
        rgb = np.repeat(image8[:, :, None], 3, axis=2)
    elif image8.shape[2] == 4:
        opaque = image8[:, :, 3] >= 128
        if opaque.all():
            opaque = None
        rgb = np.ascontiguousarray(image8[:, :, :3])
    else:
        rgb = image8
    return rgb, opaque


def _grey_step(height: int, width: int) -> int:
    """The grey test samples every this many rows and columns (about 250 000 pixels)."""
    return max(1, int(np.sqrt(height * width / 250_000)))


def _is_grey(image: NDArray[np.uint8] | NDArray[np.uint16]) -> bool:
    """Whether (nearly) every pixel has equal channels: fewer than 1 % show colour."""
    step = _grey_step(image.shape[0], image.shape[1])
    return _is_grey_sample(image[::step, ::step])


def _is_grey_sample(pixels: NDArray[np.uint8] | NDArray[np.uint16]) -> bool:
    """:func:`_is_grey` of a sample of the chart's pixels."""
    rgb, _ = _to_rgb8(pixels)
    sample = rgb.astype(np.int16)
    spread = sample.max(axis=2) - sample.min(axis=2)
    return bool((spread > 16).mean() < 0.01)


def _grey_channel(rows: NDArray[np.uint8] | NDArray[np.uint16]) -> NDArray[np.uint8]:
    """The 8-bit grey level (the red channel of colour pixels) of each pixel."""
    image8: NDArray[Any] = (rows >> 8).astype(np.uint8) if rows.dtype == np.uint16 else rows
    grey: NDArray[np.uint8] = image8 if image8.ndim == 2 else image8[:, :, 0]
    return grey


def _opaque(rows: NDArray[np.uint8] | NDArray[np.uint16]) -> NDArray[np.bool_] | None:
    """Where the alpha channel is at least half (None without alpha or when all are)."""
    if rows.ndim == 2 or rows.shape[2] != 4:
        return None
    half = 128 << 8 if rows.dtype == np.uint16 else 128
    opaque: NDArray[np.bool_] = rows[:, :, 3] >= half
    return None if opaque.all() else opaque


# --- colour charts ------------------------------------------------------------------------------


def _bin_index(rgb: NDArray[np.uint8]) -> NDArray[np.uint16]:
    """The 15-bit histogram bin of every pixel (5 bits per channel)."""
    top = np.arange(256, dtype=np.uint16) >> (8 - _BITS)
    table = np.ascontiguousarray(
        np.stack([top << (2 * _BITS), top << _BITS, top], axis=1).reshape(1, 256, 3)
    )
    index: NDArray[np.uint16] = np.empty(rgb.shape[:2], dtype=np.uint16)
    step = 1024  # rows at a time: the (rows, W, 3) uint16 temporary stays small
    for r0 in range(0, rgb.shape[0], step):
        parts: Any = cv2.LUT(np.ascontiguousarray(rgb[r0 : r0 + step]), table)
        block = index[r0 : r0 + step]
        np.bitwise_or(parts[:, :, 0], parts[:, :, 1], out=block)
        block |= parts[:, :, 2]
    return index


def _bin_colours() -> NDArray[np.uint8]:
    """(32768, 3) RGB of every bin's centre."""
    levels = (np.arange(_LEVELS) << (8 - _BITS)) + (1 << (7 - _BITS))
    r, g, b = np.meshgrid(levels, levels, levels, indexing="ij")
    return np.stack([r.ravel(), g.ravel(), b.ravel()], axis=1).astype(np.uint8)


def _lab(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """CIE L*a*b* (D65) of ``(n, 3)`` RGB colours."""
    as_image = (rgb.reshape(1, -1, 3).astype(np.float32)) / 255.0
    lab: Any = cv2.cvtColor(as_image, cv2.COLOR_RGB2Lab)
    return np.asarray(lab, dtype=np.float32).reshape(-1, 3)


def colour_class(rgb: RGB) -> int:
    """Call a dominant colour water, land or overprint by hue, saturation and value.

    White, bluish white, cyan and blue are water; yellow, buff, brown, green and
    warm-tinted near-white (web-map land) are land; black, grey, red, magenta
    and purple are overprint (ink).

    Examples
    --------
    >>> colour_class((170, 210, 240)) == WATER, colour_class((245, 222, 179)) == LAND
    (True, True)
    >>> colour_class((20, 20, 20)) == UNKNOWN
    True
    """
    r, g, b = (c / 255.0 for c in rgb)
    high, low = max(r, g, b), min(r, g, b)
    value = high
    saturation = 0.0 if high == 0 else (high - low) / high
    if value < 0.45:
        return UNKNOWN
    hue = _hue_deg(r, g, b, high, low)
    if saturation < 0.10:
        if value <= 0.88:
            return UNKNOWN
        # near-white with a warm tint (web-map land, e.g. 242,239,233) is land
        return LAND if saturation >= 0.025 and 20.0 <= hue <= 90.0 else WATER
    if 165.0 <= hue <= 265.0:
        return WATER
    if 20.0 <= hue < 165.0:
        return LAND
    return UNKNOWN


def _hue_deg(r: float, g: float, b: float, high: float, low: float) -> float:
    """HSV hue in degrees [0, 360)."""
    span = high - low
    if span == 0:
        return 0.0
    if high == r:
        hue = ((g - b) / span) % 6.0
    elif high == g:
        hue = (b - r) / span + 2.0
    else:
        hue = (r - g) / span + 4.0
    return 60.0 * hue


def _dominant_bins(counts: NDArray[np.int64], lab: NDArray[np.float32]) -> list[int]:
    """Bins that are modes of the colour histogram: frequent and 10 ΔE apart."""
    total = int(counts.sum())
    order = np.argsort(counts)[::-1]
    picked: list[int] = []
    for index in order[:4096]:
        if counts[index] < 0.002 * total or len(picked) >= 16:
            break
        if picked and np.min(np.linalg.norm(lab[picked] - lab[index], axis=1)) < 10.0:
            continue
        picked.append(int(index))
    return picked


def _colour_lut(
    counts: NDArray[np.int64], water_named: Sequence[RGB], land_named: Sequence[RGB]
) -> tuple[NDArray[np.uint8], list[RGB], list[RGB]]:
    """The class (LAND, WATER, UNKNOWN) of every colour bin, from the chart's bin counts."""
    colours = _bin_colours()
    lab = _lab(colours)
    centres: list[RGB] = []
    classes: list[int] = []
    for colour in water_named:
        centres.append(tuple(colour))  # type: ignore[arg-type]
        classes.append(WATER)
    for colour in land_named:
        centres.append(tuple(colour))  # type: ignore[arg-type]
        classes.append(LAND)
    both_named = bool(water_named) and bool(land_named)
    named_lab = _lab(np.array(centres, dtype=np.uint8)) if centres else None
    for index_bin in _dominant_bins(counts, lab):
        r, g, b = (int(c) for c in colours[index_bin])
        found: RGB = (r, g, b)
        if named_lab is not None:
            if np.min(np.linalg.norm(named_lab - lab[index_bin], axis=1)) < 12.0:
                continue
        kind = UNKNOWN if both_named else colour_class(found)
        if kind == WATER and water_named or kind == LAND and land_named:
            kind = UNKNOWN  # the user named this side's colours; others are overprint
        centres.append(found)
        classes.append(kind)
    lut = np.full(_LEVELS**3, UNKNOWN, dtype=np.uint8)
    if centres:
        centre_lab = _lab(np.array(centres, dtype=np.uint8))
        used = np.flatnonzero(counts)
        dist = np.linalg.norm(lab[used, None, :] - centre_lab[None, :, :], axis=2)
        nearest = np.argmin(dist, axis=1)
        near_enough = dist[np.arange(used.size), nearest] <= 20.0
        lut[used] = np.where(near_enough, np.array(classes, dtype=np.uint8)[nearest], UNKNOWN)
        if not both_named:
            # a colour near no dominant one but land by its hue (a small island in its own
            # green, say) stays land: losing land is unsafe, losing water only costs room
            for bin_index in used[~near_enough]:
                r, g, b = (int(c) for c in colours[bin_index])
                if colour_class((r, g, b)) == LAND:
                    lut[bin_index] = LAND
    water_c = [c for c, k in zip(centres, classes, strict=True) if k == WATER]
    land_c = [c for c, k in zip(centres, classes, strict=True) if k == LAND]
    return lut, water_c, land_c


# --- greyscale charts ---------------------------------------------------------------------------


def _otsu(hist: NDArray[np.float64]) -> int:
    """Otsu's threshold over a 256-bin histogram: levels > t are the light class."""
    levels = np.arange(hist.size, dtype=np.float64)
    weight = np.cumsum(hist)
    mean = np.cumsum(hist * levels)
    total, total_mean = weight[-1], mean[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (total_mean * weight - mean * total) ** 2 / (weight * (total - weight))
    between = np.nan_to_num(between, nan=0.0, posinf=0.0)
    return int(np.argmax(between))


def _grey_lut(hist: NDArray[np.float64]) -> tuple[NDArray[np.uint8], list[RGB], list[RGB]]:
    """The class of every grey level (Otsu; dark overprint as ink when it is)."""
    ink_below = 64
    rest = hist.copy()
    rest[:ink_below] = 0
    dark_share = hist[:ink_below].sum() / hist.sum()
    three_level = False
    if 0 < dark_share < 0.10 and rest.sum() > 0:
        t = _otsu(rest)
        light, mid = rest[t + 1 :], rest[: t + 1]
        if light.sum() > 0.05 * rest.sum() and mid.sum() > 0.05 * rest.sum():
            levels = np.arange(256)
            light_mean = (light * levels[t + 1 :]).sum() / light.sum()
            mid_mean = (mid * levels[: t + 1]).sum() / mid.sum()
            three_level = light_mean - mid_mean >= 40
    grey = np.arange(256)
    if three_level:
        classes = np.where(grey > t, WATER, LAND).astype(np.uint8)
        classes[grey < ink_below] = UNKNOWN
    else:
        t = _otsu(hist)
        classes = np.where(grey > t, WATER, LAND).astype(np.uint8)
    levels = np.arange(256)
    water_level = int(round((hist[t + 1 :] * levels[t + 1 :]).sum() / max(hist[t + 1 :].sum(), 1)))
    land_part = hist[ink_below if three_level else 0 : t + 1]
    land_level = int(
        round((land_part * levels[ink_below if three_level else 0 : t + 1]).sum()
              / max(land_part.sum(), 1))
    )
    water_rgb: RGB = (water_level, water_level, water_level)
    land_rgb: RGB = (land_level, land_level, land_level)
    return classes, [water_rgb], [land_rgb]


# --- clean-up -----------------------------------------------------------------------------------


def _drop_thin(classes: NDArray[np.uint8], kind: int, size: int) -> NDArray[np.uint8]:
    """Turn ``kind`` pixels that no ``size`` x ``size`` square of ``kind`` covers into UNKNOWN."""
    part = (classes == kind).view(np.uint8)
    kernel = np.ones((size, size), dtype=np.uint8)
    kept = cv2.morphologyEx(part, cv2.MORPH_OPEN, kernel, borderType=cv2.BORDER_REPLICATE)
    out = classes.copy()
    out[(part == 1) & (kept == 0)] = UNKNOWN
    return out


def _fill_unknown(
    classes: NDArray[np.uint8], room: NDArray[np.float64] | None = None
) -> NDArray[np.uint8] | None:
    """Give each UNKNOWN pixel the class of the nearest known (water or land) pixel.

    One distance transform labels every pixel with its nearest known pixel
    (5x5 chamfer metric, within 2 % of Euclidean); OpenCV numbers the known
    pixels in raster order, so a label indexes the known classes in that order.
    With ``room`` (a bound a row), None when an unknown pixel's nearest known pixel
    is not nearer than its row's bound: the chamfer distance of a path is at least
    the rows it crosses, so within the bound no pixel beyond a strip's cut competes,
    and both passes of the transform compare the same values as on the whole image.
    """
    unknown = classes == UNKNOWN
    known = classes[~unknown]  # raster order
    if known.size == 0:
        unbounded = room is None or not bool(np.isfinite(room).any())
        return np.full_like(classes, LAND) if unbounded else None
    dist, labels = cv2.distanceTransformWithLabels(
        unknown.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5, labelType=cv2.DIST_LABEL_PIXEL
    )
    if room is not None:
        rows = np.flatnonzero(unknown.any(axis=1))
        limit = room[rows]
        bounded = np.isfinite(limit)
        if bounded.any():
            rows, limit = rows[bounded], limit[bounded]
            nearest = np.where(unknown[rows], dist[rows], 0.0).max(axis=1)
            if not bool((nearest < limit).all()):
                return None
    out = classes.copy()
    out[unknown] = known[labels[unknown] - 1]
    return out


def _remove_specks(water: NDArray[np.bool_], speck_px: int) -> NDArray[np.bool_]:
    """Flip water and land components (8-connected) of at most ``speck_px`` pixels.

    A component that small holds no k x k square (k*k > speck_px), so an opening
    with that square removes it whole: only the removed pixels are labelled, and
    a removed piece that touches a kept pixel belongs to a bigger component.
    """
    size = math.isqrt(speck_px) + 1
    kernel = np.ones((size, size), np.uint8)
    out = water.copy()
    for value in (True, False):
        part = (out == value).view(np.uint8)
        kept = cv2.morphologyEx(
            part, cv2.MORPH_OPEN, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0
        )
        candidates = cv2.subtract(part, kept)
        if not candidates.any():
            continue
        count, found, stats, _ = cv2.connectedComponentsWithStats(candidates, connectivity=8)
        labels: NDArray[np.int32] = np.asarray(found)
        small = stats[:, cv2.CC_STAT_AREA] <= speck_px
        small[0] = False  # background label
        touching = cv2.dilate(kept, np.ones((3, 3), np.uint8)).view(bool) & candidates.view(bool)
        small[np.unique(labels[touching])] = False
        if small.any():
            out[small[labels]] = not value
    return out
