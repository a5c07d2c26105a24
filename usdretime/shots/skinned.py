"""A skinned character's walk (UsdSkel): a skeleton, a skinned mesh and a breathing blend shape, the left foot timed with a limp.

The walk shot's left foot as a UsdSkel character, laid out the way glTF exporters write one: ``/Skinned`` is
the SkelRoot, bound (``skel:skeleton``, ``skel:animationSource``) to ``/Skinned/Skel`` and to the
SkelAnimation under a sibling scope, ``/Skinned/Animations/Walk``; ``/Skinned/Body`` is one mesh skinned to
it (two influences a vertex) with one blend shape, ``Breathe``, whose weight is keyed at other times than the
joints. The feet are root joints (as IK-driven feet often are), so a planted foot keeps exactly one float
value while the hips move on. The target is joint ``LeftFoot`` of the skeleton: its keys are every 4 frames
(the walk shot's) plus the right foot's apex in the middle of each of its swings; the built-in sketch performs
the walk shot's limp. The left foot travels farthest in the side view, so ``retime`` without ``--joint``
acts it out.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from usdretime.shots import walk
from usdretime.shots._info import ShotInfo

NAME = "skinned"
ROOT = "/Skinned"
TARGET = "/Skinned/Skel"
JOINT = "LeftFoot"
ANIMATION = "/Skinned/Animations/Walk"
MESH = "/Skinned/Body"
BLEND_SHAPE = "Breathe"
VIEW = "side"
JOINTS = ("Hips", "Hips/Spine", "Hips/Spine/Head", "LeftFoot", "RightFoot")
BREATH_STEP = 6.0  # frames between the blend shape's keys (every 12 frames on a joint key, between them else)
PERFORMANCE = dict(scale=0.95, offset=(0.2, -0.35), tilt_deg=-1.2, wobble=0.0035, jitter=0.0012, seed=67)

LEG_RINGS = ((0, 0.0), (0.5, 0.5), (1, 1.0))  # (fraction from hip to foot, weight of the foot)


def intended() -> tuple[np.ndarray, np.ndarray]:
    """Old key times (the walk's every 4 frames plus the right foot's mid-swing apexes) and their limping new ones."""
    from usdretime.synth import timing_from_keys  # deferred: loaded only to build (the shots registry stays light)

    left_old, left_new = walk.intended()
    _, holds = walk.left_foot()
    apex = left_old[holds[1:]] + 0.5 * walk.STEP  # the right foot swings during the left's holds, after the stand
    old = np.union1d(left_old, apex)
    return old, np.asarray(timing_from_keys(left_old, left_new)(old), dtype=np.float64)


def poses(old: np.ndarray) -> dict[str, np.ndarray]:
    """World (= skel space) translations of the root joints and the hips at each key, and the spine's, head's and feet's angles."""
    left_old, _ = walk.intended()
    left, holds = walk.left_foot()
    lf = np.column_stack([np.interp(old, left_old, left[:, k]) for k in range(2)])
    rt, rp = [left_old[0]], [(0.5 * walk.STRIDE, 0.0)]  # the right foot stands half a stride ahead
    for i, h in enumerate(holds[1:]):
        start, end = left_old[h], left_old[h + 1]
        base = (i + 0.5) * walk.STRIDE
        rt += [start, 0.5 * (start + end), end]
        rp += [(base, 0.0), (base + 0.5 * walk.STRIDE, 0.6 * walk.SWING[1][1]), (base + walk.STRIDE, 0.0)]
    rt_a, rp_a = np.array(rt), np.array(rp)
    keep = np.concatenate([[True], np.diff(rt_a) > 0])
    rf = np.column_stack([np.interp(old, rt_a[keep], rp_a[keep][:, k]) for k in range(2)])
    spread = np.abs(lf[:, 0] - rf[:, 0])
    hip_forward = 0.5 * (lf[:, 0] + rf[:, 0])
    phase = np.interp(old, left_old, np.arange(len(left_old))) * np.pi / 5.0
    return {
        "left": np.column_stack([np.full(len(old), walk.FOOT_X), lf[:, 1], -lf[:, 0]]),
        "right": np.column_stack([np.full(len(old), -walk.FOOT_X), rf[:, 1], -rf[:, 0]]),
        "hips": np.column_stack([np.zeros(len(old)), walk.HIP_HEIGHT - 0.04 * spread / walk.STRIDE, -hip_forward]),
        "spine_yaw": 8.0 * np.sin(phase),  # degrees: the shoulders counter-swing
        "head_pitch": 3.0 * np.cos(phase),
        "left_pitch": 25.0 * lf[:, 1] / walk.SWING[1][1],  # the foot tips as it lifts
        "right_pitch": 25.0 * rf[:, 1] / walk.SWING[1][1],
    }


def _box(ring_y: list[float], half: tuple[float, float], centre: tuple[float, float]) -> list[tuple[float, float, float]]:
    hx, hz = half
    cx, cz = centre
    return [(cx + sx * hx, y, cz + sz * hz) for y in ring_y for sx, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1))]


def _faces(first: int, rings: int) -> list[list[int]]:
    """Quads of a stack of 4-vertex rings starting at vertex ``first``, capped at both ends."""
    out = [[first + 3, first + 2, first + 1, first]]
    for r in range(rings - 1):
        a, b = first + 4 * r, first + 4 * (r + 1)
        out += [[a + k, a + (k + 1) % 4, b + (k + 1) % 4, b + k] for k in range(4)]
    top = first + 4 * (rings - 1)
    out.append([top, top + 1, top + 2, top + 3])
    return out


def body(bind: dict[str, np.ndarray]) -> tuple[list, list[list[int]], list[int], list[float], list[int]]:
    """The mesh at the bind pose (skel space): points, faces, joint indices and weights (2 a vertex), the breathing points."""
    j = {name.rsplit("/", 1)[-1]: i for i, name in enumerate(JOINTS)}
    hip, head_y = bind["hips"], bind["hips"][1] + 0.62
    pts: list = []
    faces: list[list[int]] = []
    idx: list[int] = []
    wts: list[float] = []
    def part(points: list, pairs: list[tuple[int, int, float]]) -> None:
        faces.extend(_faces(len(pts), len(points) // 4))
        pts.extend(points)
        for a, b, w in pairs:
            idx.extend([a, b])
            wts.extend([w, 1.0 - w])
    torso = _box([hip[1] - 0.08, hip[1] + 0.25, hip[1] + 0.5], (0.18, 0.11), (hip[0], hip[2]))
    part(torso, [(j["Hips"], j["Spine"], 1.0)] * 4 + [(j["Spine"], j["Hips"], 0.6)] * 4 + [(j["Spine"], j["Hips"], 1.0)] * 4)
    breathe = list(range(4, 12))  # the chest's rings move out and up on a breath
    part(_box([head_y - 0.1, head_y + 0.12], (0.1, 0.1), (hip[0], hip[2])), [(j["Head"], j["Spine"], 1.0)] * 8)
    for side, foot in (("left", "LeftFoot"), ("right", "RightFoot")):
        f = bind[side]
        leg: list = []
        pairs: list[tuple[int, int, float]] = []
        for frac, w in LEG_RINGS:  # hip to foot: the thigh follows the hips, the shin blends, the ankle the foot
            y = hip[1] - 0.08 + frac * (f[1] + 0.04 - (hip[1] - 0.08))
            leg += _box([y], (0.05, 0.06), (f[0], hip[2] + frac * (f[2] - hip[2])))
            pairs += [(j[foot], j["Hips"], w)] * 4
        part(leg, pairs)
    return pts, faces, idx, wts, breathe


def build(stage_path: str | Path) -> ShotInfo:
    """Write the skinned walk to ``stage_path`` (usda) and describe it."""
    from pxr import Gf, Sdf, UsdGeom, UsdSkel, Vt  # deferred: pxr, loaded only to build (the shots registry loads none)

    from usdretime.shots import _usd  # deferred: pxr, loaded only to build (the shots registry loads none)

    old, new = intended()
    p = poses(old)
    stage = _usd.new_stage(__doc__.strip(), default_prim=ROOT, start=old[0], end=old[-1])
    root = UsdSkel.Root.Define(stage, ROOT)
    skel = UsdSkel.Skeleton.Define(stage, TARGET)
    skel.CreateJointsAttr(list(JOINTS))
    spine_off, head_off = Gf.Vec3d(0, 0.25, 0), Gf.Vec3d(0, 0.37, 0)

    def quat(axis: tuple[float, float, float], deg: float) -> Gf.Quatf:
        return Gf.Quatf(Gf.Rotation(Gf.Vec3d(*axis), float(deg)).GetQuat())

    rest_t = [Gf.Vec3d(*p["hips"][0]), spine_off, head_off, Gf.Vec3d(*p["left"][0]), Gf.Vec3d(*p["right"][0])]
    rest = [Gf.Matrix4d().SetTranslate(t) for t in rest_t]
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    bind = [rest[0], rest[1] * rest[0], rest[2] * rest[1] * rest[0], rest[3], rest[4]]
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray(bind))

    UsdGeom.Scope.Define(stage, ROOT + "/Animations")
    anim = UsdSkel.Animation.Define(stage, ANIMATION)
    anim.CreateJointsAttr(list(JOINTS))
    tr, rot, sc = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    for i, t in enumerate(old.tolist()):
        tr.Set(Vt.Vec3fArray([Gf.Vec3f(*p["hips"][i]), Gf.Vec3f(spine_off), Gf.Vec3f(head_off), Gf.Vec3f(*p["left"][i]), Gf.Vec3f(*p["right"][i])]), t)
        rot.Set(Vt.QuatfArray([Gf.Quatf(1), quat((0, 1, 0), p["spine_yaw"][i]), quat((1, 0, 0), p["head_pitch"][i]),
                               quat((1, 0, 0), p["left_pitch"][i]), quat((1, 0, 0), p["right_pitch"][i])]), t)
        sc.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(JOINTS)), t)
    anim.CreateBlendShapesAttr([BLEND_SHAPE])
    weights = anim.CreateBlendShapeWeightsAttr()
    for k, t in enumerate(np.arange(old[0], old[-1], BREATH_STEP).tolist()):  # every other one on a joint key
        weights.Set(Vt.FloatArray([0.5 - 0.5 * np.cos(np.pi * k)]), t)  # breathe in, out, in...

    binding = UsdSkel.BindingAPI.Apply(root.GetPrim())
    binding.CreateSkeletonRel().SetTargets([Sdf.Path(TARGET)])
    binding.CreateAnimationSourceRel().SetTargets([Sdf.Path(ANIMATION)])

    pts, faces, idx, wts, breathe = body({"hips": p["hips"][0], "left": p["left"][0], "right": p["right"][0]})
    mesh = UsdGeom.Mesh.Define(stage, MESH)
    mesh.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*v) for v in pts]))
    mesh.CreateFaceVertexCountsAttr([len(f) for f in faces])
    mesh.CreateFaceVertexIndicesAttr([i for f in faces for i in f])
    mesh.CreateDisplayColorAttr([Gf.Vec3f(0.35, 0.45, 0.75)])
    mb = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    mb.CreateJointIndicesPrimvar(False, 2).Set(Vt.IntArray(idx))
    mb.CreateJointWeightsPrimvar(False, 2).Set(Vt.FloatArray(wts))
    mb.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
    mb.CreateBlendShapesAttr([BLEND_SHAPE])
    shape = UsdSkel.BlendShape.Define(stage, f"{MESH}/{BLEND_SHAPE}")
    shape.CreateOffsetsAttr(Vt.Vec3fArray([Gf.Vec3f(0.0, 0.02, -0.05)] * len(breathe)))
    shape.CreatePointIndicesAttr(Vt.IntArray(breathe))
    mb.CreateBlendShapeTargetsRel().SetTargets([shape.GetPath()])
    out = _usd.save(stage, stage_path)
    return ShotInfo.of(sys.modules[__name__], out, old, new, group=(ROOT,))


def package(usda: str | Path, usdz: str | Path) -> Path:
    """The shot as a usdz package (``UsdUtils.CreateNewUsdzPackage``), as characters are shipped."""
    from pxr import Sdf, UsdUtils  # deferred: pxr, loaded only to build (the shots registry loads none)

    if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(usda)), str(usdz)):
        raise OSError(f"{usdz}: could not write the usdz package")
    return Path(usdz)
