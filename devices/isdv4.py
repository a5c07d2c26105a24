"""Wacom ISDV4 ("W8001" Tablet PC digitizers): a pure byte parser, and the encoder the simulator uses.

No IO here (h11's way): ``Isdv4Parser.feed(bytes)`` returns the pen samples the bytes completed.

Layout, from the Linux kernel's ``drivers/input/touchscreen/wacom_w8001.c`` (``parse_pen_data``) and
xf86-input-wacom's ``src/isdv4.h`` (``isdv4ParseCoordinateData``, ``isdv4ParseQuery``):

    commands   '0' stop, '*' query (answered by an 11-byte control packet), '1' start sampling
    speeds     38400 8N1, else 19200 (isdv4.c tries 38400 first, then falls back to 19200)
    sync       HEADER_BIT 0x80 is set in byte 0 only; CONTROL_BIT 0x40 marks a control packet;
               TOUCH_CONTROL_BIT 0x10 marks touch data (not pen; skipped here)

    pen packet, 9 bytes (ISDV4_PKGLEN_TPCPEN):
      data[0]  0x80 | proximity<<5 | eraser(f2)<<2 | side(f1)<<1 | tip
      x        = (data[1] & 0x7F) << 9 | (data[2] & 0x7F) << 2 | (data[6] & 0x60) >> 5
      y        = (data[3] & 0x7F) << 9 | (data[4] & 0x7F) << 2 | (data[6] & 0x18) >> 3
      pressure = (data[6] & 0x07) << 7 | (data[5] & 0x7F)               (10 bits)
      tilt_x   = data[7] & 0x7F,  tilt_y = data[8] & 0x7F

    query reply (control packet), 11 bytes (ISDV4_PKGLEN_TPCCTL):
      data[0]  0x80 | 0x40 | data_id (0 for the pen query)
      x_max, y_max, pressure_max packed exactly as x, y, pressure above
      data[7], data[8]  tilt maxima (isdv4.h reads data[7] as tilt_y_max and data[8] as tilt_x_max;
                        the kernel reads them through parse_pen_data as x then y; we follow isdv4.h)
      version  = data[9] << 7 | data[10]

The digitizer's origin is the top-left of the screen; samples here are y up (``max_y - y``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from usdretime.devices.parsing import ByteParser
from usdretime.devices.samples import BUTTON_ERASER, BUTTON_SIDE, PenSample

CMD_STOP = b"0"
CMD_QUERY = b"*"
CMD_START = b"1"
BAUD_RATES = (38400, 19200)  # tried in this order, like xf86-input-wacom's isdv4Query
PEN_LENGTH = 9
CONTROL_LENGTH = 11
HEADER_BIT = 0x80
CONTROL_BIT = 0x40
TOUCH_BIT = 0x10

# a pen packet: a header without CONTROL or TOUCH bit, then 8 bytes without HEADER; a control
# packet: a header with CONTROL, then 10 bytes without HEADER. re scans in C, much faster than a
# Python loop over bytes (the benchmark holds this to 1000x the line rate).
_PACKET = re.compile(rb"[\x80-\x8f\xa0-\xaf][\x00-\x7f]{8}|[\xc0-\xff][\x00-\x7f]{10}", re.DOTALL)
_HEADER = re.compile(rb"[\x80-\xff]")


@dataclass(frozen=True, slots=True)
class Isdv4Query:
    """What the digitizer said about itself in its query reply."""

    max_x: int
    max_y: int
    max_pressure: int
    tilt_x_max: int
    tilt_y_max: int
    version: int


def _length(header: int) -> int:
    if header & CONTROL_BIT:
        return CONTROL_LENGTH
    if header & TOUCH_BIT:
        return 13  # the longest touch packet (ISDV4_PKGLEN_TOUCH2FG): wait for at most that much
    return PEN_LENGTH


class Isdv4Parser(ByteParser):
    """Bytes in, pen samples out; resynchronizes on garbage and counts the bytes it skipped."""

    def __init__(self, max_x: int = 0xFFFF, max_y: int = 0xFFFF, max_pressure: int = 1023) -> None:
        super().__init__(max_x, max_y)
        self.max_pressure = max_pressure
        self.tilt_x_max = 0
        self.tilt_y_max = 0
        self.query: Isdv4Query | None = None
        self.ignored = 0  # bytes of touch packets (finger data, not the pen)

    def _scan(self, buf: bytearray, t: float, out: list[PenSample]) -> int:
        i, n = 0, len(buf)
        match = _PACKET.match
        while i < n:
            m = match(buf, i)
            if m is not None:
                b = m.group()
                if b[0] & CONTROL_BIT:
                    self._control(b)
                    i += CONTROL_LENGTH
                    continue
                s = self._pen(b, t)
                if s is None:  # out of range: garbage that happened to look like a packet
                    self.skipped += 1
                    i += 1
                    continue
                out.append(s)
                i += PEN_LENGTH
                continue
            h = _HEADER.search(buf, i + 1)
            j = h.start() if h is not None else n
            head = buf[i]
            if j == n and head & HEADER_BIT and n - i < _length(head):
                break  # a packet still arriving
            if head & HEADER_BIT and head & TOUCH_BIT and not head & CONTROL_BIT:
                self.ignored += j - i
            else:
                self.skipped += j - i
            i = j
        return i

    def _pen(self, b: bytes, t: float) -> PenSample | None:
        b0, b6 = b[0], b[6]
        x = b[1] << 9 | b[2] << 2 | (b6 & 0x60) >> 5
        y = b[3] << 9 | b[4] << 2 | (b6 & 0x18) >> 3
        p = (b6 & 0x07) << 7 | b[5]
        if x > self.max_x or y > self.max_y or p > self.max_pressure:
            return None
        self.packets += 1
        buttons = (BUTTON_SIDE if b0 & 0x02 else 0) | (BUTTON_ERASER if b0 & 0x04 else 0)
        return PenSample(
            t,
            float(x),
            float(self.max_y - y),
            p / self.max_pressure if self.max_pressure else 0.0,
            bool(b0 & 0x01),
            bool(b0 & 0x20),
            buttons,
            _tilt(b[7], self.tilt_x_max),
            _tilt(b[8], self.tilt_y_max),
            "isdv4",
        )

    def _control(self, b: bytes) -> None:
        if b[0] & 0x3F:  # a touch query reply (data_id 1): not about the pen
            self.ignored += CONTROL_LENGTH
            return
        b6 = b[6]
        q = Isdv4Query(
            max_x=b[1] << 9 | b[2] << 2 | (b6 >> 5) & 0x3,
            max_y=b[3] << 9 | b[4] << 2 | (b6 >> 3) & 0x3,
            max_pressure=(b6 & 0x7) << 7 | b[5],
            tilt_y_max=b[7],
            tilt_x_max=b[8],
            version=b[9] << 7 | b[10],
        )
        self.query = q
        if q.max_x and q.max_y:
            self.max_x, self.max_y = q.max_x, q.max_y
        if q.max_pressure:
            self.max_pressure = q.max_pressure
        self.tilt_x_max, self.tilt_y_max = q.tilt_x_max, q.tilt_y_max


def _tilt(raw: int, tilt_max: int) -> float:
    if not tilt_max:
        return 0.0
    half = tilt_max / 2.0
    return min(max((raw - half) / half, -1.0), 1.0)


def encode_pen(
    x: int,
    y: int,
    pressure: int = 0,
    *,
    tip: bool = False,
    proximity: bool = True,
    side: bool = False,
    eraser: bool = False,
    tilt_x: int = 0,
    tilt_y: int = 0,
) -> bytes:
    """One 9-byte pen packet for raw device coordinates (y down, as the digitizer sends them)."""
    if not (0 <= x <= 0xFFFF and 0 <= y <= 0xFFFF and 0 <= pressure <= 1023):
        raise ValueError(f"ISDV4 pen packet out of range: x={x} y={y} pressure={pressure}")
    return bytes(
        (
            HEADER_BIT | proximity << 5 | eraser << 2 | side << 1 | tip,
            x >> 9 & 0x7F,
            x >> 2 & 0x7F,
            y >> 9 & 0x7F,
            y >> 2 & 0x7F,
            pressure & 0x7F,
            (x & 3) << 5 | (y & 3) << 3 | pressure >> 7 & 0x7,
            tilt_x & 0x7F,
            tilt_y & 0x7F,
        )
    )


def encode_query(query: Isdv4Query) -> bytes:
    """The 11-byte control packet a digitizer answers '*' with."""
    x, y, p = query.max_x, query.max_y, query.max_pressure
    return bytes(
        (
            HEADER_BIT | CONTROL_BIT,
            x >> 9 & 0x7F,
            x >> 2 & 0x7F,
            y >> 9 & 0x7F,
            y >> 2 & 0x7F,
            p & 0x7F,
            (x & 3) << 5 | (y & 3) << 3 | p >> 7 & 0x7,
            query.tilt_y_max & 0x7F,
            query.tilt_x_max & 0x7F,
            query.version >> 7 & 0x7F,
            query.version & 0x7F,
        )
    )
