"""What is retimed is the *composed* timing, through every composition arc that moves time.

Each case builds real layers on disk, then checks (1) the fast read (one ``GetInfo`` plus the
layer offset applied by hand) equals USD's composed ``attr.Get`` read, and (2) a pass written
from it, stacked over the shot, gives the old value at the warped time::

    asset   0 ---- 4 ---- 8          samples in the asset's own time
    shot    10 --- 18 --- 26         referenced with offset 10, scale 2
    root    W(10)  W(18)  W(26)      the pass's samples, in stage time
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import perform_on, run_cli

from usdretime.usd.layers import composed_samples, read_samples, sample_source
from usdretime.timing._warp import TimeWarp

WARP = TimeWarp(np.array([10.0, 18.0, 26.0]), np.array([10.0, 14.0, 30.0]))
ATTR = "/Shot/Thing.xformOp:translate"


def _asset(path: Path, tcps: float = 24.0, times=(0.0, 4.0, 8.0)) -> None:
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(tcps)
    thing = UsdGeom.Xform.Define(stage, "/Thing")
    stage.SetDefaultPrim(thing.GetPrim())
    op = thing.AddTranslateOp()
    for i, t in enumerate(times):
        op.Set(Gf.Vec3d(float(i), float(i % 2), 0.0), float(t))
    stage.Save()


def _shot(path: Path) -> object:
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    UsdGeom.Xform.Define(stage, "/Shot")
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Shot"))
    return stage


def _check(shot: Path, attr_path: str = ATTR, *, fast: bool = True) -> dict:
    """Fast read == composed read; the pass over the shot gives old(t) at W(t)."""
    from pxr import Sdf, Usd

    from usdretime.usd.layers import new_pass_layer, write_warped
    from usdretime.usd.stage import shot_metadata

    stage = Usd.Stage.Open(str(shot))
    attr = stage.GetAttributeAtPath(attr_path)
    times, values = read_samples(attr)
    c_times, c_values = composed_samples(attr)
    assert (sample_source(attr) is not None) == fast
    np.testing.assert_allclose(times, c_times, atol=1e-12)
    assert values == c_values
    layer = new_pass_layer(shot_metadata(stage), {})
    write_warped(layer, [attr], [], WARP)
    root = Sdf.Layer.CreateAnonymous("root.usda")
    root.timeCodesPerSecond = stage.GetTimeCodesPerSecond()
    root.subLayerPaths = [layer.identifier, str(shot)]
    retimed_stage = Usd.Stage.Open(root)
    retimed = retimed_stage.GetAttributeAtPath(attr_path)
    np.testing.assert_allclose(retimed.GetTimeSamples(), WARP(np.array(c_times)), atol=1e-9)
    for t, v in zip(c_times, c_values):
        assert retimed.Get(float(WARP(t))) == v
    return {"times": c_times, "stage": stage, "retimed": retimed, "keep": (retimed_stage, layer, root)}


def test_reference_with_a_layer_offset_is_read_in_stage_time(tmp_path: Path) -> None:
    from pxr import Sdf

    _asset(tmp_path / "asset.usda")
    stage = _shot(tmp_path / "shot.usda")
    stage.DefinePrim("/Shot/Thing").GetReferences().AddReference("./asset.usda", layerOffset=Sdf.LayerOffset(10, 2))
    stage.Save()
    assert _check(tmp_path / "shot.usda")["times"] == [10.0, 18.0, 26.0]


def test_payload_with_a_layer_offset_is_read_in_stage_time(tmp_path: Path) -> None:
    from pxr import Sdf

    _asset(tmp_path / "asset.usda")
    stage = _shot(tmp_path / "shot.usda")
    stage.DefinePrim("/Shot/Thing").GetPayloads().AddPayload("./asset.usda", layerOffset=Sdf.LayerOffset(10, 2))
    stage.Save()
    assert _check(tmp_path / "shot.usda")["times"] == [10.0, 18.0, 26.0]


def test_sublayer_with_other_time_codes_per_second_is_rescaled(tmp_path: Path) -> None:
    # the sublayer runs at 12 tcps under a 24 tcps shot: its frame 5 is the shot's frame 10
    from pxr import Sdf

    sub = Sdf.Layer.CreateNew(str(tmp_path / "anim12.usda"))
    sub.timeCodesPerSecond = 12
    spec = Sdf.CreatePrimInLayer(sub, "/Shot/Thing")
    spec.specifier = Sdf.SpecifierDef
    spec.typeName = "Xform"
    a = Sdf.AttributeSpec(spec, "xformOp:translate", Sdf.ValueTypeNames.Double3)
    from pxr import Gf

    for i, t in enumerate((5.0, 9.0, 13.0)):
        sub.SetTimeSample(a.path, t, Gf.Vec3d(i, 0, 0))
    sub.Save()
    stage = _shot(tmp_path / "shot.usda")
    stage.GetRootLayer().subLayerPaths.append("./anim12.usda")
    stage.Save()
    assert _check(tmp_path / "shot.usda")["times"] == [10.0, 18.0, 26.0]


def test_attribute_with_a_default_and_time_samples_keeps_its_default(tmp_path: Path) -> None:
    from pxr import Gf, Usd, UsdGeom

    stage = _shot(tmp_path / "shot.usda")
    op = UsdGeom.Xform.Define(stage, "/Shot/Thing").AddTranslateOp()
    op.Set(Gf.Vec3d(7, 7, 7))  # the default
    for i, t in enumerate((10.0, 18.0, 26.0)):
        op.Set(Gf.Vec3d(i, 0, 0), t)
    stage.Save()
    out = _check(tmp_path / "shot.usda")
    assert out["retimed"].Get(Usd.TimeCode.Default()) == Gf.Vec3d(7, 7, 7)


def test_value_clips_are_read_through_the_usd_api_and_written_as_plain_samples(tmp_path: Path) -> None:
    from pxr import Sdf, Usd, Vt

    _asset(tmp_path / "clip.usda", times=(0.0, 4.0, 8.0))
    stage = _shot(tmp_path / "shot.usda")
    thing = stage.DefinePrim("/Shot/Thing", "Xform")
    thing.CreateAttribute("xformOp:translate", Sdf.ValueTypeNames.Double3)
    thing.CreateAttribute("xformOpOrder", Sdf.ValueTypeNames.TokenArray).Set(Vt.TokenArray(["xformOp:translate"]))
    clips = Usd.ClipsAPI(thing)
    clips.SetClipAssetPaths([Sdf.AssetPath("./clip.usda")])
    clips.SetClipPrimPath("/Thing")
    clips.SetClipActive([(0.0, 0.0)])
    clips.SetClipTimes([(10.0, 0.0), (26.0, 8.0)])  # stage 10..26 plays clip 0..8 at half speed
    stage.Save()
    out = _check(tmp_path / "shot.usda", fast=False)
    assert {10.0, 18.0, 26.0} <= set(out["times"])  # USD adds the clip's activation time (0) as a sample
    assert out["retimed"].GetResolveInfo().GetSource() == Usd.ResolveInfoSourceTimeSamples  # plain samples now


@pytest.mark.slow
def test_retime_cli_through_a_referenced_asset_writes_stage_time_samples(tmp_path: Path) -> None:
    from pxr import Sdf, Usd

    from usdretime.sketch import write_sketch

    _asset(tmp_path / "asset.usda", times=(0.0, 2.0, 4.0, 6.0, 8.0))
    stage = _shot(tmp_path / "shot.usda")
    stage.DefinePrim("/Shot/Thing").GetReferences().AddReference("./asset.usda", layerOffset=Sdf.LayerOffset(10, 2))
    stage.Save()
    new = np.array([10.0, 13.0, 22.0, 25.0, 34.0])
    write_sketch(tmp_path / "s.json", perform_on(stage, "/Shot/Thing", "front", new, rate=240.0))
    r = run_cli("retime", tmp_path / "shot.usda", "--target", "/Shot/Thing", "--sketch", tmp_path / "s.json",
                "-o", tmp_path / "p.usda", "--root", tmp_path / "root.usda")
    assert r.code == 0, r.err
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    got = sorted(layer.GetAttributeAtPath(ATTR).GetInfo("timeSamples"))
    np.testing.assert_allclose(got, new, atol=0.75)  # the performer's timing, in stage time (not asset time)
    root_stage = Usd.Stage.Open(str(tmp_path / "root.usda"))
    a_root = root_stage.GetAttributeAtPath(ATTR)
    assert [a_root.Get(t) for t in got] == [stage.GetAttributeAtPath(ATTR).Get(t) for t in (10.0, 14.0, 18.0, 22.0, 26.0)]


@pytest.mark.parametrize("case", ["blocked", "connected"])
def test_blocked_and_connected_attributes_are_reported_not_silently_skipped(tmp_path: Path, case: str) -> None:
    from pxr import Gf, Sdf, Usd, UsdGeom

    from usdretime.usd.group import collect

    _asset(tmp_path / "asset.usda", times=(0.0, 4.0, 8.0))
    stage = _shot(tmp_path / "shot.usda")
    prim = stage.DefinePrim("/Shot/Thing")
    prim.GetReferences().AddReference("./asset.usda")
    mover = UsdGeom.Xform.Define(stage, "/Shot/Mover").AddTranslateOp()
    mover.Set(Gf.Vec3d(0, 0, 0), 0.0)
    mover.Set(Gf.Vec3d(1, 0, 0), 8.0)
    attr = stage.GetAttributeAtPath(ATTR)
    if case == "blocked":
        attr.Block()
    else:
        src = prim.CreateAttribute("rig:src", Sdf.ValueTypeNames.Double3)
        attr.AddConnection(src.GetPath())
    g = collect(stage, ["/Shot"])
    reasons = {s.path: s.reason for s in g.skipped}
    assert ATTR in reasons and case in reasons[ATTR]
    assert [str(a.GetPath()) for a in g.sampled] == ["/Shot/Mover.xformOp:translate"]

