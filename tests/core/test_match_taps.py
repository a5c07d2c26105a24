"""Tap timing: one pen-down per feature of the path (start and end included) times the features directly."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import assert_one_line_error, keyed_prim, new_stage, run_cli

from usdretime.errors import MatchError, SketchError
from usdretime.timing._features import find_features
from usdretime.usd.motion import motion_path
from usdretime.passes.retime import retime
from usdretime.sketch import make_sketch
from usdretime.synth import perform, tap, timing_from_keys
from usdretime.timing._taps import find_taps, looks_like_taps, tap_key_seconds
from usdretime.usd.views import named_view

# bounces: every key but the two on the straight run (keys 3, 4) is a peak
OLD = np.array([0.0, 10.0, 20.0, 25.0, 30.0, 40.0, 50.0])
POS = [(0, 0, 0), (1, 3, 0), (2, 0, 0), (2.5, 0.75, 0), (3, 1.5, 0), (4, 3, 0), (5, 0.5, 0)]
FEATURE_NEW = {0: 0.0, 1: 6.0, 2: 20.0, 5: 37.0, 6: 52.0}


def _ball():
    st = new_stage(end=60.0)
    keyed_prim(st, "/World/Ball", OLD, POS)
    return st


def _known_new() -> np.ndarray:
    """The features' new times, and the two keys on the straight run 2→5 at constant speed along it."""
    new = np.zeros(len(OLD))
    for k, v in FEATURE_NEW.items():
        new[k] = v
    run = np.linalg.norm(np.diff(np.array(POS[2:6], dtype=float), axis=0), axis=1)
    frac = np.cumsum(run) / run.sum()
    new[3], new[4] = new[2] + frac[:2] * (new[5] - new[2])
    return new


def _taps(st, new, **kw):
    path = motion_path(st, "/World/Ball")
    feats = find_features(named_view("front").project(path.positions))
    return tap(path.times[[f.index for f in feats]], timing_from_keys(path.key_times, new), tcps=24.0, **kw)


def test_taps_are_found_with_their_press_times() -> None:
    t = np.arange(0, 2, 0.01)
    down = ((t >= 0.5) & (t < 0.58)) | ((t >= 1.2) & (t < 1.26))
    taps = find_taps(t, down.astype(float))
    assert np.allclose(taps.seconds, [0.495, 1.195])  # halfway between the last hover sample and the press
    assert np.allclose(taps.durations, [0.08, 0.06])
    assert taps.index.tolist() == [50, 120]


def test_a_tap_sketch_is_recognised_and_a_drawn_one_is_not() -> None:
    st = _ball()
    assert looks_like_taps(_taps(st, _known_new()))
    path = motion_path(st, "/World/Ball")
    drawn = perform(path.times, named_view("front").project(path.positions), timing_from_keys(OLD, _known_new()), tcps=24.0)
    assert not looks_like_taps(drawn)  # one long pen-down
    long_strokes = make_sketch(np.arange(100) / 50, np.arange(100.0), np.zeros(100), down=(np.arange(100) % 50 < 30).astype(float))
    assert not looks_like_taps(long_strokes)  # pen-downs of 0.6 s are strokes, not taps


def test_keys_between_taps_are_spaced_by_arclength_and_holds_keep_their_share() -> None:
    xy = np.array([[0, 0], [1, 0], [3, 0], [3, 0], [4, 0]], dtype=float)
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    secs = tap_key_seconds(xy, times, np.arange(5), np.array([0, 4]), np.array([0.0, 5.0]))
    # moving length 4 over 3 s; the hold (2→3) counts as 1 s at that speed, 4/3 of length: 16/3 in all
    assert np.allclose(secs, 5.0 * np.array([0, 1, 3, 3 + 4 / 3, 16 / 3]) / (16 / 3))


@pytest.mark.parametrize("spread", [0.0, 0.015])
def test_tapped_timing_lands_on_the_known_timing(spread: float) -> None:
    st = _ball()
    new = _known_new()
    tp = retime(st, "/World/Ball", _taps(st, new, spread=spread, seed=4), view="front")
    assert tp.timing.method == "taps" and "detected" in tp.timing.reason
    err = np.abs(tp.new_key_times - new)
    assert err.mean() < (0.15 if spread == 0 else 0.6), err
    assert np.all(np.diff(tp.new_key_times) > 0)


def test_taps_can_be_forced_and_never_used() -> None:
    st = _ball()
    slow = 2.0 * _known_new()  # features at least 0.5 s apart, so presses of 0.4 s fit between them
    sk = _taps(st, slow, hold=0.4, lead_in=0.2)  # long presses: not detected as taps
    assert not looks_like_taps(sk)
    with pytest.raises(MatchError, match="does not move"):
        retime(st, "/World/Ball", sk, view="front")
    tp = retime(st, "/World/Ball", sk, view="front", taps=True)
    assert tp.timing.method == "taps" and "(--taps)" in tp.timing.reason
    assert np.abs(tp.new_key_times - slow).mean() < 0.15


def test_a_wrong_number_of_taps_says_how_many_are_needed() -> None:
    st = _ball()
    sk = _taps(st, _known_new())
    t, d = np.asarray(sk.t), np.asarray(sk.down).copy()
    first = find_taps(t, d)
    d[first.index[0] : first.index[1]] = 0.0  # drop the first tap
    fewer = make_sketch(t, sk.x, sk.y, down=d)
    with pytest.raises(MatchError, match=r"4 taps but the motion path has 5 features in view front .*start and end included"):
        retime(st, "/World/Ball", fewer, view="front")
    d[first.index[-1] :] = 0.0  # and the last: the three inner features only
    inner = make_sketch(t, sk.x, sk.y, down=d)
    with pytest.raises(MatchError, match="start and end were not tapped"):
        retime(st, "/World/Ball", inner, view="front")
    with pytest.raises(SketchError, match="no 'down' column"):
        retime(st, "/World/Ball", make_sketch(t, sk.x, sk.y), view="front", taps=True)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from usdretime.sketch import write_sketch

    d = tmp_path_factory.mktemp("taps")
    st = _ball()
    st.GetRootLayer().Export(str(d / "ball.usda"))
    sk = _taps(st, _known_new(), spread=0.01, seed=2)
    write_sketch(d / "taps.json", sk)
    write_sketch(d / "one.json", make_sketch(sk.t, sk.x, sk.y, down=(np.asarray(sk.t) < 0.3).astype(float)))
    write_sketch(d / "nodown.json", make_sketch(sk.t, sk.x, sk.y))
    return d


def test_cli_times_a_tapped_sketch(files) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", "/World/Ball", "--sketch", files / "taps.json",
                "-o", files / "p.usda", "--json", "--force")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["method"] == "taps"
    assert np.abs(np.array(doc["new_key_times"]) - _known_new()).mean() < 0.6


@pytest.mark.parametrize(
    "sketch, extra, code, needles",
    [
        ("one.json", ["--taps"], 1, ["1 pen-down", "tap once"]),
        ("nodown.json", ["--taps"], 1, ["no 'down' column"]),
        ("taps.json", ["--taps", "--threshold", "0.5"], 1, ["5 taps", "features", "--threshold"]),
        ("taps.json", ["--taps", "--path-peaks=-1"], 2, ["--taps", "--path-peaks"]),
    ],
)
@pytest.mark.slow
def test_cli_bad_taps_are_one_clear_line(files, sketch, extra, code, needles) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", "/World/Ball", "--sketch", files / sketch,
                "-o", files / "bad.usda", "--force", *extra)
    assert_one_line_error(r, code, *needles)


@pytest.mark.slow
def test_taps_are_honoured_with_snap_and_ease_is_refused(files) -> None:
    base = ("retime", files / "ball.usda", "--target", "/World/Ball", "--sketch", files / "taps.json", "--force", "--taps")
    r = run_cli(*base, "-o", files / "snapped.usda", "--snap", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["method"] == "taps"
    assert np.allclose(doc["new_key_times"], np.round(doc["new_key_times"]))  # the keys were snapped to frames
    assert np.abs(np.array(doc["new_key_times"]) - _known_new()).mean() < 1.0
    assert_one_line_error(run_cli(*base, "-o", files / "eased.usda", "--ease"), 2, "--ease", "taps")
