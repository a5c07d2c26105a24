"""The self-check reads auto's combined result (peaks+dp) against its two readings, peaks' timing and dp's.

A combined result times each matched feature by both matchers, weighted by their expected errors. Where peaks and
dp place a key frames apart and the combined result still leans on peaks' corner fits, it stands on a reading the
sketch's shape contradicts: doubted, with both figures. Where it lies with dp (the corner fits' own errors said they
could not be trusted, as on a flat apex under jitter), the disagreement is explained and nothing is said.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from usdretime import shots
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
from usdretime.synth import perform
from usdretime.timing._check import COMBINED_LEAN_FRAMES, DISAGREE_FRAMES, DoubtfulResult
from usdretime.timing._warp import TimeWarp
from usdretime.usd.motion import motion_path
from usdretime.usd.stage import open_stage
from usdretime.usd.views import resolve_view


def _slow_ball(seconds: float, rate: float, jitter: float, seed: int):
    """The built-in ball acted over ``seconds`` (its key gaps stretched 0.6x to 1.5x along the shot), white jitter."""
    tmp = Path(tempfile.mkdtemp(prefix="usdretime-check-"))
    info, _ = shots.build("ball", tmp)
    stage = open_stage(info.file)
    path = motion_path(stage, info.target)
    xy = resolve_view(stage, "front").project(path.positions)
    k, tcps = path.key_times, stage.GetTimeCodesPerSecond()
    rel = np.r_[0, np.cumsum(np.diff(k) * np.linspace(0.6, 1.5, len(k) - 1))]
    new = k[0] + rel / rel[-1] * seconds * tcps
    sk = perform(path.times, xy, TimeWarp(k, new), tcps=tcps, rate=rate, view="front", jitter=jitter, seed=seed)
    return stage, info.target, sk, new


def test_a_combined_result_leaning_on_corner_fits_that_dp_contradicts_is_refused_with_both_figures() -> None:
    # the ball acted twice as slowly as it is keyed, at 120 Hz: peaks and dp read keys 3.8 frames apart
    stage, target, sk, new = _slow_ball(10.0, 120.0, 0.0005, 1)
    with pytest.raises(DoubtfulResult) as e:
        retime(stage, target, sk, view="front")
    kept = retime(stage, target, sk, view="front", accept_doubtful=True)
    assert kept.timing.method == "peaks+dp"
    apart, lean = kept.check.figures["peaks vs dp (frames)"], kept.check.figures["combined vs dp (frames)"]
    assert apart > DISAGREE_FRAMES and lean > COMBINED_LEAN_FRAMES, kept.check.figures
    assert "readings apart" in [d.check for d in kept.check.doubts]  # dp's own two readings disagree there too
    assert f"place a key {apart:.1f} frames apart" in str(e.value) and f"{lean:.1f} frames from dp's" in str(e.value)
    assert "--match peaks and --match dp with --check" in str(e.value)
    assert np.max(np.abs(kept.new_key_times - new)) > 1.0  # what it would have written: a key more than a frame off


def test_the_same_ball_acted_at_its_own_speed_is_combined_within_a_frame_of_dp_and_not_doubted() -> None:
    stage, target, sk, new = _slow_ball(5.0, 120.0, 0.0005, 1)
    tp = retime(stage, target, sk, view="front")
    assert tp.timing.method == "peaks+dp" and not tp.check.doubtful
    assert tp.check.figures["combined vs dp (frames)"] < COMBINED_LEAN_FRAMES
    assert np.max(np.abs(tp.new_key_times - new)) < 1.0


@pytest.mark.parametrize("name", shots.names())
def test_no_built_in_demo_is_doubted_by_auto_or_dp_and_auto_reads_both_matchers(name: str, tmp_path: Path) -> None:
    info, sketch = shots.build(name, tmp_path)
    stage = open_stage(info.file)
    auto = retime(stage, info.target, read_sketch(sketch), view=info.view)
    assert not auto.check.doubtful, auto.check.message()
    if auto.timing.method == "peaks+dp":
        assert auto.check.figures["peaks vs dp (frames)"] < 1.0, auto.check.figures
        assert auto.check.figures["combined vs dp (frames)"] < 0.5, auto.check.figures
    dp = retime(stage, info.target, read_sketch(sketch), view=info.view, match="dp")
    assert not dp.check.doubtful, dp.check.message()


def test_a_combined_result_that_lies_with_dp_where_peaks_slides_along_a_flat_apex_is_not_doubted() -> None:
    from core.test_match_real_shots import _acted_dolly  # the camera dolly acted at its real speed, as a tablet gives it

    st, sk, known = _acted_dolly(5, pixels=False)
    tp = retime(st, "/World/Cam", sk, view="front")
    assert tp.timing.method == "peaks+dp" and not tp.check.doubtful, tp.check.figures
    assert tp.check.figures["peaks vs dp (frames)"] > DISAGREE_FRAMES  # peaks alone reads the crane's apex frames away
    assert tp.check.figures["combined vs dp (frames)"] < 0.5  # the corner fit there weighed nothing
    err = np.abs(tp.new_key_times - known)
    assert err.mean() < 0.9 and err.max() < 1.6, (err.mean(), err.max())


@pytest.mark.parametrize(("seconds", "other"), [
    (20.0, "measured without what its jitter adds"),  # dp matched the length as drawn
    (10.0, "as drawn, with what its jitter adds"),  # dp matched the length measured with dividers (it fits far closer)
])
def test_dp_placing_a_key_frames_from_its_reading_on_the_other_length_is_refused(seconds: float, other: str) -> None:
    # the ball acted two and four times slower than it is keyed, 0.05 % jitter at 120 Hz: at the tops of its last
    # bounces the pen is slow for its noise, the track's jitter doubles the length there, and dp's readings on the
    # length as drawn and on the length without what the jitter adds place a key 3-6 frames apart
    stage, target, sk, _ = _slow_ball(seconds, 120.0, 0.0005, 2)
    with pytest.raises(DoubtfulResult) as e:
        retime(stage, target, sk, view="front")
    kept = retime(stage, target, sk, view="front", accept_doubtful=True)
    apart = kept.check.figures["dp vs dp without jitter's length (frames)"]
    assert apart > DISAGREE_FRAMES and "jitter's length" in [d.check for d in kept.check.doubts]
    assert f"dp places a key {apart:.1f} frames from where it does on the sketch's length {other}" in str(e.value)
