"""Correspondences beyond peaks: the dp matcher's anchors, and ``--match auto``'s choice with its reason.

A dp correspondence keeps the paper's model — matched points on both curves, arclength mapped per
segment between them — but finds the sketch's points by shape (:mod:`usdretime.timing._dp`) instead of
asking the sketch to have the same peaks. Its anchors are the path's own features plus the keys (so every key is placed by the dense match,
not only by proportion).

``auto`` decides from what can be computed without the answer: whether the features agree in
count and kind, whether the sketch overruns the path's ends, and whether every matched peak sits
where the shape match (dp) puts it — a wobble or a tilt moves a peak away from there. When they
agree it uses both: the two time a feature from different evidence with different errors. Peaks
times a turn by where two line fits through the raw samples meet, which the hand's slow wobble
does not move but the sensor's jitter does (more, the shallower the turn); dp times a key by where
the shape puts it, which averages the jitter away but reads the wobble's slide along the stroke
as time. So each feature key takes both times weighted by their expected errors (the corner fit's
standard error from the jitter; the alignment's residual over the pen's speed there), and keys
between features keep dp's placement, which finds each by shape rather than spacing it by
arclength between features.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing._order import median  # np.median's value without the numpy.ma import
from usdretime.timing._curve import diagonal, interp_rows, rising
from usdretime.timing._dp import DPMatch, match_dp
from usdretime.timing._features import Correspondence, Feature, features_agree, match_peaks
from usdretime.timing._mapping import Corners, feature_times, map_keys
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import END_SNAP, SPEED_WINDOW, Shape, Stroke

from usdretime.timing._matchers import COMBINED as COMBINED  # the method a combined result records

AUTO_DRIFT = 0.01
"""auto takes dp when a matched peak lies further than this fraction of the sketch from where dp puts it.

Peaks place features exactly where the pen turns; but a wobble that moves a flat extremum, or a
tilt that moves every one, puts a peak where the shape does not agree — dp is then the safer bet."""


FEATURELESS_APART_FRAMES = 3.0
"""On a path with no feature above the threshold auto keeps peaks (the keys spaced by arclength between the sketch's
ends) unless dp, matching the whole shape, places a key more than this many frames from it: the self-check's bound
for peaks against dp (``check.DISAGREE_FRAMES``), beyond which it doubts such a peaks result. A joint of a 50 s
clip keyed every frame, its wiggles all below the threshold on a 15 m walk, reached 11 frames there (dp 0.2 frame
off on average); the accuracy and matching suites' featureless strokes stay under it."""


@frozen_dataclass
class Choice:
    """What matched the curves and why: the correspondence, and one sentence the output prints."""

    correspondence: Correspondence
    method: str  # peaks, dp, or peaks+dp (auto's combination: dp's anchors, matched features timed by both)
    reason: str
    notes: tuple[str, ...] = ()
    seconds: np.ndarray | None = None  # sub-sample sketch time of each sketch feature, when the matcher knows it


def sketch_index_at(sketch_s: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The sketch sample index nearest to each normalized arclength ``s`` (never going back)."""
    i = np.clip(np.searchsorted(sketch_s, s, side="left"), 1, len(sketch_s) - 1)
    nearer_left = (s - sketch_s[i - 1]) <= (sketch_s[i] - s)
    return np.maximum.accumulate(np.where(nearer_left, i - 1, i))


@frozen_dataclass(eq=False)
class DPResult:
    """A dp correspondence, the dense match behind it and the sub-sample sketch time of each anchor."""

    correspondence: Correspondence
    match: DPMatch
    seconds: np.ndarray
    shape: Shape  # the track dp matched (the stroke's own, one smoothed wider: Stroke.wider_shape, or Stroke.divided_shape)


END_NOISE = 4.0
"""An end of the sketch left unmatched by dp is an overrun only beyond this many deviations of the sketch's
own noise there (see end_tolerance)."""


def end_tolerance(path: ProjectedPath, stroke: Stroke, m: DPMatch, shape: Shape) -> tuple[float, float]:
    """How much of the sketch (normalized arclength) dp may leave unmatched at its start and at its end and still
    have used it all.

    Where dp puts the path's ends on the sketch is uncertain by the sketch's misfit to the path after
    alignment (dp's residual, which carries the hand's wobble) and by its sensor jitter; an unmatched end
    within END_NOISE of those is noise, not drawing beyond the path (and at least END_SNAP). So is an unmatched
    end that stays within END_NOISE of them in *distance* from where dp put the path's end, however much arclength
    it holds: a pen easing in or out over a second or two adds its jitter to the length of the stroke sample by
    sample (on the built-in lyrics, eased in over 2 s: 2-4 % of the stroke's length, read as drawing before the path).
    """
    track, span_arclength, sp = shape.track, shape.span_arclength, shape.span_normalized
    length = float(span_arclength[-1])
    if length <= 0:
        return END_SNAP, END_SNAP
    misfit = m.residual * diagonal(path.positions) / max(float(path.arclength[-1]), 1e-300)
    base = max(END_SNAP, END_NOISE * (misfit + stroke.jitter / length))
    a, b = stroke.span
    part = track[a : b + 1]
    reach = END_NOISE * (stroke.jitter + m.residual * diagonal(part))  # in the sketch's units
    out = []
    for unmatched, at, extent in ((sp <= m.start, m.start, m.start), (sp >= m.end, m.end, 1.0 - m.end)):
        end = interp_rows(at, sp, part)
        far = float(np.max(np.linalg.norm(part[unmatched] - end, axis=1))) if unmatched.any() else 0.0
        out.append(max(base, extent + 1e-12) if far <= reach else base)
    return out[0], out[1]


def _match_shape(path: ProjectedPath, stroke: Stroke, shape: Shape) -> DPMatch:
    """dp's match of the path to one track of the stroke's moving span, with the end tolerance its noise allows."""
    a, b = stroke.span
    m = match_dp(path.positions, shape.track[a : b + 1], lengths=(path.arclength, shape.span_arclength))
    return replace(m, snap=end_tolerance(path, stroke, m, shape))


def dp_correspondence(path: ProjectedPath, stroke: Stroke, threshold: float) -> DPResult:
    """The path's features and keys with their dp-matched sketch samples and sub-sample sketch times.

    Only the stroke's moving span is matched by shape (a resting hand drifts, and that drift is not
    drawing); each sketch feature's time is when the pen reaches the matched arclength. Computed once per
    stroke, path and threshold (``Stroke.matched``).
    """
    return stroke.matched("dp", path, threshold, lambda: _dp_correspondence(path, stroke, threshold))


def _dp_correspondence(path: ProjectedPath, stroke: Stroke, threshold: float) -> DPResult:
    shape = stroke.shape
    m = _match_shape(path, stroke, shape)
    # an overrun that the track smoothed over the noise's time does not show is the length the jitter added, more
    # where the pen is slower (see Stroke.wider_shape): on the 480-frame dolly acted in 25-50 % of its length, dp read
    # 3-7 % overruns at the ends of the usual track, trimmed them, and put the keys 7-11 frames off on average (half
    # of them with nothing said); matched on the wider track they land within 0.2-0.5 frame. A real overrun shows on
    # both tracks, and a stroke whose own track dp uses all of is matched once (the suites' numbers are unchanged)
    wider = stroke.wider_shape if m.extra() is not None else None
    if wider is not None:
        m_wide = _match_shape(path, stroke, wider)
        if m_wide.extra() is None:
            shape, m = wider, m_wide
    # where the pen is slow for its noise the jitter piles length up and the shape resampled by it bends; on the length
    # measured with dividers it fits the path closer, and dp takes that match inside the span (see _divided_match)
    divided = _divided_match(path, stroke, shape, m)
    if divided is not None:
        shape, m = stroke.divided_shape, divided[0]
    a, b = stroke.span
    sp = shape.span_normalized
    ps = path.normalized
    by_index: dict[int, Feature] = {f.index: f for f in path.features(threshold)}
    for i in path.key_index:
        i = int(i)
        if i not in by_index:
            by_index[i] = Feature(i, ("key",), float(ps[i]))
    path_feats = [by_index[i] for i in sorted(by_index)]
    target = m.sketch_at(np.array([f.s for f in path_feats]))
    if divided is not None:  # the path's ends where the match on the track's own length puts them
        target[[0, -1]] = _carried(divided[1], divided[2], shape, stroke, np.array([path_feats[0].s, path_feats[-1].s]))
    idx = a + sketch_index_at(sp, target)
    # ends the sketch does not overrun are its own ends, so map_keys trims the performer's rests there
    if target[0] <= m.snap[0]:
        idx[0] = 0
    if target[-1] >= 1.0 - m.snap[1]:
        idx[-1] = len(stroke) - 1
    idx = np.maximum.accumulate(idx)
    ss = stroke.normalized
    sketch_feats = tuple(Feature(int(j), ("dp",), float(ss[j])) for j in idx)  # found by shape, not a peak of its own
    corr = Correspondence(tuple(path_feats), sketch_feats, "dp")
    t = stroke.t[a : b + 1]
    keep = rising(sp)
    seconds = np.interp(target, sp[keep], t[keep])
    seconds[[0, -1]] = stroke.t[idx[[0, -1]]]  # ends: map_keys' rest trimming
    return DPResult(corr, m, np.maximum.accumulate(seconds), shape)


DIVIDED_RESIDUAL_SHARE = 0.8
"""dp matches the moving span on its length measured with dividers (``Stroke.divided_shape``) where the shape so
resampled lies closer to the path than this share of its residual on the track's own length. The ball acted over
5-10 s under 0.05-0.1 % jitter reaches 0.51-0.76 there and lands closer (its worst key 1.3 frames off at 1,000 Hz on
its own length, 0.4-0.7 on the divided one); the accuracy and matching suites' strokes reach 0.69, and at 0.8 every
case of them holds or improves its mean key error."""


def _divided_match(path: ProjectedPath, stroke: Stroke, shape: Shape, m: DPMatch) -> tuple[DPMatch, DPMatch, Shape] | None:
    """dp's match on the length measured with dividers, with the match and track it replaces, where it fits the path's
    shape clearly closer than ``m`` on ``shape`` (DIVIDED_RESIDUAL_SHARE); None where it does not, or may not be tried."""
    if not stroke.dividers or not stroke.jitter > 0:
        return None
    divided = stroke.divided_shape
    if float(divided.span_arclength[-1]) == float(shape.span_arclength[-1]):
        return None  # no length to take away: the same match
    m_div = _match_shape(path, stroke, divided)
    return (m_div, m, shape) if m_div.residual < DIVIDED_RESIDUAL_SHARE * m.residual else None


def _carried(m: DPMatch, shape: Shape, onto: Shape, stroke: Stroke, s: np.ndarray) -> np.ndarray:
    """Where ``m`` (on ``shape``'s arclength) puts path arclengths ``s`` on the sketch, as normalized arclength of ``onto``:
    the same sketch instants. The ends stay where the match on the track's own length puts them: the length measured
    with dividers differs most where the pen creeps in and out, and an early start read on it moves the whole take
    (the looping path drawn early and over, tilted: every key 1.3 frames late)."""
    a, b = stroke.span
    t = stroke.t[a : b + 1]
    sp, to = shape.span_normalized, onto.span_normalized
    k1, k2 = rising(sp), rising(to)
    return np.interp(np.interp(m.sketch_at(s), sp[k1], t[k1]), t[k2], to[k2])


def match_by_peaks(path: ProjectedPath, stroke: Stroke, threshold: float) -> Choice:
    """``--match peaks``: the curves' features in order (usdretime.timing._features.match_peaks)."""
    corr = match_peaks(path.features(threshold), stroke.features(threshold), threshold=threshold)
    return Choice(corr, "peaks", "asked for --match peaks")


def _dp_choice(path: ProjectedPath, stroke: Stroke, threshold: float) -> tuple[DPResult, tuple[str, ...], str]:
    """dp's result for the pair, its notes (an overrun it left unmatched) and its rotation, as the reasons print it."""
    res = dp_correspondence(path, stroke, threshold)
    m = res.match
    return res, ((m.extra(),) if m.extra() else ()), f"rotation {m.align.angle_deg:+.1f}°"


def match_by_dp(path: ProjectedPath, stroke: Stroke, threshold: float) -> Choice:
    """``--match dp``: the sketch's shape matched to the path's (:func:`dp_correspondence`)."""
    res, notes, rotation = _dp_choice(path, stroke, threshold)
    return Choice(res.correspondence, "dp", f"asked for --match dp ({rotation})", notes, res.seconds)


def match_auto(path: ProjectedPath, stroke: Stroke, threshold: float) -> Choice:
    """``--match auto``: dp where the features disagree, the sketch overruns the path, a peak drifts from where the
    shape puts it or a featureless path's arclength spacing strays from the shape; else peaks and dp combined."""
    res, notes, rotation = _dp_choice(path, stroke, threshold)
    dp, m, secs = res.correspondence, res.match, res.seconds
    pf, sf = path.features(threshold), stroke.features(threshold)
    if not features_agree(pf, sf):
        why = _disagreement(pf, sf)
        return Choice(dp, "dp", f"auto chose dp: {why} (threshold {threshold:g}; {rotation})", notes, secs)
    if m.extra():
        return Choice(dp, "dp", f"auto chose dp: {m.extra()} ({rotation})", notes, secs)
    peaks = match_peaks(pf, sf, threshold=threshold)
    worst, at = peak_drift(stroke, peaks, res)
    if worst > AUTO_DRIFT:
        return Choice(
            dp,
            "dp",
            f"auto chose dp: the {len(pf) - 2} feature(s) agree in kind, but the sketch's feature {at} lies "
            f"{100 * worst:.1f}% of its length from where its shape puts that point of the path ({rotation})",
            notes,
            secs,
        )
    agree = f"both curves have {len(pf) - 2} feature(s) agreeing in kind, each within {100 * worst:.1f}% of where the shapes match"
    if len(pf) == 2:  # no feature to weigh: peaks maps arclength between the ends, dp the whole shape
        apart = _featureless_gap(path, stroke, peaks, res)
        if apart > FEATURELESS_APART_FRAMES:
            return Choice(
                dp,
                "dp",
                f"auto chose dp: the path has no feature above the threshold, and spacing the keys by arclength "
                f"alone puts one {apart:.1f} frames from where the sketch's shape puts it ({rotation})",
                notes,
                secs,
            )
        return Choice(peaks, "peaks", f"auto chose peaks: {agree} ({rotation})")
    both = combine(path, stroke, peaks, res)
    return Choice(
        both.correspondence,
        COMBINED,
        f"auto combined peaks and dp: {agree}, so each is timed by both, weighted by expected error (corner fit "
        f"±{both.typical(both.corner_sigma)} from the pen's jitter, shape ±{both.typical(both.shape_sigma)} from "
        f"dp's residual), and dp places the keys between ({rotation})",
        notes,
        both.seconds,
    )


@frozen_dataclass(eq=False)
class Combined:
    """auto's correspondence when the features agree: dp's anchors, each matched feature timed by both matchers."""

    correspondence: Correspondence
    seconds: np.ndarray  # sub-sample sketch time of every anchor
    corner_sigma: np.ndarray  # expected error (seconds) of peaks' corner fit at each matched inner feature
    shape_sigma: np.ndarray  # expected error (seconds) of dp's time there
    weight: np.ndarray  # the corner fit's share of each of those times

    @staticmethod
    def typical(sigma: np.ndarray) -> str:
        """The median of the finite errors, in milliseconds, for the reason line."""
        ok = sigma[np.isfinite(sigma)]
        return f"{1000 * float(median(ok)):.1f} ms" if len(ok) else "∞"


def combine(path: ProjectedPath, stroke: Stroke, peaks: Correspondence, dp: DPResult) -> Combined:
    """dp's correspondence with each matched peak's time the inverse-variance mean of its corner fit and dp's time.

    The two errors come from different noise (jitter for the corner fit, wobble for the shape), so
    the weighted mean is expected to be closer than either; a feature whose corner could not be
    fitted keeps dp's time.
    """
    t = stroke.t
    corners = feature_times(stroke, list(peaks.sketch))
    at = {f.index: j for j, f in enumerate(dp.correspondence.path)}
    pairs = [(k, at[f.index]) for k, f in enumerate(peaks.path) if 0 < k < len(peaks.path) - 1 and f.index in at]
    ks = np.array([k for k, _ in pairs], dtype=np.int64)
    js = np.array([j for _, j in pairs], dtype=np.int64)
    seconds = dp.seconds.copy()
    corner = np.asarray(corners.sigma, dtype=np.float64)[ks] if corners.sigma is not None else np.full(len(ks), np.inf)
    shape = shape_sigma(path, stroke, dp.match, dp.shape, seconds[js])
    c2, s2 = corner**2, shape**2
    with np.errstate(invalid="ignore"):
        w = np.where(np.isinf(corner), 0.0, np.where(np.isinf(shape), 1.0, s2 / np.maximum(c2 + s2, 1e-300)))
    seconds[js] = w * corners.seconds[ks] + (1.0 - w) * seconds[js]
    seconds = np.maximum.accumulate(seconds)
    # the record: each combined feature is the sketch sample nearest its time, of the peak's kind
    ss = stroke.normalized
    sketch = list(dp.correspondence.sketch)
    for k, j in pairs:
        i = int(np.clip(np.searchsorted(t, seconds[j]), 0, len(t) - 1))
        if i > 0 and seconds[j] - t[i - 1] < t[i] - seconds[j]:
            i -= 1
        sketch[j] = Feature(i, peaks.sketch[k].kinds, float(ss[i]))
    index = np.maximum.accumulate([f.index for f in sketch])
    sketch = [f if f.index == i else Feature(int(i), f.kinds, float(ss[i])) for f, i in zip(sketch, index)]
    corr = Correspondence(dp.correspondence.path, tuple(sketch), COMBINED)
    return Combined(corr, seconds, corner, shape, w)


def shape_sigma(path: ProjectedPath, stroke: Stroke, m: DPMatch, shape: Shape, when: np.ndarray) -> np.ndarray:
    """Expected error (seconds) of dp's time for a point the pen passes at ``when``: the shape residual over the pen's speed.

    After alignment the sketch still sits off the path by about the residual; the part of that
    offset along the stroke moves where the shape puts a key, which the pen's speed on either side
    of the key turns into time.
    """
    t = stroke.t
    path_len = float(path.arclength[-1])
    sketch_len = float(shape.span_arclength[-1]) * max(m.end - m.start, 0.0)
    offset = m.residual * diagonal(path.positions) / max(path_len, 1e-300) * sketch_len  # sketch units
    s = stroke.arclength
    before = (np.interp(when, t, s) - np.interp(when - SPEED_WINDOW, t, s)) / SPEED_WINDOW
    after = (np.interp(when + SPEED_WINDOW, t, s) - np.interp(when, t, s)) / SPEED_WINDOW
    with np.errstate(divide="ignore"):
        return offset * np.sqrt(0.5 * (1.0 / before**2 + 1.0 / after**2))


def peak_drift(stroke: Stroke, peaks: Correspondence, dp: DPResult) -> tuple[float, int]:
    """Largest distance (fraction of the sketch's arclength) between a peak's sketch feature and where dp puts it; and which.

    Arclength the pen gathers while resting does not count (as in map_keys): where in a dwell the
    jitter puts a feature is not a disagreement about the shape.
    """
    a, b = stroke.span
    sp = stroke.span_normalized
    where = dp.match.sketch_at(np.array([f.s for f in peaks.path]))
    got = sp[np.clip(np.array([f.index for f in peaks.sketch]) - a, 0, b - a)]
    still = stroke.still[a : b + 1]
    still = (still - still[0]) / (still[-1] - still[0]) if still[-1] > still[0] else np.linspace(0.0, 1.0, len(still))
    keep = rising(sp)
    shape_sp = dp.shape.span_normalized  # dp's place is along the track it matched
    shape_keep = rising(shape_sp)
    where, got = np.interp(where, shape_sp[shape_keep], still[shape_keep]), np.interp(got, sp[keep], still[keep])
    gap = np.abs(got - where)[1:-1]
    if not len(gap):
        return 0.0, 0
    k = int(np.argmax(gap))
    return float(gap[k]), k + 1


def _featureless_gap(path: ProjectedPath, stroke: Stroke, peaks: Correspondence, dp: DPResult) -> float:
    """The largest gap (frames) between the key times of a featureless peaks match and of dp's."""
    by_length = map_keys(path, stroke, peaks, feature_times(stroke, list(peaks.sketch))).seconds
    by_shape = map_keys(path, stroke, dp.correspondence, Corners.times_only(dp.seconds, stroke.raw.shape[1])).seconds
    return float(np.max(np.abs(by_length - by_shape))) * path.tcps


def _disagreement(pf: Sequence[Feature], sf: Sequence[Feature]) -> str:
    if len(pf) != len(sf):
        return f"the motion path has {len(pf) - 2} feature(s) but the sketch has {len(sf) - 2}"
    i = next(i for i, (a, b) in enumerate(zip(pf, sf)) if not set(a.kinds) & set(b.kinds))
    return f"feature {i} is a {pf[i].kind} on the path but a {sf[i].kind} on the sketch"
