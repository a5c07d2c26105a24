"""Record one stroke (pen-down to pen-up) from any source: the loop behind ``usdretime record``."""

from __future__ import annotations

import time
from typing import Callable, Sequence

from usdretime.frozen import frozen_dataclass
from usdretime.devices.samples import PenSample, StrokeRecorder
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError


@frozen_dataclass
class Recording:
    """One recorded stroke, and what went wrong while recording it (``lost``: the device went away)."""

    stroke: tuple[PenSample, ...]
    lost: DeviceError | None
    skipped: int

    @property
    def rate(self) -> float:
        """Mean samples per second over the stroke."""
        if len(self.stroke) < 2:
            return 0.0
        return (len(self.stroke) - 1) / (self.stroke[-1].t - self.stroke[0].t)


def record_stroke(source: QueueSource, *, wait: float = 30.0, longest: float = 120.0, tick: float = 0.002,
                  on_tick: Callable[[Sequence[PenSample]], None] | None = None) -> Recording:
    """Drain ``source`` until one stroke ends; ``wait``: seconds to wait for pen-down; ``longest``: for pen-up.

    A device lost mid-stroke ends the stroke with every sample received so far (``lost`` says why).
    ``on_tick(samples)`` is called after each drain with the stroke so far (the record window draws its ink);
    a DeviceError it raises (the window was closed) ends the recording as a lost device does.
    """
    rec = StrokeRecorder()
    start = time.monotonic()
    began: float | None = None
    while True:
        source.pump(tick)
        source.keep_held()  # a still mouse sends nothing: its held position is sampled here
        done = rec.add(source.drain())
        if done:
            return Recording(done[0], None, source.skipped)
        if on_tick is not None:
            try:
                on_tick(rec.live)
            except DeviceError as e:
                return Recording(rec.finish() or (), e, source.skipped)
        if source.error is not None:
            rec.add(source.drain())  # everything queued before the loss
            return Recording(rec.finish() or (), source.error, source.skipped)
        now = time.monotonic()
        if rec.in_stroke:
            began = began or now
            if now - began > longest:
                return Recording(rec.finish() or (), None, source.skipped)
        elif now - start > wait:
            garbage = f"; {source.skipped} bytes of garbage were skipped (wrong protocol or speed?)" if source.skipped else ""
            raise DeviceError(f"{source.name}: no pen-down within {wait:g} s{garbage}")
