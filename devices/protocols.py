"""The serial protocols' registry and what one protocol is: a descriptor each protocol's module fills in.

A protocol's module (``isdv4``, ``wacom4``, ``summa``) holds everything about it: its line (speeds,
framing, packet size), its pure parser, its handshake, its simulated device, and ``PROTOCOL``, the
``SerialProtocol`` that names them. ``REGISTRY`` maps each name to that module; the source factory
(``source.parse_spec``, ``serialport.SerialSource``), the CLI (``--device`` help, ``--protocol`` choices)
and the simulator read it and nothing else, so a new protocol is one module and one line here.

The registry is names only: this module imports nothing of the protocols (their parsers load numpy
through the sketch module), so ``usdretime --help`` lists the protocols without loading them.

Handshakes are sans-IO, as the parsers are: a handshake is a generator that yields *steps*
(``Send``, ``Pause``, ``Discard``, ``Receive``, ``ReadWaiting``) for the serial reader to carry out, is
sent the bytes the device answered, and returns its decision as a value: ``True`` (the device answered
and now streams), ``False`` (no answer at this speed: try the next) or ``Refused`` (something answered,
but not a tablet). The simulated device is sans-IO the other way round: ``receive(commands)`` returns
the bytes to answer with and ``PLAY`` / ``QUIET`` where the stroke starts or stops.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any, Callable, Generator, Protocol, Union

from usdretime.frozen import frozen_dataclass

if TYPE_CHECKING:
    from usdretime.devices.parsing import ByteParser

REGISTRY = {
    "isdv4": "usdretime.devices.isdv4",
    "wacom4": "usdretime.devices.wacom4",
    "summa": "usdretime.devices.summa",
}
"""Every serial protocol by name, and the module whose ``PROTOCOL`` describes it; the first is the default."""
DEFAULT = next(iter(REGISTRY))


def names() -> tuple[str, ...]:
    """The registered protocols' names, the default first."""
    return tuple(REGISTRY)


def get(name: str) -> SerialProtocol:
    """The descriptor of the protocol ``name`` (its module is imported now); ``KeyError`` when none is registered."""
    protocol: SerialProtocol = importlib.import_module(REGISTRY[name]).PROTOCOL
    return protocol


# -- the handshake's steps: what the reader does for it --------------------------------------------------
@frozen_dataclass
class Send:
    """Write ``data`` to the device; ``flush``: wait until it has left (before a pause that needs it gone)."""

    data: bytes
    flush: bool = False


@frozen_dataclass
class Pause:
    """Let ``seconds`` pass (a device that was told to stop finishes its packet; a reset takes effect)."""

    seconds: float


@frozen_dataclass
class Discard:
    """Throw away whatever the device sent so far (the host's input buffer)."""


@frozen_dataclass
class Receive:
    """Wait for the device's next bytes and send them in; ``None`` is sent when the answer's time is out.

    ``new``: this is the first wait for an answer, whose time (the reader's ``answer_timeout``) starts
    now; a ``Receive`` with ``new=False`` goes on waiting for the same answer until that time.
    """

    new: bool = True


@frozen_dataclass
class ReadWaiting:
    """Send in what the device has sent and the host not read yet (``b""`` when nothing), without waiting."""


@frozen_dataclass
class Refused:
    """The handshake's decision that what answered is not the protocol's device: ``reason`` says why (one line)."""

    reason: str


Step = Union[Send, Pause, Discard, Receive, ReadWaiting]
Outcome = Union[bool, Refused]
Handshake = Generator[Step, "bytes | None", Outcome]


def quiet(stop: bytes, settle: float) -> Generator[Step, "bytes | None", None]:
    """Stop a device that may be streaming: send ``stop``, wait ``settle`` for its last packet, drop what came."""
    yield Send(stop, flush=True)
    yield Pause(settle)
    yield Discard()


def answer(parser: ByteParser, done: Callable[[], bool]) -> Generator[Step, "bytes | None", bool]:
    """Feed the device's bytes to ``parser`` until ``done()``; False when the answer's time ran out first."""
    new = True
    while not done():
        data = yield Receive(new)
        if data is None:
            return False
        parser.feed(data)  # pen packets sent before the device stopped are dropped
        new = False
    return True


# -- the simulated device's side ---------------------------------------------------------------------------
PLAY = "play"
"""In a simulated device's reply: start sending the stroke."""
QUIET = "quiet"
"""In a simulated device's reply: stop sending (drop the packets not yet sent)."""


class SimulatedDevice(Protocol):
    """One simulated digitizer's command side: commands in, answers (and PLAY / QUIET) out, no IO."""

    area: tuple[int, int, int]  # max x, max y, max pressure (1: the tip is down or not)

    def receive(self, data: bytes) -> list[bytes | str]: ...


class BufferedDevice:
    """A simulated device whose commands may arrive cut anywhere: what is not yet a whole command is kept.

    Subclasses implement ``_commands(buf, out)``: take the whole commands off the front of ``buf`` and
    append their answers to ``out`` (as ``ByteParser._scan`` does for packets).
    """

    def __init__(self) -> None:
        self._buf = bytearray()

    def receive(self, data: bytes) -> list[bytes | str]:
        self._buf += data
        out: list[bytes | str] = []
        self._commands(self._buf, out)
        return out

    def _commands(self, buf: bytearray, out: list[bytes | str]) -> None:
        raise NotImplementedError


@frozen_dataclass
class SerialProtocol:
    """Everything the reader, the CLI and the simulator know about one serial protocol."""

    name: str
    bauds: tuple[int, ...]  # tried in this order
    packet_length: int
    bits_per_byte: int  # start + data + parity + stop bits
    parity: str  # pyserial's PARITY_NONE "N" or PARITY_ODD "O"
    rtscts: bool
    stop: bytes  # makes the device quiet
    ask: str  # the query, as the no-answer error names it
    parser: Callable[[], ByteParser]
    handshake: Callable[..., Handshake]  # (parser, *, baud, settle): see the module's docstring
    info: Callable[[Any], dict[str, Any]]  # what the device said about itself, from its parser after the handshake
    device: type[SimulatedDevice]  # makes a fresh simulated device (one per connection); its ``area`` is the class's
    encode: Callable[[int, int, int, bool, bool], bytes]  # (x, y, pressure, tip, proximity), y down -> one packet

    def packet_time(self, baud: int) -> float:
        """Seconds one packet takes on the wire at ``baud``: the fastest a device can send."""
        return self.packet_length * self.bits_per_byte / baud

    @property
    def framing(self) -> str:
        """The line's framing as people write it (8N1, 8O1)."""
        return f"8{self.parity}1"
