"""``open_device``: the concrete source for a ``--device`` spec (mouse, tablet or serial), not yet started.

The sources' modules import GLFW and pyserial only when a source starts, so importing all three here is light.
"""

from __future__ import annotations

from typing import Any

from usdretime.devices.evdev import EvdevSource
from usdretime.devices.pointer import PointerSource
from usdretime.devices.serialport import SerialSource
from usdretime.devices.source import QueueSource, parse_spec


def open_device(spec: str, **kw: Any) -> QueueSource:
    """A source for ``spec`` (the ``--device`` syntax), not yet started; ``kw`` goes to its class.

    ``mouse`` takes ``window=`` (an existing GLFW window, e.g. the viewer's) or makes its own;
    ``tablet`` takes ``area=``; ``serial`` takes ``settle=`` and ``answer_timeout=``.
    """
    s = parse_spec(spec)
    if s.kind == "mouse":
        return PointerSource(**kw)
    if s.kind == "tablet":
        return EvdevSource(s.path, **kw)
    return SerialSource(s.path or "", protocol=s.protocol, baud=s.baud, **kw)
