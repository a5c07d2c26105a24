"""Benchmark: the world path of one joint of a 100-joint skeleton over 1,000 frames (under an animated transform).

Times, in one run on the same stage, ``usdretime.usd.skel.joint_world_positions`` (one SkeletonQuery, a loop of
``ComputeJointSkelTransforms`` into one numpy array, then skel space to world for every time in one matmul) against
a plain Python loop over ``ComputeJointSkelTransforms`` (the joint's Gf matrix times the skeleton's local-to-world
from an XformCache, at each time), checks that both give the same positions, and prints the ratio with the load
average beside it. Run: ``python bench/skel.py``.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

from usdretime.usd.skel import joint_world_positions, rig

JOINTS, FRAMES, REPEAT = 100, 1000, 5


def make_stage() -> Usd.Stage:
    """A chain of JOINTS joints, every joint rotated and translated at each of FRAMES frames, under a moving Xform."""
    rng = np.random.default_rng(100)
    stage = Usd.Stage.CreateInMemory()
    mover = UsdGeom.Xform.Define(stage, "/World")
    op = mover.AddTranslateOp()
    UsdSkel.Root.Define(stage, "/World/Char")
    skel = UsdSkel.Skeleton.Define(stage, "/World/Char/Skel")
    names = ["J0"]
    for i in range(1, JOINTS):
        names.append(f"{names[-1]}/J{i}")
    skel.CreateJointsAttr(names)
    rest = Vt.Matrix4dArray([Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 0.1, 0))] * JOINTS)
    skel.CreateRestTransformsAttr(rest)
    skel.CreateBindTransformsAttr(rest)
    anim = UsdSkel.Animation.Define(stage, "/World/Char/Anim")
    anim.CreateJointsAttr(names)
    tr, rot, sc = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    ones = Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * JOINTS)
    for f in range(FRAMES):
        t = float(f)
        op.Set(Gf.Vec3d(0.01 * f, 0, 0), t)
        tr.Set(Vt.Vec3fArray([Gf.Vec3f(0, 0.1, 0)] * JOINTS), t)
        angles = rng.normal(0, 3, JOINTS)
        rot.Set(Vt.QuatfArray([Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), float(a)).GetQuat()) for a in angles]), t)
        sc.Set(ones, t)
    UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath("/World/Char")).CreateSkeletonRel().SetTargets([skel.GetPath()])
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    return stage


def plain_loop(stage: Usd.Stage, joint: int, times: np.ndarray) -> np.ndarray:
    """The baseline: per time, UsdSkel's skel transforms, the joint's matrix times the local-to-world, in Gf."""
    prim = stage.GetPrimAtPath("/World/Char/Skel")
    query = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(prim))
    cache = UsdGeom.XformCache()
    out = []
    for t in times.tolist():
        cache.SetTime(t)
        m = query.ComputeJointSkelTransforms(Usd.TimeCode(t))[joint] * cache.GetLocalToWorldTransform(prim)
        out.append(tuple(m.ExtractTranslation()))
    return np.array(out)


def median_time(fn, repeat: int = REPEAT) -> float:
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def main() -> None:
    stage = make_stage()
    times = np.arange(FRAMES, dtype=np.float64)
    joint = JOINTS - 1
    r = rig(stage, "/World/Char/Skel")
    ours = joint_world_positions(r, times, [joint])[:, 0, :]
    base = plain_loop(stage, joint, times)
    np.testing.assert_allclose(ours, base, rtol=0, atol=1e-9)
    load = os.getloadavg()
    t_ours = median_time(lambda: joint_world_positions(r, times, [joint]))
    t_base = median_time(lambda: plain_loop(stage, joint, times))
    print(f"joint world path, {JOINTS} joints x {FRAMES} frames, joint {joint} (deepest), skeleton under a moving Xform")
    print(f"  usdretime.usd.skel.joint_world_positions : {t_ours * 1e3:8.1f} ms")
    print(f"  plain loop over ComputeJointSkelTransforms: {t_base * 1e3:8.1f} ms")
    print(f"  ratio (ours / plain loop)                 : {t_ours / t_base:8.2f}   same positions within 1e-9")
    print(f"  load average (1, 5, 15 min)               : {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
