"""The default group of a character holds every SkelRoot its animation drives; what a group leaves behind is named.

The stages are real UsdSkel stages built here, laid out as a glTF converter writes a character with a prop: a
body under one SkelRoot, and a second SkelRoot (the prop) whose skeleton binds the same SkelAnimation and whose
mesh has animation of its own (its points sampled at the clip's keys).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from support import new_stage
from core.test_skel_layouts import NEW, OLD, act, rig  # the UsdSkel character those tests build

from usdretime.passes.retime import retime
from usdretime.usd.group import default_group, group_warnings
from usdretime.usd.targets import target_motion

ANIM = "/Library/Act"


def _prop_points(stage, mesh: str) -> None:
    """Give the prop's mesh points of its own, sampled at every key of the clip (a vertex cache beside the skinning)."""
    from pxr import Gf, UsdGeom, Vt

    attr = UsdGeom.Mesh(stage.GetPrimAtPath(mesh)).GetPointsAttr()
    base = np.asarray(attr.Get(), dtype=np.float64).reshape(-1, 3)
    for i, t in enumerate(OLD.tolist()):
        attr.Set(Vt.Vec3fArray([Gf.Vec3f(*(p + np.array([0.0, 0.02 * i, 0.0])).tolist()) for p in base]), t)


def _character_with_prop(stage):
    skel, _ = rig(stage, root="/Body", anim_path=ANIM)
    prop_skel, _ = rig(stage, root="/Prop", anim_path=ANIM, blend=False)
    _prop_points(stage, "/Prop/Body")
    return skel, prop_skel


def test_the_default_group_of_a_skeleton_holds_the_second_skelroot_its_animation_drives() -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel, _ = _character_with_prop(stage)
    assert default_group(stage, skel) == ["/Body", ANIM, "/Prop"]
    assert default_group(stage, "/Body/Body") == ["/Body", ANIM, "/Prop"]  # a skinned mesh of the character: the same
    assert group_warnings(stage, skel, default_group(stage, skel)) == []


def test_retiming_a_character_with_a_prop_moves_the_props_own_animation_with_the_clip(tmp_path: Path) -> None:
    from pxr import Sdf, UsdGeom

    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel, _ = _character_with_prop(stage)
    tm = target_motion(stage, skel, view="front", joint="Hand")
    tp = retime(stage, skel, act(tm), joint="Hand", view="front")
    assert set(tp.group) == {"/Body", ANIM, "/Prop"}
    assert not [w for w in tp.warnings if "leaves out" in w], tp.warnings
    out = tmp_path / "pass.usda"
    tp.save(str(out))
    written = Sdf.Layer.FindOrOpen(str(out)).ListTimeSamplesForPath("/Prop/Body.points")
    old = UsdGeom.Mesh(stage.GetPrimAtPath("/Prop/Body")).GetPointsAttr().GetTimeSamples()
    assert len(written) == len(old) == len(OLD)
    np.testing.assert_allclose(written, tp.timing.warp(np.asarray(old)), atol=1e-6)  # the prop's keys, on the new timing
    assert abs(float(np.mean(np.abs(tp.timing.new_key_times - NEW)))) < 0.5


def test_a_group_that_leaves_out_a_driven_skelroot_says_so_in_one_warning_naming_it() -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel, _ = _character_with_prop(stage)
    got = group_warnings(stage, skel, ["/Body", ANIM])
    assert len(got) == 1 and "/Prop (driven by /Library/Act too)" in got[0] and "--group" in got[0], got
    got = group_warnings(stage, skel, ["/Body"])  # the clip too: both in the one line
    assert len(got) == 1 and f"{ANIM} (its SkelAnimation)" in got[0] and "/Prop" in got[0], got


def test_a_driven_skelroot_with_no_animation_of_its_own_is_in_the_group_and_not_warned_about() -> None:
    stage = new_stage(start=OLD[0], end=OLD[-1])
    skel, _ = rig(stage, root="/Body", anim_path=ANIM)
    rig(stage, root="/Twin", anim_path=ANIM, blend=False)  # skinned by the shared clip alone
    assert default_group(stage, skel) == ["/Body", ANIM, "/Twin"]
    assert group_warnings(stage, skel, ["/Body", ANIM]) == []  # nothing there keeps an old timing
