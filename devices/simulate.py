"""A digitizer simulator: a pseudo-terminal (or TCP port) that answers the handshake and plays a stroke.

The stroke is sent as the real protocol's packets, paced at its own time stamps and never faster
than the line allows at the device's baud rate. On a pty the simulated device reads the speed the
host set (``tcgetattr`` on the master reports the slave's termios) and, like real hardware at the
wrong speed or framing, does not answer when it differs, so the host's baud fallback is exercised for real.
Each packet's send time is logged (JSON lines, monotonic clock) beside the time it was due, so tests
can check time stamps against what was really sent. A simulator that loses the CPU and falls behind
its schedule goes on (the overdue packets leave at once) and counts how far behind it fell.
"""

from __future__ import annotations

import json
import os
import select
import socket
import sys
import termios
import time
import tty
from typing import IO, Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.devices import protocols
from usdretime.devices.protocols import PLAY, QUIET
from usdretime.devices.samples import realtime_priority
from usdretime.errors import UsageError
from usdretime.sketch import Sketch


@frozen_dataclass
class DevicePoint:
    """One packet to send: raw device coordinates (y down, as the device sends them)."""

    t: float
    x: int
    y: int
    pressure: int
    down: bool
    proximity: bool = True


def device_area(protocol: str) -> tuple[int, int, int]:
    """(max x, max y, max pressure) of the simulated device (max pressure 1: the tip is down or not)."""
    return protocols.get(protocol).device.area


def synthetic_sketch_columns(rate: float = 200.0, seconds: float = 1.5) -> tuple[np.ndarray, ...]:
    """A bouncing-ball stroke in 0..1 units: x sweeps right, y bounces three times, pressure swells."""
    t = np.arange(0.0, seconds, 1.0 / rate)
    u = t / seconds
    x = 0.05 + 0.9 * u
    y = 0.05 + 0.5 * np.abs(np.sin(3 * np.pi * u)) * (1 - 0.5 * u)
    p = 0.3 + 0.6 * np.sin(np.pi * u)
    return t, x, y, p


def stroke_points(
    protocol: str, sketch: Sketch | None, *, fit: bool = False, rate: float | None = None
) -> list[DevicePoint]:
    """The stroke as device packets: sketch units are the recorded ones (0..1 of the longer side), y up.

    A digitizer samples at a fixed rate, so a sketch is resampled at ``rate`` (default: its own median
    rate, which keeps a uniformly sampled sketch's samples as they are).
    """
    if sketch is None:
        t, x, y, p = synthetic_sketch_columns(rate or 200.0)
        down = np.ones_like(t)
    else:
        rate = rate or 1.0 / float(np.median(np.diff(sketch.t)))
        t = sketch.t
        if not np.allclose(np.diff(t), 1.0 / rate, rtol=1e-6, atol=1e-9):  # uniform already: keep as is
            t = sketch.t[0] + np.arange(int(np.floor(sketch.duration * rate + 1e-6)) + 1) / rate
        x, y = np.interp(t, sketch.t, sketch.x), np.interp(t, sketch.t, sketch.y)
        p = np.interp(t, sketch.t, sketch.pressure) if sketch.pressure is not None else np.ones_like(t)
        down = np.interp(t, sketch.t, sketch.down) >= 0.5 if sketch.down is not None else np.ones_like(t)
    max_x, max_y, max_p = device_area(protocol)
    scale = float(max(max_x, max_y))
    if fit:  # the sketch's bounding box into the device area, 5% margin, shape kept
        span = max(float(np.ptp(x)), float(np.ptp(y))) or 1.0
        k = 0.9 * min(max_x, max_y) / scale / span
        x = (x - x.min()) * k + 0.05 * max_x / scale
        y = (y - y.min()) * k + 0.05 * max_y / scale
    xi = np.rint(np.asarray(x) * scale).astype(int)
    yi = np.rint(np.asarray(y) * scale).astype(int)
    if xi.min() < 0 or xi.max() > max_x or yi.min() < 0 or yi.max() > max_y:
        raise UsageError(
            f"the sketch leaves the simulated {protocol} area (0..{max_x / scale:g} x 0..{max_y / scale:g} "
            "in sketch units); pass --fit to scale it in"
        )
    pi = np.rint(np.clip(p, 0, 1) * max_p).astype(int)
    return [
        DevicePoint(float(ti), int(a), int(max_y - b), int(c), bool(d))
        for ti, a, b, c, d in zip(np.asarray(t) - t[0], xi, yi, pi, down)
    ]


def with_hover(points: Sequence[DevicePoint], n: int = 10) -> list[DevicePoint]:
    """Add hovering packets (in range, tip up) before and after the stroke, then one out of range.

    A digitizer reports at one rate while the pen is in range, so the hover is at the stroke's rate.
    """
    a, b = points[0], points[-1]
    period = (b.t - a.t) / (len(points) - 1) if len(points) > 1 else 0.005
    lead = n * period
    out = [DevicePoint(i * period, a.x, a.y, 0, False) for i in range(n)]
    out += [DevicePoint(p.t + lead, p.x, p.y, p.pressure, p.down) for p in points]
    end = out[-1].t
    out += [DevicePoint(end + (i + 1) * period, b.x, b.y, 0, False) for i in range(n)]
    out.append(DevicePoint(end + (n + 1) * period, b.x, b.y, 0, False, proximity=False))
    return out


class Simulator:
    """One simulated digitizer on one connection: answers commands, plays the stroke when started."""

    def __init__(
        self,
        protocol: str,
        points: Sequence[DevicePoint],
        *,
        baud: int | None = None,
        log: IO[str] | None = None,
        hang_after: int | None = None,
        garbage: int = 0,
        repeat: bool = False,
    ) -> None:
        self.protocol = protocol
        self.points = list(points)
        self.line = protocols.get(protocol)
        self.device = self.line.device()
        self.baud = baud or self.line.bauds[0]
        self.line_time = self.line.packet_time(self.baud)
        self.log = log
        self.hang_after = hang_after
        self.garbage = garbage
        self.repeat = repeat
        self.fd = -1
        self._slave = -1
        self._is_pty = False
        self._queue: list[tuple[float, bytes, DevicePoint | None]] = []
        self._played = False
        self._down_sent = 0
        self.behind = 0  # packets written more than 0.5 ms after they were due
        self.most_behind = 0.0  # seconds: the latest one

    # -- connections ---------------------------------------------------------------------------
    def open_pty(self) -> str:
        """Make the pseudo-terminal; return the path the host opens."""
        self.fd, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing, until the host sets its own mode
        self._is_pty = True
        return os.ttyname(self._slave)

    def open_tcp(self, port: int = 0) -> tuple[socket.socket, str]:
        """Listen on localhost; return the listening socket and the pyserial URL to open."""
        srv = socket.socket()
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(("127.0.0.1", port))
        srv.listen(1)
        return srv, f"socket://127.0.0.1:{srv.getsockname()[1]}"

    def accept(self, srv: socket.socket) -> None:
        conn, _ = srv.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._conn = conn  # keep the socket object alive: its fd is ours
        self.fd = conn.fileno()

    # -- the loop ------------------------------------------------------------------------------
    def run(self) -> int:
        """Serve until the host closes the connection; returns the number of packets sent."""
        realtime_priority()  # a device keeps its own clock: be as punctual as the OS allows
        sent = 0
        while True:
            now = time.monotonic()
            due = self._queue[0][0] if self._queue else None
            wait = 0.5 if due is None else max(0.0, due - now - 0.0004)
            ready, _, _ = select.select([self.fd], [], [], wait)
            if ready:
                try:
                    data = os.read(self.fd, 4096)
                except OSError:  # EIO: the host closed the pty
                    return sent
                if not data:
                    return sent
                if self._slave >= 0:  # the host has it open now: let its close reach us as EIO
                    os.close(self._slave)
                    self._slave = -1
                self._commands(data)
                continue
            if due is None:
                continue
            while time.monotonic() < due:  # the last 0.4 ms by spinning: select alone overshoots
                pass
            _, packet, pt = self._queue.pop(0)
            os.write(self.fd, packet)
            t_sent = time.monotonic()
            sent += 1
            if t_sent - due > 0.0005:
                self.behind += 1
                self.most_behind = max(self.most_behind, t_sent - due)
            if pt is not None:
                self._logged(t_sent, due, pt)
                if pt.down:
                    self._down_sent += 1
                    if self.hang_after is not None and self._down_sent >= self.hang_after:
                        self._queue.clear()  # the cable hangs: nothing more is sent, ever
                        self.hang_after = -1

    def _logged(self, t: float, due: float, pt: DevicePoint) -> None:
        """One JSON line per packet: when it was written (``t``) and when it was due (``due``)."""
        if self.log is not None:
            row = {"t": t, "due": due, "x": pt.x, "y": pt.y, "p": pt.pressure, "down": pt.down}
            self.log.write(json.dumps(row) + "\n")
            self.log.flush()

    def _line_ok(self) -> bool:
        """The host's speed and parity are the device's (always so over TCP, which has neither).

        Linux's pty driver forces CS8 and clears PARENB on every termios change (``pty_set_termios``),
        so PARODD is the one trace of the host's parity that survives: set for odd, cleared by
        pyserial for none (and even).
        """
        if not self._is_pty:
            return True
        attrs = termios.tcgetattr(self.fd)
        odd = bool(attrs[2] & termios.PARODD)
        return attrs[5] == getattr(termios, f"B{self.baud}", None) and odd == (self.line.parity == "O")

    def _send(self, data: bytes) -> None:
        os.write(self.fd, data)

    def _commands(self, data: bytes) -> None:
        if not self._line_ok():
            return  # at the wrong speed or parity the device sees framing errors, and answers nothing
        for answer in self.device.receive(data):
            if isinstance(answer, bytes):
                self._send(answer)
            elif answer == PLAY:
                self._play()
            elif answer == QUIET:
                self._queue.clear()

    def _play(self) -> None:
        if self._played and not self.repeat:
            return
        self._played = True
        start = time.monotonic() + 0.05
        last = start - self.line_time
        queue: list[tuple[float, bytes, DevicePoint | None]] = []
        pack = self.line.encode
        if self.garbage:  # bytes without the sync bit: never a packet, always skipped
            rng = np.random.default_rng(5)
            queue.append((start, bytes(rng.integers(0, 0x80, self.garbage).tolist()), None))
            last = start + self.garbage * self.line.bits_per_byte / self.baud
        for pt in self.points:
            due = max(start + pt.t, last + self.line_time)
            queue.append((due, pack(pt.x, pt.y, pt.pressure, pt.down, pt.proximity), pt))
            last = due
        self._queue = queue


def serve(
    protocol: str,
    points: Sequence[DevicePoint],
    *,
    tcp: int | None,
    out: IO[str],
    **kw: object,
) -> int:
    """Open the pty or TCP port, print what to open as the first line, serve one host."""
    sim = Simulator(protocol, points, **kw)  # type: ignore[arg-type]
    if tcp is None:
        path = sim.open_pty()
        print(path, file=out, flush=True)
    else:
        srv, url = sim.open_tcp(tcp)
        print(url, file=out, flush=True)
        sim.accept(srv)
        srv.close()
    sent = sim.run()
    late = f", {sim.behind} more than 0.5 ms behind schedule (at most {sim.most_behind * 1e3:.1f} ms)" if sim.behind else ""
    print(f"simulated {protocol} at {sim.baud} baud: sent {sent} packets{late}; the host closed the port", file=sys.stderr)
    return 0
