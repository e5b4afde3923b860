"""A large PNG's rows decoded on demand (GDAL's PNG driver), so a chart never lies whole in memory.

OpenCV decodes a PNG whole, into its own buffer and then the array it returns (6 bytes a
pixel of RGB). :class:`PngRows` reads windows of rows through rasterio instead: GDAL's PNG
driver decodes scanline by scanline with libpng, and restarts at the top when asked for a row
before the last it decoded, so every row is asked for once, in order, and the rows asked for
last are kept here to serve the overlap the next strip reaches back over. ``rows[r0:r1]`` is
an ``(r1 - r0, W, C)`` uint8 array as :func:`usvplan.chart.read.decode_image` would give (RGB
order; grey + alpha as RGBA), ``rows[::k, ::k]`` a sample. Only 8-bit grey, grey + alpha, RGB,
RGBA and palette PNGs (the colours looked up here from GDAL's colour table) without
interlacing or a transparency chunk are read this way (:func:`open_rows`); other PNGs (16 or
fewer than 8 bits, interlaced, with a tRNS chunk) decode whole through OpenCV.
"""

from __future__ import annotations

import importlib
import importlib.util
import struct
import warnings
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from usvplan.errors import InputFileError

_BANDS = {0: 1, 4: 2, 2: 3, 6: 4, 3: 1}  # colour type: grey, grey + alpha, RGB, RGBA, palette
#: Bytes of rows asked of GDAL at once, and of its block cache (one block is one row).
_READ_BYTES = 1 << 24
_CACHE_MB = 32


class PngRows:
    """Rows of a non-interlaced 8-bit grey (+ alpha), RGB(A) or palette PNG, read as asked for."""

    def __init__(self, path: Path, data: bytes, width: int, height: int, bands: int,
                 palette: bool = False) -> None:
        self.path, self._data, self._bands = path, data, bands
        channels = 4 if bands == 2 else 3 if palette else bands
        self._lut: NDArray[np.uint8] | None = None  # a palette's RGB by index, once open
        self._palette = palette
        self.shape: tuple[int, ...] = (height, width) if channels == 1 else (
            height, width, channels)
        self.ndim = len(self.shape)
        self.dtype = np.dtype(np.uint8)
        self._channels = channels
        self._start = 0  # chart row of self._kept[0]
        self._kept: NDArray[np.uint8] = np.empty((0, width * channels), np.uint8)
        self._next = 0  # the row after the last read from the file
        self._mem: Any = None  # rasterio's MemoryFile while the dataset is open
        self._src: Any = None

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

    # --- reading ----------------------------------------------------------------------------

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

        The rows kept run from ``self._start`` to ``self._next``. Rows before them are read
        again (GDAL decodes from the top); rows past them are read on from ``self._next``.
        """
        if r0 < self._start or r0 > self._next:  # not joined to the rows kept: start afresh
            self._kept, self._start, self._next = self._kept[:0], r0, r0
        kept = self._kept[r0 - self._start :]
        fresh = self._rows(self._next, r1) if r1 > self._next else None
        if fresh is not None:
            kept = np.concatenate([kept, fresh], axis=0) if kept.shape[0] else fresh
            self._next = r1
        self._kept, self._start = kept, r0
        return kept[: r1 - r0]

    def _rows(self, r0: int, r1: int) -> NDArray[np.uint8]:
        """Rows ``r0`` to ``r1`` read from the file, pixel-interleaved in RGB(A) order."""
        height, width = self.shape[:2]
        out = np.empty((r1 - r0, width, self._channels), np.uint8)
        step = max(1, _READ_BYTES // max(1, width * self._bands))
        rasterio = _rasterio()
        Window = importlib.import_module("rasterio.windows").Window  # noqa: N806
        try:
            with rasterio.Env(GDAL_CACHEMAX=_CACHE_MB, CPL_LOG="/dev/null"), \
                    warnings.catch_warnings():
                warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
                src = self._dataset()
                for top in range(r0, r1, step):
                    n = min(step, r1 - top)
                    part = out[top - r0 : top - r0 + n]
                    window = Window(0, top, width, n)
                    if self._lut is not None:  # palette: RGB, as the whole decode gives
                        part[...] = self._lut[src.read(1, window=window)]
                    elif self._bands == 2:  # grey + alpha: RGBA, as the whole decode gives
                        pair = src.read(window=window)
                        part[:, :, :3] = pair[0][:, :, None]
                        part[:, :, 3] = pair[1]
                    else:  # GDAL writes the bands straight into the interleaved rows
                        src.read(window=window, out=np.moveaxis(part, -1, 0))
        except rasterio.errors.RasterioError as exc:
            self.close()
            cause = exc.__cause__ or exc.__context__ or exc  # GDAL's own message comes first
            detail = " ".join(str(cause).split()) or "GDAL cannot decode it"
            raise InputFileError(self.path, f"corrupt PNG image data ({detail})") from None
        if r1 == height:
            self.close()
        return out.reshape(r1 - r0, -1)

    def _dataset(self) -> Any:
        """The open dataset; kept open so GDAL's decoder carries on from the last row read."""
        if self._src is None:
            self._mem = importlib.import_module("rasterio.io").MemoryFile(self._data)
            self._src = self._mem.open(driver="PNG")
            if (self._src.height, self._src.width, self._src.count) != (
                    *self.shape[:2], self._bands):
                raise InputFileError(self.path, "corrupt PNG (GDAL reads another size)")
            if self._palette:  # GDAL gives the indices and the colour table, not the colours
                self._lut = np.zeros((256, 3), np.uint8)  # indices past the table: black
                for index, rgba in self._src.colormap(1).items():
                    self._lut[index] = rgba[:3]
        return self._src

    def close(self) -> None:
        """Let the dataset go (it opens again when rows are asked for)."""
        if self._src is not None:
            self._src.close()
            self._src = None
        if self._mem is not None:
            self._mem.close()
            self._mem = None

    def __del__(self) -> None:
        self.close()


def _rasterio() -> Any:
    """rasterio, imported when first needed: only a large PNG needs GDAL (start-up stays short)."""
    return importlib.import_module("rasterio")


def open_rows(path: Path, data: bytes) -> PngRows | None:
    """A PNG's rows read on demand, or None when it is none this reader takes.

    Only the header and the chunk names are looked at here; the pixels are GDAL's to decode.
    Without rasterio installed every PNG decodes whole.
    """
    if importlib.util.find_spec("rasterio") is None:
        return None
    try:
        kind = struct.unpack(">4s", data[12:16])[0]
        width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data[16:29])
    except struct.error:
        return None
    if kind != b"IHDR" or depth != 8 or colour not in _BANDS or interlace != 0:
        return None
    if b"tRNS" in _chunk_names(data):
        return None  # a colour key is transparency OpenCV expands and GDAL does not
    if width * height == 0:
        return None
    return PngRows(path, data, width, height, _BANDS[colour], palette=colour == 3)


def _chunk_names(data: bytes) -> list[bytes]:
    """The PNG's chunk names up to the first image data (tRNS must come before it)."""
    names, pos = [], 8
    while pos + 8 <= len(data):
        size, name = struct.unpack(">I4s", data[pos : pos + 8])
        names.append(name)
        if name in (b"IDAT", b"IEND"):
            break
        pos += 12 + size
    return names
