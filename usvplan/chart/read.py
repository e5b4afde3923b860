"""Reading charts from disk: images, text grids and world files.

Three kinds of input (DESIGN.md, Command-line contract):

- images (PNG, JPEG, TIFF; 8 or 16 bit; grey, RGB, RGBA or palette). The pixel
  size is read from the file header *before* anything is decoded, so a file that
  claims a huge size is refused cheaply (:func:`probe_image_size`);
- text grids: Moving AI ``.map`` files and ``.txt`` files of ``0``/``1`` or
  ``.``/``@`` characters, one row a line, top row first;
- world files (``.pgw``, ``.pngw``, ``.jgw``, ``.tfw``, ``.wld`` ...): six numbers
  A D B E C F, the affine from pixel centres to CRS coordinates.

Every user-caused problem raises :class:`~usvplan.errors.InputFileError` naming the
file, the problem and a fix.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import struct
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.chart.pngrows import PngRows, open_rows
from usvplan.errors import InputFileError, ParameterError
from usvplan.fileio import existing_input
from usvplan.frames import world_file_to_affine
from usvplan.types import Affine6

ImageFormat = Literal["png", "jpeg", "tiff"]

#: Suffixes recognised as text grids.
TEXT_GRID_SUFFIXES: tuple[str, ...] = (".map", ".txt")
#: World-file suffixes tried beside an image, in this order (ESRI conventions).
WORLD_FILE_SUFFIXES: tuple[str, ...] = (
    ".pgw", ".pngw", ".jgw", ".jpgw", ".jpegw", ".tfw", ".tifw", ".tiffw", ".wld",
)

# Moving AI map characters (benchmarks/movingai/README.md): passable and blocked terrain.
_PASSABLE = frozenset(".GS0")
_BLOCKED = frozenset("@OTW1")


@dataclass(frozen=True, slots=True)
class ChartFile:
    """The raw bytes of a chart file with its name and SHA-256 (hex)."""

    path: Path
    data: bytes
    sha256: str


@dataclass(frozen=True, slots=True)
class ImageHeader:
    """What an image header says, read without decoding pixels.

    Attributes
    ----------
    format : {"png", "jpeg", "tiff"}
        The container format from the file's magic bytes.
    width_px, height_px : int
        Image size in pixels as the header claims it.
    """

    format: ImageFormat
    width_px: int
    height_px: int

    @property
    def megapixels(self) -> float:
        """Claimed size in millions of pixels."""
        return self.width_px * self.height_px / 1e6


def read_chart_file(path: str | Path) -> ChartFile:
    """Read a chart file whole and hash it.

    Raises
    ------
    InputFileError
        When the file is missing, a folder, unreadable or empty.
    """
    p = existing_input(path)
    if p.is_dir():
        raise InputFileError(p, "is a folder, not a chart file (give an image or text grid)")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputFileError(p, f"cannot read ({exc.strerror or exc})") from None
    if not data:
        raise InputFileError(p, "the file is empty (0 bytes); give a chart image or text grid")
    return ChartFile(p, data, hashlib.sha256(data).hexdigest())


def is_text_grid(path: Path) -> bool:
    """Whether ``path`` names a text grid (by suffix: ``.map`` or ``.txt``)."""
    return path.suffix.lower() in TEXT_GRID_SUFFIXES


# --- image headers ------------------------------------------------------------------------------


def sniff_image_format(data: bytes) -> ImageFormat | None:
    """The image format from the first bytes, or None when it is none we read."""
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return "png"
    if data.startswith(b"\xff\xd8\xff"):
        return "jpeg"
    if data[:4] in (b"II*\x00", b"MM\x00*"):
        return "tiff"
    return None


def probe_image_size(path: Path, data: bytes) -> ImageHeader:
    """Read the pixel size from a PNG IHDR, a JPEG SOF marker or TIFF tags.

    Nothing is decoded: this is the check that runs before decoding, since a file
    can claim any size.

    Raises
    ------
    InputFileError
        When the bytes are no PNG, JPEG or TIFF, or the header is cut short.
    """
    fmt = sniff_image_format(data)
    if fmt is None:
        raise InputFileError(
            path, "not an image we can read (expected PNG, JPEG or TIFF, or a .map/.txt grid)"
        )
    try:
        if fmt == "png":
            width, height = _png_size(data)
        elif fmt == "jpeg":
            width, height = _jpeg_size(data)
        else:
            width, height = _tiff_size(data)
    except (struct.error, IndexError, ValueError) as exc:
        raise InputFileError(path, f"corrupt {fmt.upper()} header ({exc})") from None
    return ImageHeader(fmt, width, height)


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height from the IHDR chunk that must follow the PNG signature."""
    length, kind = struct.unpack(">I4s", data[8:16])
    if kind != b"IHDR" or length != 13:
        raise ValueError("the first chunk is not IHDR")
    width, height = struct.unpack(">II", data[16:24])
    return int(width), int(height)


def _jpeg_size(data: bytes) -> tuple[int, int]:
    """Height and width from the first SOFn marker (ITU T.81, B.2.2)."""
    pos = 2
    sof_markers = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
    while pos + 4 <= len(data):
        if data[pos] != 0xFF:
            raise ValueError(f"no marker at byte {pos}")
        marker = data[pos + 1]
        if marker == 0xFF:  # fill byte
            pos += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:  # no length field
            pos += 2
            continue
        (length,) = struct.unpack(">H", data[pos + 2 : pos + 4])
        if marker in sof_markers:
            height, width = struct.unpack(">HH", data[pos + 5 : pos + 9])
            return int(width), int(height)
        if marker in (0xD9, 0xDA):
            break
        pos += 2 + length
    raise ValueError("no frame header (SOF marker) before the image data")


def _tiff_size(data: bytes) -> tuple[int, int]:
    """ImageWidth (256) and ImageLength (257) from the first TIFF directory (TIFF 6.0)."""
    endian = "<" if data[:2] == b"II" else ">"
    (ifd,) = struct.unpack(endian + "I", data[4:8])
    (count,) = struct.unpack(endian + "H", data[ifd : ifd + 2])
    found: dict[int, int] = {}
    for i in range(count):
        entry = data[ifd + 2 + 12 * i : ifd + 14 + 12 * i]
        tag, kind, _n = struct.unpack(endian + "HHI", entry[:8])
        if tag in (256, 257):
            if kind == 3:  # SHORT
                (value,) = struct.unpack(endian + "H", entry[8:10])
            elif kind == 4:  # LONG
                (value,) = struct.unpack(endian + "I", entry[8:12])
            else:
                raise ValueError(f"tag {tag} has field type {kind}, expected SHORT or LONG")
            found[tag] = int(value)
    if 256 not in found or 257 not in found:
        raise ValueError("the first directory has no ImageWidth/ImageLength tags")
    return found[256], found[257]


@dataclass(frozen=True, slots=True)
class GeoTiffRef:
    """The geo-reference a GeoTIFF carries in its tags (GeoTIFF 1.1, OGC 19-008r4).

    Attributes
    ----------
    transform : Affine6
        Pixel transform (GDAL order, pixel corners).
    epsg : int or None
        The EPSG code from ProjectedCSTypeGeoKey / GeographicTypeGeoKey, if given.
    """

    transform: Affine6
    epsg: int | None


_TIFF_TYPES = {3: ("H", 2), 4: ("I", 4), 12: ("d", 8), 16: ("Q", 8)}


def _tiff_tags(data: bytes, wanted: set[int]) -> dict[int, tuple[float, ...]]:
    """The values of ``wanted`` tags of the first TIFF directory (SHORT, LONG, DOUBLE)."""
    endian = "<" if data[:2] == b"II" else ">"
    (ifd,) = struct.unpack(endian + "I", data[4:8])
    (count,) = struct.unpack(endian + "H", data[ifd : ifd + 2])
    tags: dict[int, tuple[float, ...]] = {}
    for i in range(count):
        entry = data[ifd + 2 + 12 * i : ifd + 14 + 12 * i]
        tag, kind, n = struct.unpack(endian + "HHI", entry[:8])
        if tag not in wanted or kind not in _TIFF_TYPES:
            continue
        code, size = _TIFF_TYPES[kind]
        if n * size <= 4:
            raw = entry[8 : 8 + n * size]
        else:
            (offset,) = struct.unpack(endian + "I", entry[8:12])
            raw = data[offset : offset + n * size]
        tags[tag] = struct.unpack(endian + code * n, raw)
    return tags


def read_geotiff(path: Path, data: bytes) -> GeoTiffRef | None:
    """The geo-reference in a TIFF's GeoTIFF tags, or None when it has none.

    Reads ModelTransformationTag (34264), or ModelTiepointTag (33922) with
    ModelPixelScaleTag (33550), and the GeoKeyDirectoryTag (34735) for the EPSG
    code and the raster type (PixelIsPoint shifts the tie point by half a pixel).

    Raises
    ------
    InputFileError
        When the tags are present but malformed.
    """
    try:
        tags = _tiff_tags(data, {33550, 33922, 34264, 34735})
    except (struct.error, IndexError) as exc:
        raise InputFileError(path, f"corrupt TIFF directory ({exc})") from None
    keys: dict[int, int] = {}
    directory = tags.get(34735, ())
    for k in range(4, len(directory) - 3, 4):
        key, location, _count, value = (int(v) for v in directory[k : k + 4])
        if location == 0:
            keys[key] = value
    half = 0.5 if keys.get(1025) == 2 else 0.0  # RasterPixelIsPoint: ties name pixel centres
    transform: Affine6
    if 34264 in tags and len(tags[34264]) == 16:
        m = tags[34264]
        a, b, x0, d, e, y0 = m[0], m[1], m[3], m[4], m[5], m[7]
        transform = (x0 - half * (a + b), a, b, y0 - half * (d + e), d, e)
    elif 33922 in tags and 33550 in tags and len(tags[33922]) >= 6 and len(tags[33550]) >= 2:
        i, j, _, x, y, _ = tags[33922][:6]
        sx, sy = tags[33550][:2]
        transform = (x - (i + half) * sx, sx, 0.0, y + (j + half) * sy, 0.0, -sy)
    else:
        return None
    if not all(math.isfinite(v) for v in transform) or transform[1] * transform[5] == 0:
        raise InputFileError(path, "malformed GeoTIFF tags (zero or non-finite pixel size)")
    epsg = keys.get(3072) or keys.get(2048)
    return GeoTiffRef(transform, epsg if epsg and 1024 <= epsg < 32767 else None)


# --- image decoding -----------------------------------------------------------------------------


#: PNGs over this many megapixels are read a strip of rows at a time (:mod:`pngrows`).
STREAM_MEGAPIXELS = 50.0


def open_image(
    chart: ChartFile, *, max_megapixels: float = 200.0
) -> tuple[NDArray[np.uint8] | NDArray[np.uint16] | PngRows, ImageHeader]:
    """:func:`decode_image`, or for a PNG over :data:`STREAM_MEGAPIXELS` its rows on demand.

    The rows (:class:`~usvplan.chart.pngrows.PngRows`) slice as the decoded array would;
    PNGs that reader does not take (16 or under 8 bits, interlaced, tRNS) decode whole.
    """
    header = _checked_header(chart, max_megapixels)
    if header.format == "png" and header.megapixels > STREAM_MEGAPIXELS:
        rows = open_rows(chart.path, chart.data)
        if rows is not None:
            return rows, header
    return decode_image(chart, max_megapixels=max_megapixels)


def _checked_header(chart: ChartFile, max_megapixels: float) -> ImageHeader:
    """The image header, refused when zero-size, over the limit or the file is cut short."""
    path = chart.path
    header = probe_image_size(path, chart.data)
    if header.width_px == 0 or header.height_px == 0:
        raise InputFileError(
            path, f"zero-size image ({header.width_px}x{header.height_px} px); give a real chart"
        )
    if header.megapixels > max_megapixels:
        raise InputFileError(
            path,
            f"image is {header.width_px}x{header.height_px} px = {header.megapixels:.0f} "
            f"megapixels, over the {max_megapixels:g} megapixel limit (raise --max-megapixels "
            "or crop the chart)",
        )
    if header.format == "jpeg" and b"\xff\xd9" not in chart.data[-4096:]:
        raise InputFileError(path, "truncated JPEG (no end-of-image marker); re-export the chart")
    if header.format == "png" and b"IEND" not in chart.data[-1024:]:
        raise InputFileError(path, "truncated PNG (no IEND chunk); re-export the chart")
    return header


def decode_image(
    chart: ChartFile, *, max_megapixels: float = 200.0
) -> tuple[NDArray[np.uint8] | NDArray[np.uint16], ImageHeader]:
    """Decode a chart image after checking its header size against a limit.

    Parameters
    ----------
    chart : ChartFile
        The file's bytes.
    max_megapixels : float
        Refuse images whose header claims more than this many million pixels.

    Returns
    -------
    image : (H, W) or (H, W, 3) or (H, W, 4) uint8 or uint16
        Grey, RGB or RGBA (channels in R, G, B, A order; palettes expanded).
    header : ImageHeader
        The format and size read from the header.

    Raises
    ------
    InputFileError
        Not an image, zero-size, over the limit, truncated or corrupt.
    """
    path = chart.path
    header = _checked_header(chart, max_megapixels)
    needed, memory = decode_bytes(header), physical_memory_bytes()
    if memory is not None and needed > memory:
        raise InputFileError(
            path,
            f"image is {header.width_px}x{header.height_px} px = {header.megapixels:.0f} "
            f"megapixels: decoding it takes about {needed / 1e9:.1f} GB, more than this "
            f"machine's {memory / 1e9:.1f} GB of memory (crop or split the chart, or give a "
            "GeoTIFF raster with --water-values)",
        )
    buffer = np.frombuffer(chart.data, dtype=np.uint8)
    try:
        with _quiet_c_stderr():
            image = cv2.imdecode(buffer, cv2.IMREAD_UNCHANGED)
    except cv2.error as exc:
        raise InputFileError(path, f"corrupt {header.format.upper()} image ({exc.msg})") from None
    if image is None or image.size == 0:
        raise InputFileError(
            path, f"corrupt or truncated {header.format.upper()} image (it does not decode)"
        )
    if image.shape[:2] != (header.height_px, header.width_px):
        raise InputFileError(
            path,
            f"header says {header.width_px}x{header.height_px} px but the pixels are "
            f"{image.shape[1]}x{image.shape[0]}; the file is corrupt",
        )
    if image.dtype not in (np.uint8, np.uint16):
        raise InputFileError(
            path, f"{image.dtype} samples are not supported (convert to 8 or 16 bit)"
        )
    if image.ndim == 3:
        channels = image.shape[2]
        if channels == 1:
            image = image[:, :, 0]
        elif channels == 2:  # grey + alpha: expand to RGBA
            grey, alpha = image[:, :, 0], image[:, :, 1]
            image = np.dstack([grey, grey, grey, alpha])
        elif channels in (3, 4):
            _bgr_to_rgb_in_place(image)
        else:
            raise InputFileError(path, f"{channels} colour channels are not supported")
    pixels: Any = np.ascontiguousarray(image)
    return pixels, header


#: Rows swapped from BGR to RGB at a time (a strip's copy stays small on large charts).
_SWAP_ROWS = 512


def _bgr_to_rgb_in_place(image: NDArray[Any]) -> None:
    """Swap blue and red of a (H, W, 3|4) image in place, a strip of rows at a time."""
    for r0 in range(0, image.shape[0], _SWAP_ROWS):
        strip = image[r0 : r0 + _SWAP_ROWS]
        blue = strip[:, :, 0].copy()
        strip[:, :, 0] = strip[:, :, 2]
        strip[:, :, 2] = blue


#: Bytes a pixel while an image decodes: the decoder's buffer and the array of up to
#: 4 channels (8 bit) it fills; the strips of :mod:`usvplan.chart.strips` add a few hundred MB.
DECODE_BYTES_PER_PIXEL = 8
_STRIPS_BYTES = 512 * 2**20


def decode_bytes(header: ImageHeader) -> int:
    """About the memory that decoding and binarising an image of this size takes, in bytes."""
    return header.width_px * header.height_px * DECODE_BYTES_PER_PIXEL + _STRIPS_BYTES


def physical_memory_bytes() -> int | None:
    """Physical memory of the machine in bytes (None where the system does not say)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


@contextlib.contextmanager
def _quiet_c_stderr() -> Iterator[None]:
    """Silence what libpng/libjpeg/libtiff print on file descriptor 2 while decoding.

    Their warnings and errors would add lines to the one-line error the CLI
    promises; a failed decode is reported by :func:`decode_image` instead.
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no real descriptor 2 (embedded use): decode as is
        yield
        return
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


# --- text grids ---------------------------------------------------------------------------------


def parse_text_grid(chart: ChartFile) -> NDArray[np.bool_]:
    """Parse a Moving AI ``.map`` or a ``.txt`` grid into an obstacle mask.

    A ``.txt`` grid holds one row a line, top row first, of ``0``/``1`` or
    ``.``/``@`` (Moving AI terrain letters are accepted too); whitespace between
    characters is ignored. A ``.map`` file has the Moving AI header
    (``type``, ``height``, ``width``, ``map``).

    Returns
    -------
    (rows, cols) bool
        True where the cell is blocked (land).

    Raises
    ------
    InputFileError
        On unknown characters, ragged rows, a header that disagrees, or no rows.
    """
    path = chart.path
    try:
        text = chart.data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputFileError(path, "not a text grid (the file is not UTF-8 text)") from None
    lines = [ln.strip() for ln in text.splitlines()]
    expected: tuple[int, int] | None = None
    if lines and lines[0].lower().startswith("type"):
        lines, expected = _movingai_header(path, lines)
    rows = ["".join(ln.split()) for ln in lines if ln and not ln.startswith("#")]
    if not rows:
        raise InputFileError(path, "the text grid has no rows")
    width = len(rows[0])
    for number, row in enumerate(rows, start=1):
        if len(row) != width:
            raise InputFileError(
                path, f"row {number} has {len(row)} cells, row 1 has {width}; rows must be equal"
            )
        bad = set(row) - _PASSABLE - _BLOCKED
        if bad:
            shown = "".join(sorted(bad))[:10]
            raise InputFileError(
                path, f"row {number} has characters {shown!r}; use 0/1 or ./@ (Moving AI letters)"
            )
    if expected is not None and expected != (len(rows), width):
        raise InputFileError(
            path,
            f"header says {expected[0]}x{expected[1]} but the map has {len(rows)}x{width} cells",
        )
    table = np.zeros(256, dtype=bool)
    for ch in _BLOCKED:
        table[ord(ch)] = True
    codes = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8)
    return table[codes].reshape(len(rows), width)


def _movingai_header(path: Path, lines: list[str]) -> tuple[list[str], tuple[int, int]]:
    """Split the Moving AI header off ``lines``; return the map rows and (height, width)."""
    lowered = [line.lower() for line in lines]
    if "map" not in lowered:
        raise InputFileError(path, "Moving AI header without a 'map' line")
    index = lowered.index("map")
    fields: dict[str, str] = {}
    for line in lines[:index]:
        key, _, value = line.partition(" ")
        fields[key.lower()] = value.strip()
    try:
        height, width = int(fields["height"]), int(fields["width"])
    except (KeyError, ValueError):
        raise InputFileError(path, "Moving AI header needs integer 'height' and 'width'") from None
    return lines[index + 1 :], (height, width)


# --- world files --------------------------------------------------------------------------------


def find_world_file(image_path: Path) -> Path | None:
    """The world file beside ``image_path`` (same stem, a world-file suffix), if any."""
    for suffix in WORLD_FILE_SUFFIXES:
        for candidate in (image_path.with_suffix(suffix), image_path.with_suffix(suffix.upper())):
            if candidate.is_file():
                return candidate
    return None


def read_world_file(path: str | Path) -> Affine6:
    """Read a world file (six lines A D B E C F) into a GDAL-order pixel transform.

    Returns
    -------
    Affine6
        ``(x0, dx/dcol, dx/drow, y0, dy/dcol, dy/drow)`` from a pixel's top-left
        corner ``(col, row)`` to CRS coordinates (see ``frames.world_file_to_affine``).

    Raises
    ------
    InputFileError
        When the file is missing or does not hold six finite numbers with a
        non-zero pixel size.
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileError(p, "no such world file (check the --world-file path)")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(p, f"cannot read the world file ({exc})") from None
    tokens = text.split()
    if len(tokens) != 6:
        raise InputFileError(
            p, f"malformed world file: {len(tokens)} values, expected 6 lines (A D B E C F)"
        )
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        raise InputFileError(p, "malformed world file: every line must be a number") from None
    if not all(math.isfinite(v) for v in values):
        raise InputFileError(p, "malformed world file: values must be finite")
    a, d, b, e, c, f = values
    if a * e - b * d == 0:
        raise InputFileError(p, "malformed world file: zero pixel size (A*E - B*D = 0)")
    return world_file_to_affine(a, d, b, e, c, f)


def bounds_to_affine(
    bounds: tuple[float, float, float, float], width_px: int, height_px: int, crs: str
) -> Affine6:
    """Pixel transform for a north-up image covering ``bounds`` = (S, W, N, E).

    For a geographic CRS (EPSG:4326) S and N are latitudes and W, E longitudes,
    in degrees; for a projected CRS they are its y and x coordinates.

    Raises
    ------
    ParameterError
        When the bounds are inverted or outside the valid range.
    """
    south, west, north, east = bounds
    shown = f"--bounds {south:g},{west:g},{north:g},{east:g}"
    if not all(math.isfinite(v) for v in bounds):
        raise ParameterError(f"{shown}: bounds must be finite numbers")
    if not south < north:
        raise ParameterError(f"{shown}: south must be below north (inverted bounds); give S,W,N,E")
    if not west < east:
        raise ParameterError(f"{shown}: west must be left of east (inverted bounds); give S,W,N,E")
    if crs.upper() in ("EPSG:4326", "WGS84", "EPSG:4979"):
        if south < -90 or north > 90 or west < -180 or east > 180:
            raise ParameterError(
                f"{shown}: out of range for {crs} (latitude within [-90, 90], "
                "longitude within [-180, 180] degrees)"
            )
    return (west, (east - west) / width_px, 0.0, north, 0.0, -(north - south) / height_px)


# --- sidecar (default start and goal) -----------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SidecarPoint:
    """A default start or goal as a sidecar gives it: a cell, a pixel or a WGS84 position.

    Exactly one of ``cell`` ((row, col), text grids), ``pixel`` ((col_f, row_f) in
    image pixels) and ``latlon`` ((lat_deg, lon_deg)) is set.
    """

    cell: tuple[int, int] | None = None
    pixel: tuple[float, float] | None = None
    latlon: tuple[float, float] | None = None


def sidecar_path(chart_path: Path) -> Path:
    """Where a chart's sidecar JSON lives: beside it, same stem, ``.json``."""
    return chart_path.with_suffix(".json")


def read_sidecar(chart_path: Path) -> tuple[SidecarPoint | None, SidecarPoint | None]:
    """The default leader start and goal from the chart's sidecar JSON, if there is one.

    The sidecar may give ``start_cell``/``goal_cell`` as ``[row, col]``,
    ``start_px``/``goal_px`` as ``[col, row]`` image pixels, or ``start``/``goal`` as
    ``{"lat": deg, "lon": deg}``.

    Raises
    ------
    InputFileError
        When the sidecar exists but is not valid JSON of that shape.
    """
    path = sidecar_path(chart_path)
    if not path.is_file():
        return None, None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputFileError(path, f"sidecar is not valid JSON ({exc}); fix or remove it") from None
    if not isinstance(data, dict):
        raise InputFileError(path, "sidecar must be a JSON object")
    try:
        return _sidecar_point(data, "start"), _sidecar_point(data, "goal")
    except (TypeError, ValueError, KeyError) as exc:
        raise InputFileError(path, f"sidecar has a malformed start/goal ({exc})") from None


def _sidecar_point(data: dict[str, object], name: str) -> SidecarPoint | None:
    cell: Any = data.get(f"{name}_cell")
    if cell is not None:
        row, col = cell
        return SidecarPoint(cell=(int(row), int(col)))
    pixel: Any = data.get(f"{name}_px")
    if pixel is not None:
        x, y = pixel
        return SidecarPoint(pixel=(float(x), float(y)))
    geo = data.get(name)
    if isinstance(geo, dict):
        return SidecarPoint(latlon=(float(geo["lat"]), float(geo["lon"])))
    return None
