"""``open_device``: the concrete source for a ``--device`` spec (mouse, tablet or serial), not yet started.

The sources' modules import GLFW and pyserial only when a source starts; each is imported only for its own kind.
"""

from __future__ import annotations

from typing import Any

from usdretime.devices.source import QueueSource, parse_spec


def open_device(spec: str, **kw: Any) -> QueueSource:
    """A source for ``spec`` (the ``--device`` syntax), not yet started; ``kw`` goes to its class.

    ``mouse`` takes ``window=`` (an existing GLFW window, e.g. the viewer's) or makes its own;
    ``tablet`` takes ``area=``; ``serial`` takes ``settle=`` and ``answer_timeout=``.
    """
    # each source's module is imported for its own kind only: the serial one (its packet parsers and
    # statistics) was ~8 ms of the viewer's start with a mouse
    s = parse_spec(spec)
    if s.kind == "mouse":
        from usdretime.devices.pointer import PointerSource

        return PointerSource(**kw)
    if s.kind == "tablet":
        from usdretime.devices.evdev import EvdevSource

        return EvdevSource(s.path, **kw)
    from usdretime.devices.serialport import SerialSource

    return SerialSource(s.path or "", protocol=s.protocol, baud=s.baud, **kw)
