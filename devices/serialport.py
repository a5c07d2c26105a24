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
from typing import Any, Callable

from usdretime.devices import isdv4, wacom4
from usdretime.devices.parsing import ByteParser
from usdretime.devices.samples import realtime_priority
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError

BITS_PER_BYTE = 10  # 8N1: start, 8 data, stop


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


class _Protocol:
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
    """A serial pen digitizer (ISDV4 or Wacom Protocol IV) read by a pyserial reader thread."""

    def __init__(
        self,
        port: str,
        protocol: str = "isdv4",
        baud: int | None = None,
        *,
        settle: float = 0.25,
        answer_timeout: float = 0.6,
    ) -> None:
        super().__init__(f"serial:{port}")
        if protocol not in ("isdv4", "wacom4"):
            raise DeviceError(f"unknown serial protocol {protocol!r}; known: isdv4, wacom4")
        self.port = port
        self.protocol = protocol
        self.bauds = (baud,) if baud else (isdv4.BAUD_RATES if protocol == "isdv4" else wacom4.BAUD_RATES)
        self.settle = settle  # the kernel waits 250 ms after "stop" before it queries
        self.answer_timeout = answer_timeout
        self.parser: ByteParser = isdv4.Isdv4Parser() if protocol == "isdv4" else wacom4.Wacom4Parser()
        self.packet_length = isdv4.PEN_LENGTH if protocol == "isdv4" else wacom4.PACKET_LENGTH
        self.clock = PacketClock(self.packet_length * BITS_PER_BYTE / self.bauds[0])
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
            ser.rtscts = self.protocol == "wacom4"  # Protocol IV tablets use RTS/CTS
            ser.open()
        except (serial.SerialException, ValueError, OSError) as e:
            raise DeviceError(f"{self.port}: cannot open the serial port ({_reason(e)}); is the name right?") from None
        self._serial = ser
        try:
            baud = self._handshake(ser)
        except BaseException:
            ser.close()
            raise
        self.clock = PacketClock(self.packet_length * BITS_PER_BYTE / baud)
        self._handshake_skipped = self.parser.skipped
        self.extent = self.parser.extent
        self.info = {"protocol": self.protocol, "baud": baud, "port": self.port, **self._device_info()}
        self.status = "running"
        self._thread = serial.threaded.ReaderThread(ser, lambda: _Protocol(self))
        self._thread.daemon = True
        self._thread.start()

    def stop(self) -> None:
        """Tell the device to stop, end the reader thread and close the port (samples stay drainable)."""
        self._stopping = True
        ser, thread = self._serial, self._thread
        if ser is not None and ser.is_open and self.status == "running":
            try:
                ser.write(isdv4.CMD_STOP if self.protocol == "isdv4" else wacom4.COMMAND_STOP)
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
        for baud in self.bauds:
            ser.baudrate = baud
            if self.protocol == "isdv4" and self._isdv4_query(ser):
                ser.write(isdv4.CMD_START)
                return baud
            if self.protocol == "wacom4" and self._wacom4_query(ser):
                return baud
        tried = ", ".join(str(b) for b in self.bauds)
        ask = "'*' query" if self.protocol == "isdv4" else "'~#' model query"
        raise DeviceError(
            f"{self.port}: no answer to the {self.protocol} {ask} at {tried} baud; "
            "is the digitizer on this port, powered, and speaking that protocol?"
        )

    def _quiet(self, ser: Any, stop: bytes) -> None:
        ser.write(stop)
        ser.flush()
        time.sleep(self.settle)
        ser.reset_input_buffer()

    def _isdv4_query(self, ser: Any) -> bool:
        parser = self.parser
        assert isinstance(parser, isdv4.Isdv4Parser)
        self._quiet(ser, isdv4.CMD_STOP)
        parser.query = None
        ser.write(isdv4.CMD_QUERY)
        return self._wait(ser, lambda: parser.query is not None)

    def _wacom4_query(self, ser: Any) -> bool:
        parser = self.parser
        assert isinstance(parser, wacom4.Wacom4Parser)
        self._quiet(ser, wacom4.COMMAND_STOP)
        parser.responses.clear()
        ser.write(wacom4.REQUEST_MODEL)
        if not self._wait(ser, lambda: any(r[1:2] == b"#" for r in parser.responses)):
            if parser.flush_response() is None or parser.model is None:  # a PenPartner sends no "\r"
                return False
        for request, kind in ((wacom4.REQUEST_CONFIG, b"R"), (wacom4.REQUEST_MAX, b"C")):
            ser.write(request)
            self._wait(ser, lambda: any(r[1:2] == kind for r in parser.responses))  # optional answers
        ser.write(wacom4.COMMAND_SETUP + wacom4.COMMAND_START)
        return True

    def _wait(self, ser: Any, done: Callable[[], bool]) -> bool:
        deadline = time.monotonic() + self.answer_timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            data = ser.read(ser.in_waiting or 1)
            if data:
                self.parser.feed(data)  # pen packets sent before the device stopped are dropped
        return True

    def _device_info(self) -> dict[str, Any]:
        p = self.parser
        out: dict[str, Any] = {"max_x": p.max_x, "max_y": p.max_y}
        if isinstance(p, isdv4.Isdv4Parser) and p.query is not None:
            out.update(max_pressure=p.max_pressure, firmware=p.query.version)
        if isinstance(p, wacom4.Wacom4Parser) and p.model is not None:
            out.update(model=p.model.name, rom=".".join(map(str, p.model.version)), max_pressure=p.max_pressure)
        return out


def _reason(e: BaseException) -> str:
    text = str(e)
    if "No such file" in text or "could not open port" in text and "[Errno 2]" in text:
        return "no such port"
    return text.split("\n")[0]
