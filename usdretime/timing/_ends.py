"""Where a stroke's motion starts and ends, as read for one path: the fit's reading (``auto``), the person's
(``--start first|SECONDS``, ``--end last|SECONDS``), and a path's held ends.

A take is what the pen did from press to lift. A path that starts (ends) on a hold keeps the pen still there,
so the stillness from the press (up to the lift) is that hold: its end is read as a rest (``onset.fit_onset``'s
``held``), even where the noise alone would call it the slow edge of an ease.
"""

from __future__ import annotations

import numpy as np

from usdretime.errors import UsageError
from usdretime.timing._onset import Edge, Motion, fit_end, fit_start, ordered, stroke_noise
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import Stroke, with_motion

Reading = str | float
"""How one end of the motion is read: ``"auto"``; ``"first"`` / ``"last"`` (the motion reaches the first / last
sample: no rest there); or sketch seconds (the pen rests until / from then)."""

AUTO = "auto"


def held_ends(path: ProjectedPath) -> tuple[bool, bool]:
    """Whether ``path`` starts on a hold and whether it ends on one (consecutive keys at one position)."""
    holds = path.holds
    last = len(path.key_index) - 1
    return any(i == 0 for i, _ in holds), any(j == last for _, j in holds)


def _given(t: np.ndarray, reading: Reading, end: str, fitted: Edge) -> Edge:
    """The edge the person gave for ``end`` (``reading`` not auto): no span, as there is nothing left to tell."""
    n = len(t)
    if reading in ("first", "last"):
        i = 0 if end == "start" else n - 1
        return Edge(float(t[i]), i, fitted.power, False)
    sec = float(reading)
    if not float(t[0]) < sec < float(t[-1]):
        raise UsageError(f"--{end} {sec:g}: the sketch runs from {t[0]:.3f} to {t[-1]:.3f} s; give a time inside it")
    # the first sample at or after a start, the last at or before an end
    index = int(np.searchsorted(t, sec, side="left")) if end == "start" else int(np.searchsorted(t, sec, side="right")) - 1
    return Edge(sec, int(np.clip(index, 1, n - 2)), fitted.power, True)


def read_ends(path: ProjectedPath, stroke: Stroke, start: Reading = AUTO, end: Reading = AUTO) -> Stroke:
    """``stroke`` with its motion's start and end read for ``path``: as given, else as fitted, with an end where the
    path holds read as a rest (see the module docstring). The stroke itself when nothing changes."""
    motion = stroke.motion
    if motion is None or len(stroke) < 2:
        return stroke
    held = held_ends(path)
    onset, offset = motion.onset, motion.offset
    # a held start is fitted again: the stroke's own fit may have read an ease there; a held end only where the stroke's
    # fit did not read a rest (it reads an end as a held one does, the latest onset alike)
    need = (start == AUTO and held[0], end == AUTO and held[1] and not offset.rested)
    if any(need):
        noise = stroke_noise(stroke.raw, stroke.rounding)
        t, raw, phase = stroke.t, stroke.raw, stroke.first_phase
        on = fit_start(t, raw, noise, phase, held=True) if need[0] else onset
        off = fit_end(t, raw, noise, phase, held=True) if need[1] else offset
        if ordered(on, off):
            onset = on if on.rested else onset
            offset = off if off.rested else offset
    if start != AUTO:
        onset = _given(stroke.t, start, "start", onset)
    if end != AUTO:
        offset = _given(stroke.t, end, "end", offset)
    if offset.time <= onset.time:
        raise UsageError(f"--start/--end: the motion would end ({offset.time:.3f} s) before it starts ({onset.time:.3f} s)")
    if onset == motion.onset and offset == motion.offset:
        return stroke
    return with_motion(stroke, Motion(onset, offset))
