"""Summagraphics MM-series serial tablets (SummaSketch, and Genius/AceCad tablets in MM mode): pure parser and encoder.

No IO here: ``SummaParser.feed(bytes)`` returns the pen samples the bytes completed, ``handshake``
yields xf86SumOpen's steps for the serial reader, ``SimulatedSumma`` answers commands with bytes;
``PROTOCOL`` names them all.

Layout and init, from XFree86's ``xf86Summa.c`` (jonathangray/openbsd-XF4,
xc/programs/Xserver/hw/xfree86/input/summa/xf86Summa.c: the packet comment in ``xf86SumReadInput``,
``xf86SumOpen``, ``default_options``), checked against gpm's summa driver (telmich/gpm:
src/drivers/summa/m.c ``M_summa``, r.c ``R_summa``, i.c ``I_summa``):

    line       9600 baud, 8 data bits, ODD parity, 1 stop bit, "FlowControl Xoff" (both drivers
               name 9600 only, so there is no speed fallback)
    init       10 spaces + NUL (auto-baud, reset), wait 400 ms, "B" prompt mode (quiet), flush,
               "z?" firmware ID (answered by a string ended by CR), resolution letter + "a" config
               (answered by a 5-byte packet holding max x / max y), then "0" tablet id 0, "b" origin
               upper left, "zb" binary, "@" stream mode, "I" chr(32 + increment), "F" absolute
    packet, 5 bytes, absolute binary:
      Byte 1  bit7 phasing, always 1   bit6 proximity   bit5 tablet ID
              bit4 X sign, bit3 Y sign (always 1 in absolute mode)   bits2-0 button status
      Byte 2  bit7 0, X6-X0      Byte 3  bit7 0, X13-X7
      Byte 4  bit7 0, Y6-Y0      Byte 5  bit7 0, Y13-Y7
    xf86SumReadInput:
      prox = (data[0] & PROXIMITY_BIT) ? 0 : 1        (the bit SET means OUT of proximity)
      buttons = data[0] & BUTTON_BITS
      x = data[1] + (data[2] << 7);  y = data[3] + (data[4] << 7)
    xf86SumOpen, the config reply:
      sumMaxX = (buffer[1] & 0x7f) | (buffer[2] << 7);  sumMaxY = (buffer[3] & 0x7f) | (buffer[4] << 7)

Where the two drivers disagree we follow xf86Summa.c:
  - buttons: xf86Summa reads the 3 bits as one button *number* (it posts button ``delta``); gpm's
    M_summa reads them as a mask (1 left, 2 right, 4 middle) while its own R_summa writes left 1,
    middle 2, right 3. For a stylus we take value bit 0 as the tip, bit 1 as the first side switch
    and bit 2 as the second (a stylus's tip is button 1 in both drivers).
  - gpm's I_summa subtracts a 100-count border from the config's maxima; we keep the whole area.
  - gpm's R_summa header 0x98 (phasing + both sign bits, proximity bit clear = in range) agrees.
There is no pressure in the MM format: pressure is 1.0 while the tip is down, else 0 (as the mouse
source does). The AceCad Flair's 7-byte Z extension (xf86Summa's ``ZAxis`` option) is out of scope.
"b" puts the origin at the upper left, so y grows downward; samples here are y up (``max_y - y``).
"""

from __future__ import annotations

import re
import struct
from typing import Generator

from usdretime.devices import protocols
from usdretime.devices.parsing import ByteParser
from usdretime.devices.protocols import PLAY, QUIET, Handshake, Pause, ReadWaiting, Refused, Send, SerialProtocol, Step
from usdretime.devices.samples import BUTTON_SIDE, BUTTON_SIDE2, PenSample, new_sample

RESET = b" " * 10 + b"\0"  # spaces for a tablet that auto-bauds, then NUL: reset
RESET_WAIT = 0.4  # xf86Summa: "200 ms isn't enough for the Genius EasyPen"
ANSWER_QUIET = 0.05  # s a tablet in prompt mode stays silent after its config answer (~45 byte times at 9600)
CMD_PROMPT_MODE = b"B"  # report only when prompted: the tablet is quiet (our "stop")
CMD_FIRMWARE_ID = b"z?"
CMD_CONFIG = b"a"  # after a resolution letter: answer max x / max y as one packet
CMD_TABLET_ID0 = b"0"
CMD_UPPER_ORIGIN = b"b"
CMD_BINARY = b"zb"
CMD_STREAM_MODE = b"@"
CMD_INCREMENT = b"I"  # followed by chr(32 + increment); xf86Summa clamps the increment to 0..95
CMD_ABSOLUTE = b"F"
CMD_PROMPT = b"P"  # xf86Summa sends it when the device is switched on
# xf86SumSetResCode: lines per inch -> the MM resolution letter (500 lpi is its default)
RESOLUTION_CODES = {1: b"l", 2: b"n", 4: b"p", 100: b"d", 200: b"e", 254: b"f", 400: b"g", 500: b"h",
                    508: b"i", 1000: b"j", 1016: b"q", 2000: b"s", 2032: b"u", 2540: b"v"}
RESOLUTION = 500
BAUD_RATES = (9600,)
BITS_PER_BYTE = 11  # 8O1: start, 8 data, parity, stop
PACKET_LENGTH = 5
MAX_COORD = 0x3FFF  # 14 bits
ID_MAX = 255  # xf86SumWriteAndRead reads at most 255 bytes of firmware ID

PHASING_BIT = 0x80
PROXIMITY_BIT = 0x40  # set: OUT of proximity
TABID_BIT = 0x20
XSIGN_BIT = 0x10
YSIGN_BIT = 0x08
BUTTON_BITS = 0x07

_PACKET_RUN = re.compile(rb"(?:[\x80-\xff][\x00-\x7f]{4})+")
_PACKET = re.compile(rb"[\x80-\xff][\x00-\x7f]{4}")
_HEADER = re.compile(rb"[\x80-\xff]")
_BYTES = struct.Struct("5B")
_TIP = tuple(bool(b & 0x01) for b in range(256))
_NEAR = tuple(not b & PROXIMITY_BIT for b in range(256))
_PRESSURE = tuple(1.0 if b & 0x01 else 0.0 for b in range(256))
_BUTTONS = tuple((BUTTON_SIDE if b & 0x02 else 0) | (BUTTON_SIDE2 if b & 0x04 else 0) for b in range(256))


def config_request(resolution: int = RESOLUTION) -> bytes:
    """The resolution letter and "a": sets the resolution and asks for the maxima at it."""
    return RESOLUTION_CODES[resolution] + CMD_CONFIG


def setup_command(increment: int = 0) -> bytes:
    """The mode string xf86SumOpen sends after its queries: id 0, upper-left origin, binary, stream, increment, absolute.

    Increment 0 (the tablet reports without waiting for the pen to move, as xf86Summa sets for the
    Hitachi 1217D): a dwelling pen still reports, and the timing lives in the dwells.
    """
    if not 0 <= increment <= 95:
        raise ValueError(f"MM increment must be 0..95, not {increment}")
    return (CMD_TABLET_ID0 + CMD_UPPER_ORIGIN + CMD_BINARY + CMD_STREAM_MODE + CMD_INCREMENT
            + bytes([32 + increment]) + CMD_ABSOLUTE)


class SummaParser(ByteParser):
    """Bytes in, pen samples out; told by the reader which answer (firmware ID, config) comes next.

    The config answer is a 5-byte packet like any other, and the firmware ID is plain ASCII, so only
    the caller, which knows what it asked, can tell them from pen data: ``expect_firmware_id`` and
    ``expect_config`` say what the next answer is. Without an expectation, bytes outside a packet
    are garbage: skipped to the next header byte and counted.
    """

    source = "summa"

    def __init__(self, max_x: int = MAX_COORD, max_y: int = MAX_COORD) -> None:
        super().__init__(max_x, max_y)
        self.firmware: str | None = None
        self.config: tuple[int, int] | None = None
        self._expect: str | None = None

    def expect_firmware_id(self) -> None:
        """The next bytes up to a CR are the answer to "z?"."""
        self.firmware, self._expect = None, "id"

    def expect_config(self) -> None:
        """The next packet is the answer to "a" (max x, max y), not a pen report."""
        self.config, self._expect = None, "config"

    def _scan(self, buf: bytearray, t: float, out: list[PenSample]) -> int:
        i, n = 0, len(buf)
        while i < n:
            if self._expect == "id" and buf[i] & PHASING_BIT:  # a packet sent before "B" took effect
                if _PACKET.match(buf, i) is None and n - i < PACKET_LENGTH:
                    break
                step = PACKET_LENGTH if _PACKET.match(buf, i) is not None else 1
                self.skipped += step
                i += step
                continue
            if self._expect == "id":
                end = buf.find(b"\r", i, i + ID_MAX + 1)
                if end == -1 and n - i <= ID_MAX:
                    break  # still arriving
                stop = end if end != -1 else i + ID_MAX
                self.firmware = bytes(buf[i:stop]).decode("ascii", "replace").strip(" \0\n")
                self._expect = None
                i = stop + 1
                continue
            if self._expect == "config":
                m = _PACKET.match(buf, i)
                if m is not None:
                    self._config(m.group())
                    i += PACKET_LENGTH
                    continue
            else:
                r = _PACKET_RUN.match(buf, i)
                if r is not None:
                    i = self._packets(buf, i, r.end(), t, out)
                    continue
            h = _HEADER.search(buf, i + 1)
            j = h.start() if h is not None else n
            if j == n and buf[i] & PHASING_BIT and n - i < PACKET_LENGTH:
                break  # a packet still arriving
            self.skipped += j - i
            i = j
        return i

    def _packets(self, buf: bytearray, start: int, end: int, t: float, out: list[PenSample]) -> int:
        """Decode the back-to-back packets in ``buf[start:end]``; stop at one out of range (garbage)."""
        mx, my = self.max_x, self.max_y
        append, tip, near, pressure, buttons = out.append, _TIP, _NEAR, _PRESSURE, _BUTTONS
        o = start
        for b0, b1, b2, b3, b4 in _BYTES.iter_unpack(buf[start:end]):
            x = b1 | b2 << 7
            y = b3 | b4 << 7
            if x > mx or y > my:  # garbage that happened to look like a packet: skip its header byte
                self.skipped += 1
                self.packets += (o - start) // PACKET_LENGTH
                return o + 1
            append(new_sample(t, x + 0.0, my - y + 0.0, pressure[b0], tip[b0], near[b0], buttons[b0], 0.0, 0.0, "summa"))
            o += PACKET_LENGTH
        self.packets += (end - start) // PACKET_LENGTH
        return end

    def _config(self, b: bytes) -> None:
        mx, my = (b[1] & 0x7F) | b[2] << 7, (b[3] & 0x7F) | b[4] << 7
        self.config = (mx, my)
        self._expect = None
        if mx and my:
            self.max_x, self.max_y = mx, my


def encode_packet(
    x: int,
    y: int,
    *,
    tip: bool = False,
    proximity: bool = True,
    side: bool = False,
    side2: bool = False,
    tablet_id: int = 0,
) -> bytes:
    """One 5-byte absolute packet for raw coordinates (y down, as the tablet sends them in "b" mode)."""
    if not (0 <= x <= MAX_COORD and 0 <= y <= MAX_COORD):
        raise ValueError(f"Summagraphics MM packet out of range: x={x} y={y}")
    header = PHASING_BIT | (0 if proximity else PROXIMITY_BIT) | (TABID_BIT if tablet_id else 0) | XSIGN_BIT | YSIGN_BIT
    return bytes((header | tip | side << 1 | side2 << 2, x & 0x7F, x >> 7 & 0x7F, y & 0x7F, y >> 7 & 0x7F))


def encode_config(max_x: int, max_y: int) -> bytes:
    """The 5-byte packet a tablet answers "a" with (an in-range header, no buttons)."""
    return encode_packet(max_x, max_y)


def handshake(parser: SummaParser, *, baud: int, settle: float) -> Handshake:
    """xf86SumOpen's init: reset, prompt mode, firmware ID, config (max x, max y), then the stream modes.

    A tablet that does not answer "z?" (xf86Summa's "Compatible" ones) is still taken when it
    answers the config query: only that one is needed. ``settle`` is not used: the MM's own reset
    wait stands in for it.
    """
    yield Send(RESET, flush=True)
    yield Pause(RESET_WAIT)
    yield from protocols.quiet(CMD_PROMPT_MODE, 0.02)  # a streaming tablet may finish a packet
    parser.expect_firmware_id()
    yield Send(CMD_FIRMWARE_ID)
    yield from protocols.answer(parser, lambda: parser.firmware is not None)  # optional answer
    parser.expect_config()
    before = (parser.skipped, parser.packets)
    yield Send(config_request())
    if not (yield from protocols.answer(parser, lambda: parser.config is not None)):
        return False
    noise = yield from _noise(parser, before)
    if noise:
        # any 5 bytes after a header byte make a config packet, so a line of noise (another
        # device, the wrong speed) gets this far; a tablet in prompt mode answers and is quiet
        return Refused(f"the answers to the summa queries are not a tablet's ({noise}); "
                       f"is a Summagraphics MM tablet on this port at {baud} baud, 8O1?")
    yield Send(setup_command() + CMD_PROMPT)
    return True


def _noise(parser: SummaParser, before: tuple[int, int]) -> Generator[Step, bytes | None, str | None]:
    """What shows the answers to be noise, or None: non-text firmware, an empty tablet, or bytes besides the config.

    ``before``: the parser's (skipped, packets) when the config was asked for.
    """
    assert parser.config is not None
    if parser.firmware is not None and not (parser.firmware.isascii() and parser.firmware.isprintable()):
        return f"firmware ID {parser.firmware[:20]!a} is not text"
    if 0 in parser.config:
        return f"config says the tablet is {parser.config[0]}×{parser.config[1]}"
    yield Pause(ANSWER_QUIET)
    late = yield ReadWaiting()
    if late:
        parser.feed(late)
    extra = parser.skipped - before[0] + (parser.packets - before[1]) * PACKET_LENGTH + parser.pending
    if extra:
        return f"{extra} more bytes around the config answer, in prompt mode"
    return None


def info(parser: SummaParser) -> dict[str, object]:
    """What the tablet's firmware ID said, and the resolution it was set to."""
    return {"firmware": parser.firmware, "resolution_lpi": RESOLUTION}


# the simulated device: an 18 x 12 inch MM tablet at 500 lpi (xf86Summa's default resolution). Neither
# summa driver quotes a firmware ID (both only print it), so the simulated one says what it is.
SIMULATED_FIRMWARE = b"usdretime simulated MM 1812\r"
SIMULATED_MAX = (18 * RESOLUTION, 12 * RESOLUTION)


class SimulatedSumma(protocols.BufferedDevice):
    """The tablet's command side for what xf86SumOpen sends; "z" and "I" take the next byte, the rest are one byte."""

    area = (SIMULATED_MAX[0], SIMULATED_MAX[1], 1)  # no pressure: the tip is down or not

    def _commands(self, buf: bytearray, out: list[bytes | str]) -> None:
        i = 0
        while i < len(buf):
            c = buf[i : i + 1]
            if c in (b"z", CMD_INCREMENT):
                if i + 1 == len(buf):
                    break  # its argument is still on the way
                if buf[i : i + 2] == CMD_FIRMWARE_ID:
                    out.append(SIMULATED_FIRMWARE)
                i += 2  # "zb" binary, "I" + increment: the only format and increment simulated
                continue
            if c == b"\0" or c == CMD_PROMPT_MODE:  # reset, or prompt mode: quiet
                out.append(QUIET)
            elif c == CMD_CONFIG:  # after a resolution letter; one resolution is simulated
                out.append(encode_config(*SIMULATED_MAX))
            elif c == CMD_STREAM_MODE:
                out.append(PLAY)
            i += 1  # spaces (auto-baud), "0", "b", "F", "P" and resolution letters need no answer
        del buf[:i]


def _encode(x: int, y: int, pressure: int, tip: bool, proximity: bool) -> bytes:
    return encode_packet(x, y, tip=tip, proximity=proximity)


PROTOCOL = SerialProtocol(
    name="summa",
    bauds=BAUD_RATES,
    packet_length=PACKET_LENGTH,
    bits_per_byte=BITS_PER_BYTE,
    # XON/XOFF is not turned on: pyserial's xonxoff also sets IXON, and the tty would then eat every
    # coordinate byte that happens to be 0x11 or 0x13. xf86Summa's "Xoff" is IXOFF only (its pre-4.0
    # code: c_iflag = IXOFF), the host pausing the tablet, which a prompt reader never needs.
    parity="O",
    rtscts=False,
    stop=CMD_PROMPT_MODE,
    ask="'z?' firmware ID and 'a' config queries",
    parser=SummaParser,
    handshake=handshake,
    info=info,
    device=SimulatedSumma,
    encode=_encode,
)
