"""Wacom Protocol IV serial tablets (ArtPad, PenPartner, Graphire, Digitizer II, early Cintiq): pure parser and encoder.

Layout, from the Linux kernel's ``drivers/input/tablet/wacom_serial4.c`` (its header comment, taken
from linuxwacom-0.9.9, and ``wacom_handle_packet``):

    9600 baud 8N1 with RTS/CTS; commands are ASCII: "~#" model and ROM version, "~R\\r" configuration
    string, "~C\\r" max coordinates; "ST\\r" start, "SP\\r" stop. Answers are "~#...", "~R...", "~C..."
    ended by "\\r" (the PenPartner sends no "\\r": the driver takes what arrived by a timeout).

    7-byte packets, sync bit 0x80 in byte 0 only:
      Byte 1  bit7 sync  bit6 proximity  bit5 stylus(1)/cursor(0)  bit3 button  bit2 P0  bits1-0 X15-X14
      Byte 2  X13-X7          Byte 3  X6-X0
      Byte 4  bits6-3 B3-B0   bit2 P1   bits1-0 Y15-Y14
      Byte 5  Y13-Y7          Byte 6  Y6-Y0
      Byte 7  bit6 sign of pressure, bits5-0 P7-P2
    wacom_handle_packet:
      x = (data[0] & 3) << 14 | data[1] << 7 | data[2]
      y = (data[3] & 3) << 14 | data[4] << 7 | data[5]
      button = (data[3] & 0x78) >> 3            tip = button & 1, side = & 2, side2 = & 4
      z = data[6] & 0x7f
      if extra_z_bits >= 1: z = z << 1 | (data[3] & 0x4) >> 2
      if extra_z_bits > 1:  z = z << 1 | (data[0] & 0x4) >> 2
      z = z ^ (0x40 << extra_z_bits)             pressure 0 .. (1 << (7 + extra_z_bits)) - 1
    extra_z_bits is 1 by default, 2 for the Graphire ("ET") and the Cintiq PL-550/710/800, 0 for the
    Digitizer II ("UD") up to ROM 1.2; the Graphire's eraser is button bit 0x08, others' 0x04.

"OC1" puts the origin at the upper left; samples here are y up (``max_y - y``).

No IO here: ``Wacom4Parser.feed(bytes)`` returns samples, ``handshake`` yields the init's steps for the
serial reader, ``SimulatedWacom4`` answers commands with bytes; ``PROTOCOL`` names them all.
"""

from __future__ import annotations

import re

from usdretime.frozen import frozen_dataclass
from usdretime.devices import protocols
from usdretime.devices.parsing import ByteParser
from usdretime.devices.protocols import PLAY, QUIET, Handshake, Send, SerialProtocol
from usdretime.devices.samples import BUTTON_ERASER, BUTTON_SIDE, BUTTON_SIDE2, PenSample, new_sample

REQUEST_MODEL = b"~#"
REQUEST_CONFIG = b"~R\r"
REQUEST_MAX = b"~C\r"
# the kernel's setup string for most models: multi mode, origin upper left, macro buttons, max
# rate, absolute, continuous, z filter, start
COMMAND_SETUP = b"MU1\rOC1\r~M0\r~M1\rIT0\rIN0\rSR\rZF1\r"
COMMAND_START = b"ST\r"
COMMAND_STOP = b"SP\r"
BAUD_RATES = (9600, 19200, 38400)
PACKET_LENGTH = 7
RESPONSE_MAX = 30  # the kernel's DATA_SIZE (32) less the terminator: longer "responses" are garbage

_PACKET = re.compile(rb"[\x80-\xff][\x00-\x7f]{6}")
_HEADER = re.compile(rb"[\x80-\xff]")
_RESYNC = re.compile(rb"[~\x80-\xff]")  # where a packet or a response can start
_VERSION = re.compile(rb"V(\d+)\.(\d+)")


@frozen_dataclass
class Wacom4Model:
    """What the tablet said to "~#": its two-letter model code, ROM version, and the pressure bits it implies."""

    code: str
    name: str
    version: tuple[int, int]
    extra_z_bits: int
    eraser_mask: int


_MODELS = {"PL": "Wacom Cintiq", "DT": "Wacom Cintiq II", "UD": "Wacom Digitizer II", "ET": "Wacom Graphire", "CT": "Wacom PenPartner"}


def model_from_response(text: bytes) -> Wacom4Model:
    """Read a "~#" answer the way ``wacom_handle_model_response`` does."""
    code = text[2:4].decode("ascii", "replace")
    v = list(_VERSION.finditer(text))
    version = (int(v[-1].group(1)), int(v[-1].group(2))) if v else (0, 0)
    extra, eraser = 1, 0x04
    if code in ("PL", "DT") and text[5:7] in (b"71", b"55", b"80"):
        extra = 2
    elif code == "ET":
        extra, eraser = 2, 0x08
    elif code == "UD" and version[0] == 1 and version[1] <= 2:
        extra = 0
    return Wacom4Model(code, _MODELS.get(code, f"unknown Wacom model {code!r}"), version, extra, eraser)


class Wacom4Parser(ByteParser):
    """Bytes in, pen samples (and "~" answers) out; resynchronizes on garbage and counts what it skipped."""

    def __init__(self, max_x: int = 0xFFFF, max_y: int = 0xFFFF, extra_z_bits: int = 1, eraser_mask: int = 0x04) -> None:
        super().__init__(max_x, max_y)
        self.extra_z_bits = extra_z_bits
        self.eraser_mask = eraser_mask
        self.model: Wacom4Model | None = None
        self.resolution: tuple[int, int] | None = None
        self.responses: list[bytes] = []  # every "~..." answer, without its "\r"
        self.skipped = 0

    @property
    def max_pressure(self) -> int:
        return (1 << (7 + self.extra_z_bits)) - 1

    def _scan(self, buf: bytearray, t: float, out: list[PenSample]) -> int:
        i, n = 0, len(buf)
        while i < n:
            m = _PACKET.match(buf, i)
            if m is not None:
                s = self._packet(m.group(), t)
                if s is None:
                    self.skipped += 1
                    i += 1
                else:
                    out.append(s)
                    i += PACKET_LENGTH
                continue
            head = buf[i]
            if head & 0x80:  # a header not followed by six data bytes ("~" may be data here)
                h = _HEADER.search(buf, i + 1)
                j = h.start() if h is not None else n
                if j == n and n - i < PACKET_LENGTH:
                    break  # still arriving
                self.skipped += j - i
                i = j
            elif head == 0x7E:  # "~": an answer, up to "\r"
                end = buf.find(b"\r", i, i + RESPONSE_MAX + 1)
                h = _HEADER.search(buf, i + 1)
                cut = h.start() if h is not None else n
                if end != -1 and end < cut:
                    self._response(bytes(buf[i:end]))
                    i = end + 1
                elif cut == n and n - i <= RESPONSE_MAX:
                    break  # still arriving (or a PenPartner's unterminated answer: see flush_response)
                else:
                    self.skipped += 1
                    i += 1
            else:
                h = _RESYNC.search(buf, i + 1)
                j = h.start() if h is not None else n
                self.skipped += j - i
                i = j
        return i

    def flush_response(self) -> bytes | None:
        """Take an answer that never got its "\\r" (PenPartner) once the caller's timeout has passed."""
        if self._buf[:1] == b"~" and b"\r" not in self._buf:
            text = bytes(self._buf)
            self._buf.clear()
            self._response(text)
            return text
        return None

    def _response(self, text: bytes) -> None:
        self.responses.append(text)
        kind = text[1:2]
        if kind == b"#":
            self.model = model_from_response(text)
            self.extra_z_bits = self.model.extra_z_bits
            self.eraser_mask = self.model.eraser_mask
        elif kind == b"C":
            nums = re.findall(rb"\d+", text[2:])
            if len(nums) >= 2 and int(nums[0]) and int(nums[1]):
                self.max_x, self.max_y = min(int(nums[0]), 0xFFFF), min(int(nums[1]), 0xFFFF)
        elif kind == b"R":
            nums = re.findall(rb"[0-9A-Fa-f]+", text[2:])
            if len(nums) >= 5:
                self.resolution = (int(nums[3]), int(nums[4]))

    def _packet(self, b: bytes, t: float) -> PenSample | None:
        b0, b3 = b[0], b[3]
        x = (b0 & 3) << 14 | b[1] << 7 | b[2]
        y = (b3 & 3) << 14 | b[4] << 7 | b[5]
        if x > self.max_x or y > self.max_y:
            return None
        self.packets += 1
        proximity = bool(b0 & 0x40)
        stylus = bool(b0 & 0x20)
        button = (b3 & 0x78) >> 3
        extra = self.extra_z_bits
        pressure = 0.0
        if proximity and stylus:
            z = b[6] & 0x7F
            if extra >= 1:
                z = z << 1 | (b3 & 0x4) >> 2
            if extra > 1:
                z = z << 1 | (b0 & 0x4) >> 2
            z ^= 0x40 << extra
            pressure = z / self.max_pressure
        buttons = (BUTTON_SIDE if button & 2 else 0) | (BUTTON_SIDE2 if button & 4 and self.eraser_mask != 4 else 0)
        if stylus and button & self.eraser_mask:
            buttons |= BUTTON_ERASER
        down = bool(button & 1)
        if not stylus:  # a cursor (puck): its first button is the "tip", it has no pressure
            pressure = 1.0 if down else 0.0
        return new_sample(t, float(x), float(self.max_y - y), pressure, down, proximity, buttons, 0.0, 0.0, "wacom4")


def encode_packet(
    x: int,
    y: int,
    pressure: int = 0,
    *,
    tip: bool = False,
    proximity: bool = True,
    side: bool = False,
    side2: bool = False,
    stylus: bool = True,
    extra_z_bits: int = 1,
) -> bytes:
    """One 7-byte packet for raw coordinates (y down) and raw pressure 0..(1 << (7 + extra_z_bits)) - 1."""
    pmax = (1 << (7 + extra_z_bits)) - 1
    if not (0 <= x <= 0xFFFF and 0 <= y <= 0xFFFF and 0 <= pressure <= pmax):
        raise ValueError(f"Wacom IV packet out of range: x={x} y={y} pressure={pressure}")
    button = tip | side << 1 | side2 << 2
    z = pressure ^ (0x40 << extra_z_bits) if proximity and stylus else 0
    p0 = p1 = 0
    if extra_z_bits > 1:
        p0, z = z & 1, z >> 1
    if extra_z_bits >= 1:
        p1, z = z & 1, z >> 1
    return bytes(
        (
            0x80 | proximity << 6 | stylus << 5 | (button != 0) << 3 | p0 << 2 | x >> 14 & 3,
            x >> 7 & 0x7F,
            x & 0x7F,
            button << 3 | p1 << 2 | y >> 14 & 3,
            y >> 7 & 0x7F,
            y & 0x7F,
            z & 0x7F,
        )
    )


def handshake(parser: Wacom4Parser, *, baud: int, settle: float) -> Handshake:
    """wacom_serial4.c's init at one speed: stop, "~#" (required), "~R" and "~C" (optional), then setup and start."""
    yield from protocols.quiet(COMMAND_STOP, settle)
    parser.responses.clear()
    yield Send(REQUEST_MODEL)
    if not (yield from protocols.answer(parser, lambda: any(r[1:2] == b"#" for r in parser.responses))):
        if parser.flush_response() is None or parser.model is None:  # a PenPartner sends no "\r"
            return False
    for request, kind in ((REQUEST_CONFIG, b"R"), (REQUEST_MAX, b"C")):
        yield Send(request)
        yield from protocols.answer(parser, lambda kind=kind: any(r[1:2] == kind for r in parser.responses))  # optional
    yield Send(COMMAND_SETUP + COMMAND_START)
    return True


def info(parser: Wacom4Parser) -> dict[str, object]:
    """What the tablet's "~#" answer said: its model, ROM version and the pressure range they imply."""
    if parser.model is None:
        return {}
    return {"model": parser.model.name, "rom": ".".join(map(str, parser.model.version)), "max_pressure": parser.max_pressure}


# the simulated device: a Wacom Digitizer II, ROM 1.4 (8-bit pressure)
SIMULATED_MODEL = b"~#UD-1212-R,V1.4\r"
SIMULATED_CONFIG = b"~RE202C900,002,02,1270,1270\r"
SIMULATED_MAX = (15240, 15240)


class SimulatedWacom4(protocols.BufferedDevice):
    """The tablet's command side: "~#" answered at once, "~R", "~C", "ST", "SP" when their "\r" comes."""

    area = (SIMULATED_MAX[0], SIMULATED_MAX[1], 255)

    def _commands(self, buf: bytearray, out: list[bytes | str]) -> None:
        while buf:
            if buf.startswith(REQUEST_MODEL):
                del buf[:2]
                out.append(SIMULATED_MODEL)
            elif b"\r" in buf:
                line = bytes(buf[: buf.index(b"\r")])
                del buf[: len(line) + 1]
                if line == REQUEST_CONFIG[:-1]:
                    out.append(SIMULATED_CONFIG)
                elif line == REQUEST_MAX[:-1]:
                    out.append(b"~C%d,%d\r" % SIMULATED_MAX)
                elif line == COMMAND_START[:-1]:
                    out.append(PLAY)
                elif line == COMMAND_STOP[:-1]:
                    out.append(QUIET)
            else:
                if len(buf) > 64:
                    buf.clear()
                break


def _encode(x: int, y: int, pressure: int, tip: bool, proximity: bool) -> bytes:
    return encode_packet(x, y, pressure if proximity else 0, tip=tip, proximity=proximity)


PROTOCOL = SerialProtocol(
    name="wacom4",
    bauds=BAUD_RATES,
    packet_length=PACKET_LENGTH,
    bits_per_byte=10,  # 8N1: start, 8 data, stop
    parity="N",
    rtscts=True,  # Protocol IV tablets use RTS/CTS
    stop=COMMAND_STOP,
    ask="'~#' model query",
    parser=Wacom4Parser,
    handshake=handshake,
    info=info,
    device=SimulatedWacom4,
    encode=_encode,
)
