"""A large PNG's rows decoded on demand, so a chart never lies whole in memory.

OpenCV decodes a PNG whole, into its own buffer and then the array it returns (6 bytes a
pixel of RGB). :class:`PngRows` inflates the image data (ISO/IEC 15948, 10) and undoes
the scanline filters (9.2: None, Sub, Up, Average, Paeth) itself, keeping only the rows
asked for last: ``rows[r0:r1]`` is an ``(r1 - r0, W, C)`` uint8 array as
:func:`usvplan.chart.read.decode_image` would give (RGB order), ``rows[::k, ::k]`` a
sample. Rows are read in order; asking for rows before those kept starts again at the
top. Only 8-bit grey, RGB and RGBA without interlacing or a transparency chunk are read
this way (:func:`open_rows`); other PNGs decode whole.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numba import njit
from numpy.typing import NDArray

from usvplan.errors import InputFileError

_CHANNELS = {0: 1, 2: 3, 6: 4}  # colour type: grey, RGB, RGBA
_INFLATE_BYTES = 1 << 22


@njit(cache=True, nogil=True)
def _unfilter(raw: NDArray[np.uint8], prev: NDArray[np.uint8], out: NDArray[np.uint8],
              bpp: int) -> int:  # pragma: no cover - compiled
    """Undo the filters of ``raw`` scanlines (filter byte first) into ``out``; -1 if bad."""
    rows, length = raw.shape
    stride = length - 1
    for r in range(rows):
        kind = raw[r, 0]
        up = prev if r == 0 else out[r - 1]
        line = out[r]
        for i in range(stride):
            x = np.int32(raw[r, i + 1])
            a = np.int32(line[i - bpp]) if i >= bpp else np.int32(0)
            b = np.int32(up[i])
            if kind == 0:
                v = x
            elif kind == 1:
                v = x + a
            elif kind == 2:
                v = x + b
            elif kind == 3:
                v = x + ((a + b) >> 1)
            elif kind == 4:
                c = np.int32(up[i - bpp]) if i >= bpp else np.int32(0)
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                if pa <= pb and pa <= pc:
                    v = x + a
                elif pb <= pc:
                    v = x + b
                else:
                    v = x + c
            else:
                return -1
            line[i] = np.uint8(v & 255)
    return 0


class PngRows:
    """Rows of a non-interlaced 8-bit grey, RGB or RGBA PNG, decoded as they are asked for."""

    def __init__(self, path: Path, data: bytes, width: int, height: int, channels: int,
                 idat: list[tuple[int, int]]) -> None:
        self.path, self._data, self._idat = path, data, idat
        self.shape: tuple[int, ...] = (height, width) if channels == 1 else (
            height, width, channels)
        self.ndim = len(self.shape)
        self.dtype = np.dtype(np.uint8)
        self._channels = channels
        self._start = 0  # chart row of self._kept[0]
        self._kept: NDArray[np.uint8] = np.empty((0, width * channels), np.uint8)
        self._rows: Iterator[NDArray[np.uint8]] | None = None
        self._next = 0  # chart row the decoder gives next

    def __getitem__(self, key: Any) -> NDArray[np.uint8]:
        if isinstance(key, slice) and key.step in (None, 1):
            r0, r1, _ = key.indices(self.shape[0])
            return self._shaped(self._read(r0, max(r0, r1)))
        if isinstance(key, tuple) and len(key) == 2 and all(isinstance(k, slice) for k in key):
            return self._sample(key[0], key[1])
        raise TypeError(f"PngRows takes row slices or a strided sample, not {key!r}")

    def thumbnail(self, max_px: int) -> NDArray[np.uint8]:
        """The chart as RGB at most ``max_px`` a side, shrunk a strip at a time (INTER_AREA)."""
        height, width = self.shape[:2]
        scale = min(1.0, max_px / max(height, width))
        size = (max(1, round(width * scale)), max(1, round(height * scale)))
        step = max(64, (1 << 22) // max(1, width))
        parts = []
        for top in range(0, height, step):
            strip = self[top : top + step]
            rows = max(1, round(strip.shape[0] * scale))
            parts.append(cv2.resize(strip, (size[0], rows), interpolation=cv2.INTER_AREA))
        img: NDArray[Any] = np.concatenate(parts, axis=0)
        if img.shape[0] != size[1]:
            img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
        if img.ndim == 2:
            img = np.repeat(img[:, :, None], 3, axis=2)
        elif img.shape[2] == 4:
            img = img[:, :, :3]
        return np.ascontiguousarray(img, dtype=np.uint8)

    # --- decoding ---------------------------------------------------------------------------

    def _shaped(self, flat: NDArray[np.uint8]) -> NDArray[np.uint8]:
        return flat.reshape((flat.shape[0], *self.shape[1:]))

    def _sample(self, rows: slice, cols: slice) -> NDArray[np.uint8]:
        r0, r1, rs = rows.indices(self.shape[0])
        picked = []
        step = max(1, (1 << 22) // max(1, self.shape[1] * self._channels))
        wanted = range(r0, r1, rs)
        for top in range(0, self.shape[0], step):
            inside = [r - top for r in wanted if top <= r < top + step]
            if inside:
                picked.append(self[top : top + step][inside][:, cols])
        return np.concatenate(picked, axis=0)

    def _read(self, r0: int, r1: int) -> NDArray[np.uint8]:
        """Rows ``r0`` to ``r1`` (flat: W * channels bytes a row), keeping them for next time.

        The rows kept always run from ``self._start`` to ``self._next``, the decoder's place.
        """
        if r0 < self._start:  # rows already let go: start again at the top
            self._rows, self._next, self._start = None, 0, 0
            self._kept = self._kept[:0]
        drop = min(r0 - self._start, self._kept.shape[0])
        kept, start = self._kept[drop:], self._start + drop
        pieces = [kept]
        while self._next < r1:
            top = self._next
            block = self._decoded()
            if self._next <= r0:  # wholly before the rows wanted
                pieces, start = [kept[:0]], self._next
                continue
            if top < r0:
                block, start = block[r0 - top :], r0
            pieces.append(block)
        self._kept = np.concatenate(pieces, axis=0) if len(pieces) > 1 else pieces[0]
        self._start = start
        return self._kept[r0 - start : r1 - start]

    def _decoded(self) -> NDArray[np.uint8]:
        """The next block of unfiltered rows (advances ``self._next``)."""
        if self._rows is None:
            self._rows = self._blocks()
        try:
            block = next(self._rows)
        except StopIteration:
            raise InputFileError(self.path, "corrupt PNG: the image data ends early") from None
        self._next += block.shape[0]
        return block

    def _blocks(self) -> Iterator[NDArray[np.uint8]]:
        height = self.shape[0]
        stride = self.shape[1] * self._channels
        inflate = zlib.decompressobj()
        prev = np.zeros(stride, np.uint8)
        pending = b""
        done = 0
        for offset, length in self._idat:
            todo = self._data[offset : offset + length]
            while todo:
                try:  # at most _INFLATE_BYTES out at a time: charts compress 100-fold
                    pending += inflate.decompress(todo, _INFLATE_BYTES)
                except zlib.error as exc:
                    raise InputFileError(self.path, f"corrupt PNG image data ({exc})") from None
                todo = inflate.unconsumed_tail
                rows = min(len(pending) // (stride + 1), height - done)
                if rows == 0:
                    continue
                raw = np.frombuffer(pending, np.uint8, rows * (stride + 1)).reshape(rows, -1)
                out = np.empty((rows, stride), np.uint8)
                if _unfilter(raw, prev, out, self._channels) != 0:
                    raise InputFileError(self.path, "corrupt PNG: a scanline has no filter type")
                pending = pending[rows * (stride + 1) :]
                prev = out[-1].copy()
                done += rows
                yield out
                if done == height:
                    return


def open_rows(path: Path, data: bytes) -> PngRows | None:
    """A PNG's rows read on demand, or None when it is none this reader takes."""
    try:
        length, kind = struct.unpack(">I4s", data[8:16])
        width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data[16:29])
    except struct.error:
        return None
    if kind != b"IHDR" or depth != 8 or colour not in _CHANNELS or interlace != 0:
        return None
    idat: list[tuple[int, int]] = []
    pos = 8
    while pos + 8 <= len(data):
        size, name = struct.unpack(">I4s", data[pos : pos + 8])
        if name == b"tRNS":
            return None  # a colour key is transparency OpenCV expands; decode whole
        if name == b"IDAT":
            idat.append((pos + 8, size))
        if name == b"IEND":
            break
        pos += 12 + size
    if not idat or math.prod((width, height)) == 0:
        return None
    return PngRows(path, data, width, height, _CHANNELS[colour], idat)
