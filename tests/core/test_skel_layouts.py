"""UsdSkel characters on the layouts real files use: a joint acted out with a known timing lands on it, and the
retimed character gives, at each new time, exactly the old values at the old time (joints, weights, skin)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, new_stage, run_cli

from usdretime.errors import PrimError, UsageError
from usdretime.synth import perform, timing_from_keys
from usdretime.passes.retime import retime
from usdretime.usd.targets import target_motion

OLD = 1.0 + 3.0 * np.arange(16)
GAPS = np.random.default_rng(1601).uniform(1.5, 6.0, len(OLD) - 1)
NEW = np.concatenate([[OLD[0]], OLD[0] + np.cumsum(GAPS)])
JOINTS = ["Hips", "Hips/Arm", "Hips/Arm/Hand", "Prop"]  # Prop: at rest (not in the animation) while the others move
ANIM_JOINTS = ["Hips/Arm/Hand", "Hips", "Hips/Arm"]  # another order than the skeleton's, as exporters write


def rig(stage, *, root="/Char", bind_on="root", anim_path=None, animated_parent=False, blend=True, skel_name="Skel"):
    """A SkelRoot with a 4-joint skeleton, a skinned mesh with a blend shape, and a SkelAnimation.

    bind_on: "root" (skel:animationSource on the SkelRoot, inherited), "skel" (on the Skeleton), "parent" (on
    an Xform between them, inherited), or None (no animation bound)."""
    from pxr import Gf, Sdf, UsdGeom, UsdSkel, Vt

    if animated_parent:
        parent = UsdGeom.Xform.Define(stage, root.rsplit("/", 1)[0] or "/")
        op = parent.AddTranslateOp()
        for i, t in enumerate(OLD.tolist()):
            op.Set(Gf.Vec3d(0.0, 0.0, 0.15 * i + 0.3 * np.sin(i)), t)
    sr = UsdSkel.Root.Define(stage, root)
    holder = root + "/Rig" if bind_on == "parent" else root
    if bind_on == "parent":
        UsdGeom.Xform.Define(stage, holder)
    skel = UsdSkel.Skeleton.Define(stage, f"{holder}/{skel_name}")
    skel.CreateJointsAttr(JOINTS)
    rest = [Gf.Matrix4d().SetTranslate(Gf.Vec3d(*v)) for v in ((0, 1, 0), (0.3, 0.2, 0), (0.5, 0, 0), (-1, 0, 0))]
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([rest[0], rest[1] * rest[0], rest[2] * rest[1] * rest[0], rest[3]]))
    anim_path = anim_path or root + "/Animations/Act"
    anim = UsdSkel.Animation.Define(stage, anim_path)
    anim.CreateJointsAttr(ANIM_JOINTS)
    tr, rot, sc = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    for i, t in enumerate(OLD.tolist()):
        hips = Gf.Vec3f(0.2 * i, 1.0 + 0.4 * abs(np.sin(0.9 * i)), 0.0)
        arm = Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), 50.0 * np.sin(0.7 * i)).GetQuat())
        tr.Set(Vt.Vec3fArray([Gf.Vec3f(0.5, 0, 0), hips, Gf.Vec3f(0.3, 0.2, 0)]), t)
        rot.Set(Vt.QuatfArray([Gf.Quatf(1), Gf.Quatf(1), arm]), t)
        sc.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1), Gf.Vec3h(1, 1, 1), Gf.Vec3h(1 + 0.05 * (i % 3), 1, 1)]), t)
    if blend:
        anim.CreateBlendShapesAttr(["Frown", "Smile"])
        w = anim.CreateBlendShapeWeightsAttr()
        for k, t in enumerate(WEIGHT_TIMES.tolist()):
            w.Set(Vt.FloatArray([0.0, float(k % 2)]), t)
    if bind_on is not None:
        where = {"root": sr.GetPrim(), "skel": skel.GetPrim(), "parent": stage.GetPrimAtPath(holder)}[bind_on]
        UsdSkel.BindingAPI.Apply(where).CreateAnimationSourceRel().SetTargets([Sdf.Path(anim_path)])
    UsdSkel.BindingAPI.Apply(sr.GetPrim()).CreateSkeletonRel().SetTargets([skel.GetPath()])
    mesh = UsdGeom.Mesh.Define(stage, root + "/Body")
    mesh.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*p) for p in ((0, 1, 0), (0.3, 1.2, 0), (0.8, 1.2, 0), (0.8, 1.3, 0.1), (-1, 0, 0))]))
    mesh.CreateFaceVertexCountsAttr([3, 3])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 2, 3, 4])
    mb = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    mb.CreateJointIndicesPrimvar(False, 2).Set(Vt.IntArray([0, 1, 1, 0, 2, 1, 2, 1, 3, 0]))
    mb.CreateJointWeightsPrimvar(False, 2).Set(Vt.FloatArray([1, 0, 0.7, 0.3, 0.6, 0.4, 1, 0, 1, 0]))
    mb.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
    if blend:
        mb.CreateBlendShapesAttr(["Smile"])  # the mesh binds one of the animation's two shapes
        shape = UsdSkel.BlendShape.Define(stage, root + "/Body/Smile")
        shape.CreateOffsetsAttr(Vt.Vec3fArray([Gf.Vec3f(0, 0.5, 0.25)]))
        shape.CreatePointIndicesAttr(Vt.IntArray([2]))
        mb.CreateBlendShapeTargetsRel().SetTargets([shape.GetPath()])
    return skel.GetPath().pathString, anim_path


def act(tm, seed: int = 5):
    """The synthetic performer tracing the target's path in its view with the known timing NEW."""
    assert len(tm.path.key_times) == len(NEW), tm.path.key_times
    timing = timing_from_keys(tm.path.key_times, NEW)
    xy = tm.view.project(tm.path.positions)
    return perform(tm.path.times, xy, timing, tcps=24.0, seed=seed, wobble=0.004, jitter=0.001, lead_in=0.3, lead_out=0.3)


WEIGHT_TIMES = np.union1d(OLD[::3], OLD[1:-1:4] + 1.5)  # some on joint keys, some between them


def snapshot(stage, skel_path: str, anim_path: str, mesh: str | None, times) -> dict[str, np.ndarray]:
    """Every joint's world transform, every weight and (when given) every skinned point, at each time."""
    from pxr import UsdGeom, UsdSkel

    from usdretime.usd.skel import rig as skel_rig, skin_of, skinned_points

    r = skel_rig(stage, skel_path)
    out = {"joints": [], "weights": []}
    anim = UsdSkel.Animation(stage.GetPrimAtPath(anim_path))
    for t in times:
        out["joints"].append(np.array(r.query.ComputeJointWorldTransforms(UsdGeom.XformCache(float(t)))))
        out["weights"].append(np.array(anim.GetBlendShapeWeightsAttr().Get(float(t)) or [], dtype=np.float64))
    if mesh is not None:
        out["skin"] = skinned_points(skin_of(stage, mesh), np.asarray(times, dtype=np.float64))
    return {k: np.array(v) for k, v in out.items()}


def assert_follow(stage, retimed, warp, skel_path, anim_path, mesh, samples: dict[str, np.ndarray]) -> None:
    """At W(t) the retimed stage gives what the shot gives at t (1e-9), t each value's own samples: the joints'
    at the joints' samples, the weights' at theirs, the skin where both are authored (float arrays between
    samples interpolate with float rounding, ~1e-7, which is USD's and not the retime's)."""
    for what, times in samples.items():
        before = snapshot(stage, skel_path, anim_path, mesh if what == "skin" else None, times)
        after = snapshot(retimed, skel_path, anim_path, mesh if what == "skin" else None, warp(times))
        np.testing.assert_allclose(after[what], before[what], rtol=0, atol=1e-9, err_msg=what)


def retimed_stage(stage, tp):
    """The shot with the pass over it (in memory, as the root layer composes them)."""
    from pxr import Usd

    retimed = Usd.Stage.Open(stage.GetRootLayer())
    retimed.GetSessionLayer().subLayerPaths.append(tp.layer.identifier)
    return retimed


def assert_values_follow(stage, tp, skel_path, anim_path, mesh="/Char/Body", blend=True) -> None:
    """The retimed composition at W(t) equals the shot at t for every joint, weight and skinned point (1e-9)."""
    both = np.intersect1d(OLD, WEIGHT_TIMES) if blend else OLD
    samples = {"joints": OLD, "skin": both, **({"weights": WEIGHT_TIMES} if blend else {})}
    assert_follow(stage, retimed_stage(stage, tp), tp.warp, skel_path, anim_path, mesh, samples)


LAYOUTS = {
    "bound on the SkelRoot, animation under a sibling scope": dict(bind_on="root"),
    "bound on the Skeleton": dict(bind_on="skel"),
    "inherited from an Xform between SkelRoot and Skeleton": dict(bind_on="parent"),
    "skeleton under an animated transform": dict(bind_on="root", root="/World/Char", animated_parent=True),
}


@pytest.mark.parametrize("layout", LAYOUTS)
def test_a_joint_acted_out_with_a_known_timing_lands_on_it_and_the_whole_character_follows(layout: str) -> None:
    kw = LAYOUTS[layout]
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, anim_path = rig(stage, **kw)
    tm = target_motion(stage, skel_path, view="front", joint="Hand")
    assert tm.target.joint == "Hips/Arm/Hand"
    tp = retime(stage, skel_path, act(tm), joint="Hand", view="front")
    err = np.abs(tp.new_key_times - NEW)
    assert err.mean() < 0.3, err.round(2)
    root = kw.get("root", "/Char")
    assert root in tp.group[0] or tp.group[0] in root  # the character (or the animated transform above it)
    assert tp.record.joint == "Hips/Arm/Hand" and tp.record.to_data()["joint"] == "Hips/Arm/Hand"
    assert_values_follow(stage, tp, skel_path, anim_path, mesh=root + "/Body")


def test_the_joint_path_is_usdskels_world_transform_of_that_joint_at_every_dense_time() -> None:
    from pxr import UsdGeom

    from usdretime.usd.skel import joint_path
    from usdretime.usd.skel import rig as skel_rig

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, _ = rig(stage, root="/World/Char", animated_parent=True)
    path = joint_path(stage, skel_path, "Hips/Arm")
    np.testing.assert_array_equal(path.key_times, OLD)
    q = skel_rig(stage, skel_path).query
    for i in range(0, len(path.times), 7):
        world = np.array(q.ComputeJointWorldTransforms(UsdGeom.XformCache(float(path.times[i]))))
        np.testing.assert_allclose(path.positions[i], world[1, 3, :3], rtol=0, atol=1e-9)


def test_a_skinned_vertex_takes_its_blend_shape_before_skinning() -> None:
    from pxr import Gf, UsdGeom, UsdSkel

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, anim_path = rig(stage)
    tm = target_motion(stage, "/Char/Body", view="front", point=2)
    t = float(WEIGHT_TIMES[1])  # Smile's weight is 1 here (the animation's second shape, the mesh's only one)
    assert list(UsdSkel.Animation(stage.GetPrimAtPath(anim_path)).GetBlendShapeWeightsAttr().Get(t)) == [0.0, 1.0]
    i = int(np.flatnonzero(np.isclose(tm.path.times, t))[0])
    # by hand: the rest point plus the offset, then linear blend skinning by joints 2 and 1 (0.6, 0.4)
    from usdretime.usd.skel import rig as skel_rig

    q = skel_rig(stage, skel_path).query
    skin = np.array(q.ComputeSkinningTransforms(t))
    p = np.array([0.8, 1.2 + 0.5, 0.0 + 0.25, 1.0])
    want = 0.6 * (p @ skin[2]) + 0.4 * (p @ skin[1])
    np.testing.assert_allclose(tm.path.positions[i], want[:3], rtol=0, atol=1e-6)  # float points, double by hand
    after_skinning = 0.6 * (np.array([0.8, 1.2, 0.0, 1.0]) @ skin[2]) + 0.4 * (np.array([0.8, 1.2, 0.0, 1.0]) @ skin[1])
    assert np.linalg.norm(tm.path.positions[i] - after_skinning[:3]) > 0.2  # the shape moved it, through the skin
    assert set(WEIGHT_TIMES) <= set(tm.path.key_times)  # the weights' keys are keys of the vertex
    del Gf, UsdGeom


def test_a_skinned_vertex_acted_out_lands_on_its_timing() -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, anim_path = rig(stage, blend=False)
    tm = target_motion(stage, "/Char/Body", view="front", point=3)
    tp = retime(stage, "/Char/Body", act(tm), point=3, view="front")
    assert np.abs(tp.new_key_times - NEW).mean() < 0.3
    assert tp.group == ("/Char",)
    assert_values_follow(stage, tp, skel_path, anim_path, blend=False)


def test_a_joint_at_rest_travels_nothing_and_is_refused_in_one_line_while_its_values_stay() -> None:
    from usdretime.usd.skel import joint_travel
    from usdretime.usd.views import resolve_view

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, anim_path = rig(stage)
    travel = dict(joint_travel(stage, skel_path, resolve_view(stage, "front")))
    assert travel["Prop"] == 0.0 and travel["Hips/Arm/Hand"] > travel["Hips"] > 0
    tm = target_motion(stage, skel_path, view="front")  # no joint: the farthest, and it says so
    assert tm.target.joint == "Hips/Arm/Hand" and "travels farthest" in tm.warnings[0]
    sk = act(tm)
    from usdretime.passes.retime import time_keys

    with pytest.raises(PrimError, match="does not move at all"):
        time_keys(target_motion(stage, skel_path, view="front", joint="Prop").path, tm.view, sk, tcps=24.0)
    tp = retime(stage, skel_path, sk, view="front")
    assert_values_follow(stage, tp, skel_path, anim_path)


def test_a_usdz_laid_out_as_gltf_exporters_do_is_acted_out_and_retimed(tmp_path: Path) -> None:
    from pxr import Usd, UsdUtils

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, anim_path = rig(stage, root="/Root/Char", anim_path="/Root/Animations/Act")  # sibling scope
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Root"))
    stage.GetRootLayer().Export(str(tmp_path / "char.usda"))
    assert UsdUtils.CreateNewUsdzPackage(str(tmp_path / "char.usda"), str(tmp_path / "char.usdz"))
    z = Usd.Stage.Open(str(tmp_path / "char.usdz"))
    tm = target_motion(z, skel_path, view="front", joint="Hips/Arm/Hand")
    tp = retime(z, skel_path, act(tm), joint="Hand", view="front")
    assert np.abs(tp.new_key_times - NEW).mean() < 0.3
    assert set(tp.group) == {"/Root"} or set(tp.group) == {"/Root/Char", "/Root/Animations/Act"}
    assert_values_follow(z, tp, skel_path, anim_path, mesh="/Root/Char/Body")


def test_the_built_in_skinned_character_packaged_as_usdz_lands_within_a_third_of_a_frame(tmp_path: Path) -> None:
    from pxr import Usd

    from usdretime import shots
    from usdretime.shots import skinned
    from usdretime.sketch import read_sketch

    info, sketch = shots.build("skinned", tmp_path)
    z = skinned.package(info.file, tmp_path / "skinned.usdz")
    stage = Usd.Stage.Open(str(z))
    tp = retime(stage, info.target, read_sketch(sketch), joint=skinned.JOINT, view=info.view)
    err = np.abs(tp.new_key_times - np.array(info.new_times))
    assert err.mean() < 0.3, err.round(2)
    assert tp.group == info.group and tp.attributes == 4  # translations, rotations, scales, blendShapeWeights
    joints = np.array(info.old_times)
    weights = np.array(Usd.Attribute.GetTimeSamples(stage.GetAttributeAtPath(skinned.ANIMATION + ".blendShapeWeights")))
    samples = {"joints": joints, "weights": weights, "skin": np.intersect1d(joints, weights)}
    assert len(samples["skin"]) >= 3 and len(np.setdiff1d(weights, joints)) >= 3
    assert_follow(stage, retimed_stage(stage, tp), tp.warp, info.target, skinned.ANIMATION, skinned.MESH, samples)


def test_an_animation_shared_by_two_skeletons_is_retimed_once_and_both_are_named() -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_a, anim = rig(stage, root="/A", anim_path="/Library/Act")
    skel_b, _ = rig(stage, root="/B", anim_path="/Library/Act")
    tm = target_motion(stage, skel_a, view="front", joint="Hand")
    tp = retime(stage, skel_a, act(tm), joint="Hand", view="front")
    assert set(tp.group) == {"/A", "/B", "/Library/Act"}  # /B's skeleton binds the same clip: its SkelRoot comes along
    shared = [w for w in tp.warnings if "shared by 2 skeletons" in w]
    assert len(shared) == 1 and skel_a in shared[0] and skel_b in shared[0], tp.warnings
    written = sorted(p.name for p in tp.layer.GetPrimAtPath("/Library/Act").properties)
    assert written == ["blendShapeWeights", "rotations", "scales", "translations"]
    assert_values_follow(stage, tp, skel_b, anim, mesh="/B/Body")  # the other skeleton changes the same way


def test_a_skeleton_without_animation_and_an_unknown_joint_are_one_line_naming_the_skeleton_and_its_joints(tmp_path: Path) -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    rig(stage, bind_on=None)
    with pytest.raises(PrimError, match=r"/Char/Skel.*no SkelAnimation bound.*Hips, Hips/Arm, Hips/Arm/Hand, Prop"):
        target_motion(stage, "/Char/Skel", view="front", joint="Hand")
    stage.GetRootLayer().Export(str(tmp_path / "still.usda"))
    assert_one_line_error(run_cli("peaks", tmp_path / "still.usda", "--target", "/Char/Skel", "--joint", "Hand"), 1,
                          "/Char/Skel", "no SkelAnimation", "Hips/Arm/Hand, Prop")
    moving = new_stage(start=OLD[0], end=OLD[-1])
    rig(moving)
    moving.GetRootLayer().Export(str(tmp_path / "moving.usda"))
    assert_one_line_error(run_cli("peaks", tmp_path / "moving.usda", "--target", "/Char/Skel", "--joint", "Foot"), 2,
                          "--joint Foot", "/Char/Skel", "Hips, Hips/Arm, Hips/Arm/Hand, Prop")
    with pytest.raises(UsageError, match="is a Mesh"):
        target_motion(moving, "/Char/Body", view="front", joint="Hand")


def test_peaks_without_a_joint_lists_every_joint_with_its_travel_and_retime_says_which_it_used(tmp_path: Path) -> None:
    import json

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel_path, _ = rig(stage)
    stage.GetRootLayer().Export(str(tmp_path / "char.usda"))
    run = run_cli("peaks", tmp_path / "char.usda", "--target", skel_path, "--json")
    assert run.code == 0, run.err
    doc = json.loads(run.out)
    assert [j["joint"] for j in doc["joints"]] == JOINTS and doc["farthest"] == "Hips/Arm/Hand"
    assert doc["animation"] == "/Char/Animations/Act"
    text = run_cli("peaks", tmp_path / "char.usda", "--target", skel_path).out
    assert "Hips/Arm/Hand" in text and "<- farthest" in text and "Prop" in text
    from usdretime.sketch import write_sketch

    write_sketch(tmp_path / "take.json", act(target_motion(stage, skel_path, view="front", joint="Hips/Arm/Hand")))
    r = run_cli("retime", tmp_path / "char.usda", "--target", skel_path, "--sketch", tmp_path / "take.json", "-o", tmp_path / "p.usda")
    assert r.code == 0, r.err
    assert "acting out Hips/Arm/Hand, the joint that travels farthest" in r.err
    assert "group: /Char (4 attribute(s)" in r.out
