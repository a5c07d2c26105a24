"""Retiming real USD stages: the pass composes the new timing with exactly the old values.

    shot (old)   0 ------ 6 ------ 12 ------ 18        keys of /World/Ball
    pass (new)   0 --- 4 -------- 13 ---- 19           W(6)=4, W(12)=13, W(18)=19
    root         subLayers = [pass, shot]: the pass's samples win, values untouched
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from support import keyed_prim, new_stage, perform_on

from usdretime.errors import PrimError, UsageError
from usdretime.passes.retime import retime
from usdretime.usd.stage import open_stage


def bounce_stage(tcps: float = 24.0, up: str = "Y"):
    stage = new_stage(tcps, up, 0, 24)
    keys = [0.0, 6.0, 12.0, 18.0, 24.0]
    if up == "Y":
        pos = [(0, 0, 0), (1, 3, 0), (2, 0, 0), (3, 2, 0), (4, 0, 0)]
    else:
        pos = [(0, 0, 0), (1, 0, 3), (2, 0, 0), (3, 0, 2), (4, 0, 0)]
    keyed_prim(stage, "/World/Ball", keys, pos)
    return stage, np.array(keys)


NEW = np.array([0.0, 4.0, 13.0, 19.0, 30.0])


def sample_map(attr, times):
    return {t: attr.Get(t) for t in times}


def test_retimed_root_has_new_key_times_and_exactly_the_old_values(tmp_path: Path) -> None:
    stage, keys = bounce_stage()
    shot = tmp_path / "shot.usda"
    stage.GetRootLayer().Export(str(shot))
    stage = open_stage(shot)
    sk = perform_on(stage, "/World/Ball", "front", NEW, wobble=0.003, jitter=0.001, seed=3)
    tp = retime(stage, "/World/Ball", sk)
    assert np.abs(tp.new_key_times - NEW).max() < 0.5
    tp.save(tmp_path / "p.usda", root=tmp_path / "root.usda", shot=shot)
    from pxr import Usd

    old_stage, new_stage_ = Usd.Stage.Open(str(shot)), Usd.Stage.Open(str(tmp_path / "root.usda"))
    old = old_stage.GetAttributeAtPath("/World/Ball.xformOp:translate")
    new = new_stage_.GetAttributeAtPath("/World/Ball.xformOp:translate")
    assert np.allclose(new.GetTimeSamples(), tp.new_key_times, atol=1e-9)
    for t_old, t_new in zip(keys, tp.new_key_times):
        assert np.abs(np.array(new.Get(float(t_new))) - np.array(old.Get(float(t_old)))).max() <= 1e-9


@pytest.mark.parametrize("pass_ext, root_ext", [(".usda", ".usda"), (".usdc", ".usda"), (".usdc", ".usdc")])
def test_passes_round_trip_through_usda_and_usdc(tmp_path: Path, pass_ext: str, root_ext: str) -> None:
    stage, keys = bounce_stage()
    shot = tmp_path / "shot.usdc"
    stage.GetRootLayer().Export(str(shot))
    stage = open_stage(shot)
    tp = retime(stage, "/World/Ball", perform_on(stage, "/World/Ball", "front", NEW))
    p, r = tp.save(tmp_path / f"pass{pass_ext}", root=tmp_path / f"root{root_ext}", shot=shot)
    from pxr import Sdf, Usd

    layer = Sdf.Layer.FindOrOpen(str(p))
    assert layer.customLayerData["usdretime"]["target"] == "/World/Ball"
    composed = Usd.Stage.Open(str(r))
    a = composed.GetAttributeAtPath("/World/Ball.xformOp:translate")
    assert np.allclose(a.GetTimeSamples(), tp.new_key_times, atol=1e-9)


def test_the_users_shot_is_never_written(tmp_path: Path) -> None:
    stage, _ = bounce_stage()
    shot = tmp_path / "shot.usda"
    stage.GetRootLayer().Export(str(shot))
    before = hashlib.sha256(shot.read_bytes()).hexdigest()
    mtime = shot.stat().st_mtime_ns
    stage = open_stage(shot)
    tp = retime(stage, "/World/Ball", perform_on(stage, "/World/Ball", "front", NEW))
    tp.save(tmp_path / "p.usda", root=tmp_path / "r.usda", shot=shot)
    assert hashlib.sha256(shot.read_bytes()).hexdigest() == before and shot.stat().st_mtime_ns == mtime
    with pytest.raises(Exception, match="your own layers"):
        tp.save(shot, force=True)
    assert hashlib.sha256(shot.read_bytes()).hexdigest() == before


def test_pass_copies_time_codes_per_second_so_usd_does_not_rescale_it(tmp_path: Path) -> None:
    # without timeCodesPerSecond on the pass, USD would map samples at 10 and 20 to 12.5 and 25
    stage, keys = bounce_stage(tcps=30.0)
    shot = tmp_path / "shot.usda"
    stage.GetRootLayer().Export(str(shot))
    stage = open_stage(shot)
    tp = retime(stage, "/World/Ball", perform_on(stage, "/World/Ball", "front", NEW))
    p, r = tp.save(tmp_path / "p.usda", root=tmp_path / "r.usda", shot=shot)
    from pxr import Sdf, Usd

    from pxr import UsdGeom

    for path in (p, r):
        layer = Sdf.Layer.FindOrOpen(str(path))
        assert layer.timeCodesPerSecond == 30.0 and layer.framesPerSecond == 30.0
        assert layer.pseudoRoot.GetInfo("upAxis") == "Y"
        assert layer.pseudoRoot.GetInfo("metersPerUnit") == UsdGeom.GetStageMetersPerUnit(stage)
    composed_stage = Usd.Stage.Open(str(r))
    composed = composed_stage.GetAttributeAtPath("/World/Ball.xformOp:translate")
    assert np.allclose(composed.GetTimeSamples(), tp.new_key_times, atol=1e-9)
    # the pass under the shot in another tool's 30-tcps stack keeps its samples where they were written
    alone = Sdf.Layer.CreateAnonymous(".usda")
    alone.timeCodesPerSecond = 30.0
    alone.subLayerPaths = [str(p), str(shot)]
    alone_stage = Usd.Stage.Open(alone)
    assert np.allclose(alone_stage.GetAttributeAtPath("/World/Ball.xformOp:translate").GetTimeSamples(), tp.new_key_times)
    root = Sdf.Layer.FindOrOpen(str(r))
    assert root.startTimeCode == pytest.approx(float(tp.warp(0.0)))
    assert root.endTimeCode == pytest.approx(float(tp.warp(24.0)))


def test_z_up_stage_views_are_turned_so_up_is_z() -> None:
    from usdretime.usd.views import resolve_view

    stage, keys = bounce_stage(up="Z")
    p = np.array([[1.0, 2.0, 3.0]])
    assert resolve_view(stage, "front").project(p).tolist() == [[1.0, 3.0]]  # right +X, up +Z
    assert resolve_view(stage, "side").project(p).tolist() == [[2.0, 3.0]]  # right +Y, up +Z
    assert resolve_view(stage, "top").project(p).tolist() == [[1.0, 2.0]]  # right +X, up +Y
    sk = perform_on(stage, "/World/Ball", "front", NEW, seed=5)
    tp = retime(stage, "/World/Ball", sk, view="front")
    assert np.abs(tp.new_key_times - NEW).max() < 0.5
    # the bounce is along X and Z: looking down -X ("side") it still moves, but a ball bouncing in
    # place along Z seen from the top does not move at all in that view
    from pxr import Gf

    stage.GetPrimAtPath("/World/Ball").GetAttribute("xformOp:translate").Set(Gf.Vec3d(0, 0, 0), 12.0)
    for t in (0.0, 6.0, 18.0, 24.0):
        stage.GetPrimAtPath("/World/Ball").GetAttribute("xformOp:translate").Set(Gf.Vec3d(0, 0, t / 6), t)
    with pytest.raises(PrimError, match="does not move in the top view"):
        retime(stage, "/World/Ball", sk, view="top")


def test_y_up_named_views_follow_mayas_conventions() -> None:
    from usdretime.usd.views import resolve_view

    stage, _ = bounce_stage(up="Y")
    p = np.array([[1.0, 2.0, 3.0]])
    assert resolve_view(stage, "front").project(p).tolist() == [[1.0, 2.0]]  # right +X, up +Y
    assert resolve_view(stage, "side").project(p).tolist() == [[-3.0, 2.0]]  # right -Z, up +Y
    assert resolve_view(stage, "top").project(p).tolist() == [[1.0, -3.0]]  # right +X, up -Z


def test_a_camera_prim_is_a_view(tmp_path: Path) -> None:
    from pxr import Gf, UsdGeom

    stage, keys = bounce_stage()
    cam = UsdGeom.Camera.Define(stage, "/Cam")
    cam.AddTranslateOp().Set(Gf.Vec3d(2, 1, 20))
    cam.CreateFocalLengthAttr(35.0)
    sk = perform_on(stage, "/World/Ball", "/Cam", NEW, seed=6)
    tp = retime(stage, "/World/Ball", sk, view="/Cam")
    assert tp.view.perspective and np.abs(tp.new_key_times - NEW).max() < 0.5
    with pytest.raises(PrimError, match="not a Camera"):
        retime(stage, "/World/Ball", sk, view="/World/Ball")


def character_stage():
    """A moving root with the target under it, a sibling keyed at other times, and assorted attributes."""
    from pxr import Gf, Sdf, Ts, UsdGeom, Vt

    stage = new_stage(24.0, "Y", 0, 24)
    keys = [0.0, 6.0, 12.0, 18.0, 24.0]
    keyed_prim(stage, "/Char", [0.0, 24.0], [(0, 0, 0), (2, 0, 0)], kind="Xform")
    keyed_prim(stage, "/Char/Hand", keys, [(0, 0, 0), (1, 3, 0), (2, 0, 0), (3, 2, 0), (4, 0, 0)])
    head = UsdGeom.Xform.Define(stage, "/Char/Head")
    rot = head.AddRotateYOp()
    for t, v in [(3.0, 0.0), (9.0, 40.0), (15.0, -20.0), (21.0, 0.0)]:
        rot.Set(v, t)
    vis = UsdGeom.Imageable(head.GetPrim()).CreateVisibilityAttr()
    vis.Set(UsdGeom.Tokens.inherited, 0.0)
    vis.Set(UsdGeom.Tokens.invisible, 10.0)
    mesh = UsdGeom.Mesh.Define(stage, "/Char/Body")
    pts = mesh.CreatePointsAttr()
    for t in (1.0, 11.0, 23.0):
        pts.Set(Vt.Vec3fArray([Gf.Vec3f(t, 0, 0), Gf.Vec3f(0, t, 0), Gf.Vec3f(0, 0, t)]), t)
    blink = mesh.GetPrim().CreateAttribute("char:blink", Sdf.ValueTypeNames.Float)
    for t, v in [(2.0, 0.0), (2.5, 1.0), (3.0, 0.0)]:
        blink.Set(v, t)
    ant = UsdGeom.Xform.Define(stage, "/Char/Antenna").AddRotateZOp()
    spline = Ts.Spline("float")
    for t, v, w, m in [(0.0, 0.0, 2.0, 1.5), (10.0, 20.0, 3.0, -0.5), (20.0, 5.0, 2.0, 0.0)]:
        spline.SetKnot(Ts.Knot(typeName="float", time=t, value=v, nextInterp=Ts.InterpCurve,
                               preTanWidth=w, preTanSlope=m, postTanWidth=w, postTanSlope=m))
    ant.GetAttr().SetSpline(spline)
    keyed_prim(stage, "/Other", [0.0, 24.0], [(0, 0, 0), (0, 5, 0)])
    return stage, np.array(keys)


def test_default_group_is_the_subtree_of_the_highest_animated_ancestor() -> None:
    stage, keys = character_stage()
    sk = perform_on(stage, "/Char/Hand", "front", NEW, seed=8)
    tp = retime(stage, "/Char/Hand", sk)
    assert tp.group == ("/Char",)
    assert tp.layer.GetPrimAtPath("/Other") is None  # outside the group: not touched


def test_every_animated_attribute_in_the_group_moves_by_the_warp_with_its_values_kept() -> None:
    from pxr import Sdf, Usd

    stage, keys = character_stage()
    sk = perform_on(stage, "/Char/Hand", "front", NEW, seed=8)
    tp = retime(stage, "/Char/Hand", sk)
    root = Sdf.Layer.CreateAnonymous(".usda")
    root.subLayerPaths = [tp.layer.identifier, stage.GetRootLayer().identifier]
    root.timeCodesPerSecond = 24.0
    new_stage_ = Usd.Stage.Open(root)
    w = tp.warp
    checked = 0
    for path in ["/Char.xformOp:translate", "/Char/Hand.xformOp:translate", "/Char/Head.xformOp:rotateY",
                 "/Char/Head.visibility", "/Char/Body.points", "/Char/Body.char:blink"]:
        a_old = stage.GetAttributeAtPath(path)
        a_new = new_stage_.GetAttributeAtPath(path)
        old_times = a_old.GetTimeSamples()
        assert np.allclose(a_new.GetTimeSamples(), w(np.array(old_times)), atol=1e-9), path
        for t in old_times:
            assert a_new.Get(float(w(t))) == a_old.Get(t), (path, t)
            checked += 1
    assert checked == 19  # 2 + 5 + 4 + 2 + 3 + 3 samples
    # the spline keeps its shape through the warp: new(W(t)) == old(t) densely
    s_old = stage.GetAttributeAtPath("/Char/Antenna.xformOp:rotateZ")
    s_new = new_stage_.GetAttributeAtPath("/Char/Antenna.xformOp:rotateZ")
    assert s_new.HasSpline()
    for t in np.linspace(-2.0, 26.0, 281):
        assert s_new.Get(float(w(t))) == pytest.approx(s_old.Get(float(t)), abs=1e-4)


def test_a_group_that_leaves_out_an_animated_ancestor_is_warned_about() -> None:
    stage, keys = character_stage()
    sk = perform_on(stage, "/Char/Hand", "front", NEW, seed=8)
    tp = retime(stage, "/Char/Hand", sk, group=["/Char/Hand"])
    assert tp.group == ("/Char/Hand",)
    assert any("leaves out /Char" in w and "world" in w for w in tp.warnings)


def test_pass_records_what_made_it() -> None:
    stage, keys = bounce_stage()
    sk = perform_on(stage, "/World/Ball", "front", NEW, seed=9)
    tp = retime(stage, "/World/Ball", sk, threshold=0.05)
    rec = tp.layer.customLayerData["usdretime"]
    assert rec["target"] == "/World/Ball" and list(rec["group"]) == ["/World/Ball"]
    assert rec["view"] == "front" and rec["threshold"] == 0.05 and rec["method"] in ("peaks", "dp", "peaks+dp")
    assert list(rec["warp"]["new"]) == pytest.approx(list(tp.new_key_times))
    assert len(rec["sketch"]["t"]) == len(sk) and list(rec["sketch"]["x"])[:3] == pytest.approx(list(sk.x[:3]))
    kinds = [rec["features"]["path"][k]["kind"] for k in sorted(rec["features"]["path"], key=int)]
    assert kinds[0] == "start" and kinds[-1] == "end"


def test_bad_target_paths_are_usage_errors_or_prim_errors() -> None:
    stage, _ = bounce_stage()
    sk = perform_on(stage, "/World/Ball", "front", NEW)
    with pytest.raises(UsageError, match="not an absolute prim path"):
        retime(stage, "World//Ball", sk)
    with pytest.raises(PrimError, match="no such prim"):
        retime(stage, "/World/Nope", sk)
    with pytest.raises(PrimError, match="not transformable"):
        retime(stage, "/World", sk)
    from pxr import Gf, UsdGeom

    UsdGeom.Xform.Define(stage, "/Still").AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    with pytest.raises(PrimError, match="at least two keys"):
        retime(stage, "/Still", sk)
