"""Snapping (``--snap [STEP]``): the target's new key times rounded to whole frames (or STEP), in order.

Keys that would round onto a frame already taken move to the next free one, and are reported. The
rest of the warp follows: a correction through (new key time → snapped time), slope 1 outside, is
composed after the warp, so every other sample keeps its place relative to the keys.
"""

from __future__ import annotations


import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import UsageError
from usdretime.timing._warp import TimeWarp


@frozen_dataclass
class Move:
    """A key that could not take its rounded time because an earlier key holds it."""

    key: int
    wanted: float
    got: float

    def message(self) -> str:
        return f"snap: key {self.key} would land on {self.wanted:g}, already taken; moved to {self.got:g}"


@frozen_dataclass(eq=False)
class Snapped:
    """The snapped warp and the keys that had to move past a collision."""

    warp: TimeWarp
    moved: tuple[Move, ...]


def check_step(step: float) -> float:
    """A snap step must be a positive, finite number of frames."""
    if not (np.isfinite(step) and step > 0):
        raise UsageError(f"--snap {step:g}: the step must be a positive number of frames, e.g. --snap or --snap 2")
    return float(step)


def snap_times(times: np.ndarray, step: float) -> tuple[np.ndarray, tuple[int, ...]]:
    """``times`` (increasing) rounded to multiples of ``step``, each at least one step after the last; and which collided."""
    wanted = np.floor(np.asarray(times, dtype=np.float64) / step + 0.5)
    out = wanted.copy()
    moved = []
    for i in range(1, len(out)):  # a scan: each collision can push the next key on
        if out[i] <= out[i - 1]:
            out[i] = out[i - 1] + 1
            moved.append(i)
    return out * step, tuple(moved)


def snap_warp(warp: TimeWarp, key_times: np.ndarray, step: float, first: int = 0) -> Snapped:
    """``warp`` with the new times of ``key_times`` (the keys it spans) snapped; ``first``: index of key 0 in the report."""
    step = check_step(step)
    keys = np.asarray(key_times, dtype=np.float64)
    new = np.asarray(warp(keys), dtype=np.float64)
    snapped, moved = snap_times(new, step)
    wanted = np.floor(new / step + 0.5) * step
    correction = TimeWarp(new, snapped)
    moves = tuple(Move(first + i, float(wanted[i]), float(snapped[i])) for i in moved)
    return Snapped(correction.compose(warp), moves)
