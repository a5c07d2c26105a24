"""A refusal says what to try, and never the matcher that just ran; a prim that only turns is told how to act it."""

from __future__ import annotations

import re

import numpy as np
import pytest
from support import assert_one_line_error, new_stage, run_cli

from usdretime.errors import MatchError
from usdretime.passes.retime import checked_time_keys
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.targets import target_motion

TCPS = 24.0


def _named_matchers(hint: str) -> set[str]:
    """The matchers a doubt's hint says to try (``try --match a or b``)."""
    m = re.search(r"--match ((?:\w+)(?: or \w+)*)", hint)
    return set(m.group(1).split(" or ")) if m else set()


def _zigzag():
    from pxr import Gf, UsdGeom

    st = new_stage(end=48.0)
    op = UsdGeom.Xform.Define(st, "/World/Ball").AddTranslateOp()
    for i, t in enumerate(np.arange(0.0, 49.0, 8.0)):
        op.Set(Gf.Vec3d(float(i), 3.0 if i % 2 else 0.0, 0.0), float(t))
    return st


def _straight_dolly():
    """A camera trucking 8 m along x in centimetres (Z-up), eased in and out as keyed, a key every frame; its crane
    runs in depth, so the front view sees a straight line, one featureless stroke."""
    from pxr import Gf, UsdGeom

    st = new_stage(end=120.0, up="Z")
    UsdGeom.SetStageMetersPerUnit(st, 0.01)
    op = UsdGeom.Xform.Define(st, "/World/Cam").AddTranslateOp()
    for t in np.arange(0.0, 121.0):
        a = 0.5 - 0.5 * np.cos(np.pi * min(t, 100.0) / 100.0)
        op.Set(Gf.Vec3d(800 * a, 40 * np.sin(np.pi * a), 150.0), float(t))
    return st


def _acted(st, target: str, new_of, seed: int, **kw):
    tm = target_motion(st, target, view="front")
    new = new_of(tm.path.key_times)
    return tm, perform(tm.path.times, tm.view.project(tm.path.positions), timing_from_keys(tm.path.key_times, new),
                       tcps=TCPS, seed=seed, jitter=0.001, wobble=0.003, **kw)


@pytest.mark.parametrize("method", ["auto", "peaks", "dp"])
def test_no_doubt_suggests_the_matcher_that_just_ran(method: str) -> None:
    from usdretime.sketch import Sketch

    cases = []
    st = _zigzag()
    th = np.linspace(0, 2 * np.pi, 400)  # a circle for a zig-zag: nudged keys and a shape far from the path
    cases.append((st, "/World/Ball", Sketch(t=np.arange(400) / 120.0, x=3 * np.cos(th), y=3 * np.sin(th))))
    st = _straight_dolly()
    for seed in (1, 2):
        cases.append((st, "/World/Cam", _acted(st, "/World/Cam", lambda k: np.where(k <= 100, k * 1.08, 108 + (k - 100) * 1.5), seed)[1]))
    hints = 0
    for st, target, sketch in cases:
        tm = target_motion(st, target, view="front")
        try:
            timing, check = checked_time_keys(tm.path, tm.view, sketch, tcps=TCPS, method=method)
        except MatchError:  # peaks cannot match a circle to a zig-zag at all, and says so: no doubt to read
            continue
        ran = {"auto", *timing.method.split("+")} if method == "auto" else {method}
        for d in check.doubts:
            named = _named_matchers(d.hint)
            assert not named & ran, (method, timing.method, d.line())
            hints += bool(named)
    assert hints > 0  # some doubt did name a matcher to try


def test_auto_on_a_featureless_stroke_whose_arclength_is_frames_from_its_shape_takes_dp_and_peaks_is_told_to_try_it() -> None:
    st = _straight_dolly()
    _, sk = _acted(st, "/World/Cam", lambda k: np.where(k <= 100, k * 1.08, 108 + (k - 100) * 1.5), 1)
    tm = target_motion(st, "/World/Cam", view="front")
    timing, _ = checked_time_keys(tm.path, tm.view, sk, tcps=TCPS)
    assert timing.method == "dp" and "no feature above the threshold" in timing.reason, timing.reason
    timing, check = checked_time_keys(tm.path, tm.view, sk, tcps=TCPS, method="peaks")
    assert [d.check for d in check.doubts] == ["off shape"], check.message()
    assert check.doubts[0].hint == "try --match auto or dp"


def test_a_prim_that_only_turns_is_told_to_act_a_vertex_or_an_attribute_not_another_view(tmp_path) -> None:
    from pxr import Gf, Usd, UsdGeom

    from usdretime.sketch import Sketch, write_sketch

    shot = tmp_path / "spin.usda"
    st = Usd.Stage.CreateNew(str(shot))
    st.SetStartTimeCode(0)
    st.SetEndTimeCode(48)
    mesh = UsdGeom.Mesh.Define(st, "/World/Top")
    mesh.GetPointsAttr().Set([Gf.Vec3f(1, 0.5, 0), Gf.Vec3f(-1, 0.5, 1), Gf.Vec3f(0, 1, 0)])
    op = mesh.AddRotateYOp()
    for t, a in ((0.0, 0.0), (24.0, 180.0), (48.0, 360.0)):
        op.Set(a, t)
    st.GetRootLayer().Save()
    t = np.arange(240) / 120.0
    sketch = write_sketch(tmp_path / "take.json", Sketch(t=t, x=np.cos(np.pi * t), y=np.sin(np.pi * t)))
    for command in (("retime", "-o", tmp_path / "spin.pass.usda"), ("peaks",)):
        run = run_cli(command[0], shot, "--target", "/World/Top", "--sketch", sketch, *command[1:])
        assert_one_line_error(run, 1, "/World/Top", "--point N", "PRIM.ATTR")
        assert "--view" not in run.err
    assert not (tmp_path / "spin.pass.usda").exists()
    acted = run_cli("peaks", shot, "--target", "/World/Top", "--point", "0", "--view", "top")  # the hint works
    assert acted.code == 0, acted.err
