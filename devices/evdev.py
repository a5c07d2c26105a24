"""Pen tablets with pressure on Linux, read straight from ``/dev/input/eventN`` (no extra dependency).

``struct input_event`` (linux/input.h) is ``struct timeval time; __u16 type; __u16 code; __s32 value``
(``llHHi`` natively: 24 bytes on 64-bit). A frame of ``EV_ABS`` / ``EV_KEY`` changes ends at
``SYN_REPORT``; after ``SYN_DROPPED`` the kernel's buffer overflowed, so everything up to the next
``SYN_REPORT`` is discarded and the state is read again with ``EVIOCGABS`` / ``EVIOCGKEY``
(Documentation/input/event-codes.rst). Time stamps are the kernel's, switched to CLOCK_MONOTONIC
with ``EVIOCSCLOCKID`` so they share the clock of every other source. python-evdev would do this
too, but it is a compiled extension for ~100 lines of ``struct`` and ``ioctl``.
"""

from __future__ import annotations

import errno
import fcntl
import glob
import os
import select
import struct
import threading
import time
from dataclasses import replace
from typing import Callable, Mapping

from usdretime.frozen import frozen_dataclass
from usdretime.devices.samples import BUTTON_ERASER, BUTTON_SIDE, BUTTON_SIDE2, HOLD_AFTER, HOLD_PERIOD, PenSample, new_sample
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError

EVENT = struct.Struct("llHHi")
EV_SYN, EV_KEY, EV_ABS = 0x00, 0x01, 0x03
SYN_REPORT, SYN_DROPPED = 0, 3
ABS_X, ABS_Y, ABS_PRESSURE, ABS_TILT_X, ABS_TILT_Y = 0x00, 0x01, 0x18, 0x1A, 0x1B
BTN_TOOL_PEN, BTN_TOOL_RUBBER, BTN_TOUCH, BTN_STYLUS, BTN_STYLUS2 = 0x140, 0x141, 0x14A, 0x14B, 0x14C
KEY_MAX = 0x2FF
CLOCK_MONOTONIC = 1


def _ioc(direction: int, nr: int, size: int) -> int:
    return direction << 30 | size << 16 | ord("E") << 8 | nr


ABSINFO = struct.Struct("6i")  # value, minimum, maximum, fuzz, flat, resolution


def EVIOCGABS(axis: int) -> int:
    return _ioc(2, 0x40 + axis, ABSINFO.size)


EVIOCSCLOCKID = _ioc(1, 0xA0, 4)
EVIOCGKEY = _ioc(2, 0x18, (KEY_MAX + 7) // 8)
EVIOCGBIT_ABS = _ioc(2, 0x20 + EV_ABS, 8)


@frozen_dataclass
class AbsInfo:
    """One absolute axis as the kernel describes it."""

    value: int
    minimum: int
    maximum: int
    resolution: int = 0


State = tuple[dict[int, int], set[int]]  # axis values, keys held


class EvdevParser:
    """``input_event`` bytes in, one pen sample per ``SYN_REPORT`` out; ``resync`` re-reads state after a drop."""

    def __init__(self, absinfo: Mapping[int, AbsInfo], resync: Callable[[], State] | None = None) -> None:
        if ABS_X not in absinfo or ABS_Y not in absinfo:
            raise DeviceError("not a tablet: the device has no ABS_X / ABS_Y axes")
        self.absinfo = dict(absinfo)
        self.resync = resync
        self.abs = {code: info.value for code, info in absinfo.items()}
        self.keys: set[int] = set()
        self.dropped = 0  # SYN_DROPPED seen
        self._pending_abs: dict[int, int] = {}
        self._pending_keys: dict[int, bool] = {}
        self._dropping = False
        self._buf = bytearray()

    @property
    def extent(self) -> tuple[float, float]:
        x, y = self.absinfo[ABS_X], self.absinfo[ABS_Y]
        return (float(x.maximum - x.minimum), float(y.maximum - y.minimum))

    def feed(self, data: bytes) -> list[PenSample]:
        """Parse whole events from ``data`` (any chunking); keep a partial event for the next call."""
        buf = self._buf
        buf += data
        whole = len(buf) - len(buf) % EVENT.size
        out: list[PenSample] = []
        for sec, usec, typ, code, value in EVENT.iter_unpack(bytes(buf[:whole])):
            if typ == EV_SYN:
                if code == SYN_DROPPED:
                    self.dropped += 1
                    self._dropping = True
                    self._pending_abs.clear()
                    self._pending_keys.clear()
                elif code == SYN_REPORT:
                    if self._dropping:
                        self._dropping = False
                        if self.resync is not None:
                            self.abs, self.keys = self.resync()
                        continue
                    self._commit()
                    out.append(self._sample(sec + usec / 1e6))
            elif self._dropping:
                continue
            elif typ == EV_ABS:
                self._pending_abs[code] = value
            elif typ == EV_KEY:
                self._pending_keys[code] = bool(value)
        del buf[:whole]
        return out

    def _commit(self) -> None:
        self.abs.update(self._pending_abs)
        for code, held in self._pending_keys.items():
            (self.keys.add if held else self.keys.discard)(code)
        self._pending_abs.clear()
        self._pending_keys.clear()

    def _norm(self, code: int) -> float:
        info = self.absinfo.get(code)
        if info is None or info.maximum <= info.minimum:
            return 0.0
        v = min(max(self.abs.get(code, info.minimum), info.minimum), info.maximum)
        return (v - info.minimum) / (info.maximum - info.minimum)

    def _sample(self, t: float) -> PenSample:
        x, y = self.absinfo[ABS_X], self.absinfo[ABS_Y]
        ax = min(max(self.abs.get(ABS_X, x.minimum), x.minimum), x.maximum)
        ay = min(max(self.abs.get(ABS_Y, y.minimum), y.minimum), y.maximum)
        keys = self.keys
        buttons = (BUTTON_SIDE if BTN_STYLUS in keys else 0) | (BUTTON_SIDE2 if BTN_STYLUS2 in keys else 0)
        if BTN_TOOL_RUBBER in keys:
            buttons |= BUTTON_ERASER
        return new_sample(
            t,
            float(ax - x.minimum),
            float(y.maximum - ay),  # tablets put the origin at the top left
            self._norm(ABS_PRESSURE) if ABS_PRESSURE in self.absinfo else (1.0 if BTN_TOUCH in keys else 0.0),
            BTN_TOUCH in keys,
            bool(keys & {BTN_TOOL_PEN, BTN_TOOL_RUBBER}),
            buttons,
            2 * self._norm(ABS_TILT_X) - 1 if ABS_TILT_X in self.absinfo else 0.0,
            2 * self._norm(ABS_TILT_Y) - 1 if ABS_TILT_Y in self.absinfo else 0.0,
            "evdev",
        )


def read_absinfo(fd: int) -> dict[int, AbsInfo]:
    """The pen axes of an event device (EVIOCGABS), skipping axes it does not have."""
    bits = int.from_bytes(fcntl.ioctl(fd, EVIOCGBIT_ABS, bytes(8)), "little")
    out = {}
    for axis in (ABS_X, ABS_Y, ABS_PRESSURE, ABS_TILT_X, ABS_TILT_Y):
        if bits >> axis & 1:
            value, lo, hi, _fuzz, _flat, res = ABSINFO.unpack(fcntl.ioctl(fd, EVIOCGABS(axis), bytes(ABSINFO.size)))
            out[axis] = AbsInfo(value, lo, hi, res)
    return out


def read_state(fd: int, axes: Mapping[int, AbsInfo]) -> State:
    """Axis values and held keys now (after SYN_DROPPED): EVIOCGABS per axis, EVIOCGKEY."""
    values = {a: ABSINFO.unpack(fcntl.ioctl(fd, EVIOCGABS(a), bytes(ABSINFO.size)))[0] for a in axes}
    keybits = int.from_bytes(fcntl.ioctl(fd, EVIOCGKEY, bytes((KEY_MAX + 7) // 8)), "little")
    keys = {k for k in (BTN_TOOL_PEN, BTN_TOOL_RUBBER, BTN_TOUCH, BTN_STYLUS, BTN_STYLUS2) if keybits >> k & 1}
    return values, keys


def find_pen_device() -> str:
    """The first ``/dev/input/event*`` with ABS_X, ABS_Y and ABS_PRESSURE: a pen tablet."""
    paths = sorted(glob.glob("/dev/input/event*"), key=lambda p: int(p.rsplit("event", 1)[1] or 0))
    for path in paths:
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        except OSError:
            continue
        try:
            axes = read_absinfo(fd)
        except OSError:
            continue
        finally:
            os.close(fd)
        if {ABS_X, ABS_Y, ABS_PRESSURE} <= axes.keys():
            return path
    where = "no /dev/input on this machine" if not os.path.isdir("/dev/input") else "none readable has ABS_PRESSURE"
    raise DeviceError(f"tablet: no pen tablet found ({where}); give tablet:/dev/input/eventN")


class EvdevSource(QueueSource):
    """A pen tablet read from an event device (or any file / pipe of ``input_event`` records)."""

    def __init__(self, path: str | None = None, *, absinfo: Mapping[int, AbsInfo] | None = None,
                 monotonic: bool | None = None) -> None:
        """``monotonic``: whether the stream's times are on ``time.monotonic``'s clock (None: whether the kernel
        took EVIOCSCLOCKID, as a device does and a recorded stream does not); only then is a resting pen sampled."""
        super().__init__(f"tablet:{path}" if path else "tablet")
        self._monotonic = monotonic
        self.path = path
        self._absinfo = absinfo
        self._fd = -1
        self._thread: threading.Thread | None = None
        self._stop_r, self._stop_w = -1, -1
        self.parser: EvdevParser | None = None
        self._live = False  # the kernel stamps on CLOCK_MONOTONIC: a still pen may be sampled on that clock

    def start(self) -> None:
        """Open the device, use the monotonic clock, read its axes, start the reader thread."""
        path = self.path or find_pen_device()
        self.path, self.name = path, f"tablet:{path}"
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        except OSError as e:
            raise DeviceError(f"{path}: cannot open the tablet ({e.strerror}); is it the right event device, and readable?") from None
        try:
            fcntl.ioctl(fd, EVIOCSCLOCKID, struct.pack("i", CLOCK_MONOTONIC))
            self._live = True
        except OSError:
            pass  # a recorded stream (pipe, file): its times are whatever was recorded
        if self._monotonic is not None:
            self._live = self._monotonic
        absinfo = self._absinfo
        if absinfo is None:
            try:
                absinfo = read_absinfo(fd)
            except OSError:
                os.close(fd)
                raise DeviceError(f"{path}: not an input event device (EVIOCGABS failed)") from None
        self._fd = fd
        self.parser = EvdevParser(absinfo, resync=lambda: self._resync(absinfo))
        self.extent = self.parser.extent
        self.info = {"path": path, "axes": {hex(k): [v.minimum, v.maximum, v.resolution] for k, v in absinfo.items()}}
        self._stop_r, self._stop_w = os.pipe()
        self.status = "running"
        self._thread = threading.Thread(target=self._run, name=f"evdev {path}", daemon=True)
        self._thread.start()

    def _resync(self, absinfo: Mapping[int, AbsInfo]) -> State:
        assert self.parser is not None
        try:
            return read_state(self._fd, absinfo)
        except OSError:  # not a device (a recorded stream): keep what we had
            return self.parser.abs, self.parser.keys

    def _run(self) -> None:
        from usdretime.devices.samples import realtime_priority

        realtime_priority()
        assert self.parser is not None
        held: PenSample | None = None  # the last sample, while its tip is down
        resting = False  # a sample of the resting pen went out since the last report
        while True:
            # the kernel drops a report that changes nothing, so a generic tablet's pen resting on it sends
            # nothing; with the tip down and no report for HOLD_AFTER it is sampled where it rests every HOLD_PERIOD
            wait = (HOLD_PERIOD if resting else HOLD_AFTER) if (self._live and held is not None) else None
            ready, _, _ = select.select([self._fd, self._stop_r], [], [], wait)
            if self._stop_r in ready:
                return
            if not ready and held is not None:
                held = replace(held, t=max(time.monotonic(), held.t))
                self._queue.put(held)
                resting = True
                continue
            try:
                data = os.read(self._fd, EVENT.size * 64)
            except BlockingIOError:
                continue
            except OSError as e:
                gone = "unplugged" if e.errno in (errno.ENODEV, errno.EIO) else e.strerror
                self._lost(f"{self.path}: the tablet went away ({gone})")
                return
            if not data:
                self._lost(f"{self.path}: end of the event stream")
                return
            for s in self.parser.feed(data):
                if held is not None and s.t < held.t:  # a report stamped just before a rest sample went out
                    s = replace(s, t=held.t)
                self._queue.put(s)
                held, resting = (s if s.down else None), False

    def stop(self) -> None:
        """End the reader thread and close the device."""
        if self._thread is not None:
            os.write(self._stop_w, b"x")
            self._thread.join(2)
            for fd in (self._stop_r, self._stop_w, self._fd):
                os.close(fd)
            self._thread = None
        if self.status != "lost":
            self.status = "stopped"
