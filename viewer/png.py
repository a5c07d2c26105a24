"""PNG files from (height, width, 3|4) uint8 arrays, with the standard library only.

Hand-written (zlib + struct, ~30 lines) because the project has no imaging dependency and adding
Pillow for one file format is not worth it; ``read_png`` exists for the tests and reads only what
``write_png`` writes (8-bit RGB/RGBA, non-interlaced).
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def write_png(path: str | Path, img: np.ndarray, *, force: bool = True, protected: tuple[Path, ...] = ()) -> Path:
    """Write ``img`` (rows top to bottom) as an 8-bit RGB or RGBA PNG, atomically and under the one
    output rule (usdretime.io.atomic.check_output: a ``.png`` name, no link out of the folder, none of
    ``protected``); an existing file is replaced only with ``force`` (a screenshot replaces its own)."""
    from usdretime.io.atomic import write_bytes

    a = np.ascontiguousarray(img, dtype=np.uint8)
    h, w, c = a.shape
    color_type = {3: 2, 4: 6}[c]
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), a.reshape(h, w * c)], axis=1).tobytes()  # filter 0 per row
    data = _SIGNATURE + _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0))
    data += _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b"")
    return write_bytes(Path(path), data, "image", force=force, protected=protected)


def read_png(path: str | Path) -> np.ndarray:
    """Read a PNG written by ``write_png`` back into (height, width, channels) uint8."""
    data = Path(path).read_bytes()
    if data[:8] != _SIGNATURE:
        raise ValueError(f"{path}: not a PNG file")
    pos, idat = 8, b""
    w = h = c = 0
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or interlace or ctype not in (2, 6):
                raise ValueError(f"{path}: only 8-bit RGB/RGBA non-interlaced PNGs are read here")
            c = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
    rows = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * c)
    if np.any(rows[:, 0] != 0):
        raise ValueError(f"{path}: filtered rows are not supported by this reader")
    return rows[:, 1:].reshape(h, w, c).copy()
