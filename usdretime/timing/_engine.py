"""The timing engine's one entry point: a projected path, a prepared stroke and the match options in, the
keys' new timing out (:func:`time_path`). Matching (taps, a given correspondence, peaks, dp, auto), key
mapping and the warp are its steps; shaping (``usdretime.timing._shaping``) runs above it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError, UsageError
from usdretime.timing._matchers import METHODS as METHODS, matcher  # defined where the CLI reads it without numpy
from usdretime.timing._curve import diagonal
from usdretime.timing._features import DEFAULT_THRESHOLD, Correspondence
from usdretime.timing._mapping import Corners, KeyTiming, feature_times, map_keys, to_stage_times
from usdretime.timing._onset import other_readings, uncertain_edges
from usdretime.timing._path import ProjectedPath, check_moves
from usdretime.timing._stroke import Stroke, coarse_timing
from usdretime.timing._taps import tap_timing
from usdretime.timing._warp import TimeWarp

if TYPE_CHECKING:
    from usdretime.timing._editing import PeakEdits
    from usdretime.timing._shapes import TimingOptions


@frozen_dataclass
class MatchOptions:
    """How to match a stroke to a path: the matcher, its noise threshold, whether to fit the old key range,
    taps (True: read as taps, False: never, None: when it looks like taps), a correspondence given outright, or
    feature edits (usdretime.timing._editing) that make one from each curve's features."""

    method: str = "auto"
    threshold: float = DEFAULT_THRESHOLD
    fit: bool = False
    taps: bool | None = None
    correspondence: Correspondence | None = None
    edits: PeakEdits | None = None


@frozen_dataclass(eq=False)
class Timing:
    """The new timing of a target's keys, before anything is written: match, key times, warp."""

    correspondence: Correspondence
    old_key_times: np.ndarray
    new_key_times: np.ndarray
    key_seconds: np.ndarray
    warp: TimeWarp
    method: str
    threshold: float
    warnings: tuple[str, ...] = ()
    holds: tuple[tuple[int, int], ...] = ()
    reason: str = ""  # which matcher made the correspondence and why (auto's choice)
    shaping: TimingOptions | None = None  # the range/ripple/blend/snap/ease that shaped it (usdretime.timing._shaping)
    messages: tuple[str, ...] = ()  # what the options did, for stdout (e.g. keys snap moved past a collision)
    inbetweens: np.ndarray | None = None  # --ease: old times whose values are added at their eased new times
    nudged: tuple[int, ...] = ()  # keys that fell on one instant and were nudged apart (see mapping.strictly_increasing)
    other_ends: tuple[tuple[str, str], ...] = ()  # (end, --start/--end value) of each uncertain end's untimed reading


def check_threshold(threshold: float) -> None:
    """Refuse a noise threshold outside (0, 1)."""
    if not (0 < threshold < 1):
        raise UsageError(f"--threshold {threshold:g} must lie between 0 and 1 (a fraction of each curve's size)")


def match_and_map(path: ProjectedPath, stroke: Stroke, options: MatchOptions) -> tuple[Correspondence, str, tuple[str, ...], KeyTiming]:
    """The correspondence (taps, given, or chosen by ``options.method``), why, the matcher's notes, and each key's sketch seconds."""
    if options.correspondence is None:
        tapped = tap_timing(path, stroke, options.threshold, options.taps)
        if tapped is not None:
            return tapped.correspondence, tapped.reason, (), tapped.timing
    if diagonal(stroke.raw) <= 0:  # the raw samples: smoothing a still pen leaves rounding noise
        raise MatchError("the sketch does not move; trace the motion, not a single point (or tap it, with a down column)")
    notes: tuple[str, ...] = ()
    seconds: np.ndarray | None = None
    if options.correspondence is not None:
        corr = options.correspondence
        reason = f"the given ({corr.method}) correspondence"
    else:
        asked = matcher(options.method)
        if not asked.asked:
            raise UsageError(f"unknown --match {options.method!r}; use one of {', '.join(METHODS)}")
        choice = asked.match(path, stroke, options.threshold)
        corr, reason, notes, seconds = choice.correspondence, choice.reason, choice.notes, choice.seconds
    times = feature_times(stroke, list(corr.sketch)) if seconds is None else Corners.times_only(seconds, stroke.raw.shape[1])
    return corr, reason, notes, map_keys(path, stroke, corr, times)


def time_path(path: ProjectedPath, stroke: Stroke, options: MatchOptions) -> Timing:
    """Match ``stroke`` to ``path`` and give every key its new stage time (no USD writes)."""
    check_threshold(options.threshold)
    check_moves(path)
    corr, reason, notes, timing = match_and_map(path, stroke, options)
    if options.fit and timing.seconds[-1] - timing.seconds[0] <= 0:
        raise MatchError("--fit: the sketch's keys all fall at one instant; sketch the whole motion")
    new = to_stage_times(timing.seconds, path.key_times, path.tcps, fit=options.fit)
    by_motion = matcher(corr.method).motion  # taps are timed by pen-downs: no motion's ends, no pen speed
    bounds = (float(stroke.t[0]), float(stroke.t[-1]))
    edges = uncertain_edges(stroke.motion, 1.0 / path.tcps, bounds) if by_motion and stroke.motion is not None else ()
    others = other_readings(stroke.motion, 1.0 / path.tcps, bounds) if by_motion and stroke.motion is not None else ()
    if by_motion:
        edges += coarse_timing(stroke, 1.0 / path.tcps, timing.seconds)
    return Timing(
        correspondence=corr,
        old_key_times=path.key_times,
        new_key_times=new,
        key_seconds=timing.seconds,
        warp=TimeWarp(path.key_times, new),
        method=corr.method,
        threshold=options.threshold,
        warnings=tuple(notes) + tuple(timing.warnings) + edges,
        holds=timing.holds,
        reason=reason,
        nudged=timing.nudged,
        other_ends=others,
    )
