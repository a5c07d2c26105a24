"""Capture: arming, the stroke in progress (pen samples in window pixels, y up) and the take it makes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from usdretime.devices.samples import StrokeRecorder, stroke_sketch


class Capture:
    """One take: armed by a key, pen-down starts the stroke, pen-up ends it and makes the Sketch.

    Samples are ``usdretime.devices.PenSample`` in window pixels, y up (a tablet's are mapped there).
    """

    def __init__(self) -> None:
        self.armed = False
        self.recorder = StrokeRecorder()
        self.last: tuple[Any, ...] = ()  # the finished stroke shown after pen-up
        self.revision = 0  # bumps when the stroke on screen changes (renderers re-upload then)

    def arm(self) -> None:
        self.armed = True
        self.recorder = StrokeRecorder()

    def disarm(self) -> None:
        self.armed = False
        self.recorder.finish()

    @property
    def in_stroke(self) -> bool:
        return self.armed and self.recorder.in_stroke

    def feed(self, samples: Sequence[Any]) -> tuple[Any, ...] | None:
        """Take pen samples; return the stroke a pen-up completed (capture then disarms), else None."""
        if not self.armed or not samples:
            return None
        done = self.recorder.add(samples)
        if self.recorder.in_stroke or done:
            self.revision += 1
        if done:
            self.last = done[-1]
            self.armed = False
            return done[-1]
        return None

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
