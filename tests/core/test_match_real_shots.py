"""Shots built like the real, public ones of issue 13 (a two-key loop, a long camera move acted at its real
speed in whole pixels, a resting mouse, a spin-only vertex, a scalar with jitter, a shot with no time range),
each acted with a known timing and retimed: the key times must land on it, and the tool must never be
silently wrong (its self-check refuses what it cannot match, and fires on none of these)."""

from __future__ import annotations

import numpy as np
from support import new_stage

from usdretime.passes.retime import retime
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.targets import target_motion

TCPS = 24.0


def _mild(old: np.ndarray) -> tuple[np.ndarray, object]:
    """The issue's mild known timing: 1.15x the length, the first half of it in 35 % of the new time."""
    first, last = float(old[0]), float(old[-1])
    mid = 0.5 * (first + last)
    length = 1.15 * (last - first)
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


def test_a_slow_steady_move_in_whole_pixels_is_motion_not_a_chain_of_rests() -> None:
    from usdretime.timing.stroke import prepare_stroke

    keys = np.arange(0.0, 481.0)  # 480 frames keyed every frame, acted at its real speed: 23 s for 400 px
    st = _camera_dolly(keys)
    tm = target_motion(st, "/World/Cam", view="front")
    known, timing = _mild(keys)
    sk = _whole_pixels(perform(
        tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=5, scale=40.0, jitter=0.001,
        lead_in=0.3, lead_out=0.3,  # the jitter, rounded, flickers across pixel edges: 0.58 px of "noise"
    ))
    stroke = prepare_stroke(sk.t, np.column_stack([sk.x, sk.y]))
    moving_part = (0.5, float(sk.t[-1]) - 0.5)  # the performer rests 0.3 s before and after
    inner = [d for d in stroke.rests if d.t1 > moving_part[0] and d.t0 < moving_part[1]]
    assert inner == []  # the pen repeats each pixel ~7 samples, as long as its trend takes to cross one
    a, b = np.searchsorted(stroke.t, moving_part)
    moving = stroke.still[b] - stroke.still[a]
    assert moving > 0.95 * (stroke.arclength[b] - stroke.arclength[a])  # the move's length is not taken as rest
    tp = retime(st, "/World/Cam", sk, view="front", match="peaks")
    assert tp.timing.warnings == ()  # no key "fell on the same instant" (were 480 of 481: range 0..0.27)
    # within 2 % of the move's length (it was 235 frames off on average); where the rest after it ends is
    # the onset/offset estimate's to say (issue 13, item 1), not this rule's
    assert np.mean(np.abs(tp.new_key_times - known)) < 0.02 * known[-1], tp.new_key_times[::60]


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
