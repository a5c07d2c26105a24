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
from dataclasses import dataclass, replace
from typing import Any, Callable

from usdretime.devices import isdv4, summa, wacom4
from usdretime.devices.parsing import ByteParser
from usdretime.devices.samples import realtime_priority
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError

BITS_PER_BYTE = 10  # 8N1: start, 8 data, stop


@dataclass(frozen=True, slots=True)
class Line:
    """How a protocol's device talks: speeds to try, framing, packet size, and how to ask and stop it."""

    bauds: tuple[int, ...]  # tried in this order
    packet_length: int
    bits_per_byte: int  # start + data + parity + stop bits
    parity: str  # pyserial's PARITY_NONE "N" or PARITY_ODD "O"
    rtscts: bool
    stop: bytes  # makes the device quiet
    ask: str  # the query, as the no-answer error names it
    parser: type[ByteParser]

    def packet_time(self, baud: int) -> float:
        """Seconds one packet takes on the wire at ``baud``: the fastest a device can send."""
        return self.packet_length * self.bits_per_byte / baud


LINES = {
    "isdv4": Line(isdv4.BAUD_RATES, isdv4.PEN_LENGTH, BITS_PER_BYTE, "N", False, isdv4.CMD_STOP, "'*' query",
                  isdv4.Isdv4Parser),
    "wacom4": Line(wacom4.BAUD_RATES, wacom4.PACKET_LENGTH, BITS_PER_BYTE, "N", True, wacom4.COMMAND_STOP,
                   "'~#' model query", wacom4.Wacom4Parser),
    # XON/XOFF is not turned on for summa: pyserial's xonxoff also sets IXON, and the tty would then
    # eat every coordinate byte that happens to be 0x11 or 0x13. xf86Summa's "Xoff" is IXOFF only
    # (its pre-4.0 code: c_iflag = IXOFF), the host pausing the tablet, which a prompt reader never needs.
    "summa": Line(summa.BAUD_RATES, summa.PACKET_LENGTH, summa.BITS_PER_BYTE, "O", False, summa.CMD_PROMPT_MODE,
                  "'z?' firmware ID and 'a' config queries", summa.SummaParser),
}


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
    """A serial pen digitizer (ISDV4, Wacom Protocol IV or Summagraphics MM) read by a pyserial reader thread."""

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
        if protocol not in LINES:
            raise DeviceError(f"unknown serial protocol {protocol!r}; known: {', '.join(LINES)}")
        self.port = port
        self.protocol = protocol
        self.line = LINES[protocol]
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
            ser.rtscts = self.line.rtscts  # Protocol IV tablets use RTS/CTS
            ser.parity = self.line.parity  # MM tablets: odd parity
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
        query = {"isdv4": self._isdv4_query, "wacom4": self._wacom4_query, "summa": self._summa_query}[self.protocol]
        for baud in self.bauds:
            if ser.baudrate != baud:  # not re-applied needlessly: on a Linux pty, re-applying
                ser.baudrate = baud  # odd parity (PARENB, which the pty drops) fails with EINVAL
            if query(ser):  # each query starts the device streaming when it answered
                return baud
        tried = ", ".join(str(b) for b in self.bauds)
        framing = " (8O1)" if self.line.parity == "O" else ""
        raise DeviceError(
            f"{self.port}: no answer to the {self.protocol} {self.line.ask} at {tried} baud{framing}; "
            "is the digitizer on this port, powered, and speaking that protocol?"
        )

    def _quiet(self, ser: Any, stop: bytes, settle: float | None = None) -> None:
        ser.write(stop)
        ser.flush()
        time.sleep(self.settle if settle is None else settle)
        ser.reset_input_buffer()

    def _isdv4_query(self, ser: Any) -> bool:
        parser = self.parser
        assert isinstance(parser, isdv4.Isdv4Parser)
        self._quiet(ser, isdv4.CMD_STOP)
        parser.query = None
        ser.write(isdv4.CMD_QUERY)
        if not self._wait(ser, lambda: parser.query is not None):
            return False
        ser.write(isdv4.CMD_START)
        return True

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
            self._wait(ser, lambda kind=kind: any(r[1:2] == kind for r in parser.responses))  # optional answers
        ser.write(wacom4.COMMAND_SETUP + wacom4.COMMAND_START)
        return True

    def _summa_query(self, ser: Any) -> bool:
        """xf86SumOpen's init: reset, prompt mode, firmware ID, config (max x, max y), then the stream modes.

        A tablet that does not answer "z?" (xf86Summa's "Compatible" ones) is still taken when it
        answers the config query: only that one is needed.
        """
        parser = self.parser
        assert isinstance(parser, summa.SummaParser)
        ser.write(summa.RESET)
        ser.flush()
        time.sleep(summa.RESET_WAIT)
        self._quiet(ser, summa.CMD_PROMPT_MODE, 0.02)  # a streaming tablet may finish a packet
        parser.expect_firmware_id()
        ser.write(summa.CMD_FIRMWARE_ID)
        self._wait(ser, lambda: parser.firmware is not None)  # optional answer
        parser.expect_config()
        before = (parser.skipped, parser.packets)
        ser.write(summa.config_request())
        if not self._wait(ser, lambda: parser.config is not None):
            return False
        noise = self._summa_noise(ser, before)
        if noise:
            # any 5 bytes after a header byte make a config packet, so a line of noise (another
            # device, the wrong speed) gets this far; a tablet in prompt mode answers and is quiet
            raise DeviceError(f"{self.port}: the answers to the summa queries are not a tablet's ({noise}); "
                              f"is a Summagraphics MM tablet on this port at {ser.baudrate} baud, 8O1?")
        ser.write(summa.setup_command() + summa.CMD_PROMPT)
        return True

    def _summa_noise(self, ser: Any, before: tuple[int, int]) -> str | None:
        """What shows the summa answers to be noise, or None: non-text firmware, an empty tablet, or bytes besides the config.

        ``before``: the parser's (skipped, packets) when the config was asked for.
        """
        parser = self.parser
        assert isinstance(parser, summa.SummaParser) and parser.config is not None
        if parser.firmware is not None and not (parser.firmware.isascii() and parser.firmware.isprintable()):
            return f"firmware ID {parser.firmware[:20]!a} is not text"
        if 0 in parser.config:
            return f"config says the tablet is {parser.config[0]}×{parser.config[1]}"
        time.sleep(summa.ANSWER_QUIET)
        if ser.in_waiting:
            parser.feed(ser.read(ser.in_waiting))
        extra = parser.skipped - before[0] + (parser.packets - before[1]) * summa.PACKET_LENGTH + parser.pending
        if extra:
            return f"{extra} more bytes around the config answer, in prompt mode"
        return None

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
        if isinstance(p, summa.SummaParser):
            out.update(firmware=p.firmware, resolution_lpi=summa.RESOLUTION)
        return out


def _reason(e: BaseException) -> str:
    text = str(e)
    if "No such file" in text or "could not open port" in text and "[Errno 2]" in text:
        return "no such port"
    return text.split("\n")[0]
