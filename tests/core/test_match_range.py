"""Partial retime: --range with ripple, --no-ripple and --blend; API and CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from support import assert_one_line_error, run_cli
from timing_cases import BALL, KEYS, ball_stage, perform_part, saved
from usdretime.errors import InputError, UsageError
from usdretime.usd.record import RECORD_KEY, from_vt
from usdretime.timing._partial import blend, keys_in_range, parse_range
from usdretime.passes.retime import retime
from usdretime.timing._shaping import TimingOptions
from usdretime.timing._warp import TimeWarp

KNOWN = np.array([12.0, 15.0, 22.0, 26.0, 34.0])  # new times of the keys at 12, 18, 24, 30, 36


@pytest.fixture(scope="module")
def stage():
    return ball_stage()


@pytest.fixture(scope="module")
def sketch(stage):
    return perform_part(stage, 12, 36, KNOWN)


def test_keys_after_the_range_ripple_by_its_change_in_duration(stage, sketch) -> None:
    tp = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36)))
    new = tp.new_key_times
    assert new[:3] == pytest.approx(KEYS[:3], abs=1e-9)  # before and at the range's start: unchanged
    assert np.mean(np.abs(new[2:7] - KNOWN)) < 0.5  # inside: the performed timing
    shift = new[6] - 36.0
    assert shift == pytest.approx(-2.0, abs=0.5)
    assert new[7:] == pytest.approx(KEYS[7:] + shift, abs=1e-9)
    assert tp.warp(48.0) == pytest.approx(48.0 + shift)  # and every other sample with them


def test_no_ripple_squeezes_the_new_timing_into_the_old_range(stage, sketch) -> None:
    tp = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36), ripple=False))
    new = tp.new_key_times
    assert new[[0, 1, 2, 6, 7, 8]] == pytest.approx(KEYS[[0, 1, 2, 6, 7, 8]], abs=1e-9)
    squeezed = 12 + (KNOWN - 12) * 24 / 22  # the performed proportions over the old 24 frames
    assert np.max(np.abs(new[2:7] - squeezed)) < 0.6


def test_the_pass_records_the_options_and_the_range_features_in_whole_path_indices(stage, sketch) -> None:
    tp = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36), blend=3.0))
    rec = from_vt(tp.layer.customLayerData[RECORD_KEY])
    assert rec["options"]["key_range"] == [12.0, 36.0] and rec["options"]["blend"] == 3.0 and rec["options"]["ripple"] == 1
    path_idx = [f["index"] for f in rec["features"]["path"]]
    assert path_idx[0] == 16 and path_idx[-1] == 48  # keys 2 and 6 at 8 dense samples per interval


def test_blend_meets_slope_one_at_both_ends_and_keeps_the_timing_outside_its_windows(stage, sketch) -> None:
    plain = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36))).warp
    w = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36), blend=4.0)).warp
    slopes = w.slopes()
    assert np.all(slopes > 0)
    assert w.slope_at(12.0) == pytest.approx(1.0, abs=0.01) and w.slope_at(36.0, "left") == pytest.approx(1.0, abs=0.01)
    assert plain.slope_at(12.0) == pytest.approx(0.5, abs=0.1)  # without it: a jump from 1 to ~0.5
    keep = np.array([12.0, 16.0, 18.0, 24.0, 30.0, 32.0, 36.0])
    assert w(keep) == pytest.approx(plain(keep), abs=1e-9)
    inside = np.linspace(12.0, 16.0, 200)
    assert np.max(np.abs(np.diff(w(inside)) / np.diff(inside) - plain.slope_at(12.0))) < 0.55
    assert np.max(np.abs(np.diff([w.slope_at(t) for t in inside]))) < 0.05  # small steps, no jump


@pytest.mark.parametrize("inner", [0.15, 0.5, 3.0])
def test_blend_never_runs_backwards_even_for_a_steep_change_in_speed(inner: float) -> None:
    w = TimeWarp(np.array([0.0, 10.0, 20.0]), np.array([0.0, 10 * inner, 10 * inner + 10]))
    b = blend(w, 5.0)
    assert np.all(np.diff(b.new) > 0)
    assert b(np.array([0.0, 5.0, 10.0, 15.0, 20.0])) == pytest.approx(w(np.array([0.0, 5.0, 10.0, 15.0, 20.0])))


def test_two_blended_partial_passes_meet_without_a_jump_in_speed(tmp_path: Path) -> None:
    from usdretime.usd.stage import open_stage

    shot = tmp_path / "ball.usda"
    stage = ball_stage(shot)
    first = perform_part(stage, 0, 24, np.array([0.0, 3.0, 7.0, 10.0, 14.0]), seed=2)  # fast: slope ~0.6 at 24
    jumps = {}
    for frames in (0.0, 4.0):
        opts = TimingOptions(key_range=(0, 24), blend=frames)
        a = retime(open_stage(shot), BALL, first, shaping=opts)
        root = tmp_path / f"root{frames:g}.usda"
        a.save(tmp_path / f"a{frames:g}.usda", root=root, shot=shot, force=True)
        composed = open_stage(root)
        end = float(a.warp(48.0))
        meet = float(a.warp(24.0))
        later = perform_part(composed, meet, end, meet + np.array([0.0, 10.0, 22.0, 28.0, 33.0]), seed=3)  # slow: ~1.7
        b = retime(composed, BALL, later, shaping=TimingOptions(key_range=(meet, end), blend=frames))
        both = b.warp.compose(a.warp)
        jumps[frames] = abs(both.slope_at(24.0, "right") - both.slope_at(24.0, "left"))
        steps = np.abs(np.diff([both.slope_at(t) for t in np.linspace(24.0 - frames, 24.0 + frames, 81)]))
        if frames:
            assert steps.max() < 0.15  # the bend spread over many small steps (sampled every 0.1 frame)
    assert jumps[0.0] > 0.5
    assert jumps[4.0] < 0.02


def test_a_range_is_parsed_as_start_colon_end() -> None:
    assert parse_range("12:36.5") == (12.0, 36.5)
    for bad in ("12-36", "36:12", "a:b", "1:2:3"):
        with pytest.raises(UsageError, match="--range"):
            parse_range(bad)


def test_a_range_outside_the_animation_or_with_one_key_is_refused() -> None:
    with pytest.raises(InputError, match="outside the animation"):
        keys_in_range(KEYS, 60, 80, BALL)
    with pytest.raises(InputError, match="holds 1 key"):
        keys_in_range(KEYS, 10, 14, BALL)
    assert keys_in_range(KEYS, 10, 26, BALL).first == 2


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory, stage, sketch) -> Path:
    d = tmp_path_factory.mktemp("range")
    ball_stage(d / "ball.usda")
    saved(sketch, d / "part.json")
    return d


def test_cli_range_with_blend_writes_a_pass_and_reports_the_rippled_keys(files: Path) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", BALL, "--sketch", files / "part.json", "-o", files / "p.usda",
                "--range", "12:36", "--blend", "3", "--json", "--force")
    assert r.code == 0, r.err
    import json

    doc = json.loads(r.out)
    assert doc["options"]["key_range"] == [12.0, 36.0]
    assert doc["new_key_times"][:3] == [0.0, 6.0, 12.0]
    assert doc["new_key_times"][8] - 48 == pytest.approx(doc["new_key_times"][6] - 36)


@pytest.mark.parametrize(
    "extra, code, needle",
    [
        (["--range", "60:90"], 1, "outside the animation"),
        (["--range", "10:14"], 1, "at least two"),
        (["--range", "12-36"], 2, "START:END"),
        (["--range", "12:36", "--blend", "20"], 2, "larger than half"),
        (["--range", "12:36", "--blend", "-1"], 2, "positive"),
        (["--blend", "3"], 2, "needs --range"),
        (["--no-ripple"], 2, "needs --range"),
        (["--range", "12:36", "--path-peaks=-1"], 2, "cannot be combined with --range"),
    ],
)
@pytest.mark.slow
def test_cli_bad_ranges_are_one_clear_line(files: Path, extra: list[str], code: int, needle: str) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", BALL, "--sketch", files / "part.json", "-o", files / "bad.usda", "--force", *extra)
    assert_one_line_error(r, code, needle)
