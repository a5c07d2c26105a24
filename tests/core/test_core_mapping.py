"""Mapping sketch time stamps to keys: round trips, invariances, and holds timed by the pen's stillness."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from usdretime.usd.motion import MotionPath, dense_times
from usdretime.passes.retime import time_keys
from usdretime.timing._engine import Timing
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.views import named_view

FRONT = named_view("front")
TCPS = 24.0


def path_from_keys(key_times: np.ndarray, key_xy: np.ndarray, sub: int = 8) -> MotionPath:
    """A MotionPath for keys linearly interpolated in time (what USD does between time samples)."""
    times, key_index = dense_times(key_times, sub)
    xyz = np.column_stack([key_xy, np.zeros(len(key_xy))])
    pos = np.column_stack([np.interp(times, key_times, xyz[:, i]) for i in range(3)])
    return MotionPath("/P", key_times, xyz, times, pos, key_index)


@st.composite
def zigzags(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """A path that hops up and down across the view, with 0–2 extra keys on the line of each hop.

    Hops are at least a fifth of the path's width high, so every hop is a feature well above the
    default threshold, and extra keys are a quarter of a hop apart, so the pen between them moves
    faster than a resting pen: the tests below check timing, not where the thresholds fall.
    """
    hops = draw(st.integers(2, 6))
    xs = np.cumsum([0.0] + [draw(st.floats(0.8, 1.6)) for _ in range(hops)])
    ys = [(draw(st.floats(0.3, 0.6)) * xs[-1] if h % 2 else 0.0) for h in range(hops + 1)]
    corners = np.column_stack([xs, ys])
    out = [corners[0]]
    for a, b in zip(corners[:-1], corners[1:]):
        for f in sorted(draw(st.lists(st.sampled_from([0.25, 0.5, 0.75]), max_size=2, unique=True))):
            out.append(a + f * (b - a))
        out.append(b)
    key_xy = np.array(out)
    gaps = np.array(draw(st.lists(st.integers(2, 9), min_size=len(key_xy) - 1, max_size=len(key_xy) - 1)), float)
    key_times = np.concatenate([[1.0], 1.0 + np.cumsum(gaps)])
    return key_times, key_xy


def new_timing(key_times: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    gaps = np.diff(key_times) * rng.uniform(0.4, 2.5, len(key_times) - 1)
    return np.concatenate([[key_times[0]], key_times[0] + np.cumsum(gaps)])


@settings(max_examples=40, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(zigzags())
def test_tracing_the_path_with_its_own_timing_gives_back_the_original_key_times(case) -> None:
    key_times, key_xy = case
    path = path_from_keys(key_times, key_xy)
    sk = perform(path.times, FRONT.project(path.positions), timing_from_keys(key_times, key_times), tcps=TCPS, seed=1)
    t = time_keys(path, FRONT, sk, tcps=TCPS, method="peaks")
    err = np.abs(t.new_key_times - key_times)  # frames
    assert err.mean() < 0.1
    # Where the pen slows sharply right after a key, a tiny distance is a long time, so the strict
    # check is of place: at its new time each key is within one sample's travel of the pen there.
    sec = sk.t[0] + (t.new_key_times - key_times[0]) / TCPS
    pen = np.column_stack([np.interp(sec, sk.t, sk.x), np.interp(sec, sk.t, sk.y)])
    step = np.linalg.norm(np.diff(sk.xy, axis=0), axis=1)
    near = np.clip(np.searchsorted(sk.t, sec), 1, len(step))
    allowed = np.maximum(step[near - 1], step[np.minimum(near, len(step) - 1)])
    assert np.all(np.linalg.norm(pen - key_xy, axis=1) <= allowed + 1e-9)


@settings(max_examples=30, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(zigzags(), st.floats(0.01, 100.0), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3))
def test_scaling_or_moving_the_sketch_changes_nothing(case, scale: float, dx: float, dy: float) -> None:
    key_times, key_xy = case
    path = path_from_keys(key_times, key_xy)
    rng = np.random.default_rng(7)
    timing = timing_from_keys(key_times, new_timing(key_times, rng))
    xy = FRONT.project(path.positions)
    a = perform(path.times, xy, timing, tcps=TCPS, seed=2, wobble=0.003, jitter=0.001)
    b = perform(path.times, xy, timing, tcps=TCPS, seed=2, wobble=0.003, jitter=0.001, scale=scale, offset=(dx, dy))
    ta = time_keys(path, FRONT, a, tcps=TCPS, method="peaks")
    tb = time_keys(path, FRONT, b, tcps=TCPS, method="peaks")
    assert np.allclose(ta.new_key_times, tb.new_key_times, atol=1e-6)


@pytest.mark.parametrize("hold_frames", [6.0, 15.0, 30.0])
def test_a_hold_takes_the_start_and_end_of_the_pens_dwell(hold_frames: float) -> None:
    # keys: ground, apex, apex (a hold at the top), ground
    key_times = np.array([0.0, 6.0, 12.0, 18.0])
    key_xy = np.array([[0.0, 0.0], [2.0, 3.0], [2.0, 3.0], [4.0, 0.0]])
    path = path_from_keys(key_times, key_xy)
    new = np.array([0.0, 10.0, 10.0 + hold_frames, 16.0 + hold_frames])
    sk = perform(path.times, FRONT.project(path.positions), timing_from_keys(key_times, new), tcps=TCPS, seed=4, jitter=0.0005)
    t = time_keys(path, FRONT, sk, tcps=TCPS, method="peaks")
    assert t.holds == ((1, 2),)
    assert t.new_key_times[1] == pytest.approx(new[1], abs=0.5)
    assert t.new_key_times[2] == pytest.approx(new[2], abs=0.5)
    assert t.new_key_times[2] - t.new_key_times[1] == pytest.approx(hold_frames, abs=0.6)


def test_the_performers_rest_before_and_after_the_stroke_is_not_timing() -> None:
    key_times = np.array([0.0, 6.0, 12.0, 18.0, 24.0])
    key_xy = np.array([[0, 0], [1, 2], [2, 0], [3, 2], [4, 0.0]])
    path = path_from_keys(key_times, key_xy)
    new = np.array([0.0, 4.0, 14.0, 18.0, 30.0])
    sk = perform(path.times, FRONT.project(path.positions), timing_from_keys(key_times, new), tcps=TCPS, lead_in=0.6, lead_out=0.8, wobble=0.003, seed=5)
    t = time_keys(path, FRONT, sk, tcps=TCPS, method="peaks")
    assert np.max(np.abs(t.new_key_times - new)) < 0.4


def test_new_key_times_strictly_increase_even_when_the_pen_jumps() -> None:
    key_times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    key_xy = np.array([[0, 0], [1, 1], [1.001, 1.001], [2, 0], [3, 1.0]])
    path = path_from_keys(key_times, key_xy)
    # a sketch with only a handful of samples: several keys land between two samples
    sk_t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    from usdretime.sketch import make_sketch

    sk = make_sketch(sk_t, key_xy[:, 0] * 1.0, key_xy[:, 1] * 1.0)
    t = time_keys(path, FRONT, sk, tcps=TCPS, method="peaks")
    assert np.all(np.diff(t.new_key_times) > 0)


def test_fit_keeps_the_first_and_last_key_times() -> None:
    key_times = np.array([3.0, 9.0, 15.0, 21.0])
    key_xy = np.array([[0, 0], [1, 2], [2, 0], [3, 2.0]])
    path = path_from_keys(key_times, key_xy)
    new = np.array([3.0, 5.0, 20.0, 40.0])
    sk = perform(path.times, FRONT.project(path.positions), timing_from_keys(key_times, new), tcps=TCPS)
    t = time_keys(path, FRONT, sk, tcps=TCPS, fit=True, method="peaks")
    assert t.new_key_times[0] == 3.0 and t.new_key_times[-1] == pytest.approx(21.0)
    expected = 3.0 + (new - 3.0) / (40.0 - 3.0) * 18.0
    assert np.allclose(t.new_key_times, expected, atol=0.2)


def test_an_extremum_no_corner_fits_keeps_its_sample_time_with_the_spread_of_its_flat_top() -> None:
    # y rises, stays at its top for a while, then falls: the lines either side do not meet at a turn, so the
    # feature keeps its sample time, and its uncertainty is the flat top's width (within the fit's reach) as a
    # uniform spread, which auto's combination weighs against dp's time instead of taking dp's whatever its error
    from usdretime.timing._features import Feature
    from usdretime.timing._mapping import EXTREMUM_FIT, feature_times
    from usdretime.timing._stroke import prepare_stroke

    t = np.arange(0.0, 1.5, 1.0 / 120.0)
    y = np.minimum(np.minimum(4.0 * t, 2.0), 2.0 - 4.0 * np.maximum(t - 0.8, 0.0))  # at its top from 0.5 s to 0.8 s
    stroke = prepare_stroke(t, np.column_stack([t, y]))
    top = int(np.argmax(y))  # the first sample of the flat top: the side after it is still, no turn
    got = feature_times(stroke, [Feature(0, ("start",), 0.0), Feature(top, ("y-max",), 0.5), Feature(len(t) - 1, ("end",), 1.0)])
    assert got.seconds[1] == t[top]
    # the flat top as far as the fit reaches (its samples and the ones smoothing may have moved), a uniform spread
    reach = stroke.shift + max(3, round(EXTREMUM_FIT * 120.0))
    assert got.sigma[1] == pytest.approx(reach / 120.0 / np.sqrt(12.0), rel=1e-9)


HOLD_TCPS = 48.0
"""The holds below are timed at 48 fps, where a frame is 2.5 samples of a 120 Hz pen."""


def acted(key_xy: Sequence[Sequence[float]], new: Sequence[float], seed: int, jitter: float) -> tuple[Timing, np.ndarray]:
    """The keys ``key_xy`` (one key every 6 frames) acted at 120 Hz at the new key times ``new`` (frames): the timing."""
    xy = np.array(key_xy, dtype=np.float64)
    old = 6.0 * np.arange(len(xy))
    path = path_from_keys(old, xy)
    new_keys = np.array(new, dtype=np.float64)
    sk = perform(path.times, FRONT.project(path.positions), timing_from_keys(old, new_keys), tcps=HOLD_TCPS, seed=seed,
                 jitter=jitter)
    return time_keys(path, FRONT, sk, tcps=HOLD_TCPS), new_keys


def hold_warnings(timing: Timing) -> list[str]:
    """The warnings about a hold's uncertain edges."""
    return [w for w in timing.warnings if "may be more than a frame off" in w]


def hold_keys(timing: Timing, new: np.ndarray, hold: tuple[int, int]) -> np.ndarray:
    """How far (frames) the hold's keys land from their known times."""
    i, j = hold
    return np.abs(timing.new_key_times[i : j + 1] - new[i : j + 1])


# a fast stroke into a hold of 5 frames (about 100 ms at 48 fps) and out again
SHORT_HOLD = ([[0, 0], [3, 1], [4, 3], [4, 3], [6, 1], [7, 3]], [0.0, 6.0, 9.0, 14.0, 19.0, 24.0])
# the pen slows onto the hold's point over a short segment, then holds 20 frames
SLOW_APPROACH = ([[0.0, 0.0], [3.0, 2.0], [3.3, 2.1], [3.3, 2.1], [5.0, 0.0], [6.0, 2.0]], [0.0, 5.0, 17.0, 37.0, 42.0, 48.0])


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
@pytest.mark.parametrize("jitter", [0.0005, 0.002])
def test_a_short_hold_after_a_fast_arrival_is_timed_from_the_whole_stillness(seed: int, jitter: float) -> None:
    timing, new = acted(*SHORT_HOLD, seed=seed, jitter=jitter)
    assert timing.holds == ((2, 3),)
    assert np.max(np.abs(timing.new_key_times - new)) <= 1.0
    assert timing.warnings == ()  # a clean hold, arrived at and left at speed: nothing to say


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
@pytest.mark.parametrize("jitter", [0.0005, 0.002])
def test_a_hold_after_a_slow_approach_is_timed_within_a_frame_or_warned(seed: int, jitter: float) -> None:
    timing, new = acted(*SLOW_APPROACH, seed=seed, jitter=jitter)
    assert timing.holds == ((2, 3),)
    err = hold_keys(timing, new, (2, 3))
    assert err.max() <= 1.0 or any(w.startswith("hold at keys 2..3 ") for w in hold_warnings(timing)), (err, timing.warnings)


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("jitter", [0.002, 0.003])
@pytest.mark.parametrize("approach", [22.0, 30.0])
def test_a_pen_creeping_onto_a_hold_at_its_noise_is_warned_naming_the_hold(seed: int, jitter: float, approach: float) -> None:
    # a tenth of a unit into the hold over 22-30 frames: the pen nears the point at about its noise for frames
    new = [0.0, 5.0, 5.0 + approach, 25.0 + approach, 30.0 + approach, 36.0 + approach]
    timing, _ = acted([[0, 0], [3, 2], [3.3, 2.1], [3.3, 2.1], [5, 0], [6, 2]], new, seed=seed, jitter=jitter)
    assert timing.holds == ((2, 3),)
    said = hold_warnings(timing)
    assert len(said) == 1 and said[0].startswith("hold at keys 2..3 ") and "hold's start may" in said[0], timing.warnings


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_hold_the_rests_missed_under_heavy_jitter_is_timed_from_the_stillness(seed: int) -> None:
    # 0.3 % jitter over a 100 ms hold: the pen's speed there stays above the resting speed, its positions do not move
    timing, new = acted(*SHORT_HOLD, seed=seed, jitter=0.003)
    assert timing.holds == ((2, 3),)
    assert hold_keys(timing, new, (2, 3)).max() <= 1.0
    assert not any("did not stay" in w for w in timing.warnings)
