"""The synthetic performer traces a path with a known timing, so tests and shots can know the answer."""

from __future__ import annotations

import numpy as np
import pytest

from usdretime.errors import UsageError
from usdretime.sketch import dumps_sketch
from usdretime.synth import pen, perform, timing_from_keys

TCPS = 24.0
KEYS = np.array([0.0, 6.0, 12.0, 18.0, 24.0, 30.0])
KEY_XY = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]])  # keys 2..3 hold
NEW = np.array([0.0, 10.0, 13.0, 25.0, 29.0, 40.0])


def dense(keys: np.ndarray = KEYS, key_xy: np.ndarray = KEY_XY, sub: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A dense polyline through the keys (linear between them), like motion_path's."""
    frac = np.arange(sub) / sub
    t = np.concatenate([(keys[:-1, None] + np.diff(keys)[:, None] * frac).ravel(), keys[-1:]])
    xy = np.column_stack([np.interp(t, keys, key_xy[:, 0]), np.interp(t, keys, key_xy[:, 1])])
    return t, xy


def test_pen_is_at_each_key_at_its_intended_second() -> None:
    t, xy = dense()
    p = pen(t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS)
    at = p((NEW - NEW[0]) / TCPS)
    np.testing.assert_allclose(at, KEY_XY, atol=1e-9)
    assert p.duration == pytest.approx((NEW[-1] - NEW[0]) / TCPS)


def test_noise_free_samples_lie_on_the_pen_and_start_and_end_exactly() -> None:
    t, xy = dense()
    timing = timing_from_keys(KEYS, NEW)
    sk = perform(t, xy, timing, tcps=TCPS, seed=3)
    p = pen(t, xy, timing, tcps=TCPS)
    np.testing.assert_allclose(sk.xy, p(sk.t), atol=1e-12)
    assert sk.t[0] == 0.0
    assert sk.t[-1] == pytest.approx(p.duration, abs=1e-12)
    np.testing.assert_allclose(sk.xy[[0, -1]], KEY_XY[[0, -1]], atol=1e-12)


def test_samples_come_at_the_rate_with_a_random_phase() -> None:
    t, xy = dense()
    a = perform(t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS, rate=120.0, seed=1)
    b = perform(t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS, rate=120.0, seed=2)
    inner = np.diff(a.t)[1:-1]
    np.testing.assert_allclose(inner, 1 / 120.0, atol=1e-9)
    assert a.t[1] != b.t[1]  # the phase of the first tick differs with the seed
    assert 0.0 < a.t[1] < 1 / 120.0


def test_a_hold_becomes_a_dwell_as_long_as_the_timing_gives_it() -> None:
    t, xy = dense()
    sk = perform(t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS, rate=120.0, seed=5)
    at_hold = np.all(np.abs(sk.xy - KEY_XY[2]) < 1e-12, axis=1)
    dwell = sk.t[at_hold]
    expected = (NEW[3] - NEW[2]) / TCPS  # 12 frames = 0.5 s
    assert dwell[-1] - dwell[0] == pytest.approx(expected, abs=1 / 120.0)
    assert dwell[0] == pytest.approx((NEW[2] - NEW[0]) / TCPS, abs=1 / 120.0)


def test_same_seed_gives_identical_output_and_another_seed_does_not() -> None:
    t, xy = dense()
    kw = dict(tcps=TCPS, wobble=0.01, jitter=0.002, tilt_deg=3.0, scale=2.0, offset=(1.0, -1.0))
    one = dumps_sketch(perform(t, xy, timing_from_keys(KEYS, NEW), seed=7, **kw))
    two = dumps_sketch(perform(t, xy, timing_from_keys(KEYS, NEW), seed=7, **kw))
    other = dumps_sketch(perform(t, xy, timing_from_keys(KEYS, NEW), seed=8, **kw))
    assert one == two
    assert one != other


def test_scale_tilt_and_offset_act_about_the_paths_centre() -> None:
    t, xy = dense()
    timing = timing_from_keys(KEYS, NEW)
    plain = perform(t, xy, timing, tcps=TCPS, seed=4)
    moved = perform(t, xy, timing, tcps=TCPS, seed=4, scale=3.0, tilt_deg=30.0, offset=(10.0, -5.0))
    centre = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    a = np.deg2rad(30.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    expected = centre + np.array([10.0, -5.0]) + 3.0 * (plain.xy - centre) @ rot.T
    np.testing.assert_allclose(moved.xy, expected, atol=1e-12)
    np.testing.assert_array_equal(moved.t, plain.t)


def test_wobble_and_jitter_have_the_amplitude_asked_for() -> None:
    zig_keys = np.arange(0.0, 121.0, 6.0)
    zig_xy = np.column_stack([np.arange(len(zig_keys), dtype=float), np.tile([0.0, 1.0], 11)[: len(zig_keys)]])
    t, xy = dense(zig_keys, zig_xy)
    timing = timing_from_keys(zig_keys, 2.0 * zig_keys)  # 10 s of steady drawing, for steady statistics
    plain = perform(t, xy, timing, tcps=TCPS, seed=9)
    diag = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0))) * 2.0
    wob = perform(t, xy, timing, tcps=TCPS, seed=9, scale=2.0, wobble=0.01)
    centre = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    dev = wob.xy - (centre + 2.0 * (plain.xy - centre))
    rms = np.sqrt(np.mean(dev**2, axis=0))
    np.testing.assert_allclose(rms, 0.01 * diag, rtol=0.35)
    # wobble is smooth (neighbouring samples nearly equal); jitter is white (neighbours unrelated)
    assert min(np.corrcoef(dev[1:, k], dev[:-1, k])[0, 1] for k in (0, 1)) > 0.95
    jit = perform(t, xy, timing, tcps=TCPS, seed=9, jitter=0.005)
    jdev = jit.xy - plain.xy
    np.testing.assert_allclose(np.sqrt(np.mean(jdev**2, axis=0)), 0.005 * diag / 2.0, rtol=0.15)
    assert max(abs(np.corrcoef(jdev[1:, k], jdev[:-1, k])[0, 1]) for k in (0, 1)) < 0.15


def test_wobble_rests_with_the_pen_so_a_hold_stays_a_dwell() -> None:
    t, xy = dense()
    timing = timing_from_keys(KEYS, NEW)
    sk = perform(t, xy, timing, tcps=TCPS, seed=5, wobble=0.02, lead_in=0.3, lead_out=0.3)
    p = pen(t, xy, timing, tcps=TCPS)
    s = sk.t - 0.3
    held = (s > (NEW[2] - NEW[0]) / TCPS + 0.02) & (s < (NEW[3] - NEW[0]) / TCPS - 0.02)
    assert held.sum() > 40
    np.testing.assert_allclose(sk.xy[held], np.broadcast_to(sk.xy[held][0], (held.sum(), 2)), atol=1e-12)
    for rest in (s < 0.0, s > p.duration):
        np.testing.assert_allclose(sk.xy[rest], np.broadcast_to(sk.xy[rest][0], (rest.sum(), 2)), atol=1e-12)
    assert np.abs(sk.xy - p(np.clip(s, 0, p.duration))).max() > 0.005  # but it does wobble while moving


def test_lead_in_and_lead_out_rest_the_pen_at_the_ends() -> None:
    t, xy = dense()
    timing = timing_from_keys(KEYS, NEW)
    sk = perform(t, xy, timing, tcps=TCPS, seed=2, lead_in=0.4, lead_out=0.25)
    duration = (NEW[-1] - NEW[0]) / TCPS
    assert sk.t[0] == 0.0
    assert sk.t[-1] == pytest.approx(0.4 + duration + 0.25)
    rest_in = sk.t <= 0.4
    rest_out = sk.t >= 0.4 + duration
    np.testing.assert_allclose(sk.xy[rest_in], np.broadcast_to(KEY_XY[0], (rest_in.sum(), 2)), atol=1e-12)
    np.testing.assert_allclose(sk.xy[rest_out], np.broadcast_to(KEY_XY[-1], (rest_out.sum(), 2)), atol=1e-12)
    p = pen(t, xy, timing, tcps=TCPS)
    np.testing.assert_allclose(sk.xy, p(sk.t - 0.4), atol=1e-12)


def test_start_sets_the_clock_of_the_first_movement() -> None:
    t, xy = dense()
    timing = timing_from_keys(KEYS, NEW)
    base = perform(t, xy, timing, tcps=TCPS, seed=2, lead_in=0.5)
    late = perform(t, xy, timing, tcps=TCPS, seed=2, lead_in=0.5, start=100.0)
    np.testing.assert_allclose(late.t, base.t + 99.5, atol=1e-9)
    np.testing.assert_array_equal(late.xy, base.xy)


def test_pressure_is_plausible_and_the_pen_is_always_down() -> None:
    t, xy = dense()
    sk = perform(t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS, seed=1, wobble=0.01)
    assert sk.pressure is not None and sk.down is not None
    assert sk.pressure.min() >= 0.3 and sk.pressure.max() <= 0.9
    assert np.abs(np.diff(sk.pressure)).max() < 0.05  # smooth
    assert np.all(sk.down == 1)


def test_info_says_how_the_sketch_was_made() -> None:
    t, xy = dense()
    sk = perform(
        t, xy, timing_from_keys(KEYS, NEW), tcps=TCPS, seed=42, wobble=0.003, tilt_deg=2.0, view="side", info={"shot": "x"}
    )
    assert sk.info["generator"] == "usdretime.synth.perform"
    assert sk.info["parameters"]["seed"] == 42
    assert sk.info["parameters"]["wobble"] == 0.003
    assert sk.info["parameters"]["tilt_deg"] == 2.0
    assert sk.info["timing"]["old"] == KEYS.tolist() and sk.info["timing"]["new"] == NEW.tolist()
    assert sk.info["shot"] == "x"
    assert sk.view == "side"


def test_any_increasing_callable_is_a_timing_even_a_scalar_only_one() -> None:
    t, xy = dense()

    def scalar_only(u: float) -> float:
        return float(u) ** 1.5  # float() of an array raises: the performer falls back to one call per time

    sk = perform(t, xy, scalar_only, tcps=TCPS, seed=0)
    assert sk.duration == pytest.approx((30.0**1.5 - 0.0) / TCPS)
    assert sk.info["timing"]["new"] == [0.0, pytest.approx(30.0**1.5)]


def test_a_timing_that_goes_back_is_refused() -> None:
    t, xy = dense()
    with pytest.raises(ValueError, match="strictly increasing"):
        perform(t, xy, lambda u: -u, tcps=TCPS)
    with pytest.raises(UsageError):
        timing_from_keys([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])


def test_known_timing_is_linear_between_keys_with_slope_one_outside() -> None:
    w = timing_from_keys([0.0, 10.0], [5.0, 25.0])
    assert w(5.0) == 15.0
    assert w(-1.0) == 4.0 and w(12.0) == 27.0
    assert w.inverse()(w(7.0)) == pytest.approx(7.0)


@pytest.mark.parametrize("shape", ["linear", "cosine", "smoothstep", "minimum-jerk"])
def test_an_eased_pen_gathers_speed_from_zero_as_its_ramp_says_between_the_paths_dense_samples(shape: str) -> None:
    # a straight path sampled every 6 frames, as coarse as a keyed shot's dense path can be: the ease acts on
    # each instant of the pen, so its speed follows the ramp inside a dense step too (easing the timing at the
    # dense samples alone left the pen at a constant speed across the first step: an abrupt start, not an ease)
    from usdretime.synth import RAMPS, Ease

    keys = np.array([0.0, 48.0])
    t = np.arange(0.0, 48.1, 6.0)
    xy = np.column_stack([t / 48.0, np.zeros_like(t)])
    ease = Ease(shape, "at once", fraction=0.25)
    sk = perform(t, xy, timing_from_keys(keys, keys), tcps=TCPS, rate=2000.0, seed=1, ease=ease)
    speed = np.diff(sk.x) / np.diff(sk.t)
    mid = 0.5 * (sk.t[1:] + sk.t[:-1])
    ramp = mid < 0.25 * 2.0  # the motion lasts 2 s, eased over its first quarter
    cruise = float(np.median(speed[mid > 0.6]))
    np.testing.assert_allclose(speed[ramp] / cruise, RAMPS[shape](mid[ramp] / 0.5), atol=0.01)
    assert ease.key_times(keys)[-1] == keys[-1] and sk.x[-1] == pytest.approx(1.0)
