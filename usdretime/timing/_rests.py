"""Rest or slow move, told by what the pen does on a quantized device (a mouse in whole pixels).

A pen whose positions come in whole quanta repeats one position for as long as it takes to cross the next
quantum: at 17 px/s and 120 Hz, seven samples in a row. A speed threshold reads every such repeat as a rest
(and the quantization, as jitter, raises the threshold above the whole move). Here a repeat is a rest only
when it lasts longer than the stroke's own local trend would take to cross one quantum (REST_QUANTA times
over); a shorter repeat is a slow move, and the quantization itself is noise, not motion.
"""

from __future__ import annotations

import numpy as np

QUANTIZED_REPEATS = 0.1
"""A stroke on a grid counts as quantized when at least this share of its samples repeat the one before exactly."""

GRID_TOLERANCE = 1e-6
"""Coordinates within this fraction of the quantum of a multiple of it lie on the grid."""

TREND_QUANTA = 3
"""The local trend next to a repeat is measured over the time the pen takes to move this many quanta."""

TREND_SECONDS = 1.0
"""The trend is looked for within this many seconds of a repeat (a slower pen: what it moved in that time)."""

REST_QUANTA = 3.0
"""A repeat is a rest when it lasts longer than this many times the trend's time to cross one quantum.

Above 1, because a steady move's repeats vary by a sample with the grid's phase (7 or 8 samples at 17 px/s)
and jitter flickering across a pixel edge makes the trend look up to half as fast again; a hold of 0.2 s at
17 px/s is 3.4 crossings. Set on a whole-pixel camera move acted at its real speed (no rest inside at 3, one
false one at 2) and a resting mouse (tests/core/test_match_real_shots.py)."""


def quantum(raw: np.ndarray) -> float | None:
    """The grid step a quantized stroke's positions lie on (e.g. 1 pixel), or None when it is not quantized.

    Quantized: every coordinate a whole multiple of the smallest non-zero step between samples, and at
    least QUANTIZED_REPEATS of the samples an exact repeat of the one before.
    """
    xy = np.asarray(raw, dtype=np.float64)
    if len(xy) < 3 or not np.all(np.isfinite(xy)):
        return None
    d = np.abs(np.diff(xy, axis=0))
    repeats = float(np.mean(np.all(d == 0, axis=1)))
    steps = d[d > 0]
    if repeats < QUANTIZED_REPEATS or not len(steps):
        return None
    q = float(steps.min())
    k = xy / q
    if not np.all(np.abs(k - np.round(k)) <= GRID_TOLERANCE):
        return None
    return q


def rounding_noise(raw: np.ndarray) -> float:
    """The noise a grid's rounding puts into a quantized stroke (one standard deviation over all its coordinates: a
    quantum over √12 per coordinate), 0 when the stroke is not quantized. On a grid most samples repeat, so a noise
    measured from the median second difference reads 0 there."""
    q = quantum(raw)
    return 0.0 if q is None else q / np.sqrt(12.0) * np.sqrt(np.asarray(raw).shape[1])


def repeat_runs(raw: np.ndarray) -> list[tuple[int, int]]:
    """Runs ``(a, b)``, b > a, of samples that repeat one position exactly."""
    same = np.all(np.diff(np.asarray(raw), axis=0) == 0, axis=1)
    edges = np.diff(np.concatenate([[0], same.astype(np.int8), [0]]))
    return [(int(a), int(b)) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]


def _trend_speed(t: np.ndarray, raw: np.ndarray, at: int, direction: int, q: float) -> float:
    """The pen's speed next to sample ``at`` on one side: TREND_QUANTA quanta over the time it takes to move them
    (what it moves to the stroke's end, when that is less); 0 when it does not move on that side."""
    p = raw[at]
    if direction > 0:
        idx = np.arange(at + 1, int(np.searchsorted(t, t[at] + TREND_SECONDS, side="right")))
    else:
        idx = np.arange(at - 1, int(np.searchsorted(t, t[at] - TREND_SECONDS, side="left")) - 1, -1)
    if not len(idx):
        return 0.0
    dist = np.linalg.norm(raw[idx] - p, axis=1)
    far = np.flatnonzero(dist >= TREND_QUANTA * q - 1e-9 * q)
    j = int(idx[far[0]]) if len(far) else int(idx[int(np.argmax(dist))])
    span = abs(float(t[j] - t[at]))
    moved = float(np.linalg.norm(raw[j] - p))
    return moved / span if span > 0 and moved > 0 else 0.0


def quantized_rest_mask(t: np.ndarray, raw: np.ndarray, q: float) -> np.ndarray:
    """Which samples of a quantized stroke are at rest: repeats longer than REST_QUANTA crossings of a quantum
    at the local trend (the faster side's), or a repeat with no motion on either side (a perfectly still pen)."""
    mask = np.zeros(len(t), dtype=bool)
    for a, b in repeat_runs(raw):
        v = max(_trend_speed(t, raw, a, -1, q), _trend_speed(t, raw, b, +1, q))
        if v <= 0 or float(t[b] - t[a]) * v > REST_QUANTA * q:
            mask[a : b + 1] = True
    return mask

