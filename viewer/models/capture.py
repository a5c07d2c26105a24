"""Capture: the stroke in progress (pen samples in window pixels, y up), and whether it was a take or a click."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from usdretime.devices.samples import StrokeRecorder, stroke_sketch


DRAG_PIXELS = 4.0  # a press that moves less than this (window pixels) before its release is a click, not a take


def is_drag(stroke: Sequence[Any]) -> bool:
    """Whether a pen-down..pen-up moved at least ``DRAG_PIXELS`` from where it was pressed."""
    if len(stroke) < 2:
        return False
    x0, y0 = stroke[0].x, stroke[0].y
    return any((q.x - x0) ** 2 + (q.y - y0) ** 2 >= DRAG_PIXELS ** 2 for q in stroke)


class Capture:
    """Every pen-down..pen-up that drags is a take; one that does not is a click (picking, marker edits).

    There is no arming: capture is always ready. Samples are ``usdretime.devices.PenSample`` in window
    pixels, y up (a tablet's are mapped there). ``armed`` stays for the R key and ``--arm``, which are
    harmless aliases now; ``disarm`` (Esc, a device lost) drops the stroke in progress.
    """

    def __init__(self) -> None:
        self.armed = True
        self.recorder = StrokeRecorder()
        self.last: tuple[Any, ...] = ()  # the finished stroke shown after pen-up
        self.revision = 0  # bumps when the stroke on screen changes (renderers re-upload then)
        self.clicked: tuple[float, float] | None = None  # where the last pen-down..up that did not drag was pressed

    def arm(self) -> None:
        self.armed = True
        self.recorder = StrokeRecorder()

    def disarm(self) -> None:
        """Drop the stroke in progress (capture stays ready for the next drag)."""
        self.recorder = StrokeRecorder()
        self.revision += 1

    @property
    def in_stroke(self) -> bool:
        return self.recorder.in_stroke

    def feed(self, samples: Sequence[Any]) -> tuple[Any, ...] | None:
        """Take pen samples; return the stroke a pen-up completed when it dragged (a take), else None.

        A pen-down..up that did not drag leaves its press position in ``clicked`` (``take_click``).
        """
        if not samples:
            return None
        done = self.recorder.add(samples)
        if self.recorder.in_stroke or done:
            self.revision += 1
        if done:
            if not is_drag(done[-1]):
                self.clicked = (done[-1][0].x, done[-1][0].y)
                return None
            self.last = done[-1]
            return done[-1]
        return None

    def take_click(self) -> tuple[float, float] | None:
        """The press position of a pen-down..up that did not drag, once (None when there was none)."""
        c, self.clicked = self.clicked, None
        return c

    def stroke(self) -> tuple[Any, ...]:
        """The stroke on screen: the one in progress, else the last finished one."""
        cur = self.recorder.current
        return cur if cur else self.last

    def points(self, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(n, 2) pixel positions and (n,) pressures of the stroke on screen, from sample ``start`` on."""
        s = self.stroke()[start:]
        if not s:
            return np.zeros((0, 2)), np.zeros(0)
        return np.array([(q.x, q.y) for q in s], dtype=np.float64), np.array([q.pressure for q in s], dtype=np.float64)


def stroke_to_sketch(stroke: Sequence[Any], extent: tuple[float, float], view: Any) -> Any:
    """The Sketch of a stroke in window pixels (the devices' own conversion, positions / max(extent))."""
    return stroke_sketch(list(stroke), extent, view=view, info={"device": "viewer"})
