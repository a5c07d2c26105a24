"""The timing checks its own result: never silently wrong.

After matching, figures that can be computed without the answer say whether the result is to be trusted:
keys nudged apart (the match put several on one instant), the new range squeezed to a fraction of a frame,
dp's shape residual far above the sketch's own jitter, and dp trimming an overrun small enough for jitter
to fake while peaks, matching the same features, places the keys frames away, peaks (asked for, or auto's
on a featureless stroke) placing keys frames from where dp, using all of the sketch, puts them, and auto's combined
result leaning on peaks where peaks and dp, its two readings, place a key frames apart. Each figure beyond its
threshold is a :class:`Doubt` naming what looks wrong and what to try; :func:`usdretime.retime` refuses a
doubtful result unless asked to keep it. Pure numpy over the engine's own steps."""

from __future__ import annotations

import dataclasses
from dataclasses import field

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError, UsdRetimeError
from usdretime.timing._curve import diagonal
from usdretime.timing._engine import MatchOptions, Timing, time_path
from usdretime.timing._matchers import METHODS, Matcher, matcher
from usdretime.timing._matching import DPResult, dp_correspondence
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import Stroke, as_drawn, divided, noise_kind
from usdretime.timing._features import features_agree

NUDGED_SHARE = 0.05
"""Doubtful when more than this share of the keys (and more than one) fell on one instant and were nudged apart."""

SQUEEZED_FRAMES = 1.0
"""Doubtful when the new range is shorter than this many frames while the old one was longer."""

UNMATCHED_SHARE = 0.5
"""Not a doubt of its own, a figure: the share of the sketch's moving span outside the first and last key
(the suites reach 0.34 with real 10 % early starts and overshoots, and what leaves more unmatched also
leaves dp's residual far above the noise, which is the doubt)."""

RESIDUAL_JITTERS = 20.0
"""Doubtful when dp's shape residual exceeds this many times the sketch's jitter (both as fractions of their curve's size)."""

RESIDUAL_FLOOR = 0.03
"""... and exceeds this fraction of the path's size (a quiet sketch's jitter is nearly zero)."""

DISAGREE_FRAMES = 3.0
"""Doubtful when dp was used for a small overrun (see SMALL_OVERRUN) and peaks, matching the same features,
places a key further from it than this many frames; or when peaks was used and dp, whose fit is not doubted and
leaves none of the sketch unmatched, places a key so far from it: in the accuracy suite the flat extrema and the
Int attribute, where peaks is 1.0-1.7 frames off on average and dp 0.08-0.15, reach 3.2-4.4 frames; every other
case of it and of the built-in demos at most 1.4."""

COMBINED_LEAN_FRAMES = 1.0
"""auto's combined result (peaks+dp: each matched feature timed by both, weighted by their expected errors) is doubted
when peaks and dp place a key more than DISAGREE_FRAMES apart and the combined result lies more than this many frames
(the accuracy bound's worst key) from dp's: it then stands on corner fits the shape contradicts. Where it lies with dp,
the corner fits' own errors said they were unreliable (a flat apex under jitter) and the disagreement is explained:
a camera dolly acted at its real speed reaches 3-11 frames between peaks and dp with its combined result within 0.2
of dp's; the accuracy and matching suites' combined results stay within 0.8 of dp's, with peaks and dp at most 1.4
apart; the ball acted 4-20 times slower than it is keyed, under jitter, reached 1.5-10 frames from dp's with peaks
and dp 3.8-97 apart (its worst keys 3.5-19 frames off)."""

SMALL_OVERRUN = 0.06
"""An overrun dp reports at an end of at most this fraction of the sketch is within what jitter can fake (3 %
seen per end); the matching suites' real early starts and overshoots are 9 % and more."""


COARSE_DOUBT_FRAMES = 1.0
"""Doubtful when the stroke's timing cannot be read finer than this many frames (``Stroke.resolution``; the warning
comes at ``stroke.COARSE_FRAMES``): a camera move acted at its real speed in whole pixels of a 100-200 px view, or
under 0.4 % jitter, reached 1.1-2.3 and was timed 1.4-8 frames off on average, most of those with no other warning."""


class DoubtfulResult(MatchError):
    """A timing its self-check doubts, refused (exit 1, nothing written): the message names every doubt."""

    def __init__(self, check: "SelfCheck") -> None:
        super().__init__(check.message() + "; or write it anyway with --accept-doubtful")
        self.check = check


@frozen_dataclass
class Doubt:
    """One check beyond its threshold: what looks wrong (with its figure) and what to try."""

    check: str
    what: str
    hint: str

    def line(self) -> str:
        return f"{self.what}; {self.hint}"


@frozen_dataclass
class SelfCheck:
    """The figures every check computed (name -> value) and the doubts among them."""

    figures: dict[str, float] = field(default_factory=dict)
    doubts: tuple[Doubt, ...] = ()

    @property
    def doubtful(self) -> bool:
        return bool(self.doubts)

    def message(self) -> str:
        """The refusal's one line: every doubt, then how to write it anyway."""
        return "the result looks wrong: " + " — ".join(d.line() for d in self.doubts)

    def lines(self) -> list[str]:
        """Each figure as ``name: value`` (for ``retime --check``)."""
        return [f"{k}: {v:.4g}" for k, v in self.figures.items()]


@frozen_dataclass(eq=False)
class _Checked:
    """What one self-check reads: the path, the stroke, the timing, the options it was matched with, and its matcher."""

    path: ProjectedPath
    stroke: Stroke
    timing: Timing
    options: MatchOptions
    kind: Matcher

    @property
    def own(self) -> bool:
        """Whether the timing is the matcher's own result, not a correspondence given to it."""
        return self.options.correspondence is None


Figures = dict[str, float]


def check_timing(path: ProjectedPath, stroke: Stroke, timing: Timing, options: MatchOptions, *, full: bool = True) -> SelfCheck:
    """The self-check of ``timing`` (what ``time_path`` gave for ``path`` and ``stroke``).

    ``full`` also runs the figures over the whole sketch (unmatched, dp's residual, peaks against dp):
    off for taps, a given correspondence and a partial range, whose sketch is not the whole path's.
    """
    c = _Checked(path, stroke, timing, options, matcher(timing.method))
    figures: Figures = {}
    doubts: list[Doubt] = []
    _check_keys(c, figures, doubts)
    if c.kind.motion:
        _check_motion(c, figures, doubts)
    if not full:
        return SelfCheck(figures, tuple(doubts))
    _coverage(c, figures)
    try:
        dp = dp_correspondence(path, stroke, options.threshold)
    except UsdRetimeError:
        return SelfCheck(figures, tuple(doubts))
    shape_doubted = _check_shape(c, dp, figures, doubts)
    overrun = max(float(dp.match.start), 1.0 - float(dp.match.end))
    figures["dp overrun"] = overrun
    reported = dp.match.extra() is not None  # an overrun beyond the end snap: dp left that part unmatched
    if "disagree" in c.kind.checks and c.own and reported and overrun <= SMALL_OVERRUN:
        _check_small_overrun(c, overrun, figures, doubts)
    if "off shape" in c.kind.checks and c.own and not reported and not shape_doubted:
        _check_off_shape(c, figures, doubts)
    combined = "readings apart" in c.kind.checks and c.own and not shape_doubted
    readings = _readings(path, stroke, options, c.kind.uses) if combined else {}
    if "jitter's length" in c.kind.checks and c.own and not shape_doubted:
        _check_other_length(c, dp, readings.get("dp") if combined else timing, figures, doubts)
    if combined and len(readings) == 2:
        _check_readings_apart(c, readings, figures, doubts)
    return SelfCheck(figures, tuple(doubts))


def _check_keys(c: _Checked, figures: Figures, doubts: list[Doubt]) -> None:
    """Keys nudged apart, and the new range squeezed below a frame."""
    timing = c.timing
    n = len(timing.new_key_times)
    nudged = len(timing.nudged)
    figures["nudged keys"] = float(nudged)
    if nudged > 1 and nudged > NUDGED_SHARE * n:
        doubts.append(Doubt(
            "nudged", f"{nudged} of {n} keys fell on one instant and were nudged apart",
            _try_matchers(timing, c.options, "another --threshold"),
        ))
    old_span = float(timing.old_key_times[-1] - timing.old_key_times[0])
    new_span = float(timing.new_key_times[-1] - timing.new_key_times[0])
    figures["new range (frames)"] = new_span
    if old_span > SQUEEZED_FRAMES and new_span < SQUEEZED_FRAMES:
        doubts.append(Doubt(
            "squeezed", f"the range {old_span:g} frames became {new_span:.3g}",
            _try_matchers(timing, c.options, "check the target (--point, --view)"),
        ))


def _check_motion(c: _Checked, figures: Figures, doubts: list[Doubt]) -> None:
    """How far the noise leaves each end of the motion (the warnings' figure), and the timing's resolution."""
    stroke, tcps = c.stroke, c.path.tcps
    if stroke.motion is not None:
        figures["start uncertain (frames)"] = stroke.motion.onset.uncertainty * tcps
        figures["end uncertain (frames)"] = stroke.motion.offset.uncertainty * tcps
    coarse = stroke.resolution * tcps
    figures["timing resolution (frames)"] = coarse
    if coarse > COARSE_DOUBT_FRAMES:
        doubts.append(Doubt(
            "coarse", f"at its typical speed the pen takes {coarse:.1f} frames to move as far as its noise "
            f"({noise_kind(stroke)}), so its timing cannot be read within a frame",
            "zoom the view in so the motion covers more of the screen, or use a steadier pen",
        ))


def _coverage(c: _Checked, figures: Figures) -> None:
    """How much of the sketch the keys span, and the share of its moving span left outside them."""
    stroke, seconds = c.stroke, c.timing.key_seconds
    duration = float(stroke.t[-1] - stroke.t[0])
    if duration > 0:  # the keys' sketch seconds lie within the sketch (with --fit the range is the old one, as asked)
        figures["range / sketch length"] = float(seconds[-1] - seconds[0]) / duration
    a, b = stroke.span
    moving = float(stroke.t[b] - stroke.t[a])
    if moving > 0:
        matched = min(float(seconds[-1]), float(stroke.t[b])) - max(float(seconds[0]), float(stroke.t[a]))
        figures["unmatched share"] = 1.0 - max(matched, 0.0) / moving


def _check_shape(c: _Checked, dp: DPResult, figures: Figures, doubts: list[Doubt]) -> bool:
    """dp's shape residual against the sketch's jitter; whether it is doubted."""
    size = diagonal(c.stroke.track)
    noise = c.stroke.jitter / size if size > 0 else 0.0
    residual = float(dp.match.residual)
    if noise > 0:
        figures["dp residual / jitter"] = residual / noise
    figures["dp residual"] = residual
    doubted = residual > RESIDUAL_FLOOR and residual > RESIDUAL_JITTERS * noise
    if doubted:
        doubts.append(Doubt(
            "residual", f"the sketch's shape stays {100 * residual:.1f}% of the path's size from it after alignment",
            "check the target and --view, or sketch the motion again",
        ))
    return doubted


def _check_small_overrun(c: _Checked, overrun: float, figures: Figures, doubts: list[Doubt]) -> None:
    """dp trimmed an overrun jitter can fake: peaks, matching the same features, against it."""
    disagree = _disagreement(c.path, c.stroke, c.options)
    if disagree is None:
        return
    figures["peaks vs dp (frames)"] = disagree
    if disagree > DISAGREE_FRAMES:
        doubts.append(Doubt(
            "disagree", f"dp trimmed a {100 * overrun:.0f}% overrun jitter can fake and places a key "
            f"{disagree:.1f} frames from where peaks does", "try --match peaks",
        ))


def _check_off_shape(c: _Checked, figures: Figures, doubts: list[Doubt]) -> None:
    """A peaks result against dp, which matches all of the sketch."""
    off = _off_shape(c.path, c.stroke, c.timing, c.options)
    if off is None:
        return
    figures["peaks vs dp (frames)"] = off
    if off > DISAGREE_FRAMES:
        doubts.append(Doubt(
            "off shape", f"peaks places a key {off:.1f} frames from where the sketch's shape puts it (dp, "
            "which matches all of the sketch within its noise)", _try_matchers(c.timing, c.options, "", ("auto", "dp")),
        ))


def _check_other_length(c: _Checked, dp: DPResult, first: Timing | None, figures: Figures, doubts: list[Doubt]) -> None:
    """dp's reading (``first``) against dp on the sketch's other length: without what the jitter adds, or, where dp's
    match took that, as drawn."""
    stroke = c.stroke
    on_divided = stroke.dividers and dp.shape is stroke.divided_shape
    second = _timed_as(c.path, as_drawn(stroke) if on_divided else divided(stroke), c.options, "dp")
    if first is None or second is None:
        return
    apart = _largest_gap(first, second)
    figures["dp vs dp without jitter's length (frames)"] = apart
    if apart > DISAGREE_FRAMES:
        doubts.append(Doubt(
            "jitter's length", f"dp places a key {apart:.1f} frames from where it does on the sketch's length "
            + ("as drawn, with what its jitter adds" if on_divided else "measured without what its jitter adds")
            + " (the pen is slow for its noise)",
            "act the motion faster, or zoom the view in so it covers more of the screen",
        ))


def _check_readings_apart(c: _Checked, readings: dict[str, Timing], figures: Figures, doubts: list[Doubt]) -> None:
    """A combined result's two readings, peaks' corner fits and dp's shape, and how far it leans from dp's."""
    apart = _largest_gap(readings["peaks"], readings["dp"])
    lean = _largest_gap(c.timing, readings["dp"])
    figures["peaks vs dp (frames)"] = apart
    figures["combined vs dp (frames)"] = lean
    if apart > DISAGREE_FRAMES and lean > COMBINED_LEAN_FRAMES:
        doubts.append(Doubt(
            "readings apart", f"peaks and dp, each reading the whole sketch, place a key {apart:.1f} frames "
            f"apart, and the combined result, {lean:.1f} frames from dp's, leans on peaks' corner fits there",
            "compare --match peaks and --match dp with --check, or act the motion again",
        ))


def _try_matchers(timing: Timing, options: MatchOptions, otherwise: str, only: tuple[str, ...] = METHODS) -> str:
    """What to try: the matchers among ``only`` but the one that just ran (the one asked for; under auto, auto and
    what it used: peaks, dp or both), then ``otherwise``."""
    ran = {options.method, *(matcher(timing.method).made_by if matcher(options.method).chooses else ())}
    others = [m for m in only if m not in ran]
    return "try " + ", or ".join(([f"--match {' or '.join(others)}"] if others else []) + ([otherwise] if otherwise else []))


def _readings(path: ProjectedPath, stroke: Stroke, options: MatchOptions, made_by: tuple[str, ...]) -> dict[str, Timing]:
    """The independent readings a combined result stands on (the matchers that made it, each where it can time the sketch)."""
    out: dict[str, Timing] = {}
    for method in made_by:
        got = _timed_as(path, stroke, options, method)
        if got is not None:
            out[method] = got
    return out


def _off_shape(path: ProjectedPath, stroke: Stroke, timing: Timing, options: MatchOptions) -> float | None:
    """Largest |peaks − dp| key time (frames) of a peaks timing, or None when dp cannot time the sketch."""
    dp = _timed_as(path, stroke, options, "dp")
    return None if dp is None else _largest_gap(timing, dp)


def _disagreement(path: ProjectedPath, stroke: Stroke, options: MatchOptions) -> float | None:
    """Largest |peaks − dp| key time (frames) when the features agree (peaks can match them), else None."""

    if not features_agree(path.features(options.threshold), stroke.features(options.threshold)):
        return None
    peaks = _timed_as(path, stroke, options, "peaks")
    dp = None if peaks is None else _timed_as(path, stroke, options, "dp")
    return None if peaks is None or dp is None else _largest_gap(peaks, dp)


def _timed_as(path: ProjectedPath, stroke: Stroke, options: MatchOptions, method: str) -> Timing | None:
    """The timing ``method`` gives (never as taps), or None when it cannot time the sketch."""
    try:
        return time_path(path, stroke, dataclasses.replace(options, method=method, taps=False))
    except MatchError:
        return None


def _largest_gap(a: Timing, b: Timing) -> float:
    """The largest |a − b| new key time (frames)."""
    return float(np.max(np.abs(a.new_key_times - b.new_key_times)))
