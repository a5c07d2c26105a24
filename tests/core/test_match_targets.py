"""Targets with no translation of their own: one vertex of a mesh (``--point N``) and a scalar attribute (``PRIM.ATTR``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import assert_one_line_error, new_stage, run_cli

from usdretime.errors import PrimError, UsageError
from usdretime.passes.retime import retime
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.targets import VALUE_ASPECT, parse_target, target_motion

OLD = np.array([0.0, 12.0, 24.0, 36.0, 48.0])
NEW = np.array([0.0, 7.0, 25.0, 33.0, 50.0])


def _spinner(stage, *, scale: bool = False):
    """A cube mesh at the origin that only rotates (or only scales): no translation anywhere."""
    from pxr import Gf, UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, "/World/Spinner")
    mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(1, 0.5, 1), Gf.Vec3f(-1, 0.5, 1), Gf.Vec3f(0, 2, 0)]))
    if scale:
        op = mesh.AddScaleOp()
        for t, s in zip(OLD, (1.0, 2.0, 0.5, 1.5, 1.0)):
            op.Set(Gf.Vec3f(s, s, s), float(t))
    else:
        op = mesh.AddRotateYOp()
        for t, a in zip(OLD, (0.0, 90.0, 200.0, 300.0, 360.0)):
            op.Set(float(a), float(t))
    return mesh


def _lamp(stage, values=(0.0, 5.0, 1.0, 4.0, 2.0), attr: str = "inputs:intensity", type_name: str = "Float"):
    from pxr import Sdf, UsdGeom

    prim = UsdGeom.Xform.Define(stage, "/World/Lamp").GetPrim()
    a = prim.CreateAttribute(attr, getattr(Sdf.ValueTypeNames, type_name))
    for t, v in zip(OLD, values):
        a.Set(v, float(t))
    return a


def _act(tm, new=NEW, seed: int = 3, **kw):
    timing = timing_from_keys(tm.path.key_times, new)
    kw.setdefault("wobble", 0.01)
    kw.setdefault("jitter", 0.001)
    return perform(tm.path.times, tm.view.project(tm.path.positions), timing, tcps=24.0, seed=seed, lead_in=0.3, lead_out=0.3, **kw)


def _frames(tp) -> float:
    return float(np.mean(np.abs(tp.new_key_times - NEW)))


# --- a point as the target -------------------------------------------------------------------


def test_a_vertex_of_a_spinning_mesh_has_a_world_path_through_its_rotated_positions() -> None:
    st = new_stage()
    _spinner(st)
    tm = target_motion(st, "/World/Spinner", view="top", point=0)
    assert np.allclose(tm.path.key_times, OLD)
    c, s = np.cos(np.deg2rad(200.0)), np.sin(np.deg2rad(200.0))
    assert np.allclose(tm.path.key_positions[2], [c * 1 + s * 1, 0.5, -s * 1 + c * 1], atol=1e-6)
    assert np.allclose(tm.path.key_positions[0], tm.path.key_positions[-1], atol=1e-6)


@pytest.mark.parametrize("scale", [False, True], ids=["spinning", "scaling"])
def test_acting_out_a_vertex_times_an_object_that_does_not_translate(scale: bool) -> None:
    st = new_stage()
    _spinner(st, scale=scale)
    view = "front" if scale else "top"
    tm = target_motion(st, "/World/Spinner", view=view, point=0)
    tp = retime(st, "/World/Spinner", _act(tm), view=view, point=0)
    assert _frames(tp) < 1.0, tp.new_key_times
    assert tp.group == ("/World/Spinner",)
    assert tp.record.point == 0


def test_time_sampled_points_move_the_vertex_without_any_transform() -> None:
    from pxr import Gf, UsdGeom, Vt

    st = new_stage()
    mesh = UsdGeom.Mesh.Define(st, "/World/Blob")
    for t, x in zip(OLD, (0.0, 2.0, 0.5, 3.0, 1.0)):
        mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(x, x * x / 3, 0)]), float(t))
    tm = target_motion(st, "/World/Blob", view="front", point=1)
    assert np.allclose(tm.path.key_positions[:, 0], [0.0, 2.0, 0.5, 3.0, 1.0])
    tp = retime(st, "/World/Blob", _act(tm), view="front", point=1)
    assert _frames(tp) < 1.0, tp.new_key_times


def test_point_errors_name_the_vertex_and_what_to_do() -> None:
    st = new_stage()
    _spinner(st)
    with pytest.raises(PrimError, match=r"--point 9: out of range; the prim has 3 points \(0\.\.2\)"):
        target_motion(st, "/World/Spinner", view="top", point=9)
    with pytest.raises(PrimError, match="vertex 2 stays at .* rotation axis"):
        target_motion(st, "/World/Spinner", view="top", point=2)
    from pxr import UsdGeom

    UsdGeom.Sphere.Define(st, "/World/Ball").AddTranslateOp().Set((1, 2, 3), 0.0)
    with pytest.raises(PrimError, match="a Sphere has no points"):
        target_motion(st, "/World/Ball", point=0)
    with pytest.raises(UsageError, match="with a prim target"):
        parse_target("/World/Lamp.intensity", point=0)


# --- an attribute as the target --------------------------------------------------------------


def test_an_attribute_becomes_a_graph_with_time_across_and_its_value_up() -> None:
    st = new_stage()
    _lamp(st)
    tm = target_motion(st, "/World/Lamp.inputs:intensity")
    assert tm.view.name == "value" and tm.path.prim == "/World/Lamp.inputs:intensity"
    assert np.allclose(tm.path.key_positions[:, 0], VALUE_ASPECT * OLD / 48.0)
    assert np.allclose(tm.path.key_positions[:, 1], np.array([0.0, 5.0, 1.0, 4.0, 2.0]) / 5.0)
    from usdretime.timing._features import find_features

    kinds = [f.kind for f in find_features(tm.view.project(tm.path.positions))]
    assert kinds == ["start", "y-max", "y-min", "y-max", "end"]  # its peaks are the value's maxima and minima


@pytest.mark.parametrize("type_name", ["Float", "Double", "Half", "Int"])
def test_acting_out_a_scalar_attribute_retimes_its_samples(type_name: str) -> None:
    st = new_stage()
    values = (0, 5, 1, 4, 2) if type_name == "Int" else (0.0, 5.0, 1.0, 4.0, 2.0)
    a = _lamp(st, values, type_name=type_name)
    tm = target_motion(st, "/World/Lamp.inputs:intensity")
    tp = retime(st, "/World/Lamp.inputs:intensity", _act(tm))
    assert _frames(tp) < 1.0, tp.new_key_times
    assert tp.group == ("/World/Lamp",)
    spec = tp.layer.GetAttributeAtPath(a.GetPath())
    assert np.allclose(sorted(tp.layer.ListTimeSamplesForPath(spec.path)), tp.new_key_times)


def test_one_channel_of_a_colour_is_acted_out_and_the_whole_colour_retimed() -> None:
    from pxr import Gf, Sdf, UsdGeom

    st = new_stage()
    prim = UsdGeom.Xform.Define(st, "/World/Lamp").GetPrim()
    a = prim.CreateAttribute("inputs:color", Sdf.ValueTypeNames.Color3f)
    for t, g in zip(OLD, (0.1, 0.9, 0.2, 0.8, 0.4)):
        a.Set(Gf.Vec3f(1.0, g, 0.5), float(t))
    tm = target_motion(st, "/World/Lamp.inputs:color[1]")
    assert np.allclose(tm.path.key_positions[:, 1], (np.array([0.1, 0.9, 0.2, 0.8, 0.4]) - 0.1) / 0.8, atol=1e-6)
    tp = retime(st, "/World/Lamp.inputs:color[1]", _act(tm, seed=5))
    assert _frames(tp) < 1.0, tp.new_key_times
    assert tp.record.target == "/World/Lamp.inputs:color[1]"


def test_a_splined_attribute_takes_its_knots_as_keys() -> None:
    from pxr import Sdf, Ts, UsdGeom

    st = new_stage()
    prim = UsdGeom.Xform.Define(st, "/World/Rig").GetPrim()
    attr = prim.CreateAttribute("rig:weight", Sdf.ValueTypeNames.Double)
    spline = Ts.Spline("double")
    for t, v in zip(OLD, (0.0, 1.0, 0.2, 0.9, 0.3)):
        k = Ts.Knot("double")
        k.SetTime(float(t))
        k.SetValue(float(v))
        k.SetNextInterpolation(Ts.InterpLinear)
        spline.SetKnot(k)
    attr.SetSpline(spline)
    tm = target_motion(st, "/World/Rig.rig:weight")
    assert np.allclose(tm.path.key_times, OLD)
    tp = retime(st, "/World/Rig.rig:weight", _act(tm, seed=7))
    assert _frames(tp) < 1.0, tp.new_key_times
    assert tp.attributes == 1


def test_attribute_errors_say_what_is_wrong_and_what_to_do() -> None:
    st = new_stage()
    _lamp(st, (3.0, 3.0, 3.0, 3.0, 3.0))
    with pytest.raises(PrimError, match="its value is 3 at every key; an attribute that never changes"):
        target_motion(st, "/World/Lamp.inputs:intensity")
    with pytest.raises(PrimError, match="has no attribute 'nope'"):
        target_motion(st, "/World/Lamp.nope")
    with pytest.raises(UsageError, match="a float is a single value; leave out"):
        target_motion(st, "/World/Lamp.inputs:intensity[0]")
    with pytest.raises(UsageError, match="acted out on its own value graph"):
        target_motion(st, "/World/Lamp.inputs:intensity", view="side")
    _lamp(st, ("a", "b", "c", "d", "e"), attr="label", type_name="String")
    with pytest.raises(PrimError, match="a string attribute cannot be acted out"):
        target_motion(st, "/World/Lamp.label")


# --- CLI -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    """A file shot with a spinning mesh and a lamp, and a sketch of each."""
    from usdretime.sketch import write_sketch

    d = tmp_path_factory.mktemp("targets")
    st = new_stage()
    _spinner(st)
    _lamp(st)
    _lamp(st, (2.0, 2.0, 2.0, 2.0, 2.0), attr="inputs:exposure")
    st.GetRootLayer().Export(str(d / "shot.usda"))
    write_sketch(d / "point.json", _act(target_motion(st, "/World/Spinner", view="top", point=0)))
    write_sketch(d / "lamp.json", _act(target_motion(st, "/World/Lamp.inputs:intensity")))
    return d


@pytest.mark.slow
def test_cli_retimes_a_point_and_an_attribute(shot) -> None:
    r = run_cli("retime", shot / "shot.usda", "--target", "/World/Spinner", "--point", "0", "--view", "top",
                "--sketch", shot / "point.json", "-o", shot / "p.usda", "--json", "--force")
    assert r.code == 0, r.err
    assert np.mean(np.abs(np.array(json.loads(r.out)["new_key_times"]) - NEW)) < 1.0
    r = run_cli("retime", shot / "shot.usda", "--target", "/World/Lamp.inputs:intensity",
                "--sketch", shot / "lamp.json", "-o", shot / "l.usda", "--root", shot / "l.root.usda", "--force")
    assert r.code == 0, r.err
    assert "view value" in r.out and "group: /World/Lamp" in r.out
    r = run_cli("peaks", shot / "shot.usda", "--target", "/World/Lamp.inputs:intensity")
    assert r.code == 0 and "3 feature(s)" in r.out and "5 taps" in r.out, r.out


@pytest.mark.parametrize(
    "args, code, needles",
    [
        (["--target", "/World/Spinner", "--point", "7", "--view", "top"], 1, ["--point 7", "out of range", "0..2"]),
        (["--target", "/World/Spinner", "--point", "2", "--view", "top"], 1, ["vertex 2 stays at"]),
        (["--target", "/World/Spinner", "--point", "-1"], 2, ["--point", "negative"]),
        (["--target", "/World/Spinner", "--point", "x"], 2, ["--point", "not a vertex index"]),
        (["--target", "/World/Lamp.inputs:exposure"], 1, ["never changes"]),
        (["--target", "/World/Lamp.inputs:intensity", "--view", "front"], 2, ["leave out --view"]),
        (["--target", "/World/Lamp.inputs:intensity[2]"], 2, ["single value"]),
        (["--target", "/World/Lamp.inputs:intensity", "--point", "0"], 2, ["--point goes with a prim"]),
        (["--target", "/World/Lamp.missing"], 1, ["no attribute 'missing'"]),
    ],
)
@pytest.mark.slow
def test_cli_bad_targets_are_one_clear_line(shot, args, code, needles) -> None:
    r = run_cli("retime", shot / "shot.usda", *args, "--sketch", shot / "lamp.json", "-o", shot / "bad.usda", "--force")
    assert_one_line_error(r, code, *needles)
