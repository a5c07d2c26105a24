"""Shots built like real, public ones (a two-key loop, a long camera move acted at its real
speed in whole pixels, a resting mouse, a spin-only vertex, a scalar with jitter, a shot with no time range),
each acted with a known timing and retimed: the key times must land on it, and the tool must never be
silently wrong (its self-check refuses what it cannot match, and fires on none of these)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from ceilings import WORST_MARGIN
from support import new_stage

from usdretime.passes.retime import retime
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.targets import target_motion

SUITE_NUMBERS = Path(__file__).parent / "data" / "suite_numbers.json"

TCPS = 24.0


def _mild(old: np.ndarray, share: float = 1.0) -> tuple[np.ndarray, object]:
    """The issue's mild known timing: 1.15x the length (times ``share``), the first half of it in 35 % of the new time."""
    first, last = float(old[0]), float(old[-1])
    mid = 0.5 * (first + last)
    length = share * 1.15 * (last - first)
    timing = timing_from_keys([first, mid, last], [first, first + 0.35 * length, first + length])
    return np.asarray(timing(old), dtype=np.float64), timing


def _spinning_top(stage, end: float = 96.0):
    """A vertex that goes once round a circle between two keys (rotateY 0 -> 360): a closed loop, no translation."""
    from pxr import Gf, UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, "/World/Top")
    mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(1, 0.5, 0), Gf.Vec3f(-1, 0.5, 1)]))
    op = mesh.AddRotateYOp()
    op.Set(0.0, 0.0)
    op.Set(360.0, end)
    return mesh


# --- item 6: holds are where the path stays put ------------------------------------------------


def test_two_keys_at_one_place_with_a_full_turn_between_are_a_segment_not_a_hold() -> None:
    st = new_stage()
    _spinning_top(st)
    tm = target_motion(st, "/World/Top", view="top", point=0)
    assert np.allclose(tm.path.key_positions[0], tm.path.key_positions[-1], atol=1e-5)  # the keys sit at one place
    known, timing = _mild(tm.path.key_times)
    sk = perform(
        tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=3, wobble=0.01, jitter=0.001,
        lead_in=0.3, lead_out=0.3,
    )
    tp = retime(st, "/World/Top", sk, view="top", point=0)
    assert tp.timing.holds == ()
    assert np.max(np.abs(tp.new_key_times - known)) < 1.0, (tp.new_key_times, known)


# --- item 9: a shot with no authored time range ------------------------------------------------


def _bouncer_without_a_range(path) -> tuple[np.ndarray, np.ndarray]:
    """A ball bouncing across keys 0..115 in a file that authors no startTimeCode/endTimeCode; its key times."""
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(TCPS)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    op = UsdGeom.Xform.Define(stage, "/World/Ball").AddTranslateOp()
    keys = np.array([0.0, 15.0, 30.0, 48.0, 62.0, 80.0, 97.0, 115.0])
    for i, t in enumerate(keys):
        op.Set(Gf.Vec3d(float(i), 3.0 if i % 2 else 0.0, 0.0), float(t))
    stage.GetRootLayer().Save()
    assert not stage.HasAuthoredTimeCodeRange()
    return keys


def test_a_root_over_a_shot_with_no_time_range_spans_the_retimed_keys(tmp_path) -> None:
    from pxr import Sdf, Usd

    shot = tmp_path / "norange.usda"
    keys = _bouncer_without_a_range(shot)
    stage = Usd.Stage.Open(str(shot))
    tm = target_motion(stage, "/World/Ball", view="front")
    known, timing = _mild(keys)
    sk = perform(tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=4, wobble=0.003, jitter=0.001)
    tp = retime(stage, "/World/Ball", sk, view="front")
    assert np.max(np.abs(tp.new_key_times - known)) < 1.0, (tp.new_key_times, known)
    tp.save(tmp_path / "norange.pass.usda", root=tmp_path / "norange.retimed.usda", shot=shot)
    root = Sdf.Layer.FindOrOpen(str(tmp_path / "norange.retimed.usda"))
    assert (root.startTimeCode, root.endTimeCode) == (tp.new_key_times[0], tp.new_key_times[-1])
    assert tp.record.old_range == (0.0, 115.0)
    assert abs(root.endTimeCode - known[-1]) < 1.0


# --- item 7: rest or motion by what the pen does ----------------------------------------------


def _whole_pixels(sketch):
    """The sketch as a mouse gives it: positions rounded to whole pixels."""
    import dataclasses

    return dataclasses.replace(sketch, x=np.round(sketch.x), y=np.round(sketch.y))


def _camera_dolly(keys: np.ndarray):
    """A camera keyed on every frame, trucking steadily along x with a crane up and down in y."""
    from pxr import Gf, UsdGeom

    st = new_stage(end=float(keys[-1]))
    op = UsdGeom.Xform.Define(st, "/World/Cam").AddTranslateOp()
    u = keys / keys[-1]
    for t, a in zip(keys, u):
        op.Set(Gf.Vec3d(10 * a, 1.5 * np.sin(np.pi * a), 0), float(t))
    return st


def _acted_dolly(seed: int, *, scale: float = 40.0, jitter: float = 0.001, pixels: bool = True, share: float = 1.0):
    """The 480-frame dolly (keyed every frame) acted with the issue's mild timing, its length times ``share`` (1: at
    its real speed, 23 s for 400 px at scale 40), resting 0.3 s before and after; in whole pixels unless not ``pixels``.
    The stage, the sketch and the known new key times."""
    keys = np.arange(0.0, 481.0)
    st = _camera_dolly(keys)
    tm = target_motion(st, "/World/Cam", view="front")
    known, timing = _mild(keys, share)
    sk = perform(tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=seed, scale=scale, jitter=jitter,
                 lead_in=0.3, lead_out=0.3)
    return st, (_whole_pixels(sk) if pixels else sk), known


def test_a_slow_steady_move_in_whole_pixels_is_motion_not_a_chain_of_rests() -> None:
    from usdretime.timing._stroke import prepare_stroke

    st, sk, known = _acted_dolly(5)  # the jitter, rounded, flickers across pixel edges: 0.58 px of "noise"
    stroke = prepare_stroke(sk.t, np.column_stack([sk.x, sk.y]))
    moving_part = (0.5, float(sk.t[-1]) - 0.5)  # the performer rests 0.3 s before and after
    inner = [d for d in stroke.rests if d.t1 > moving_part[0] and d.t0 < moving_part[1]]
    assert inner == []  # the pen repeats each pixel ~7 samples, as long as its trend takes to cross one
    a, b = np.searchsorted(stroke.t, moving_part)
    moving = stroke.still[b] - stroke.still[a]
    assert moving > 0.95 * (stroke.arclength[b] - stroke.arclength[a])  # the move's length is not taken as rest
    tp = retime(st, "/World/Cam", sk, view="front")  # auto: refused before, dp reading the jitter as a 5 % overrun
    assert not tp.timing.nudged  # no key "fell on the same instant" (were 480 of 481)
    # the stop and the 0.3 s rest after it are told apart over a slow move's longer first phase (over 8 noise
    # deviations, 0.4 s here, the rest was a soft ease to the last sample and the last keys 7.9 frames late); how
    # finely the pixels let the timing be read is said
    assert [w.split(":")[0] for w in tp.timing.warnings] == ["the sketch's timing is coarse"], tp.timing.warnings
    assert "takes 0.56 frames to move as far as its noise (its jitter across whole pixels)" in tp.timing.warnings[0]
    err = np.abs(tp.new_key_times - known)
    assert err.mean() < 0.6 and err.max() < 1.5, (err.mean(), err[::60])  # was 235 frames off on average


def test_a_slow_steady_move_from_a_tablet_under_sub_pixel_jitter_is_motion_not_one_long_rest() -> None:
    from usdretime.timing._stroke import prepare_stroke

    # the dolly again, positions as a tablet gives them (not rounded): 17 px/s under 0.5 px of jitter, so over the
    # 50 ms speed window a still pen's jitter explains more than the move's speed, and seed 5's whole stroke was one
    # rest (0..23.6 s): every key but the first fell at its end, 480 of 481 nudged apart
    for seed in (5, 1, 2):
        st, sk, known = _acted_dolly(seed, pixels=False)
        stroke = prepare_stroke(sk.t, np.column_stack([sk.x, sk.y]))
        end = float(sk.t[-1])
        assert len(stroke.rests) == 2, (seed, [(d.t0, d.t1) for d in stroke.rests])
        before, after = stroke.rests
        assert before.t0 == 0.0 and abs(before.t1 - 0.3) < 0.05 and abs(after.t0 - (end - 0.3)) < 0.05 and after.t1 == end
        a, b = np.searchsorted(stroke.t, (0.5, end - 0.5))
        assert stroke.still[b] - stroke.still[a] > 0.95 * (stroke.arclength[b] - stroke.arclength[a])
        assert stroke.window > 40  # 0.35 s of smoothing: over 35 ms the jitter was most of the track's length
        tp = retime(st, "/World/Cam", sk, view="front")  # auto: refused before, dp reading a 5 % overrun
        err = np.abs(tp.new_key_times - known)
        assert err.mean() < 0.9 and err.max() < 1.6, (seed, err.mean(), err.max())  # keys 40 frames early after dp's trim


def test_a_resting_mouse_that_repeats_its_pixel_is_a_dwell_and_times_the_hold() -> None:
    from pxr import Gf, UsdGeom

    st = new_stage(end=72.0)
    op = UsdGeom.Xform.Define(st, "/World/Box").AddTranslateOp()
    keys = np.array([0.0, 12, 24, 36, 48, 60, 72])
    for t, (x, y) in zip(keys, [(0, 0), (2, 3), (4, 0), (4, 0), (6, 3), (8, 0), (10, 2)]):
        op.Set(Gf.Vec3d(x, y, 0), float(t))
    tm = target_motion(st, "/World/Box", view="front")
    new = np.array([0.0, 10, 22, 40, 50, 64, 80])  # the hold at keys 2..3 lasts 18 frames
    sk = _whole_pixels(perform(
        tm.path.times, tm.view.project(tm.path.positions), timing_from_keys(keys, new), tcps=TCPS, seed=6,
        scale=40.0, lead_in=0.3, lead_out=0.3,
    ))
    tp = retime(st, "/World/Box", sk, view="front")
    assert tp.timing.holds == ((2, 3),)
    assert not any("did not stay" in w for w in tp.warnings)
    assert np.max(np.abs(tp.new_key_times - new)) < 0.5, tp.new_key_times


# --- item 8: never silently wrong ---------------------------------------------------------------


def _zigzag():
    """A ball zig-zagging across seven keys, 8 frames apart."""
    from pxr import Gf, UsdGeom

    st = new_stage(end=48.0)
    op = UsdGeom.Xform.Define(st, "/World/Ball").AddTranslateOp()
    keys = np.array([0.0, 8, 16, 24, 32, 40, 48])
    for i, t in enumerate(keys):
        op.Set(Gf.Vec3d(float(i), 3.0 if i % 2 else 0.0, 0.0), float(t))
    return st, keys


def _acted(st, keys, new, **kw):
    tm = target_motion(st, "/World/Ball", view="front")
    kw.setdefault("jitter", 0.001)
    kw.setdefault("wobble", 0.003)
    return perform(tm.path.times, tm.view.project(tm.path.positions), timing_from_keys(keys, new), tcps=TCPS, seed=1, **kw)


def _refusal(st, sketch, **kw) -> str:
    from usdretime.timing._check import DoubtfulResult

    with pytest.raises(DoubtfulResult) as e:
        retime(st, "/World/Ball", sketch, view="front", **kw)
    msg = str(e.value)
    assert "\n" not in msg and "--accept-doubtful" in msg
    return msg


def test_a_stroke_shorter_than_a_frame_is_refused_as_a_squeezed_range() -> None:
    from usdretime.sketch import Sketch

    st, keys = _zigzag()
    good = _acted(st, keys, keys * 1.1)
    pick = np.linspace(0, len(good.t) - 1, 6).astype(int)
    short = Sketch(t=np.arange(6) / 240.0, x=good.x[pick], y=good.y[pick])  # the whole motion in 1/48 s
    assert "range 48 frames became 0.5" in _refusal(st, short)


def test_a_sketch_of_another_shape_is_refused_for_its_residual_and_its_nudged_keys() -> None:
    from usdretime.sketch import Sketch

    st, _ = _zigzag()
    th = np.linspace(0, 2 * np.pi, 400)
    circle = Sketch(t=np.arange(400) / 120.0, x=3 * np.cos(th), y=3 * np.sin(th))
    msg = _refusal(st, circle)
    assert "stays" in msg and "from it after alignment" in msg  # the residual
    assert "keys fell on one instant and were nudged apart" in msg


def test_an_overshoot_far_past_the_path_is_refused_by_its_residual_and_written_when_accepted() -> None:
    from match_cases import FRONT, case

    from usdretime.passes.retime import checked_time_keys

    c = case("bouncing", seed=1, overshoot=0.8)  # dp's match is 19 frames off on average
    timing, check = checked_time_keys(c.path, FRONT, c.sketch, tcps=TCPS)
    assert [d.check for d in check.doubts] == ["residual"]
    assert np.mean(np.abs(timing.new_key_times - c.truth)) > 5  # a doubt about a result that is wrong


def test_a_fast_acted_dolly_is_matched_on_a_track_smoothed_over_its_noise_not_trimmed_for_the_length_its_jitter_adds() -> None:
    # the dolly acted in 30-50 % of its length (7-12 s), fast enough for the usual smoothing, whose jitter still adds
    # 15-45 % to the track's length, more where the pen is slower: dp read 3-7 % overruns at the ends, trimmed them and
    # put every key after the trim up to 26 frames early (9-11 frames on average), half of them with nothing said
    from usdretime.passes.retime import project_path, sketch_stroke
    from usdretime.timing._matching import dp_correspondence

    for seed, share, pixels in ((2, 0.4, True), (3, 0.4, False), (2, 0.5, False), (1, 0.3, True), (5, 0.3, True)):
        st, sk, known = _acted_dolly(seed, share=share, pixels=pixels)
        tp = retime(st, "/World/Cam", sk, view="front")  # not refused, and nothing to say
        err = np.abs(tp.new_key_times - known)
        assert err.mean() <= 0.5 and err.max() <= 1.0, (seed, share, round(float(err.mean()), 2), round(float(err.max()), 2))
        assert not tp.check.doubtful and not [w for w in tp.warnings if "unmatched" in w], tp.warnings
        tm = target_motion(st, "/World/Cam", view="front")
        stroke = sketch_stroke(sk, tm.view)
        res = dp_correspondence(project_path(tm.path, tm.view, TCPS), stroke, 0.1)
        # no overrun read: a stroke slow for its noise on its projected length (which carries none of the jitter's
        # length), any other on the track smoothed over its noise
        assert res.match.extra() is None
        assert stroke.projected or (res.shape is stroke.wider_shape and res.shape.window > stroke.window)


def test_dp_trimming_a_jitter_sized_overrun_where_peaks_disagrees_by_frames_is_doubted_with_peaks_to_try() -> None:
    # the same dolly (40 % of its length, whole pixels) matched on its usual track and length alone, as before dp could
    # take the wider track or the length measured with dividers: dp trims a 6 % overrun the jitter made and every key
    # after it is up to 20 frames early; peaks, matching the same features, is within a frame of the truth, and the
    # check says so
    import dataclasses

    from usdretime.passes.retime import project_path, sketch_stroke
    from usdretime.timing._check import check_timing
    from usdretime.timing._engine import MatchOptions, time_path

    st, sk, known = _acted_dolly(1, share=0.4)
    tm = target_motion(st, "/World/Cam", view="front")
    path = project_path(tm.path, tm.view, TCPS)
    stroke = sketch_stroke(sk, tm.view)
    usual = dataclasses.replace(stroke, dividers=False, _shapes=[], _divided=[], _features={}, _matches={})
    usual._shapes.append(None)  # no wider track to try
    options = MatchOptions(method="auto")
    timing = time_path(path, usual, options)
    check = check_timing(path, usual, timing, options)
    # and dp on the sketch's length measured without what its jitter adds places keys frames from it too
    assert [d.check for d in check.doubts] == ["disagree", "jitter's length"] and "try --match peaks" in check.message()
    assert check.figures["peaks vs dp (frames)"] > 10
    assert np.mean(np.abs(timing.new_key_times - known)) > 5.0
    peaks = time_path(path, usual, dataclasses.replace(options, method="peaks"))
    assert np.mean(np.abs(peaks.new_key_times - known)) < 1.0


def test_peaks_asked_for_where_it_puts_keys_frames_from_the_sketchs_shape_is_refused_with_auto_or_dp_to_try() -> None:
    # the dolly's crane has one flat apex, and under jitter the sketch's extremum slides along it: --match peaks
    # wrote the dolly acted in half its length 28.7 frames off on average (a key 114 frames off), with nothing said
    from usdretime.timing._check import DoubtfulResult

    st, sk, known = _acted_dolly(2, share=0.5, pixels=False)
    with pytest.raises(DoubtfulResult) as e:
        retime(st, "/World/Cam", sk, view="front", match="peaks")
    assert "try --match auto or dp" in str(e.value)
    kept = retime(st, "/World/Cam", sk, view="front", match="peaks", accept_doubtful=True)
    off = kept.check.figures["peaks vs dp (frames)"]
    assert off > 3.0 and f"peaks places a key {off:.1f} frames from where the sketch's shape puts it" in str(e.value)
    err = np.abs(kept.new_key_times - known)
    assert err.mean() > 3.0 and err.max() > off - 1.0, (err.mean(), err.max())  # what it would have written
    auto = retime(st, "/World/Cam", sk, view="front")
    assert np.mean(np.abs(auto.new_key_times - known)) < 0.5 and not auto.check.doubtful


def test_peaks_asked_for_on_the_built_in_demos_is_not_doubted(tmp_path) -> None:
    from usdretime import shots
    from usdretime.sketch import read_sketch
    from usdretime.usd.stage import open_stage

    for name in shots.names():
        info, sketch = shots.build(name, tmp_path / name)
        tp = retime(open_stage(info.file), info.target, read_sketch(sketch), view=info.view, match="peaks")
        assert not tp.check.doubtful and tp.check.figures["peaks vs dp (frames)"] < 1.0, (name, tp.check.figures)


def test_a_move_too_slow_for_its_pixels_to_time_within_a_frame_is_refused_with_what_to_try(tmp_path) -> None:
    # the dolly in a 100-pixel view, in whole pixels: 4 px/s, a pixel every 0.23 s, and the keys landed 3-5 frames
    # off on average with no warning; the pen takes 1.6 frames to move as far as its jitter (flickering across pixels)
    st, sk, known = _acted_dolly(4, scale=10.0, jitter=0.002)
    from usdretime.timing._check import DoubtfulResult

    with pytest.raises(DoubtfulResult) as e:
        retime(st, "/World/Cam", sk, view="front")
    assert "1.6 frames to move as far as its noise (its jitter across whole pixels), so its timing cannot be read within a frame" in str(e.value)
    assert "zoom the view in" in str(e.value)
    kept = retime(st, "/World/Cam", sk, view="front", accept_doubtful=True)
    assert kept.check.figures["timing resolution (frames)"] == pytest.approx(1.58, abs=0.02)
    assert np.mean(np.abs(kept.new_key_times - known)) > 3.0  # what it would have written
    # in a 400-pixel view the same move is timed, with the coarseness said
    st, sk, known = _acted_dolly(4)
    tp = retime(st, "/World/Cam", sk, view="front")
    assert any(w.startswith("the sketch's timing is coarse: ") for w in tp.warnings)
    assert np.mean(np.abs(tp.new_key_times - known)) < 1.0


def test_a_rest_in_whole_pixels_before_a_slow_move_is_found_though_most_samples_repeat() -> None:
    # in a 200-pixel view the still pen repeats its pixel and the moving one repeats each for 14 samples: the median
    # second difference is 0, so the noise read 0, the onset fit's first phase shrank to one pixel, and the 0.3 s
    # rest was taken as the start of the motion (every key 7-14 frames late)
    from usdretime.timing._onset import fit_motion

    for seed in (2, 3):
        _, sk, _ = _acted_dolly(seed, scale=20.0)
        m = fit_motion(sk.t, np.column_stack([sk.x, sk.y]))
        assert m.onset.rested and abs(m.onset.time - 0.3) < 0.08, (seed, m.onset)


def _worst_key_off(timing, case) -> float:
    """The largest |new − known| key time (frames) of a suite case's timing."""
    new = np.asarray(timing.new_key_times)
    return float(np.max(np.abs(new[np.arange(len(new)) if case.known is None else case.known] - case.truth)))


DOUBTED_PEAKS = {
    "Int attribute", "looping with flat extrema seed=1", "looping with flat extrema seed=2", "looping with flat extrema seed=3",
    *(f"bouncing seed={s} tilt={t} early=0 over=0" for s, t in ((1, 15), (1, 30), (2, -30), (2, 15), (2, 30), (3, 30))),
}
"""The suite cases whose --match peaks result the self-check doubts ("off shape"): every one a key over 3 frames off."""


@pytest.mark.slow  # every suite case: 12-17 s; the full run has it, the inner loop does not
def test_no_check_fires_on_any_accuracy_or_matching_suite_case_or_built_in_shot_but_peaks_keys_frames_off(tmp_path, monkeypatch) -> None:
    import suite_numbers as SN

    import usdretime.passes.retime as R

    seen, timings = [], []
    checked = R.checked_time_keys

    def recording(*a, **kw):
        timing, check = checked(*a, **kw)
        seen.append(check)
        timings.append(timing)
        return timing, check

    monkeypatch.setattr(R, "checked_time_keys", recording)  # retime() checks every result
    monkeypatch.setattr(R, "time_keys", lambda *a, **kw: recording(*a, **kw)[0])  # the suites' synthetic cases
    groups = {
        "accuracy": SN.accuracy_cases(tmp_path), "dp": SN.dp_cases(tmp_path), "range": SN.range_cases(),
        "snap": SN.snap_cases(), "ease": SN.ease_cases(), "taps": SN.taps_cases(), "3d": SN.three_d_cases(),
        "targets": SN.targets_cases(), "editing": SN.editing_cases(tmp_path),
    }
    recorded = json.loads(SUITE_NUMBERS.read_text())["suites"]
    from usdretime.errors import UsdRetimeError
    from usdretime.timing._check import DoubtfulResult

    doubted_peaks, peaks_off = set(), set()
    for group, cases in groups.items():
        numbers = recorded["accuracy"] if group == "accuracy" else recorded["matching"][group]
        for name, c in cases.items():
            for m in SN.METHODS:
                n = len(seen)
                refused = numbers[name]["methods"][m].get("refused")  # what the suite numbers recorded
                try:
                    c.run(m)
                except DoubtfulResult as e:
                    # --match peaks asked for where it is truly frames off is the one doubt expected (below)
                    assert m == "peaks" and [d.check for d in e.check.doubts] == ["off shape"], (name, m, str(e))
                    assert _worst_key_off(timings[-1], c) > 3.0, name  # what the refusal kept back is wrong
                    assert refused == "DoubtfulResult", (name, m, refused)
                    doubted_peaks.add(name)
                    peaks_off.add(name)
                    continue
                except UsdRetimeError as e:  # a refusal before any result to check: the one the suite numbers record
                    assert type(e).__name__ == refused, (name, m, str(e), refused)
                    continue
                assert refused is None, (name, m, refused)
                assert len(seen) > n, (name, m)  # every result the case gave was checked
                for ch, timing in zip(seen[n:], timings[n:]):
                    if m == "peaks" and _worst_key_off(timing, c) > 3.0:
                        peaks_off.add(name)
                    if not ch.doubtful:
                        continue
                    assert m == "peaks" and [d.check for d in ch.doubts] == ["off shape"], (name, m, ch.message())
                    assert _worst_key_off(timing, c) > 3.0, name  # a doubt about a result that is wrong
                    doubted_peaks.add(name)
    # peaks asked for on the flat extrema, the Int attribute and the tilted dp cases: a key 3-17 frames off each, doubted;
    # peaks on the early-start and overshooting dp cases is as far off and not doubted (its features still fit the shape)
    assert doubted_peaks == DOUBTED_PEAKS, (sorted(doubted_peaks - DOUBTED_PEAKS), sorted(DOUBTED_PEAKS - doubted_peaks))
    assert doubted_peaks < peaks_off


def test_the_cli_refuses_a_doubtful_result_in_one_line_writes_it_when_accepted_and_checks_without_writing(tmp_path) -> None:
    from support import assert_one_line_error, run_cli

    from usdretime.sketch import Sketch, write_sketch

    st, _ = _zigzag()
    shot = tmp_path / "zigzag.usda"
    st.GetRootLayer().Export(str(shot))
    th = np.linspace(0, 2 * np.pi, 400)
    sketch = tmp_path / "circle.json"
    write_sketch(sketch, Sketch(t=np.arange(400) / 120.0, x=3 * np.cos(th), y=3 * np.sin(th)))
    out, root = tmp_path / "p.usda", tmp_path / "r.usda"
    base = ("retime", shot, "--target", "/World/Ball", "--sketch", sketch, "--view", "front")
    refused = run_cli(*base, "-o", out, "--root", root)
    assert_one_line_error(refused, 1, "looks wrong", "nudged apart", "--accept-doubtful")
    assert not out.exists() and not root.exists()
    checked = run_cli(*base, "--check")
    assert checked.code == 1 and "dp residual:" in checked.out and "looks wrong" in checked.out
    assert "written anyway" not in checked.err  # --check writes nothing, and does not say it did
    assert not out.exists() and not root.exists()
    kept = run_cli(*base, "-o", out, "--root", root, "--accept-doubtful")
    assert kept.code == 0, kept.err
    assert out.exists() and root.exists() and "written anyway" in kept.err


# --- the other shots of the issue: a spin-only vertex and a scalar, acted with jitter ----------------


def _act_mild(tm, seed: int):
    known, timing = _mild(tm.path.key_times)
    sk = perform(
        tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=seed, wobble=0.003, jitter=0.001,
        lead_in=0.3, lead_out=0.3,
    )
    return known, sk


def test_a_vertex_of_a_mesh_that_only_spins_lands_on_its_acted_timing() -> None:
    from pxr import Gf, UsdGeom, Vt

    st = new_stage(end=96.0)
    mesh = UsdGeom.Mesh.Define(st, "/World/Spin")
    mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(1, 0.5, 1), Gf.Vec3f(0, 2, 0)]))
    op = mesh.AddRotateYOp()
    for t, a in zip((0.0, 24.0, 48.0, 72.0, 96.0), (0.0, 70.0, 200.0, 290.0, 360.0)):
        op.Set(a, t)
    tm = target_motion(st, "/World/Spin", view="top", point=0)
    known, sk = _act_mild(tm, seed=7)
    tp = retime(st, "/World/Spin", sk, view="top", point=0)
    assert not tp.check.doubtful
    err = np.abs(tp.new_key_times - known)
    # within half a frame on average (0.47 today); its worst key 1.17 frames, over the frame the other cases meet, is
    # held to that number plus the ceiling margin of the known-short cells (tests/ceilings.py)
    assert np.mean(err) < 0.5 and np.max(err) <= 1.17 + WORST_MARGIN, (tp.new_key_times, known)


def test_a_scalar_attribute_acted_with_jitter_lands_on_its_acted_timing() -> None:
    from pxr import Sdf, UsdGeom

    st = new_stage(end=96.0)
    attr = UsdGeom.Xform.Define(st, "/World/Arm").GetPrim().CreateAttribute("xformOp:rotateX", Sdf.ValueTypeNames.Float)
    for t, v in zip((0.0, 20.0, 44.0, 70.0, 96.0), (0.0, 45.0, -10.0, 30.0, 5.0)):
        attr.Set(v, t)
    tm = target_motion(st, "/World/Arm.xformOp:rotateX")
    known, sk = _act_mild(tm, seed=8)
    tp = retime(st, "/World/Arm.xformOp:rotateX", sk)
    assert not tp.check.doubtful
    assert np.max(np.abs(tp.new_key_times - known)) < 1.0, (tp.new_key_times, known)
