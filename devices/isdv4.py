"""Wacom ISDV4 ("W8001" Tablet PC digitizers): a pure byte parser, and the encoder the simulator uses.

No IO here (h11's way): ``Isdv4Parser.feed(bytes)`` returns the pen samples the bytes completed,
``handshake`` yields the steps of the init for the serial reader to carry out, and ``SimulatedIsdv4``
answers commands with bytes; ``PROTOCOL`` (read through ``protocols.REGISTRY``) names them all.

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
import struct

from usdretime.frozen import frozen_dataclass
from usdretime.devices import protocols
from usdretime.devices.parsing import ByteParser
from usdretime.devices.protocols import PLAY, QUIET, Handshake, Send, SerialProtocol
from usdretime.devices.samples import BUTTON_ERASER, BUTTON_SIDE, PenSample, new_sample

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
# Python loop over bytes (the benchmark holds this to 1000x the line rate), and a run of
# back-to-back pen packets (the steady stream while the pen is in range) is matched at once.
_CONTROL = re.compile(rb"[\xc0-\xff][\x00-\x7f]{10}", re.DOTALL)
_HEADER = re.compile(rb"[\x80-\xff]")
_PEN_RUN = re.compile(rb"(?:[\x80-\x8f\xa0-\xaf][\x00-\x7f]{8})+", re.DOTALL)
_PEN_BYTES = struct.Struct("9B")
# data[0] & 0x06 -> buttons: side switch (f1) 0x02, eraser (f2) 0x04
_TIP = tuple(bool(b & 0x01) for b in range(256))  # data[0] -> tip down
_PROXIMITY = tuple(bool(b & 0x20) for b in range(256))  # data[0] -> pen in range
_BUTTONS = tuple((BUTTON_SIDE if b & 0x02 else 0) | (BUTTON_ERASER if b & 0x04 else 0) for b in range(8))


@frozen_dataclass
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
        self._tilt_key: tuple[int, int] | None = None  # the tilt maxima _tilts was built for
        self._tilts: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())

    def _scan(self, buf: bytearray, t: float, out: list[PenSample]) -> int:
        i, n = 0, len(buf)
        pens, control = _PEN_RUN.match, _CONTROL.match
        while i < n:
            r = pens(buf, i)
            if r is not None:
                i = self._pens(buf, i, r.end(), t, out)
                continue
            m = control(buf, i)
            if m is not None:
                self._control(m.group())
                i += CONTROL_LENGTH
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

    def _pens(self, buf: bytearray, start: int, end: int, t: float, out: list[PenSample]) -> int:
        """Decode the back-to-back pen packets in ``buf[start:end]``; stop at one out of range (garbage)."""
        mx, my, mp = self.max_x, self.max_y, self.max_pressure
        if self._tilt_key != (self.tilt_x_max, self.tilt_y_max):
            self._tilt_key = (self.tilt_x_max, self.tilt_y_max)
            self._tilts = _tilt_table(self.tilt_x_max), _tilt_table(self.tilt_y_max)
        tx, ty = self._tilts
        append, buttons, tip, near = out.append, _BUTTONS, _TIP, _PROXIMITY
        o = start
        for b0, b1, b2, b3, b4, b5, b6, b7, b8 in _PEN_BYTES.iter_unpack(buf[start:end]):
            x = b1 << 9 | b2 << 2 | (b6 & 0x60) >> 5
            y = b3 << 9 | b4 << 2 | (b6 & 0x18) >> 3
            p = (b6 & 0x07) << 7 | b5
            if x > mx or y > my or p > mp:  # garbage that happened to look like a packet: skip its header byte
                self.skipped += 1
                self.packets += (o - start) // PEN_LENGTH
                return o + 1
            append(new_sample(t, x + 0.0, my - y + 0.0, p / mp if mp else 0.0, tip[b0], near[b0], buttons[b0 & 0x06],
                              tx[b7], ty[b8], "isdv4"))  # x + 0.0 is float(x), exactly, without a call
            o += PEN_LENGTH
        self.packets += (end - start) // PEN_LENGTH
        return end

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


def _tilt_table(tilt_max: int) -> tuple[float, ...]:
    """``_tilt(raw, tilt_max)`` for every 7-bit raw value."""
    return tuple(_tilt(raw, tilt_max) for raw in range(128))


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


def handshake(parser: Isdv4Parser, *, baud: int, settle: float) -> Handshake:
    """isdv4.c's init at one speed: stop, ask '*', and on an answer (which sets the parser's ranges) start."""
    yield from protocols.quiet(CMD_STOP, settle)
    parser.query = None
    yield Send(CMD_QUERY)
    if not (yield from protocols.answer(parser, lambda: parser.query is not None)):
        return False
    yield Send(CMD_START)
    return True


def info(parser: Isdv4Parser) -> dict[str, object]:
    """What the digitizer's query reply said: its pressure range and firmware version."""
    if parser.query is None:
        return {}
    return {"max_pressure": parser.max_pressure, "firmware": parser.query.version}


# the simulated device: an ISDV4 Tablet PC digitizer without tilt
SIMULATED_QUERY = Isdv4Query(max_x=26312, max_y=16520, max_pressure=1023, tilt_x_max=0, tilt_y_max=0, version=0x20C)


class SimulatedIsdv4:
    """The digitizer's command side: '0' stop, '*' the query reply, '1' start; every command is one byte."""

    area = (SIMULATED_QUERY.max_x, SIMULATED_QUERY.max_y, SIMULATED_QUERY.max_pressure)

    def receive(self, data: bytes) -> list[bytes | str]:
        out: list[bytes | str] = []
        for c in data:
            if c == CMD_STOP[0]:
                out.append(QUIET)
            elif c == CMD_QUERY[0]:
                out.append(encode_query(SIMULATED_QUERY))
            elif c == CMD_START[0]:
                out.append(PLAY)
        return out


def _encode(x: int, y: int, pressure: int, tip: bool, proximity: bool) -> bytes:
    return encode_pen(x, y, pressure, tip=tip, proximity=proximity)


PROTOCOL = SerialProtocol(
    name="isdv4",
    bauds=BAUD_RATES,
    packet_length=PEN_LENGTH,
    bits_per_byte=10,  # 8N1: start, 8 data, stop
    parity="N",
    rtscts=False,
    stop=CMD_STOP,
    ask="'*' query",
    parser=Isdv4Parser,
    handshake=handshake,
    info=info,
    device=SimulatedIsdv4,
    encode=_encode,
)
