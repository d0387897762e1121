"""A small PNG writer with fixed settings: the same pixels give the same bytes for one zlib.

The overlay must not depend on Pillow's encoder (its defaults, chunks and filter choice move
between versions), so the file is written here: the signature, ``IHDR`` (8-bit RGB or RGBA,
no interlace), one ``IDAT`` compressed by :mod:`zlib` at a fixed level with every row "Sub"
filtered (PNG filter type 1; flat map colours compress well), and ``IEND``. No time, text,
gamma or colour-profile chunks: decoders show the raw sRGB values.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

__all__ = ["encode_png", "ZLIB_LEVEL"]

#: zlib compression level of every PNG anisonav writes.
ZLIB_LEVEL = 6
_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def encode_png(image) -> bytes:
    """PNG bytes of an 8-bit RGB ``(h, w, 3)`` or RGBA ``(h, w, 4)`` array.

    Examples
    --------
    >>> data = encode_png(np.zeros((2, 3, 3), dtype=np.uint8))
    >>> data[:8] == _SIGNATURE, data[12:16]
    (True, b'IHDR')
    """
    image = np.ascontiguousarray(image, dtype=np.uint8)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or 0 in image.shape[:2]:
        raise ValueError(f"an RGB or RGBA image is (h, w, 3|4) and not empty, got {image.shape}")
    height, width, channels = image.shape
    header = struct.pack(">IIBBBBB", width, height, 8, 6 if channels == 4 else 2, 0, 0, 0)
    rows = image.reshape(height, width * channels)
    filtered = np.empty((height, width * channels + 1), dtype=np.uint8)
    filtered[:, 0] = 1  # "Sub": each byte minus the same channel of the pixel to its left
    filtered[:, 1:channels + 1] = rows[:, :channels]
    filtered[:, channels + 1:] = rows[:, channels:] - rows[:, :-channels]  # uint8 wraps mod 256
    data = zlib.compress(filtered.tobytes(), ZLIB_LEVEL)
    return _SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", data) + _chunk(b"IEND", b"")
