"""What every serial parser shares: the byte buffer kept across ``feed`` calls, ranges, and counters.

Each protocol implements ``_scan(buf, t, out) -> consumed``; ``feed`` keeps what is not yet a whole
packet for the next call, so the samples never depend on how the bytes were chunked.
"""

from __future__ import annotations

from usdretime.devices.samples import PenSample


class ByteParser:
    """Base of the pure serial parsers: ``feed(bytes) -> list[PenSample]``, no IO."""

    source = ""

    def __init__(self, max_x: int = 0xFFFF, max_y: int = 0xFFFF) -> None:
        self.max_x = max_x
        self.max_y = max_y
        self.skipped = 0  # bytes thrown away while resynchronizing (garbage, out-of-range packets)
        self.packets = 0  # pen packets decoded
        self._buf = bytearray()

    @property
    def extent(self) -> tuple[float, float]:
        """The digitizer's area in its own units (max x, max y)."""
        return (float(self.max_x), float(self.max_y))

    def feed(self, data: bytes, t: float = 0.0) -> list[PenSample]:
        """Parse ``data`` (any chunking); every sample gets time ``t`` (the reader spreads them)."""
        buf = self._buf
        buf += data
        out: list[PenSample] = []
        del buf[: self._scan(buf, t, out)]
        return out

    @property
    def pending(self) -> int:
        """Bytes kept for the next ``feed`` (the start of a packet still arriving)."""
        return len(self._buf)

    def _scan(self, buf: bytearray, t: float, out: list[PenSample]) -> int:
        raise NotImplementedError
