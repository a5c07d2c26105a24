"""A small character group: a waving hand as the target, with parts keyed at other times and a spline.

``/Character`` is itself animated (it drifts and turns: translate and rotateY keyed at the hand's key
times, pausing with it), so DESIGN.md's default group is the whole ``/Character`` subtree. The target
``/Character/Arm/Hand`` (under a static shoulder ``/Character/Arm``) rises, pauses (a hold: two equal
keys), waves twice, and comes down, keyed evenly every 6 frames from frame 1. The other parts are
keyed at **other** times, so a retime has to carry them along through the warp:

- ``/Character/Head``: a nod and a look — ``xformOp:rotateY`` and ``xformOp:rotateX`` samples;
  a custom ``float character:blink`` attribute with a blink at 20–23 and 44–47.
- ``/Character/Head/Antenna``: ``xformOp:rotateZ`` held by a **Ts spline** (Bezier knots with non-zero
  tangents at fractional times), not time samples.
- ``/Character/Tail``: ``visibility`` samples toggling invisible / inherited.
- ``/Character/Body/Belly``: a Mesh whose ``points`` are time-sampled (breathing).

The built-in sketch times the gesture with anticipation: a slow rise, a long pause at the top, quick
waves, an unhurried return. View ``front``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from usdretime.shots._info import ShotInfo

NAME = "character"
ROOT = "/Character"
TARGET = "/Character/Arm/Hand"
VIEW = "front"
FIRST, STEP = 1.0, 6.0
SHOULDER = (0.3, 1.4, 0.0)
HAND = (  # hand keys relative to the shoulder (x, y); keys 2 and 3 hold at the top
    (0.1, -0.6), (0.35, -0.2), (0.45, 0.35), (0.45, 0.35), (0.75, 0.45), (0.25, 0.65),
    (0.75, 0.45), (0.25, 0.65), (0.5, 0.45), (0.35, -0.1), (0.1, -0.6),
)
HOLD = (2, 3)
GAPS = (8.0, 6.0, 10.0, 4.0, 4.0, 4.0, 4.0, 5.0, 9.0, 10.0)  # intended frames between hand keys

HEAD_TIMES = (4.0, 16.0, 28.0, 40.0, 52.0)
HEAD_YAW = (0.0, 20.0, -15.0, 10.0, 0.0)
HEAD_PITCH = (0.0, 12.0, 0.0, 12.0, 0.0)
BLINK = ((20.0, 0.0), (21.0, 1.0), (23.0, 0.0), (44.0, 0.0), (45.0, 1.0), (47.0, 0.0))
TAIL = ((10.0, "invisible"), (22.0, "inherited"), (34.0, "invisible"), (46.0, "inherited"))
BELLY_TIMES = (3.0, 15.0, 27.0, 39.0, 51.0, 63.0)
# antenna spline knots: (time, value, tangent width (frames), tangent slope (degrees per frame))
ANTENNA = ((2.5, 0.0, 2.0, 1.5), (18.0, 25.0, 4.0, 0.5), (33.5, -20.0, 4.0, -0.8), (50.0, 5.0, 3.0, 1.0))
END = 64.0

PERFORMANCE = dict(scale=0.95, offset=(-1.6, 0.05), tilt_deg=-3.0, wobble=0.004, jitter=0.0015, seed=53)


def intended() -> tuple[np.ndarray, np.ndarray]:
    old = FIRST + STEP * np.arange(len(HAND))
    return old, FIRST + np.concatenate([[0.0], np.cumsum(GAPS)])


def _root_motion(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Root translate (n,3) and rotateY (n,) at the hand's keys; paused over the hand's hold."""
    u = np.arange(n, dtype=np.float64)
    u[HOLD[1]:] -= 1.0  # the pause: the same value on both hold keys
    u /= u[-1]
    translate = np.column_stack([0.6 * u, 0.03 * np.sin(2 * np.pi * 2 * u), np.zeros(n)])
    return translate, -8.0 + 16.0 * u


def _belly_points(breath: float) -> list[tuple[float, float, float]]:
    """A 4×4 grid on the front of the body, pushed out by ``breath``."""
    g = np.linspace(-0.15, 0.15, 4)
    xs, ys = np.meshgrid(g, g)
    z = 0.13 + breath * (0.05 - (xs**2 + ys**2))
    return [(float(x), float(0.95 + y), float(zz)) for x, y, zz in zip(xs.ravel(), ys.ravel(), z.ravel())]


def _antenna_spline():
    from pxr import Ts  # deferred: the shots registry loads no pxr

    spline = Ts.Spline("float")  # rotateZ is a float op: the spline's value type must match
    for t, v, w, m in ANTENNA:
        spline.SetKnot(
            Ts.Knot(
                typeName="float",
                time=t,
                value=v,
                nextInterp=Ts.InterpCurve,
                preTanWidth=w,
                preTanSlope=m,
                postTanWidth=w,
                postTanSlope=m,
            )
        )
    return spline


def build(stage_path: str | Path) -> ShotInfo:
    """Write the character shot to ``stage_path`` (usda) and describe it."""
    from pxr import Gf, Sdf, UsdGeom, Vt  # deferred with _usd below: the shots registry (names, infos, sketch paths) loads no pxr

    from usdretime.shots import _usd  # deferred: pxr, loaded only to build (the shots registry loads none)

    old, new = intended()
    stage = _usd.new_stage(__doc__.strip(), default_prim=ROOT, start=old[0], end=END)
    root = UsdGeom.Xform(stage.GetPrimAtPath(ROOT))
    translate, yaw = _root_motion(len(old))
    _usd.keyed_translate(root, old, translate)
    op = root.AddRotateYOp()
    for t, a in zip(old.tolist(), yaw.tolist()):
        op.Set(float(a), t)

    UsdGeom.Xform.Define(stage, ROOT + "/Body")
    _usd.cube(stage, ROOT + "/Body/Trunk", size=(0.5, 0.9, 0.25), at=(0.0, 1.0, 0.0), color=(0.8, 0.55, 0.3))
    belly = UsdGeom.Mesh.Define(stage, ROOT + "/Body/Belly")
    faces = [[r * 4 + c, r * 4 + c + 1, r * 4 + c + 5, r * 4 + c + 4] for r in range(3) for c in range(3)]
    belly.CreateFaceVertexCountsAttr(Vt.IntArray([4] * len(faces)))
    belly.CreateFaceVertexIndicesAttr(Vt.IntArray([i for f in faces for i in f]))
    points = belly.CreatePointsAttr()
    for i, t in enumerate(BELLY_TIMES):
        points.Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in _belly_points(1.0 if i % 2 else 0.0)]), t)
    belly.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(-0.15, 0.8, 0.13), Gf.Vec3f(0.15, 1.1, 0.18)]))

    # the look only, nothing keyed (the hand's path and every keyed attribute stay as they were): legs under the
    # trunk, a neck up to the head, the other arm hanging, and a shoulder and upper arm towards the waving hand
    for side, x in (("L", -0.13), ("R", 0.13)):
        _usd.cube(stage, ROOT + f"/Body/Leg{side}", size=(0.16, 0.55, 0.18), at=(x, 0.28, 0.0), color=(0.3, 0.38, 0.62))
        _usd.cube(stage, ROOT + f"/Body/Foot{side}", size=(0.2, 0.08, 0.3), at=(x, 0.04, 0.05), color=(0.85, 0.85, 0.8))
    _usd.cube(stage, ROOT + "/Body/Neck", size=(0.12, 0.16, 0.12), at=(0.0, 1.5, 0.0), color=(0.95, 0.75, 0.6))
    _usd.cube(stage, ROOT + "/Body/OtherArm", size=(0.12, 0.6, 0.12), at=(-0.33, 1.12, 0.0), color=(0.8, 0.55, 0.3))
    arm = UsdGeom.Xform.Define(stage, ROOT + "/Arm")
    _usd.static_translate(arm, SHOULDER)
    _usd.sphere(stage, ROOT + "/Arm/Shoulder", radius=0.09, color=(0.8, 0.55, 0.3))
    _usd.cube(stage, ROOT + "/Arm/Upper", size=(0.22, 0.1, 0.1), at=(0.1, 0.0, 0.0), color=(0.8, 0.55, 0.3))
    hand = UsdGeom.Xform.Define(stage, TARGET)
    _usd.keyed_translate(hand, old, np.column_stack([np.array(HAND), np.zeros(len(HAND))]))
    _usd.sphere(stage, TARGET + "/Geom", radius=0.08, color=(0.95, 0.75, 0.6))

    head = UsdGeom.Xform.Define(stage, ROOT + "/Head")
    _usd.static_translate(head, (0.0, 1.75, 0.0))
    yaw_op, pitch_op = head.AddRotateYOp(), head.AddRotateXOp()
    for t, y, p in zip(HEAD_TIMES, HEAD_YAW, HEAD_PITCH):
        yaw_op.Set(float(y), t)
        pitch_op.Set(float(p), t)
    _usd.sphere(stage, ROOT + "/Head/Geom", radius=0.2, color=(0.95, 0.75, 0.6))
    blink = _usd.custom_attr(head.GetPrim(), "character:blink", Sdf.ValueTypeNames.Float)
    for t, v in BLINK:
        blink.Set(v, t)
    antenna = UsdGeom.Xform.Define(stage, ROOT + "/Head/Antenna")
    _usd.static_translate(antenna, (0.0, 0.2, 0.0))
    antenna.AddRotateZOp().GetAttr().SetSpline(_antenna_spline())
    _usd.cube(stage, ROOT + "/Head/Antenna/Stalk", size=(0.02, 0.25, 0.02), at=(0.0, 0.125, 0.0), color=(0.2, 0.2, 0.2))

    tail = UsdGeom.Xform.Define(stage, ROOT + "/Tail")
    _usd.static_translate(tail, (0.0, 0.6, -0.2))
    _usd.cube(stage, ROOT + "/Tail/Geom", size=(0.06, 0.06, 0.4), at=(0.0, 0.0, -0.2), color=(0.8, 0.55, 0.3))
    vis = tail.CreateVisibilityAttr()
    for t, token in TAIL:
        vis.Set(token, t)

    out = _usd.save(stage, stage_path)
    return ShotInfo.of(sys.modules[__name__], out, old, new, group=(ROOT,))
