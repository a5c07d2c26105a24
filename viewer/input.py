"""Pen input for the window: the window's own pointer, or any ``usdretime.devices`` source mapped onto it.

The window owns its GLFW callbacks (imgui's backend is created with ``attach_callbacks=False``, so
nothing fights over them) and hands cursor and button events to ``WindowPointer``, which stamps
them on ``time.monotonic()`` (the devices' clock) the moment GLFW delivers them — during the
``poll_events`` the window loop runs at ≥ 500 Hz while a stroke is in progress.
"""

from __future__ import annotations

import time
from typing import Any

from usdretime.devices.samples import PenSample


class WindowPointer:
    """Mouse samples in window pixels, y up, from the window's callbacks; drained once a frame."""

    def __init__(self, height: int) -> None:
        self.height = height
        self.down = False
        self.x = self.y = 0.0
        self.status = "running"
        self.error = None
        self._queue: list[PenSample] = []
        self.events = 0  # callbacks seen (the poll-rate check counts them)

    def cursor(self, x: float, y: float) -> None:
        self.x, self.y = float(x), float(self.height - y)
        self.events += 1
        if self.down:
            self._queue.append(PenSample(time.monotonic(), self.x, self.y, 1.0, True, source="mouse"))

    def button(self, pressed: bool) -> None:
        self.down = pressed
        self._queue.append(PenSample(time.monotonic(), self.x, self.y, 1.0 if pressed else 0.0, pressed, source="mouse"))

    def drain(self) -> list[PenSample]:
        out, self._queue = self._queue, []
        return out

    def stop(self) -> None:
        self.status = "stopped"


class MappedDevice:
    """A devices source (tablet, serial digitizer) whose area is mapped onto the window, aspect kept."""

    def __init__(self, source: Any, size: tuple[int, int]) -> None:
        self.source = source
        self.size = size

    @property
    def status(self) -> str:
        return self.source.status

    @property
    def error(self) -> Any:
        return self.source.error

    def drain(self) -> list[PenSample]:
        w, h = self.source.extent
        s = min(self.size[0] / (w or 1.0), self.size[1] / (h or 1.0))
        ox, oy = (self.size[0] - w * s) / 2, (self.size[1] - h * s) / 2
        out = []
        for q in self.source.drain():
            out.append(PenSample(q.t, ox + q.x * s, oy + q.y * s, q.pressure, q.down, q.proximity, q.buttons, q.tilt_x, q.tilt_y, q.source))
        return out

    def stop(self) -> None:
        self.source.stop()


def open_input(spec: str, height: int, size: tuple[int, int]) -> tuple[WindowPointer, Any]:
    """The window pointer (always: it also drives picking) and the pen source for ``--device``."""
    pointer = WindowPointer(height)
    if spec == "mouse":
        return pointer, pointer
    from usdretime.devices import open_device

    src = open_device(spec)
    src.start()
    return pointer, MappedDevice(src, size)
