"""Shots shaped like the public files real users bring, built here (seeded), each acted at a known timing with
0.1 % jitter at 120 Hz, plain and with a 0.3 s rest and a cosine ease over the first and last quarter, and retimed.

The shapes: a joint of a skinned mesh exported in centimetres and Z-up (a Y-up rig under a rotated, scaled root),
a joint of a two-key skeleton as in UsdSkel's bake-skinning tests, a sphere moved by a matrix xformOp, a vertex of
a points prim, a camera dolly exported from Maya (centimetres, Z-up, a key every frame, ending on held keys), and a
50 s clip keyed every frame on a joint of a whole-body animation. Key times land within 0.5
frame on average (1.25 with the rest and ease) and 2 at worst of the known timing, or the result is refused, or
warned with a reading that holds the truth.
"""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Gf, Sdf, UsdGeom, UsdSkel, Vt
from support import new_stage

from usdretime.passes.retime import retime
from usdretime.synth import Ease, perform, timing_from_keys
from usdretime.timing._check import DoubtfulResult
from usdretime.usd.targets import target_motion

TCPS = 24.0


def mild(old):
    """The known timing: 1.15x the length, the first half of it in 35 % of the new time."""
    first, last = float(old[0]), float(old[-1])
    length = 1.15 * (last - first)
    return timing_from_keys([first, 0.5 * (first + last), last], [first, first + 0.35 * length, first + length])


def cm_stage(end: float, up: str = "Y"):
    """An in-memory stage in centimetres, as Maya exports."""
    st = new_stage(end=end, up=up)
    UsdGeom.SetStageMetersPerUnit(st, 0.01)
    return st


def skinned_cm_zup():
    """The skinned character of test_skel_layouts (a Y-up rig) under a root rotated and scaled into a Z-up, centimetre
    scene, as a Maya skinCluster export lays it out; acted at its hand."""
    from core.test_skel_layouts import rig  # the UsdSkel character those tests build

    st = cm_stage(46.0, up="Z")
    root = UsdGeom.Xform.Define(st, "/Maya")
    root.AddRotateXOp().Set(90.0)
    root.AddScaleOp().Set(Gf.Vec3f(100, 100, 100))  # Y-up rig in a Z-up cm scene
    skel, _ = rig(st, root="/Maya/Char")
    return st, skel, {"joint": "Hand"}, "front"


def whole_body_clip(seconds: float = 50.0, fps: float = TCPS):
    """A 20-joint body walking 30 cm/s for ``seconds``, every joint swinging, its SkelAnimation keyed every frame
    at ``fps`` (mocap's layout); acted at the left hand."""
    n = int(round(seconds * fps))
    keys = np.arange(0.0, n + 1.0)
    st = new_stage(tcps=fps, end=float(keys[-1]))
    sr = UsdSkel.Root.Define(st, "/Body")
    names = ["Hips"]
    for side in ("L", "R"):
        names += [f"Hips/{side}Leg", f"Hips/{side}Leg/{side}Knee", f"Hips/{side}Leg/{side}Knee/{side}Foot"]
    names += ["Hips/Spine", "Hips/Spine/Chest"]
    for side in ("L", "R"):
        names += [f"Hips/Spine/Chest/{side}Arm", f"Hips/Spine/Chest/{side}Arm/{side}Elbow", f"Hips/Spine/Chest/{side}Arm/{side}Elbow/{side}Hand"]
    names += ["Hips/Spine/Chest/Head"]
    skel = UsdSkel.Skeleton.Define(st, "/Body/Skel")
    skel.CreateJointsAttr(names)
    off = {
        "Hips": (0, 100, 0),
        "Leg": (10, -10, 0),
        "Knee": (0, -45, 0),
        "Foot": (0, -45, 5),
        "Spine": (0, 15, 0),
        "Chest": (0, 25, 0),
        "Arm": (18, 10, 0),
        "Elbow": (28, 0, 0),
        "Hand": (25, 0, 0),
        "Head": (0, 25, 0),
    }

    def rest_of(j):
        leaf = j.rsplit("/", 1)[-1]
        key = leaf[1:] if leaf[0] in "LR" and leaf[1:] in off else leaf
        x, y, z = off[key]
        x = -x if leaf.startswith("R") and key in ("Leg", "Arm", "Elbow", "Hand") else x
        return Gf.Matrix4d().SetTranslate(Gf.Vec3d(x, y, z))

    rest = [rest_of(j) for j in names]
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    world = {}
    for j, m in zip(names, rest):
        parent = j.rsplit("/", 1)[0] if "/" in j else None
        world[j] = m * world[parent] if parent else m
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([world[j] for j in names]))
    anim = UsdSkel.Animation.Define(st, "/Body/Anim")
    anim.CreateJointsAttr(names)
    tr, rot, sc = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    rng = np.random.default_rng(29)
    ph = rng.uniform(0, 2 * np.pi, len(names))
    for t in keys.tolist():
        s = t / fps
        hips = rest[0].ExtractTranslation() + Gf.Vec3d(30 * s, 3 * np.sin(2 * np.pi * s), 0)
        trs = [Gf.Vec3f(*(hips if i == 0 else rest[i].ExtractTranslation())) for i in range(len(names))]
        rots = []
        for i, j in enumerate(names):
            amp = 35.0 if ("Arm" in j or "Leg" in j or "Elbow" in j) else 8.0
            ang = amp * np.sin(2 * np.pi * 0.9 * s + ph[i]) * (1 + 0.3 * np.sin(0.21 * s))
            rots.append(Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1) if "Arm" in j or "Elbow" in j else Gf.Vec3d(1, 0, 0), ang).GetQuat()))
        tr.Set(Vt.Vec3fArray(trs), t)
        rot.Set(Vt.QuatfArray(rots), t)
        sc.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(names)), t)
    UsdSkel.BindingAPI.Apply(sr.GetPrim()).CreateAnimationSourceRel().SetTargets([Sdf.Path("/Body/Anim")])
    UsdSkel.BindingAPI.Apply(sr.GetPrim()).CreateSkeletonRel().SetTargets([skel.GetPath()])
    return st, "/Body/Skel", {"joint": "LHand"}, "front"


def two_key_bake():
    """A three-joint chain whose animation has two keys (UsdSkel's bake-skinning tests): its tip sweeps an arc."""
    st = new_stage(end=24.0)
    sr = UsdSkel.Root.Define(st, "/Root")
    skel = UsdSkel.Skeleton.Define(st, "/Root/Skel")
    skel.CreateJointsAttr(["A", "A/B", "A/B/C"])
    rest = [Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 0, 0)), Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 2, 0)), Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 2, 0))]
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([rest[0], rest[1] * rest[0], rest[2] * rest[1] * rest[0]]))
    anim = UsdSkel.Animation.Define(st, "/Root/Anim")
    anim.CreateJointsAttr(["A", "A/B", "A/B/C"])
    anim.CreateTranslationsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(0, 2, 0), Gf.Vec3f(0, 2, 0)]))
    anim.CreateScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * 3))
    r = anim.CreateRotationsAttr()

    def q(degrees: float):
        return Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), degrees).GetQuat())

    r.Set(Vt.QuatfArray([q(0), q(0), q(0)]), 1.0)
    r.Set(Vt.QuatfArray([q(60), q(60), q(45)]), 24.0)
    UsdSkel.BindingAPI.Apply(sr.GetPrim()).CreateAnimationSourceRel().SetTargets([Sdf.Path("/Root/Anim")])
    UsdSkel.BindingAPI.Apply(sr.GetPrim()).CreateSkeletonRel().SetTargets([skel.GetPath()])
    return st, "/Root/Skel", {"joint": "C"}, "front"


def matrix_op():
    """A sphere moved by one matrix xformOp (a turn and a move per key), as DCCs write baked transforms."""
    keys = np.array([1.0, 13, 25, 37, 49, 61, 73])
    st = new_stage(end=73.0)
    s = UsdGeom.Sphere.Define(st, "/World/Sphere")
    op = s.AddTransformOp()
    for i, t in enumerate(keys):
        m = Gf.Matrix4d().SetRotate(Gf.Rotation(Gf.Vec3d(0, 1, 0), 30.0 * i)) * Gf.Matrix4d().SetTranslate(Gf.Vec3d(2 * i, 3 * abs(np.sin(0.8 * i)), 0.5 * i))
        op.Set(m, float(t))
    return st, "/World/Sphere", {}, "front"


def points_vertex():
    """A points prim (a particle spray) whose positions are time-sampled; acted at one of its points."""
    keys = np.array([0.0, 10, 22, 30, 41, 55, 64, 80])
    st = new_stage(end=80.0)
    pts = UsdGeom.Points.Define(st, "/World/Spray")
    rng = np.random.default_rng(7)
    base = rng.normal(size=(50, 3))
    for i, t in enumerate(keys):
        p = base + np.array([0.5 * i, 2.0 * np.sin(1.1 * i), 0.3 * np.cos(0.7 * i)]) * (1 + 0.1 * base[:, :1])
        pts.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*map(float, r)) for r in p]), float(t))
    return st, "/World/Spray", {"point": 3}, "front"


def maya_dolly():
    """A camera keyed every frame in centimetres, Z-up, trucking 8 m with a 60 cm crane over 100 frames and holding its
    last 20 keys (the dolly of test_take_ends), as Maya exports a camera move."""
    from core.test_take_ends import _dolly

    return _dolly(), "/World/Cam", {}, "front"


def _acted(build, styled: bool, seed: int = 3):
    """The shot, its target and options, a performance of the known timing (with the rest and ease when ``styled``)
    and the key times it means."""
    st, target, kw, view = build()
    tm = target_motion(st, target, view=view, **kw)
    timing = mild(tm.path.key_times)
    new = np.asarray(timing(tm.path.key_times), dtype=np.float64)
    ease = Ease("cosine", "cosine") if styled else None
    sk = perform(tm.path.times, tm.view.project(tm.path.positions), timing, tcps=st.GetTimeCodesPerSecond(), seed=seed, jitter=0.001,
                 lead_in=0.3 if styled else 0.0, ease=ease)
    return st, target, kw, view, sk, (ease.key_times(new) if ease else new)


CASES = [
    (skinned_cm_zup, False),
    (skinned_cm_zup, True),
    (two_key_bake, False),
    (two_key_bake, True),
    (matrix_op, False),
    (matrix_op, True),
    (points_vertex, False),
    (points_vertex, True),
    (maya_dolly, False),
]


@pytest.mark.parametrize(("build", "styled"), CASES, ids=[f"{b.__name__}-{'rest+ease' if s else 'plain'}" for b, s in CASES])
def test_a_real_file_shaped_shot_lands_on_its_known_timing(build, styled: bool) -> None:
    st, target, kw, view, sk, truth = _acted(build, styled)
    tp = retime(st, target, sk, view=view, **kw)
    err = np.abs(tp.new_key_times - truth)
    assert err.mean() <= (1.25 if styled else 0.5) and err.max() <= 2.0, (err.mean(), err.max(), tp.warnings)


def test_shot_values_units_and_up_axis_come_through_a_centimetre_z_up_export(tmp_path) -> None:
    from pxr import Usd

    st, target, kw, view, sk, truth = _acted(skinned_cm_zup, False)
    tp = retime(st, target, sk, view=view, **kw)
    tp.save(str(tmp_path / "pass.usda"))
    layer = Usd.Stage.Open(str(tmp_path / "pass.usda"))
    assert UsdGeom.GetStageUpAxis(layer) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(layer) == 0.01
    assert layer.GetTimeCodesPerSecond() == TCPS


def test_a_50_s_clip_keyed_every_frame_is_timed_by_its_shape_where_arclength_alone_is_frames_off() -> None:
    # the hand's path has no feature above the threshold (its swing is 3 % of a 15 m walk): spacing the keys by
    # arclength between the ends (peaks) puts some 10 frames from where the shape puts them, so auto takes dp
    st, target, kw, view, sk, truth = _acted(whole_body_clip, False)
    assert len(truth) == 1201
    tp = retime(st, target, sk, view=view, **kw)
    assert tp.timing.method == "dp" and "no feature above the threshold" in tp.timing.reason, tp.timing.reason
    apart = float(tp.timing.reason.split("puts one ")[1].split(" frames")[0])
    peaks = retime(st, target, sk, view=view, match="peaks", accept_doubtful=True, **kw)
    assert apart > 3.0 and np.max(np.abs(peaks.new_key_times - truth)) > 0.8 * apart  # arclength alone is that far off
    err = np.abs(tp.new_key_times - truth)
    assert err.mean() <= 0.5 and err.max() <= 2.0, (err.mean(), err.max(), tp.warnings)


@pytest.mark.parametrize("seconds", [30.0, 50.0, 60.0])
def test_a_whole_body_clip_acted_whole_moves_from_its_first_sample_to_its_last(seconds: float) -> None:
    # the hand swings within the seconds the slow pen takes to cross its end fits' noise deviations, so the pen's
    # path turns there: its first and last keys land on the first and last samples, not after a rest read into a
    # turn, and no end is called uncertain; over seeds 1-3, none refused, each within half a frame on average
    st, target, kw, view = whole_body_clip(seconds)
    tm = target_motion(st, target, view=view, **kw)
    timing = mild(tm.path.key_times)
    truth = np.asarray(timing(tm.path.key_times), dtype=np.float64)
    for seed in (1, 2, 3):
        sk = perform(tm.path.times, tm.view.project(tm.path.positions), timing, tcps=TCPS, seed=seed, jitter=0.001)
        tp = retime(st, target, sk, view=view, **kw)
        err = tp.new_key_times - truth
        assert abs(err[0]) <= 0.5 and abs(err[-1]) <= 0.5, (seed, err[0], err[-1])
        assert not [w for w in tp.warnings if "is uncertain" in w], (seed, tp.warnings)
        assert np.abs(err).mean() <= 0.5, (seed, np.abs(err).mean())


def test_auto_keeps_peaks_on_a_featureless_path_whose_arclength_agrees_with_its_shape() -> None:
    # the two-key joint's tip sweeps one smooth arc: no feature, and spacing its keys by arclength lands where dp's
    # shape match puts them (well within the 3 frames at which auto would take dp)
    st, target, kw, view, sk, truth = _acted(two_key_bake, False)
    tp = retime(st, target, sk, view=view, **kw)
    dp = retime(st, target, sk, view=view, match="dp", **kw)
    assert tp.timing.method == "peaks" and tp.timing.reason.startswith("auto chose peaks"), tp.timing.reason
    assert np.max(np.abs(tp.new_key_times - dp.new_key_times)) <= 3.0
    assert np.max(np.abs(tp.new_key_times - truth)) <= 0.5


def _refused_as_far_off_as_its_two_dp_readings(build):
    """The shot acted with the rest and ease: refused because dp's two readings place a key frames apart, and kept,
    at least that far off at its worst key. The kept result and its key errors."""
    st, target, kw, view, sk, truth = _acted(build, True)
    with pytest.raises(DoubtfulResult) as e:
        retime(st, target, sk, view=view, **kw)
    kept = retime(st, target, sk, view=view, accept_doubtful=True, **kw)
    apart = kept.check.figures["dp vs dp without jitter's length (frames)"]
    assert f"dp places a key {apart:.1f} frames from where it does" in str(e.value)
    err = kept.new_key_times - truth
    assert apart > 3.0 and np.max(np.abs(err)) > apart, (apart, np.max(np.abs(err)))
    return kept, err


def test_a_50_s_clip_eased_over_12_s_after_a_rest_is_refused_as_far_off_as_it_says() -> None:
    # eased over its first and last quarter, the start creeps for seconds under the noise: auto times the shape (dp),
    # whose two readings place a key frames apart, and it is refused; kept, it is further off than its doubt says,
    # with a start warning whose other reading (every key so many frames later, or earlier) holds the truth
    kept, err = _refused_as_far_off_as_its_two_dp_readings(whole_body_clip)
    assert kept.timing.method == "dp"
    start = next(w for w in kept.warnings if w.startswith("the sketch's start is uncertain"))
    words = start.split("every key would ")[1].split(" frames ")
    shift = float(words[0].rsplit(" ", 1)[1]) * (1.0 if words[1].startswith("later") else -1.0)
    assert 0.0 < -np.median(err) / shift <= 1.0, (np.median(err), start)


def test_a_dolly_ending_on_held_keys_acted_with_a_rest_and_ease_is_refused_as_far_off_as_it_says() -> None:
    # the ease slows the pen over the last quarter of the take, which holds the last 20 keys: the pen stands still
    # from its arrival to the lift, so where the eased timing puts each held key is nowhere in the sketch (a still
    # pen's hold is spread from arrival to lift); the self-check's two dp readings lie frames apart and it refuses,
    # and what it would have written is at least that far off
    _refused_as_far_off_as_its_two_dp_readings(maya_dolly)
    st, target, kw, view, sk, truth = _acted(maya_dolly, True)
    held = truth[100:-1]  # the known times of the held keys crowd toward the lift, as the ease slows the pen
    steps = np.diff(held)
    assert steps[-1] > 1.5 * steps[0], steps
    # the pen is still over them: it moves no further than its noise from its arrival until the lift
    tm = target_motion(st, target, view=view, **kw)
    arrive = sk.t[0] + 0.3 + (truth[100] - truth[0]) / TCPS
    xy = np.stack([sk.x, sk.y], axis=1)[sk.t > arrive + 0.05]
    assert np.max(np.linalg.norm(xy - xy.mean(axis=0), axis=1)) < 6 * 0.001 * np.hypot(*np.ptp(tm.view.project(tm.path.positions), axis=0))
