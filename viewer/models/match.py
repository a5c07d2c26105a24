"""MatchModel: method, threshold, the features on both curves (editable), and the Timing or what went wrong."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import UsdRetimeError
from usdretime.timing import add_feature, edited_correspondence, remove_feature
from usdretime.timing import DEFAULT_THRESHOLD
from usdretime.timing import AUTO, Reading, read_ends
from usdretime.timing import smooth
from usdretime.passes.retime import METHODS, project_path, sketch_stroke, time_keys
from usdretime.timing import check_timing
from usdretime.timing import MatchOptions
from usdretime.timing import matcher
from usdretime.viewer.models.readings import Readings, reading_of, stroke_words, value_words

BACKWARDS_ADVICE = "the stroke runs backwards, from the path's end to its start: draw it from marker 0 (the path's start)"


@frozen_dataclass(eq=False)
class MatchResult:
    """What the last match gave: the Timing (None on failure), the features on both curves, and the problem."""

    timing: Any  # usdretime.passes.retime.Timing | None
    path_features: tuple[Any, ...]  # the markers: the features as `usdretime peaks` numbers them (or as edited)
    sketch_features: tuple[Any, ...]
    error: str | None = None
    advice: str | None = None
    edited: bool = False
    seconds: float = 0.0  # how long the match took
    backwards: bool = False  # the stroke runs from the path's end to its start
    checked: bool = False  # the self-check (retime's, what a save runs) has run on this timing
    doubt: str | None = None  # what the self-check doubts, in its own words (None: nothing)
    readings: Readings | None = None  # both readings of an uncertain start or end (None: the take has one)

    @property
    def ok(self) -> bool:
        return self.timing is not None

    @property
    def doubtful(self) -> bool:
        return self.doubt is not None

    def counted(self) -> str:
        """The features matched, counted as ``usdretime peaks`` and ``retime`` count them: between start and end."""
        n = max(0, len(self.path_features) - 2)
        return f"matched {n} feature(s) between start and end (markers 0-{len(self.path_features) - 1})"


BACKWARDS_RATIO = 0.6  # the stroke is backwards when reversed it lies this much closer to the path than as drawn


def _resampled(xy: np.ndarray, n: int = 64) -> np.ndarray:
    """``n`` points evenly spaced along a curve, in its own box (centred, longest side 1): only the shape counts."""
    xy = np.asarray(xy, dtype=np.float64)[:, :2]
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return np.zeros((n, 2))
    u = np.linspace(0.0, s[-1], n)
    out = np.column_stack([np.interp(u, s, xy[:, 0]), np.interp(u, s, xy[:, 1])])
    lo, hi = out.min(axis=0), out.max(axis=0)
    return (out - (lo + hi) / 2) / max(float(np.max(hi - lo)), 1e-12)


def runs_backwards(path_xy: np.ndarray, sketch_xy: np.ndarray) -> bool:
    """Whether a stroke runs against the path's direction: reversed, its shape lies much closer to the path's
    (a closed loop, the same either way, is never called backwards)."""
    if len(path_xy) < 2 or len(sketch_xy) < 2:
        return False
    p, k = _resampled(path_xy), _resampled(sketch_xy)
    forward = float(np.mean(np.hypot(*(p - k).T)))
    reverse = float(np.mean(np.hypot(*(p - k[::-1]).T)))
    return reverse < BACKWARDS_RATIO * forward


def warm_up() -> None:
    """Pay, once the first frame is up, what the first take would pay on top of any other: a first run of the
    start/end fit on a small stroke (its arrays' first allocation and numpy's first calls)."""
    from usdretime.timing import fit_motion

    t = np.linspace(0.0, 1.0, 120)
    fit_motion(t, np.column_stack([np.clip(t - 0.2, 0.0, None) ** 2, np.zeros_like(t)]))


def available_methods() -> tuple[str, ...]:
    """The matching methods the core offers (``usdretime.passes.retime.METHODS``); a new MatchModel uses the first."""
    return tuple(METHODS)


class MatchModel:
    """Method, threshold and feature edits; ``compute`` runs the core's ``time_keys`` (pure, no writes)."""

    def __init__(self, method: str | None = None, threshold: float | None = None) -> None:
        self.method = method or available_methods()[0]
        self.threshold = DEFAULT_THRESHOLD if threshold is None else float(threshold)
        self.path_edit: list[Any] | None = None  # user-edited feature lists (None: found automatically)
        self.sketch_edit: list[Any] | None = None
        self.result: MatchResult | None = None
        self._prepared: Any = None  # (projected path, stroke, match options, full check) of the last timing
        self.other_reading = False  # an uncertain start or end is read the other way (the CLI's --start/--end it names)
        self._other: Any = None  # times the other reading of the last timing, while it is pending

    def reset_edits(self) -> None:
        self.path_edit = self.sketch_edit = None

    def curves(self, path: Any, view: Any, sketch: Any) -> tuple[np.ndarray, np.ndarray]:
        """The two curves features live on: the projected path and the smoothed sketch (as the core uses them)."""
        return view.project(path.positions), smooth(sketch.t, sketch.xy)

    def compute(self, path: Any, view: Any, sketch: Any, tcps: float, options: Any = None) -> MatchResult:
        """Match ``sketch`` to ``path`` in ``view``; a mismatch is a result that says what differs, not an exception."""
        t0 = time.perf_counter()
        edited = self.path_edit is not None or self.sketch_edit is not None
        pf: Sequence[Any] = self.path_edit or ()
        sf: Sequence[Any] = self.sketch_edit or ()
        self._prepared = None
        self._other = None
        backwards = False
        try:
            # the path projected and the stroke prepared (smoothed, its features found) once, for the markers and the
            # match alike: the features are the ones `usdretime peaks` prints and the engine matches
            projected = project_path(path, view, tcps)
            pf = self.path_edit if self.path_edit is not None else projected.features(self.threshold)
            # an edited match is of the pen's positions: a sketch without them is not read as taps (positions zeros)
            # but refused, as time_keys refuses it with a correspondence
            stroke = sketch_stroke(sketch, view, taps=False if edited else None)
            backwards = runs_backwards(np.asarray(projected.positions), np.asarray(sketch.xy))
            sf = self.sketch_edit if self.sketch_edit is not None else stroke.features(self.threshold)
            corr = edited_correspondence(pf, sf) if edited else None  # the CLI's --path-peaks/--sketch-peaks way
            def timed(start: Reading = AUTO, end: Reading = AUTO) -> Any:
                return time_keys(path, view, sketch, tcps=tcps, method=self.method, threshold=self.threshold, correspondence=corr,
                                 shaping=options, prepared=(projected, stroke), start=start, end=end)

            timing = timed()
            readings = self._readings(timing, timed, projected, stroke) if timing.other_ends else None
            if readings is not None and readings.pending:
                self._other = lambda: timed(**reading_of(True, readings.ends))
        except UsdRetimeError as e:
            advice = BACKWARDS_ADVICE if backwards else _advice(pf, sf)
            self.result = MatchResult(None, tuple(pf), tuple(sf), str(e), advice, edited, time.perf_counter() - t0, backwards)
            return self.result
        # the markers are the features as `usdretime peaks` numbers them (dp and auto also pin every key in the
        # correspondence; keys are drawn as keys, not numbered)
        # the self-check reads the stroke as the timing in use did (its ends as read for this path, or as chosen)
        ends = reading_of(readings is not None and readings.other_in_use, readings.ends if readings else ())
        self._prepared = (projected, read_ends(projected, stroke, ends["start"], ends["end"]),
                          MatchOptions(method=self.method, threshold=self.threshold, correspondence=corr),
                          not (options is not None and options.active()) and corr is None)
        chosen = readings.chosen if readings is not None else timing
        self.result = MatchResult(chosen, tuple(pf), tuple(sf), None, None, edited, time.perf_counter() - t0, backwards,
                                  readings=readings)
        return self.result

    def _readings(self, timing: Any, timed: Any, projected: Any, stroke: Any) -> Readings:
        """Both readings of a timing with uncertain ends: as timed, and retimed with the values ``other_ends`` names
        (what ``retime --check`` prints for each). The other is timed now only when it is the one in use; else it is
        pending (``complete_readings``), so that a pen-up pays for one timing before its preview."""
        ends = tuple(timing.other_ends)
        names = tuple(end for end, _ in ends)
        rd = Readings(ends, timing, None, stroke_words(read_ends(projected, stroke), names),
                      "; ".join(value_words(end, value) for end, value in ends), self.other_reading, pending=True)
        return _timed_other(rd, lambda: timed(**reading_of(True, ends))) if self.other_reading else rd

    def complete_readings(self) -> bool:
        """Time the pending other reading of the current timing (after its preview is up, as the check); True when it
        ran now."""
        r = self.result
        if r is None or r.readings is None or not r.readings.pending or self._other is None:
            return False
        self.result = replace(r, readings=_timed_other(r.readings, self._other))
        self._other = None
        return True

    def reading(self) -> dict[str, Reading]:
        """``retime``'s ``start`` and ``end`` for the timing in use (what S saves): auto, or the other reading's."""
        r = self.result
        rd = r.readings if r is not None else None
        return reading_of(rd is not None and rd.other_in_use, rd.ends if rd is not None else ())

    def check(self) -> MatchResult | None:
        """Run retime's self-check (what S runs before writing) on the current timing, once; the result says the doubt.

        Kept out of ``compute``, which runs at pen-up before the preview: the check matches again.
        """
        r = self.result
        if r is None or not r.ok or r.checked or self._prepared is None:
            return r
        projected, stroke, match, full = self._prepared
        chk = check_timing(projected, stroke, r.timing, match, full=full and matcher(r.timing.method).whole_sketch)
        self.result = replace(r, checked=True, doubt=chk.message() if chk.doubtful else None)
        return self.result

    # -- peak editing (the paper's section 5), through the core's usdretime.timing._editing ----------------
    def _lists(self) -> tuple[list[Any], list[Any]]:
        r = self.result
        pf = list(self.path_edit if self.path_edit is not None else (r.path_features if r else ()))
        sf = list(self.sketch_edit if self.sketch_edit is not None else (r.sketch_features if r else ()))
        return pf, sf

    def remove(self, curve: str, number: int) -> None:
        """Remove feature ``number`` (numbered as ``usdretime peaks`` prints them) from "path" or "sketch"."""
        self._set(curve, remove_feature(self._lists()[curve == "sketch"], number, CURVE_NAMES[curve]))

    def add(self, curve: str, index: int, xy: np.ndarray) -> None:
        """Add a feature at sample ``index`` of ``curve`` (its points ``xy``), kept in order along the curve."""
        self._set(curve, add_feature(xy, self._lists()[curve == "sketch"], index, CURVE_NAMES[curve]))

    def _set(self, curve: str, features: list[Any]) -> None:
        pf, sf = self._lists()
        self.path_edit, self.sketch_edit = (features, sf) if curve == "path" else (pf, features)


def _timed_other(rd: Readings, timed: Any) -> Readings:
    """``rd`` with its other reading timed by ``timed()``, or its refusal kept (not raised)."""
    try:
        return replace(rd, other=timed(), pending=False)
    except UsdRetimeError as e:
        return replace(rd, refused=str(e), pending=False)


CURVE_NAMES = {"path": "the motion path", "sketch": "the sketch"}


def _advice(pf: Sequence[Any], sf: Sequence[Any]) -> str:
    """What to do about a mismatch, in the words of the markers on screen."""
    if len(pf) != len(sf):
        more = "sketch" if len(sf) > len(pf) else "motion path"
        return (
            f"{len(pf) - 2} peak(s) on the path, {len(sf) - 2} on the sketch: click a marker on the {more} to "
            "remove it, click the other curve to add one, or change the threshold ([ and ])"
        )
    for i, (a, b) in enumerate(zip(pf, sf)):
        if not set(a.kinds) & set(b.kinds):
            return f"marker {i} is a {a.kind} on the path but a {b.kind} on the sketch: sketch the same shape, or edit the markers"
    return "edit the markers or change the threshold"
