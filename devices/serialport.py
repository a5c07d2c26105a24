"""Serial digitizers through pyserial: open by URL, handshake with baud fallback, a reader thread that only queues.

Ports are opened with ``serial.serial_for_url``, so a device path, ``loop://``, ``socket://host:port``
and ``spy://`` all work. The reader is pyserial's own ``serial.threaded.ReaderThread``: its loop
keeps our protocol code in a separate ``try`` and ends with ``connection_lost(error)`` instead of a
silent death; our ``data_received`` only parses, stamps and puts samples on the source's queue.
"""

from __future__ import annotations

import collections
import statistics
import time
from dataclasses import replace
from typing import Any

from usdretime.devices import protocols
from usdretime.devices.parsing import ByteParser
from usdretime.devices.protocols import Discard, Handshake, Pause, ReadWaiting, Receive, Refused, Send, SerialProtocol
from usdretime.devices.samples import realtime_priority
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError


class PacketClock:
    """Times for the packets of each read, at the device's measured packet rate: none shared, no drift.

    A digitizer samples at a fixed rate, and a read returns late (scheduler, the tty's flip-buffer
    worker) far more often than early. So each packet gets ``min(read time, previous time + period)``:
    the read time when the read was prompt, else one period after the packet before, but never more
    than half a period before the read; packets that share a read are spread one period apart. The period is the median of recent read gaps per
    packet, taken 1% long so an estimate never runs ahead of the device (the error of a late read is
    then bounded by the previous packet's plus 1% of a period), and never below the line's limit.
    Until eight gaps are measured, and after a pause (three periods), packets are spread back from the
    read's time at the period: nothing to predict from.
    """

    def __init__(self, min_period: float) -> None:
        self.min_period = min_period
        self.period = min_period
        self._last_read: float | None = None
        self._last_t = float("-inf")
        self._gaps: collections.deque[float] = collections.deque(maxlen=31)

    def stamp(self, t_read: float, n: int) -> list[float]:
        """``n`` strictly increasing times, none after ``t_read``, for the packets of one read."""
        if n == 0:
            return []
        if self._last_read is not None and 0 < t_read - self._last_read < 0.05:
            self._gaps.append((t_read - self._last_read) / n)
            self.period = max(self.min_period, statistics.median(self._gaps))
        self._last_read = t_read
        step = self.period * 1.01
        reliable = len(self._gaps) >= 8
        times = []
        last = self._last_t
        for i in range(n):
            t = t_read - (n - 1 - i) * self.period  # spread back at the period from the read
            if reliable and t_read - last < (n + 3) * self.period:  # streaming: predict from the last
                t = max(min(t_read - (n - 1 - i) * self.min_period, last + step), t - 0.5 * self.period)
            if t <= last:
                t = last + (t_read - last) / (n - i + 1)
            times.append(t)
            last = t
        self._last_t = last
        return times


class _Reader:
    """The ``serial.threaded.Protocol`` the reader thread calls: parse, stamp, queue; nothing else."""

    def __init__(self, source: "SerialSource") -> None:
        self.source = source

    def connection_made(self, transport: Any) -> None:
        self.source.info["realtime"] = realtime_priority()  # runs in the reader thread itself

    def data_received(self, data: bytes) -> None:
        t = time.monotonic()
        src = self.source
        samples = src.parser.feed(data)
        put = src._queue.put
        for s, ti in zip(samples, src.clock.stamp(t, len(samples))):
            put(replace(s, t=ti))
        src.received += len(samples)
        src.skipped = src.parser.skipped - src._handshake_skipped

    def connection_lost(self, exc: BaseException | None) -> None:
        src = self.source
        if exc is None or src._stopping:
            src.status = "stopped"
            return
        src._lost(
            f"{src.port}: connection lost ({exc}); the {src.received} samples received before it are kept"
        )


class SerialSource(QueueSource):
    """A serial pen digitizer (any protocol in ``protocols.REGISTRY``) read by a pyserial reader thread.

    The protocol's descriptor gives the line, the parser and the handshake; this class only carries out
    the handshake's steps on the port, at each of the protocol's speeds in turn, and then reads.
    """

    def __init__(
        self,
        port: str,
        protocol: str = protocols.DEFAULT,
        baud: int | None = None,
        *,
        settle: float = 0.25,
        answer_timeout: float = 0.6,
    ) -> None:
        super().__init__(f"serial:{port}")
        if protocol not in protocols.REGISTRY:
            raise DeviceError(f"unknown serial protocol {protocol!r}; known: {', '.join(protocols.names())}")
        self.port = port
        self.protocol = protocol
        self.line: SerialProtocol = protocols.get(protocol)
        self.bauds = (baud,) if baud else self.line.bauds
        self.settle = settle  # the kernel waits 250 ms after "stop" before it queries
        self.answer_timeout = answer_timeout
        self.parser: ByteParser = self.line.parser()
        self.clock = PacketClock(self.line.packet_time(self.bauds[0]))
        self.received = 0
        self._handshake_skipped = 0
        self._stopping = False
        self._serial: Any = None
        self._thread: Any = None

    def start(self) -> None:
        """Open the port, find the speed the device answers at, start it streaming, start the reader."""
        import serial
        import serial.threaded

        try:
            ser = serial.serial_for_url(self.port, do_not_open=True)
            ser.baudrate = self.bauds[0]
            ser.timeout = 0.05
            ser.rtscts = self.line.rtscts
            ser.parity = self.line.parity
            ser.open()
        except (serial.SerialException, ValueError, OSError) as e:
            raise DeviceError(f"{self.port}: cannot open the serial port ({_reason(e)}); is the name right?") from None
        self._serial = ser
        try:
            baud = self._handshake(ser)
        except BaseException:
            ser.close()
            raise
        self.clock = PacketClock(self.line.packet_time(baud))
        self._handshake_skipped = self.parser.skipped
        self.extent = self.parser.extent
        self.info = {"protocol": self.protocol, "baud": baud, "port": self.port, "max_x": self.parser.max_x,
                     "max_y": self.parser.max_y, **self.line.info(self.parser)}
        self.status = "running"
        self._thread = serial.threaded.ReaderThread(ser, lambda: _Reader(self))
        self._thread.daemon = True
        self._thread.start()

    def stop(self) -> None:
        """Tell the device to stop, end the reader thread and close the port (samples stay drainable)."""
        self._stopping = True
        ser, thread = self._serial, self._thread
        if ser is not None and ser.is_open and self.status == "running":
            try:
                ser.write(self.line.stop)
            except Exception:  # the device may be gone already; stopping must still succeed
                pass
        if thread is not None:
            thread.stop()
        if ser is not None:
            ser.close()
        if self.status != "lost":
            self.status = "stopped"

    # -- the init handshake -------------------------------------------------------------------
    def _handshake(self, ser: Any) -> int:
        """The speed the device answered the protocol's handshake at; it streams from then on."""
        for baud in self.bauds:
            if ser.baudrate != baud:  # not re-applied needlessly: on a Linux pty, re-applying
                ser.baudrate = baud  # odd parity (PARENB, which the pty drops) fails with EINVAL
            outcome = self._carry_out(ser, self.line.handshake(self.parser, baud=baud, settle=self.settle))
            if isinstance(outcome, Refused):
                raise DeviceError(f"{self.port}: {outcome.reason}")
            if outcome:
                return baud
        tried = ", ".join(str(b) for b in self.bauds)
        framing = f" ({self.line.framing})" if self.line.parity != "N" else ""
        raise DeviceError(
            f"{self.port}: no answer to the {self.protocol} {self.line.ask} at {tried} baud{framing}; "
            "is the digitizer on this port, powered, and speaking that protocol?"
        )

    def _carry_out(self, ser: Any, steps: Handshake) -> bool | Refused:
        """Do each step the handshake yields on the port and send it what the device answered; its decision."""
        reply: bytes | None = None
        deadline = 0.0
        try:
            while True:
                step = steps.send(reply)
                reply = None
                if isinstance(step, Send):
                    ser.write(step.data)
                    if step.flush:
                        ser.flush()
                elif isinstance(step, Receive):
                    if step.new:
                        deadline = time.monotonic() + self.answer_timeout
                    while time.monotonic() <= deadline:
                        data = ser.read(ser.in_waiting or 1)
                        if data:
                            reply = data
                            break
                elif isinstance(step, Pause):
                    time.sleep(step.seconds)
                elif isinstance(step, Discard):
                    ser.reset_input_buffer()
                elif isinstance(step, ReadWaiting):
                    reply = ser.read(ser.in_waiting) if ser.in_waiting else b""
        except StopIteration as done:
            return done.value  # type: ignore[no-any-return]


def _reason(e: BaseException) -> str:
    text = str(e)
    if "No such file" in text or "could not open port" in text and "[Errno 2]" in text:
        return "no such port"
    return text.split("\n")[0]
