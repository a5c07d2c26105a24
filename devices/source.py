"""The one interface every input source offers the viewer and ``usdretime record``, and the ``--device`` specs.

``open_device`` (in ``factory``) picks the concrete source for a spec; it is a module of its own because
the concrete sources subclass ``QueueSource`` from here.

A source is started, drained once a frame (never blocking), and stopped. Reader threads only put
samples on a ``queue.Queue``; ``drain`` takes everything queued since the last call. A lost
connection never raises in a thread: it sets ``error`` (a ``DeviceError``) and ``status = "lost"``,
and every sample received before it is still drained.
"""

from __future__ import annotations

import queue
import time
from typing import TYPE_CHECKING, Any

from usdretime.frozen import frozen_dataclass
from usdretime.devices import protocols
from usdretime.errors import DeviceError, UsageError

if TYPE_CHECKING:  # the samples module loads numpy (through the sketch); the CLI's help reads spec_help from here
    from usdretime.devices.samples import PenSample


def spec_help() -> str:
    """The ``--device`` syntax, with every registered serial protocol."""
    return f"mouse | tablet[:/dev/input/eventN] | serial:PORT[,protocol={'|'.join(protocols.names())}][,baud=N]"


@frozen_dataclass
class DeviceSpec:
    """A parsed ``--device`` string."""

    kind: str  # "mouse", "tablet" or "serial"
    path: str | None = None  # event device or serial port / pyserial URL
    protocol: str = protocols.DEFAULT
    baud: int | None = None  # None: try the protocol's speeds in turn


def parse_spec(spec: str) -> DeviceSpec:
    """Read a device spec: ``mouse``, ``tablet[:/dev/input/eventN]``, ``serial:PORT[,protocol=P][,baud=N]``."""
    kind, _, rest = spec.strip().partition(":")
    if kind == "mouse" and not rest:
        return DeviceSpec("mouse")
    if kind == "tablet":
        return DeviceSpec("tablet", rest or None)
    if kind != "serial":
        raise UsageError(f"unknown device {spec!r}; give {spec_help()}")
    # a pyserial URL may itself hold commas? It does not (its options follow "?"), so split on them
    port, *opts = rest.split(",")
    if not port:
        raise UsageError(f"device {spec!r} names no port; give serial:/dev/ttyS0 or serial:socket://host:port")
    protocol, baud = protocols.DEFAULT, None
    for opt in opts:
        key, eq, value = opt.partition("=")
        if key == "protocol" and eq:
            if value not in protocols.REGISTRY:
                raise UsageError(f"unknown protocol {value!r} in {spec!r}; known: {', '.join(protocols.names())}")
            protocol = value
        elif key == "baud" and eq:
            if not value.isdigit() or int(value) <= 0:
                raise UsageError(f"baud must be a positive whole number, not {value!r}")
            baud = int(value)
        else:
            raise UsageError(f"unknown option {opt!r} in {spec!r}; give protocol=... or baud=...")
    return DeviceSpec("serial", port, protocol, baud)


class QueueSource:
    """Base of every source: a thread-safe queue of samples, drained without blocking, and a status."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.status = "idle"  # idle -> running -> stopped | lost
        self.error: DeviceError | None = None
        self.extent: tuple[float, float] = (1.0, 1.0)  # the source's area (width, height) in its units
        self.info: dict[str, Any] = {}  # protocol, speed, model, ranges: what the device said
        self.skipped = 0  # garbage bytes thrown away while resynchronizing
        self._queue: queue.SimpleQueue[PenSample] = queue.SimpleQueue()

    def start(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        raise NotImplementedError

    def pump(self, seconds: float) -> None:
        """Let ``seconds`` pass while the source collects (a pointer source dispatches window events here)."""
        time.sleep(seconds)

    def keep_held(self) -> None:
        """Sample a held, still pen again when its source went quiet (a pointer's: see ``PointerSource``).

        Called on the thread that dispatches the source's events, after each dispatch; sources whose
        device keeps reporting while the pen rests (serial digitizers stream) or whose reader thread
        does it (evdev) need nothing here.
        """

    def drain(self) -> list[PenSample]:
        """Every sample queued since the last call, oldest first; never blocks."""
        out = []
        get = self._queue.get_nowait
        try:
            while True:
                out.append(get())
        except queue.Empty:
            return out

    def _lost(self, message: str) -> None:
        self.error = DeviceError(message)
        self.status = "lost"

    def __enter__(self) -> "QueueSource":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
