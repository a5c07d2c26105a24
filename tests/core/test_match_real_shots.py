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
