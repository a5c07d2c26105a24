"""Tap timing (the paper's section 7): the pen is pressed once at each moment a feature should happen.

Convention: one tap for every feature of the motion path *including its start and end* (the
count ``usdretime peaks`` prints plus two); each feature takes the time its tap went down, and the
keys between two features are spaced by the path's arclength (a hold, which has none, keeps its
share of the segment's original duration at the segment's speed). A sketch is read as taps when
the pen is mostly up with short pen-down bursts (:func:`looks_like_taps`), or when asked (``--taps``).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing._order import median  # np.median's value without the numpy.ma import
from usdretime.errors import MatchError, SketchError
from usdretime.timing._curve import path_holds
from usdretime.timing._features import Correspondence, Feature
from usdretime.timing._mapping import KeyTiming, strictly_increasing
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import Stroke

TAP_MAX_SECONDS = 0.3
"""A pen-down burst longer than this is drawing, not a tap (a deliberate click lasts 50–150 ms)."""

TAP_DOWN_FRACTION = 0.5
"""A tap sketch has the pen down at most this fraction of its duration."""

MIN_TAP_SAMPLES = 3
"""A sketch of fewer samples is never read as taps."""

HOLD_STEP = 1e-9
"""Every step of the path's progress is at least this share of the mean speed's step, so features stay distinct."""


class PenSamples(Protocol):
    """What tap detection reads: time stamps and the pen-down column (a ``Sketch`` or a ``Stroke``)."""

    @property
    def t(self) -> np.ndarray: ...

    @property
    def down(self) -> np.ndarray | None: ...

    def __len__(self) -> int: ...


@frozen_dataclass(eq=False)
class Taps:
    """Pen-down bursts: when each went down (seconds), its first down sample, and how long it lasted."""

    seconds: np.ndarray
    index: np.ndarray
    durations: np.ndarray
    down_fraction: float


def find_taps(t: np.ndarray, down: np.ndarray) -> Taps:
    """Every run of pen-down samples; its time is halfway between the last up and first down sample
    when the device kept reporting while up (else the first down sample's time)."""
    t = np.asarray(t, dtype=np.float64)
    d = np.asarray(down, dtype=np.float64) > 0.5
    edges = np.diff(np.concatenate([[0], d.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    dt = float(median(np.diff(t))) if len(t) > 1 else 0.0
    secs = t[starts].copy()
    for k, a in enumerate(starts.tolist()):
        if a > 0 and t[a] - t[a - 1] <= 2.0 * dt:
            secs[k] = 0.5 * (t[a - 1] + t[a])
    # a burst lasts until the pen comes up: the next sample after its last down one
    lift = np.array([t[min(b + 1, len(t) - 1)] for b in ends.tolist()], dtype=np.float64)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    down_time = float(np.sum(lift - t[starts])) if len(starts) else 0.0
    return Taps(secs, starts, lift - t[starts], down_time / span if span > 0 else 1.0)


def looks_like_taps(sketch: PenSamples) -> bool:
    """Whether a sketch is taps: a ``down`` column, two or more bursts, each short, the pen mostly up."""
    if sketch.down is None or len(sketch) < MIN_TAP_SAMPLES:
        return False
    taps = find_taps(sketch.t, sketch.down)
    return (
        len(taps.seconds) >= 2
        and taps.down_fraction <= TAP_DOWN_FRACTION
        and float(taps.durations.max()) <= TAP_MAX_SECONDS
    )


def progress(path_xy: np.ndarray, times: np.ndarray, key_index: np.ndarray) -> np.ndarray:
    """Cumulative arclength along the dense path, with each hold's stretch given length in proportion
    to its duration at the path's mean moving speed (so keys in a hold do not fall on one instant)."""
    ds = np.linalg.norm(np.diff(path_xy, axis=0), axis=1)
    dt = np.diff(times)
    still = np.zeros(len(ds), dtype=bool)
    for i, j in path_holds(path_xy, key_index):
        still[key_index[i] : key_index[j]] = True
    moving_time = float(dt[~still].sum())
    speed = float(ds[~still].sum()) / moving_time if moving_time > 0 else 1.0
    w = np.where(still, dt * speed, ds) + HOLD_STEP * speed * dt  # never flat: features stay distinct
    return np.concatenate([[0.0], np.cumsum(w)])


def tap_key_seconds(
    path_xy: np.ndarray, times: np.ndarray, key_index: np.ndarray, feature_index: np.ndarray, tap_seconds: np.ndarray
) -> np.ndarray:
    """Sketch seconds of each key: features at their taps, keys between by the path's progress (see :func:`progress`)."""
    p = progress(path_xy, times, key_index)
    return np.interp(p[key_index], p[np.asarray(feature_index)], np.asarray(tap_seconds, dtype=np.float64))


@frozen_dataclass(eq=False)
class TapTiming:
    """The taps' correspondence (path features ↔ taps), the keys' sketch seconds, and why taps were used."""

    correspondence: Correspondence
    timing: KeyTiming
    reason: str


def reads_as_taps(sketch: PenSamples, taps: bool | None) -> bool:
    """Whether the sketch is to be timed as taps: ``taps`` True always, False never, None when it looks like taps."""
    return bool(taps) or (taps is None and looks_like_taps(sketch))


def tap_timing(path: ProjectedPath, stroke: Stroke, threshold: float, taps: bool | None = None) -> TapTiming | None:
    """Time the path's features by the stroke's taps; None when it is not taps (``taps`` None: detect)."""
    if not reads_as_taps(stroke, taps):
        return None
    if stroke.down is None:
        raise SketchError("--taps: the sketch has no 'down' column, so its taps cannot be told apart; record it with pen-down")
    found = find_taps(stroke.t, stroke.down)
    n = len(found.seconds)
    if n < 2:
        raise SketchError(f"--taps: the sketch has {n} pen-down(s); tap once at the start, at each feature and at the end")
    pf = path.features(threshold)
    if n != len(pf):
        inner = ", ".join(f.kind for f in pf[1:-1][:8]) or "none"
        hint = "; it looks like the start and end were not tapped" if n == len(pf) - 2 else ""
        where = f" in view {path.view}" if path.view else ""
        raise MatchError(
            f"taps: the sketch has {n} taps but the motion path has {len(pf)} features{where} (start, {len(pf) - 2} "
            f"between: {inner}, end){hint}; tap once for each, start and end included, or change --threshold (now {threshold:g})"
        )
    seconds = tap_key_seconds(path.positions, path.times, path.key_index, np.array([f.index for f in pf]), found.seconds)
    seconds, nudged = strictly_increasing(seconds, stroke.t)
    warnings = (f"{len(nudged)} key(s) fell on one instant and were nudged apart: {list(nudged)[:10]}",) if nudged else ()
    holds = path.holds
    span = max(float(found.seconds[-1] - found.seconds[0]), 1e-12)
    sk = tuple(Feature(int(i), ("tap",), float((s - found.seconds[0]) / span)) for i, s in zip(found.index, found.seconds))
    corr = Correspondence(tuple(pf), sk, "taps")
    how = "--taps" if taps else (
        f"detected: the pen was down {100 * found.down_fraction:.0f}% of the time, in {n} bursts of at most "
        f"{float(found.durations.max()):.2f} s"
    )
    reason = f"taps timed the path's {n} features (start, {n - 2} between, end) directly; keys between spaced by arclength ({how})"
    return TapTiming(corr, KeyTiming(seconds, holds, tuple(nudged), warnings), reason)

