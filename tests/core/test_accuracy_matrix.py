"""Accuracy by how the performance starts and ends: slow in, slow out, rests, abrupt starts.

Each built-in shot is acted out with its own intended timing by the synthetic performer
(``usdretime.synth.perform``, seeded, with the accuracy suite's hand: wobble, jitter, 120 Hz), starting
{at once, easing in, after a rest at once, after a rest easing in} and ending {at once, easing out,
easing out then resting}. The eases are cosine, smoothstep and minimum-jerk ramps of speed over the first
and last quarter (one per seed), none of them the onset estimator's own power-law family; the ball's and the
character's eased cells are acted again with a logistic ramp, no power of time at all, a shape nothing was fitted on.
The truth is when the eased pen really reaches each key (``Ease.key_times``).

Where the shot's first (or last) keys are a hold (the walk, the lyrics), a rest before (after) the performance
is one stillness with the hold: nothing the pen does tells where the rest ends and the hold begins, and the
tool times the whole stillness as the hold (README, "Where the motion starts and ends"). The truth there is
the hold lengthened by the rest, the keys after it moved by the rest's length; every other key keeps its eased time.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from ceilings import SEED_SETS, Measure, check, of_auto, of_errors, params
from support import HAND, perform_on

from usdretime.errors import MatchError
from usdretime.passes.retime import retime
from usdretime.shots import build_shot
from usdretime.synth import Ease
from usdretime.usd.motion import motion_path
from usdretime.usd.stage import open_stage

SHOTS = ("ball", "character", "lyrics", "walk")
EASES = ("cosine", "smoothstep", "minimum-jerk")  # one per seed, start and end shifted by one
STARTS = {"moves at once": (0.0, False), "eases in": (0.0, True), "rest then at once": (0.4, False), "rest then eases in": (0.3, True)}
ENDS = {"stops at once": (0.0, False), "eases out": (0.0, True), "eases out then rests": (0.4, True)}
MEAN_BOUND, WORST_BOUND = 0.3, 1.0  # frames


def _performance(shot: str, start: str, end: str, seed: int, directory, shape: str | None = None):
    """The shot's stage and target, a seeded eased performance of its intended timing, and the true key times; the
    eases rotate through EASES by seed, or are all ``shape``."""
    info = build_shot(shot, directory)
    stage = open_stage(info.file)
    (lead_in, ease_in), (lead_out, ease_out) = STARTS[start], ENDS[end]
    shape_in, shape_out = (shape, shape) if shape else (EASES[seed % 3], EASES[(seed + 1) % 3])
    ease = Ease(shape_in if ease_in else "at once", shape_out if ease_out else "at once")
    new = np.asarray(info.new_times, dtype=np.float64)
    sk = perform_on(stage, info.target, info.view, new, seed=seed, lead_in=lead_in, lead_out=lead_out, ease=ease, **HAND)
    truth = ease.key_times(new)
    fps = stage.GetTimeCodesPerSecond()
    return stage, info, sk, _rest_into_end_holds(truth, motion_path(stage, info.target), lead_in * fps, lead_out * fps)


def _end_hold(key_positions: np.ndarray, first: bool) -> int:
    """How many keys after the first (before the last) sit where it does: 0 when the shot starts (ends) moving.

    The shots' holds are keys at one position with the path still between (none of these shots loops between
    two keys at one place)."""
    pos = key_positions if first else key_positions[::-1]
    same = np.linalg.norm(pos - pos[0], axis=1) <= 1e-9 * max(float(np.ptp(key_positions, axis=0).max()), 1.0)
    return int(np.argmin(same)) - 1 if not same.all() else len(pos) - 1


def _rest_into_end_holds(truth: np.ndarray, path, lead_in: float, lead_out: float) -> np.ndarray:
    """The true key times (frames) when a rest beside an end hold is one stillness with it (see the module docstring)."""
    out, old = truth.copy(), np.asarray(path.key_times, dtype=np.float64)
    j = _end_hold(path.key_positions, first=True)
    if j and lead_in:
        out[j + 1 :] += lead_in
        out[: j + 1] = out[0] + (old[: j + 1] - old[0]) / (old[j] - old[0]) * (out[j] + lead_in - out[0])
    i = len(out) - 1 - _end_hold(path.key_positions, first=False)
    if i < len(out) - 1 and lead_out:
        out[i:] = out[i] + (old[i:] - old[i]) / (old[-1] - old[i]) * (out[-1] + lead_out - out[i])
    return out


def _errors(
    shot: str, start: str, end: str, method: str, directory, seeds: tuple[int, ...] = SEED_SETS["tuning"], shape: str | None = None
) -> np.ndarray:
    """|new key time − true| (frames) of every key over the seeds; inf for every key of a refused performance."""
    out = []
    for seed in seeds:
        stage, info, sk, truth = _performance(shot, start, end, seed, directory, shape)
        try:
            tp = retime(stage, info.target, sk, view=info.view, match=method)
        except MatchError:
            out.append(np.full(len(truth), np.inf))
            continue
        out.append(np.abs(tp.new_key_times - truth))
    return np.concatenate(out)


# Cells measured short of the bound are recorded per seed set in tests/core/data/short_cells.json (tests/ceilings.py):
# each a strict xfail with a ceiling beside it, so one that comes within the bound fails until it is taken off, and one
# that gets worse than recorded fails. What is short on the tuning seeds is the edge of an ease the noise hides (the
# performer's eases ramp the pen's speed from zero at every instant): an ease after a rest is found 0.4-0.6 frame off
# on average, its worst key 1.2-2.7 (ball, character) and, on the lyrics, eased in over 2 s, not at all: its 0.3 s rest
# is timed as the start of the ease (every key 5-7 frames late; the pen stays within its noise for half a second either
# way), an ease-out before a rest puts the
# last key 0.9-1.6 frames early on average, up to 3.1 (ball, character), a minimum-jerk ease from the first sample of the ball fits worse than a
# rest and is trimmed (one seed, 3.7 frames); and one key a frame off when the lyrics eases in and stops at once.
CEILING_CELLS = [(shot, s, e) for shot in SHOTS for s in STARTS for e in ENDS]


def measure_cell(cell: tuple[str, str, str], seeds: tuple[int, ...]) -> Measure:
    """Mean and worst key error (frames) of auto over the seeds of one cell."""
    with tempfile.TemporaryDirectory(prefix="matrix-") as d:
        return of_errors(_errors(*cell, "auto", Path(d), seeds), MEAN_BOUND, WORST_BOUND)


@pytest.mark.parametrize("seed_set, shot, start, end", params("matrix", CEILING_CELLS))
def test_every_start_and_end_style_lands_within_a_third_of_a_frame_on_average_and_a_frame_at_worst(seed_set: str, shot: str, start: str, end: str) -> None:
    cell = (shot, start, end)
    check("matrix", seed_set, cell, measure_cell(cell, SEED_SETS[seed_set]))


UNSEEN = "logistic"
"""An ease the onset fit was never fitted on: the performer's logistic ramp, whose speed grows exponentially from zero
(no power of time at its start, as the fit's family is)."""

CEILING_UNSEEN = [(shot, s, e) for shot in ("ball", "character") for s in STARTS for e in ENDS if STARTS[s][1] or ENDS[e][1]]
"""Every cell of the ball and the character with an ease in it, both eases logistic: the matrix's bound on a shape the
estimator never saw (its known-short cells recorded as the others are)."""


def measure_unseen(cell: tuple[str, str, str], seeds: tuple[int, ...]) -> Measure:
    """Mean and worst key error (frames) of auto over the seeds of one cell acted with the logistic ease."""
    with tempfile.TemporaryDirectory(prefix="matrix-") as d:
        return of_errors(_errors(*cell, "auto", Path(d), seeds, UNSEEN), MEAN_BOUND, WORST_BOUND)


@pytest.mark.parametrize("seed_set, shot, start, end", params("matrix unseen ease", CEILING_UNSEEN))
def test_an_ease_the_estimator_never_saw_lands_within_the_same_bound_or_is_recorded_short(seed_set: str, shot: str, start: str, end: str) -> None:
    cell = (shot, start, end)
    check("matrix unseen ease", seed_set, cell, measure_unseen(cell, SEED_SETS[seed_set]))


CEILING_AUTO = [(shot,) for shot in SHOTS]


def measure_auto(cell: tuple[str], seeds: tuple[int, ...]) -> Measure:
    """auto's mean key error (frames) when the pen rests and eases, and how far it is over the better of peaks and dp."""
    with tempfile.TemporaryDirectory(prefix="matrix-") as d:
        err = {m: float(np.mean(_errors(cell[0], "rest then eases in", "eases out then rests", m, Path(d), seeds))) for m in ("auto", "peaks", "dp")}
    return of_auto(err)


@pytest.mark.parametrize("seed_set, shot", params("matrix auto", CEILING_AUTO))
def test_auto_is_no_worse_than_the_better_of_peaks_and_dp_when_the_pen_rests_and_eases(seed_set: str, shot: str) -> None:
    check("matrix auto", seed_set, (shot,), measure_auto((shot,), SEED_SETS[seed_set]))


def test_the_eased_performer_reaches_the_keys_late_when_it_eases_in_and_on_time_when_it_eases_at_every_key() -> None:
    new = np.array([0.0, 6.0, 12.0, 24.0, 30.0])
    eased_in = Ease("cosine", "at once").key_times(new)
    assert eased_in[0] == new[0] and eased_in[-1] == new[-1] and np.all(eased_in[1:-1] > new[1:-1])
    np.testing.assert_allclose(Ease("smoothstep", "minimum-jerk", every_key=True).key_times(new), new, atol=1e-9)


def test_a_hold_is_timed_by_the_longest_stillness_at_its_place_not_a_slow_sample_beside_it(tmp_path) -> None:
    # the walk's foot plants for 12 frames (keys 5..6); as it leaves, one sample slowed below the dwell speed a little
    # further along, nearer the hold's matched arclength, and was taken for the plant: 0 s long, so the hold kept no
    # length and its first key was timed 13 frames late (seeds 4 and 6, outside the matrix's seeds)
    for seed in (4, 6):
        stage, info, sk, truth = _performance("walk", "moves at once", "stops at once", seed, tmp_path)
        tp = retime(stage, info.target, sk, view=info.view)
        assert not [w for w in tp.warnings if "hold" in w or "nudged" in w], tp.warnings
        assert np.max(np.abs(tp.new_key_times - truth)) <= 1.0, (seed, np.round(tp.new_key_times - truth, 2))


def test_a_start_or_end_the_noise_cannot_place_within_two_frames_is_reported_with_what_the_other_reading_changes(tmp_path) -> None:
    # a rest before a 2 s ease: timed as the ease (every key 7.2 frames late), and said so; an ease-out before a rest:
    # the last key 2.2 frames early, and said so; an abrupt start after a rest and an abrupt stop: nothing to say
    # (seed 8 is outside the matrix's seeds: the one take there timed 19 frames off)
    cases = {
        ("lyrics", "rest then eases in", "stops at once", 1): ("start", 7.2),
        ("ball", "moves at once", "eases out then rests", 3): ("end", 2.2),
        # an ease from the first sample whose first 0.8 s, under the hand's wobble, fit a rest best: every key 18.9
        # frames early; the 'rest' drifts (REST_DRIFT), so the motion may have begun at the first sample, and that is said
        ("lyrics", "eases in", "stops at once", 8): ("start", 18.9),
        ("ball", "rest then at once", "stops at once", 1): (None, 0.0),
        ("character", "rest then at once", "stops at once", 2): (None, 0.0),
    }
    for (shot, start, end, seed), (which, off) in cases.items():
        stage, info, sk, truth = _performance(shot, start, end, seed, tmp_path)
        tp = retime(stage, info.target, sk, view=info.view)
        said = [w for w in tp.warnings if "is uncertain" in w]
        err = tp.new_key_times - truth
        if which is None:
            assert not said and np.max(np.abs(err)) <= 1.0, (shot, said)
            continue
        said = [w for w in said if w.startswith(f"the sketch's {which} is uncertain: ")]
        assert len(said) == 1, tp.warnings
        frames = float(said[0].split(" frames ")[0].rsplit(" ", 1)[1])  # what the other reading would move the keys by
        assert frames >= off - 0.5, (said, np.round(err, 2))  # at least as far as the keys really are off
        assert abs(np.median(err[1:]) if which == "start" else err[-1]) == pytest.approx(off, abs=0.1)
