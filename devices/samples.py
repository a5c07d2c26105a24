"""The one pen-sample type every device produces, strokes cut at pen-down / pen-up, and the sketch it makes.

Coordinates are floats in the source's own units (digitizer counts, tablet axis units, window
pixels), y up, origin at the bottom-left of the source's area; ``extent`` (width, height) says how
big that area is. Times are seconds on ``time.monotonic()``'s clock (CLOCK_MONOTONIC), the same in
every process, so samples from any source, and a driver's logged send times, compare directly.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Iterable, Mapping, Sequence

from usdretime.sketch import Sketch, make_sketch

BUTTON_SIDE = 1  # first side switch (BTN_STYLUS) or, for a mouse, the right button
BUTTON_SIDE2 = 2  # second side switch (BTN_STYLUS2) or the middle button
BUTTON_ERASER = 4  # the eraser end is the tool in proximity
# A mouse or a generic tablet sends nothing while still, but a take is every instant from press to lift:
# after HOLD_AFTER seconds without a report a held pen is taken to rest, and sampled where it rests every
# HOLD_PERIOD (a frame at 60 Hz) until it moves or lifts. A moving mouse reports every 8 ms or less (125 Hz
# and up); HOLD_AFTER is far above that, so a loaded machine's late events are never read as a rest.
HOLD_AFTER = 0.05
HOLD_PERIOD = 1 / 60


# The one record in the project not made with usdretime.frozen.frozen_dataclass: the parsers make one per
# packet, and new_sample fills its slots through their descriptors (docs/DESIGN.md, "Records").
@dataclass(frozen=True, slots=True)
class PenSample:
    """One time-stamped pen state: where, how hard, and which switches, as the device reported it."""

    t: float  # seconds, monotonic clock
    x: float  # source units, never truncated
    y: float  # source units, y up
    pressure: float = 0.0  # 0..1
    down: bool = False  # the tip touches (or, for a mouse, the left button is held)
    proximity: bool = True  # the pen is in range of the tablet (a mouse is always "in proximity")
    buttons: int = 0  # BUTTON_* bits
    tilt_x: float = 0.0  # -1..1, 0 upright, when the device reports tilt
    tilt_y: float = 0.0
    source: str = ""  # which device: "isdv4", "wacom4", "evdev", "mouse"


_new = object.__new__
_SETS = tuple(PenSample.__dict__[name].__set__ for name in PenSample.__slots__)  # the slots' own descriptors
_S0, _S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8, _S9 = _SETS
assert PenSample.__slots__ == ("t", "x", "y", "pressure", "down", "proximity", "buttons", "tilt_x", "tilt_y", "source")


def new_sample(t: float, x: float, y: float, pressure: float, down: bool, proximity: bool, buttons: int,
               tilt_x: float, tilt_y: float, source: str) -> PenSample:
    """``PenSample(...)`` with every field given, about twice as fast: the parsers' hot path.

    It fills the slots through their descriptors, skipping the frozen dataclass's ``__init__`` (which
    looks ``object.__setattr__`` up again for each field); the result is equal to the constructor's.
    """
    s = _new(PenSample)
    _S0(s, t)
    _S1(s, x)
    _S2(s, y)
    _S3(s, pressure)
    _S4(s, down)
    _S5(s, proximity)
    _S6(s, buttons)
    _S7(s, tilt_x)
    _S8(s, tilt_y)
    _S9(s, source)
    return s


class StrokeRecorder:
    """Cut a sample stream into strokes: a stroke is the run of tip-down samples from pen-down to pen-up."""

    def __init__(self) -> None:
        self.strokes: list[tuple[PenSample, ...]] = []
        self._current: list[PenSample] = []

    @property
    def in_stroke(self) -> bool:
        """True between a pen-down and the next pen-up."""
        return bool(self._current)

    @property
    def current(self) -> tuple[PenSample, ...]:
        return tuple(self._current)

    @property
    def live(self) -> Sequence[PenSample]:
        """The stroke in progress without a copy (for drawing it as it grows; do not change it)."""
        return self._current

    def add(self, samples: Iterable[PenSample]) -> list[tuple[PenSample, ...]]:
        """Take samples in time order; return the strokes they completed (also kept in ``strokes``).

        The lift is the stroke's last instant: when it comes more than ``HOLD_PERIOD`` after the last
        tip-down sample (the pen rested and its source went quiet), it is added as a sample where the
        pen rested, so the stillness before the lift belongs to the take. A streaming digitizer's last
        packet is a period from its lift, and nothing is added.
        """
        done: list[tuple[PenSample, ...]] = []
        for s in samples:
            if s.down:
                self._current.append(s)
            elif self._current:
                last = self._current[-1]
                if s.t - last.t > HOLD_PERIOD:
                    self._current.append(replace(last, t=s.t))
                done.append(self._end())
        return done

    def finish(self) -> tuple[PenSample, ...] | None:
        """End the stroke in progress (the device went away mid-stroke), keeping every sample so far."""
        return self._end() if self._current else None

    def _end(self) -> tuple[PenSample, ...]:
        stroke = tuple(self._current)
        self._current = []
        self.strokes.append(stroke)
        return stroke


def stroke_sketch(
    stroke: Sequence[PenSample],
    extent: tuple[float, float],
    *,
    t0: float | None = None,
    view: Any = None,
    info: Mapping[str, Any] | None = None,
    source: str = "stroke",
) -> Sketch:
    """The sketch of a stroke: times from ``t0`` (default: the first sample), positions scaled to 0..1.

    Both axes are divided by the larger side of ``extent``, so the longer axis spans 0..1 and the
    shape is kept: a different scale per axis would bend the arclengths the retiming matches on.
    """
    if not stroke:
        return make_sketch([], [], [], source=source)  # raises the "record a longer stroke" error
    scale = float(max(extent)) or 1.0
    start = stroke[0].t if t0 is None else t0
    doc_info = {"t0_monotonic": start, "extent": [float(extent[0]), float(extent[1])], "scale": scale}
    doc_info.update(info or {})
    return make_sketch(
        [s.t - start for s in stroke],
        [s.x / scale for s in stroke],
        [s.y / scale for s in stroke],
        pressure=[min(max(s.pressure, 0.0), 1.0) for s in stroke],
        down=[1.0 if s.down else 0.0 for s in stroke],
        view=view,
        info=doc_info,
        source=source,
    )


def realtime_priority(level: int = 10) -> bool:
    """Ask for real-time (SCHED_FIFO) scheduling for the calling thread; True if the OS allowed it.

    Time stamps are taken when a thread wakes; on a loaded machine an ordinary thread can wait a
    whole scheduler slice (several ms) to run. Capture threads block almost always and never spin
    long, so a fixed real-time priority costs the system nothing. Without the privilege (most users)
    this is a no-op, and the stamps are as good as the load allows.
    """
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(level))
        return True
    except (AttributeError, OSError):
        return False

