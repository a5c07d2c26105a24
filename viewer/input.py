"""Pen input for the window: the devices' pointer source on the window itself, or any other source mapped onto it.

``--device mouse`` is ``usdretime.devices.open_device("mouse", window=win)``: the devices' one
pointer implementation, which chains the window's own callbacks (imgui and picking need them) and
stamps samples on ``time.monotonic()`` during the ``poll_events`` the loop runs at >= 500 Hz while
a stroke is in progress. A tablet or serial digitizer is mapped onto the window, aspect kept.
"""

from __future__ import annotations

from typing import Any, Callable

from usdretime.devices.samples import PenSample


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

    def keep_held(self) -> None:
        self.source.keep_held()

    def stop(self) -> None:
        self.source.stop()


def open_input(spec: str, window: Any, size: tuple[int, int], gate: Callable[[int], bool]) -> Any:
    """The started pen source for ``--device``; ``gate(mods)`` says whether a left press on the window is a pen-down.

    Call it after the window's own callbacks are installed: the pointer source chains them.
    """
    from usdretime.devices import open_device

    if spec == "mouse":
        src = open_device("mouse", window=window, gate=gate)
        src.start()
        return src
    src = open_device(spec)
    src.start()
    return MappedDevice(src, size)
