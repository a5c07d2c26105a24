"""Ts splines through a time warp keep their shape: new(W(t)) == old(t), densely, to 1e-9.

The rig's translate samples (the target) are keyed at 1, 7, 13, ... so warp knots fall inside the
spline segments (knots at 3, 10, 22, 28)::

    warp knots  1     7     13    19    25    31
    spline         3      10          22     28
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, perform_on, run_cli

from usdretime.usd.splines import warp_spline
from usdretime.timing._warp import TimeWarp

WARP = TimeWarp(np.array([1.0, 7.0, 13.0, 19.0, 25.0, 31.0]), np.array([1.0, 4.0, 15.0, 18.5, 30.0, 33.0]))
DENSE = np.linspace(-15.0, 50.0, 6501)
TOL = {"double": 1e-9, "float": 2e-6, "half": 5e-3}


def _knot(t, v, pre=(0.0, 0.0), post=(0.0, 0.0), *, typ="double", interp=None, pre_value=None, algo=None):
    from pxr import Ts

    k = Ts.Knot(typ)
    k.SetTime(float(t))
    k.SetValue(float(v))
    k.SetNextInterpolation(interp if interp is not None else Ts.InterpCurve)
    k.SetPreTanWidth(pre[0])
    k.SetPreTanSlope(pre[1])
    k.SetPostTanWidth(post[0])
    k.SetPostTanSlope(post[1])
    if pre_value is not None:
        k.SetPreValue(float(pre_value))
    if algo is not None:
        k.SetPreTanAlgorithm(algo)
        k.SetPostTanAlgorithm(algo)
    return k


def _spline(typ="double", curve=None, pre=None, post=None, *, dual=False, modes=False, algo=None):
    """Four Bezier knots with non-zero tangents of different widths on each side."""
    from pxr import Ts

    s = Ts.Spline(typ)
    s.SetCurveType(curve if curve is not None else Ts.CurveTypeBezier)
    s.SetKnot(_knot(3, 1.0, (2.0, 0.5), (2.5, -0.4), typ=typ, algo=algo))
    s.SetKnot(_knot(10, 3.0, (1.5, 1.0), (4.0, 2.0), typ=typ, pre_value=2.0 if dual else None, algo=algo,
                    interp=Ts.InterpLinear if modes else None))
    s.SetKnot(_knot(22, -1.0, (5.0, 0.2), (2.0, 0.1), typ=typ, algo=algo, interp=Ts.InterpHeld if modes else None))
    s.SetKnot(_knot(28, 0.5, (1.0, -0.7), (3.0, 0.9), typ=typ, algo=algo))
    s.SetPreExtrapolation(Ts.Extrapolation(pre if pre is not None else Ts.ExtrapLinear))
    s.SetPostExtrapolation(Ts.Extrapolation(post if post is not None else Ts.ExtrapLinear))
    return s


def _max_error(old, new, warp=WARP) -> float:
    return max(abs(new.Eval(float(warp(t))) - old.Eval(float(t))) for t in DENSE)


@pytest.mark.parametrize("typ", ["double", "float", "half"])
@pytest.mark.parametrize("curve", ["Bezier", "Hermite"])
def test_warped_spline_takes_the_old_value_at_the_warped_time(typ: str, curve: str) -> None:
    from pxr import Ts

    old = _spline(typ, getattr(Ts, f"CurveType{curve}"))
    new = warp_spline(old, WARP)
    scale = max(abs(old.Eval(float(t))) for t in DENSE)
    assert _max_error(old, new) <= TOL[typ] * max(scale, 1.0)
    assert new.GetCurveType() == old.GetCurveType() and new.GetValueTypeName() == old.GetValueTypeName()


def test_knot_times_move_with_the_warp_and_tangents_scale_by_its_slope_on_each_side() -> None:
    warp = TimeWarp(np.array([3.0, 10.0, 22.0, 28.0]), np.array([3.0, 24.0, 30.0, 31.0]))
    old = _spline()
    new = warp_spline(old, warp)
    assert list(new.GetKnots().keys()) == [3.0, 24.0, 30.0, 31.0]  # knots on warp knots: no breakdown
    k = new.GetKnots()[24.0]
    left, right = 21.0 / 7.0, 6.0 / 12.0  # the warp's slope before and after old time 10
    assert k.GetPreTanWidth() == pytest.approx(1.5 * left) and k.GetPreTanSlope() == pytest.approx(1.0 / left)
    assert k.GetPostTanWidth() == pytest.approx(4.0 * right) and k.GetPostTanSlope() == pytest.approx(2.0 / right)
    assert _max_error(old, new, warp) <= 1e-9


def test_a_knot_is_broken_down_at_every_warp_knot_inside_a_segment() -> None:
    new = warp_spline(_spline(), WARP)
    times = set(new.GetKnots().keys())
    assert {float(WARP(t)) for t in (3.0, 10.0, 22.0, 28.0)} <= times
    # inside the spline's range, and before it where linear extrapolation moves
    assert {float(WARP(t)) for t in (1.0, 7.0, 13.0, 19.0, 25.0)} <= times


def test_dual_valued_knots_interpolation_modes_and_extrapolation_are_kept() -> None:
    from pxr import Ts

    old = _spline(dual=True, modes=True, pre=Ts.ExtrapHeld, post=Ts.ExtrapSloped)
    new = warp_spline(old, WARP)
    assert _max_error(old, new) <= 1e-9
    k = new.GetKnots()[float(WARP(10.0))]
    assert k.IsDualValued() and k.GetPreValue() == 2.0
    assert k.GetNextInterpolation() == Ts.InterpLinear
    assert new.GetKnots()[float(WARP(22.0))].GetNextInterpolation() == Ts.InterpHeld
    assert new.GetPreExtrapolation().mode == Ts.ExtrapHeld and new.GetPostExtrapolation().mode == Ts.ExtrapSloped


def test_linear_extrapolation_keeps_its_slope_beyond_the_warped_end_segments() -> None:
    from pxr import Ts

    old = _spline()
    new = warp_spline(old, WARP)
    assert _max_error(old, new) <= 1e-9
    # outside the warp's knots the warp has slope 1: the line beyond the spline keeps its slope
    assert new.EvalDerivative(-10.0) == pytest.approx(old.EvalDerivative(-10.0), abs=1e-12)
    assert new.GetPreExtrapolation().mode in (Ts.ExtrapLinear, Ts.ExtrapSloped)


def test_auto_ease_tangents_follow_the_warp() -> None:
    from pxr import Ts

    old = _spline(algo=Ts.TangentAlgorithmAutoEase)
    assert _max_error(old, warp_spline(old, WARP)) <= 1e-9


def test_looping_extrapolation_is_refused_with_what_to_do() -> None:
    from pxr import Ts

    from usdretime.errors import InputError

    old = _spline(pre=Ts.ExtrapLoopRepeat)
    with pytest.raises(InputError, match="bake the loops"):
        warp_spline(old, WARP, "/Rig.xformOp:rotateY")


def _rig(path: Path, *, loop: bool = False) -> None:
    """A shot: /Rig with translate samples (the target) and spline attributes of three types on it."""
    from pxr import Gf, Sdf, Ts, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(31)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    rig = UsdGeom.Xform.Define(stage, "/Rig")
    stage.SetDefaultPrim(rig.GetPrim())
    op = rig.AddTranslateOp()
    for i, t in enumerate(range(1, 32, 6)):
        op.Set(Gf.Vec3d(i * 1.0, 2.0 if i % 2 == 0 else 0.0, 0.0), float(t))
    arm = UsdGeom.Xform.Define(stage, "/Rig/Arm")
    arm.AddTranslateXOp().GetAttr().SetSpline(_spline("double", pre=Ts.ExtrapLoopRepeat if loop else None))
    arm.AddRotateYOp().GetAttr().SetSpline(_spline("float"))
    arm.GetPrim().CreateAttribute("rig:weight", Sdf.ValueTypeNames.Double, custom=True).SetSpline(_spline("double", dual=True))
    arm.GetPrim().CreateAttribute("rig:blend", Sdf.ValueTypeNames.Half, custom=True).SetSpline(_spline("half"))
    stage.Save()


SPLINED = {"/Rig/Arm.xformOp:translateX": "double", "/Rig/Arm.xformOp:rotateY": "float",
           "/Rig/Arm.rig:weight": "double", "/Rig/Arm.rig:blend": "half"}


@pytest.mark.slow
def test_retime_through_the_cli_keeps_every_spline_shape_on_the_composed_root(tmp_path: Path) -> None:
    from pxr import Usd

    from usdretime.usd.record import from_vt

    shot = tmp_path / "rig.usda"
    _rig(shot)
    stage = Usd.Stage.Open(str(shot))
    sketch = tmp_path / "rig.sketch.json"
    from usdretime.sketch import write_sketch

    write_sketch(sketch, perform_on(stage, "/Rig", "front", WARP.new, rate=240.0))
    r = run_cli("retime", shot, "--target", "/Rig", "--sketch", sketch, "-o", tmp_path / "p.usda", "--root", tmp_path / "root.usda")
    assert r.code == 0, r.err
    root = Usd.Stage.Open(str(tmp_path / "root.usda"))
    knots = from_vt(Usd.Stage.Open(str(tmp_path / "p.usda")).GetRootLayer().customLayerData["usdretime"])["warp"]
    w = type(WARP)(np.asarray(knots["old"], dtype=np.float64), np.asarray(knots["new"], dtype=np.float64))  # as recorded
    assert np.max(np.abs(w.new - WARP.new)) < 0.5  # the performer's timing came through
    for path, typ in SPLINED.items():
        a_old, a_new = stage.GetAttributeAtPath(path), root.GetAttributeAtPath(path)
        assert a_new.HasSpline()
        err = max(abs(a_new.Get(float(w(t))) - a_old.Get(float(t))) for t in DENSE)
        assert err <= TOL[typ] * 4, (path, err)


def test_a_looping_spline_in_the_group_is_one_clear_error(tmp_path: Path) -> None:
    from pxr import Usd

    from usdretime.sketch import write_sketch

    shot = tmp_path / "loop.usda"
    _rig(shot, loop=True)
    sketch = tmp_path / "s.json"
    write_sketch(sketch, perform_on(Usd.Stage.Open(str(shot)), "/Rig", "front", WARP.new, rate=240.0))
    r = run_cli("retime", shot, "--target", "/Rig", "--sketch", sketch, "-o", tmp_path / "p.usda")
    assert_one_line_error(r, 1, "/Rig/Arm.xformOp:translateX", "loops", "bake the loops")
    assert not (tmp_path / "p.usda").exists()


@pytest.mark.parametrize("ext", [".usda", ".usdc"])
def test_a_pass_writes_the_bytes_a_text_layer_holding_it_writes(tmp_path: Path, ext: str) -> None:
    """The pass is built in a crate (binary) layer in memory, to save memory; what it writes, splines
    and samples, .usda or .usdc, is byte for byte what the same content in a text layer writes."""
    from pxr import Sdf, Usd

    from usdretime.passes.retime import retime

    shot = tmp_path / "rig.usda"
    _rig(shot)
    stage = Usd.Stage.Open(str(shot))
    tp = retime(stage, "/Rig", perform_on(stage, "/Rig", "front", WARP.new, rate=240.0))
    assert tp.layer.GetAttributeAtPath("/Rig/Arm.rig:weight").GetInfo("spline")
    text = Sdf.Layer.CreateAnonymous("text.usda")
    text.TransferContent(tp.layer)
    tp.save(tmp_path / f"pass{ext}")
    assert text.Export(str(tmp_path / f"text{ext}"))
    assert (tmp_path / f"pass{ext}").read_bytes() == (tmp_path / f"text{ext}").read_bytes()
