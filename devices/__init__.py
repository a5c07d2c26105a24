"""Input sources that turn a mouse, a pen tablet or a serial digitizer into time-stamped pen samples.

No USD here: devices depend only on ``usdretime.sketch`` (pxr-free), ``usdretime.errors``, numpy,
pyserial and glfw (the last two imported only by the sources that need them).

The one interface (for the viewer and ``usdretime record``)
-----------------------------------------------------------
``open_device(spec, **kw) -> source`` parses the same strings as ``usdretime record --device``:

    mouse                                        GLFW cursor + buttons; kw ``window=`` an existing
                                                 GLFW window (the viewer's), else it opens its own
    tablet[:/dev/input/eventN]                   Linux evdev pen tablet with pressure (first pen
                                                 device found when no path is given)
    serial:PORT[,protocol=NAME][,baud=N]          serial digitizer; PORT a device path or a pyserial
                                                 URL (socket://, loop://, spy://); NAME one of
                                                 ``protocols.REGISTRY`` (isdv4, the default, wacom4,
                                                 summa); baud= turns the speed fallback off

Every source (``source.QueueSource``) has:

    start()              open and start collecting (serial: handshake with baud fallback); raises
                         ``usdretime.errors.DeviceError`` with one clear line when it cannot
    drain() -> list      every ``PenSample`` since the last call, oldest first; never blocks
    pump(seconds)        let time pass while collecting: a pointer source dispatches GLFW events
                         here at >= 500 Hz; others just sleep. A viewer that polls events itself
                         need not call it, but must poll at >= 500 Hz while ``in_stroke``
    stop()               stop and close; what was queued can still be drained
    status               "idle" | "running" | "stopped" | "lost"
    error                None, or the ``DeviceError`` saying how the device was lost (unplugged
                         mid-stroke); samples received before it are all still drained
    extent               (width, height) of the source's area in its units: map it onto the
                         drawing area (keep the aspect: divide both axes by ``max(extent)``)
    info                 dict: protocol, baud, model, ranges -- what the device said
    skipped              garbage bytes thrown away while resynchronizing (serial)

``PenSample`` (``samples.py``), frozen and slotted, one per report:

    t         seconds on time.monotonic()'s clock (CLOCK_MONOTONIC; evdev uses the kernel's stamps
              on that clock, serial spreads a read's packets at the measured packet period)
    x, y      floats in the source's units, y up, origin bottom-left of ``extent``; never truncated
    pressure  0..1 (a mouse: 1 while the button is down)
    down      tip touching / left button held        proximity  pen in range
    buttons   BUTTON_SIDE | BUTTON_SIDE2 | BUTTON_ERASER bits
    tilt_x, tilt_y   -1..1 when the device reports tilt, else 0
    source    "isdv4" | "wacom4" | "summa" | "evdev" | "mouse"

``StrokeRecorder`` cuts a sample stream into pen-down..pen-up strokes; ``stroke_sketch`` turns a
stroke into a ``usdretime.sketch.Sketch`` (DESIGN.md's format, positions / max(extent)).

Modules: ``samples`` (PenSample, strokes), ``parsing`` (the parsers' common buffer), ``protocols``
(the serial protocols' registry and descriptor), ``isdv4``, ``wacom4`` and ``summa`` (one module per
protocol: its pure ``feed(bytes)`` parser, sans-IO handshake, simulated device and encoder),
``serialport`` (pyserial reader that carries out a handshake's steps),
``evdev`` (Linux input_event reader), ``pointer`` (GLFW capture), ``simulate`` (digitizer
simulator), ``record`` (one-stroke loop), ``source`` (the interface, specs), ``factory`` (``open_device``),
``cli``.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "open_device": "usdretime.devices.factory",
    "parse_spec": "usdretime.devices.source",
    "DeviceSpec": "usdretime.devices.source",
    "QueueSource": "usdretime.devices.source",
    "PenSample": "usdretime.devices.samples",
    "StrokeRecorder": "usdretime.devices.samples",
    "stroke_sketch": "usdretime.devices.samples",
    "record_stroke": "usdretime.devices.record",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'usdretime.devices' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return __all__
