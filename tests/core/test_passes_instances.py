"""``--instances skip|prototype``: prims inside instances are listed, or retimed at their prototype's source."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, perform_on, run_cli

BRANCH = "Branch.xformOp:rotateZ"
ACT = np.array([1.0, 5.0, 14.0, 18.0, 30.0])


def _shot(path: Path, offsets=(None, None), external: bool = False) -> Path:
    """/World/Crowd moves (the target); /World/Crowd/I0 and I1 are instanceable and reference
    /Prototypes/Tree (internal, optionally with layer offsets) or ./tree.usda (``external``),
    whose child Branch has a keyed rotateZ."""
    from pxr import Gf, Sdf, Usd, UsdGeom

    def tree(stage, root):
        UsdGeom.Xform.Define(stage, root)
        op = UsdGeom.Xform.Define(stage, f"{root}/Branch").AddRotateZOp()
        for t, v in ((1.0, 0.0), (7.0, 30.0), (13.0, -10.0), (25.0, 90.0)):
            op.Set(v, t)

    if external:
        asset = Usd.Stage.CreateNew(str(path.parent / "tree.usda"))
        tree(asset, "/Tree")
        asset.SetDefaultPrim(asset.GetPrimAtPath("/Tree"))
        asset.Save()
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(25)
    UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    op = UsdGeom.Xform.Define(stage, "/World/Crowd").AddTranslateOp()
    for i, t in enumerate((1.0, 7.0, 13.0, 19.0, 25.0)):
        op.Set(Gf.Vec3d(i, 2.0 * (i % 2), 0), t)
    if not external:
        stage.CreateClassPrim("/Prototypes")
        tree(stage, "/Prototypes/Tree")
    for name, off in zip(("I0", "I1"), offsets):
        p = stage.DefinePrim(f"/World/Crowd/{name}", "Xform")
        off = Sdf.LayerOffset(*off) if off else Sdf.LayerOffset()
        if external:
            p.GetReferences().AddReference("./tree.usda", off)
        else:
            p.GetReferences().AddInternalReference("/Prototypes/Tree", off)
        p.SetInstanceable(True)
    stage.Save()
    return path


def _retime(shot: Path, tmp: Path, instances: str | None):
    from pxr import Usd

    from usdretime.passes.retime import retime

    stage = Usd.Stage.Open(str(shot))
    sketch = perform_on(stage, "/World/Crowd", "front", ACT, rate=240.0)
    kw = {} if instances is None else {"instances": instances}
    tp = retime(stage, "/World/Crowd", sketch, **kw)
    tp.save(tmp / "p.usda", root=tmp / "root.usda", shot=shot)
    return stage, tp


_OPEN: list = []  # the composed roots stay open while their attributes are used


def _old_new(stage, root: Path, name: str, warp):
    from pxr import Usd

    new = Usd.Stage.Open(str(root))
    _OPEN.append(new)
    a0 = stage.GetAttributeAtPath(f"/World/Crowd/{name}/{BRANCH}")
    a1 = new.GetAttributeAtPath(f"/World/Crowd/{name}/{BRANCH}")
    times = np.asarray(a0.GetTimeSamples())
    old = np.array([a0.Get(t) for t in times])
    got = np.array([a1.Get(float(warp(t))) for t in times])
    return times, old, got, a1


def _sketch_file(shot: Path, tmp: Path) -> Path:
    from pxr import Usd

    from usdretime.sketch import write_sketch

    write_sketch(tmp / "s.json", perform_on(Usd.Stage.Open(str(shot)), "/World/Crowd", "front", ACT, rate=240.0))
    return tmp / "s.json"


def test_skip_lists_both_instances_and_retimes_the_rest(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda")
    before = shot.read_bytes()
    r = run_cli("retime", shot, "--target", "/World/Crowd", "--sketch", _sketch_file(shot, tmp_path),
                "-o", tmp_path / "p.usda", "--instances", "skip")
    assert r.code == 0, r.err
    for name in ("I0", "I1"):
        line = [l for l in r.err.splitlines() if f"/World/Crowd/{name}/{BRANCH}" in l]
        assert len(line) == 1 and f"inside instance of /World/Crowd/{name}" in line[0]
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    assert layer.GetAttributeAtPath("/World/Crowd.xformOp:translate")
    assert not layer.GetPrimAtPath("/Prototypes/Tree/Branch") and not layer.GetPrimAtPath("/World/Crowd/I0/Branch")
    assert shot.read_bytes() == before


def test_prototype_retimes_the_source_once_and_both_instances_follow(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda")
    before = shot.read_bytes()
    stage, tp = _retime(shot, tmp_path, "prototype")
    assert not tp.warp.is_identity(0.0)
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    spec = layer.GetAttributeAtPath(f"/Prototypes/Tree/{BRANCH}")
    assert spec and len(layer.ListTimeSamplesForPath(spec.path)) == 4  # written once, not once per instance
    assert not layer.GetPrimAtPath("/World/Crowd/I0") and not layer.GetPrimAtPath("/World/Crowd/I1")
    assert tp.attributes == 2 and tp.record.prototype_sources == (f"/Prototypes/Tree/{BRANCH}",)
    for name in ("I0", "I1"):
        times, old, got, a1 = _old_new(stage, tmp_path / "root.usda", name, tp.warp)
        assert a1.GetPrim().IsInstanceProxy()
        np.testing.assert_allclose(got, old, atol=1e-9)
        np.testing.assert_allclose(a1.GetTimeSamples(), tp.warp(times), atol=1e-9)
    warn = [w for w in tp.warnings if "/Prototypes/Tree" in w]
    assert len(warn) == 1 and "/World/Crowd/I0" in warn[0] and "/World/Crowd/I1" in warn[0] and "every instance" in warn[0]
    assert not [w for w in tp.warnings if "not retimed" in w]
    assert shot.read_bytes() == before


def test_prototype_maps_times_through_the_references_layer_offset(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda", offsets=((3.0, 0.5), (3.0, 0.5)))
    stage, tp = _retime(shot, tmp_path, "prototype")
    for name in ("I0", "I1"):
        times, old, got, a1 = _old_new(stage, tmp_path / "root.usda", name, tp.warp)
        np.testing.assert_allclose(times, np.array([1.0, 7.0, 13.0, 25.0]) * 0.5 + 3.0)  # stage time through the offset
        np.testing.assert_allclose(got, old, atol=1e-9)
        np.testing.assert_allclose(a1.GetTimeSamples(), tp.warp(times), atol=1e-9)
    # the over is in the source's own time: offset⁻¹(W(offset(s)))
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    src = np.asarray(layer.ListTimeSamplesForPath(f"/Prototypes/Tree/{BRANCH}"))
    s = np.array([1.0, 7.0, 13.0, 25.0])
    np.testing.assert_allclose(src, (tp.warp(s * 0.5 + 3.0) - 3.0) / 0.5, atol=1e-9)
    assert any("offset 3, scale 0.5" in w for w in tp.warnings)


def test_instances_of_one_source_at_different_offsets_are_refused(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda", offsets=(None, (4.0, 1.0)))
    _, tp = _retime(shot, tmp_path, "prototype")
    lines = [w for w in tp.warnings if "/Prototypes/Tree" in w]
    assert len(lines) == 1 and "different layer offsets" in lines[0] and "instanceable = false" in lines[0]
    assert not Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda")).GetPrimAtPath("/Prototypes")


def test_an_external_asset_prototype_is_refused_in_one_line(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda", external=True)
    asset = (tmp_path / "tree.usda").read_bytes()
    r = run_cli("retime", shot, "--target", "/World/Crowd", "--sketch", _sketch_file(shot, tmp_path),
                "-o", tmp_path / "p.usda", "--instances", "prototype")
    assert r.code == 0, r.err
    lines = [l for l in r.err.splitlines() if "Branch" in l or "/Tree" in l or "instance" in l]
    assert len(lines) == 1, r.err
    line = lines[0]
    for needle in ("/World/Crowd/I0", "/World/Crowd/I1", "tree.usda", "never writes", "instanceable = false", "retime that asset"):
        assert needle in line, (needle, line)
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    assert layer.GetAttributeAtPath("/World/Crowd.xformOp:translate")
    assert [str(p.path) for p in layer.rootPrims] == ["/World"]
    assert not layer.GetPrimAtPath("/World/Crowd/I0") and not layer.GetPrimAtPath("/Tree")
    assert (tmp_path / "tree.usda").read_bytes() == asset


def test_the_cli_prototype_choice_writes_the_source(tmp_path: Path) -> None:
    from pxr import Sdf

    shot = _shot(tmp_path / "crowd.usda")
    before = shot.read_bytes()
    r = run_cli("retime", shot, "--target", "/World/Crowd", "--sketch", _sketch_file(shot, tmp_path),
                "-o", tmp_path / "p.usda", "--instances", "prototype")
    assert r.code == 0, r.err
    warn = [l for l in r.err.splitlines() if "/Prototypes/Tree" in l]
    assert len(warn) == 1 and "/World/Crowd/I0" in warn[0] and "/World/Crowd/I1" in warn[0]
    assert Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda")).GetAttributeAtPath(f"/Prototypes/Tree/{BRANCH}")
    assert shot.read_bytes() == before


def test_a_bad_instances_choice_is_a_usage_error(tmp_path: Path) -> None:
    shot = _shot(tmp_path / "crowd.usda")
    r = run_cli("retime", shot, "--target", "/World/Crowd", "--sketch", tmp_path / "none.json",
                "-o", tmp_path / "p.usda", "--instances", "clone")
    assert_one_line_error(r, 2, "--instances", "clone")
    assert not (tmp_path / "p.usda").exists()


def test_the_python_api_refuses_a_bad_choice(tmp_path: Path) -> None:
    from usdretime.errors import UsageError

    shot = _shot(tmp_path / "crowd.usda")
    with pytest.raises(UsageError, match="prototype"):
        _retime(shot, tmp_path, "clone")


def test_an_instance_outside_the_group_is_named_and_onto_a_root_works(tmp_path: Path) -> None:
    from pxr import Sdf, Usd

    shot = _shot(tmp_path / "crowd.usda")
    st = Usd.Stage.Open(str(shot))
    other = st.DefinePrim("/World/Other", "Xform")
    other.GetReferences().AddInternalReference("/Prototypes/Tree")
    other.SetInstanceable(True)
    st.Save()
    _, tp = _retime(shot, tmp_path, "prototype")
    warn = [w for w in tp.warnings if "/Prototypes/Tree" in w]
    assert len(warn) == 1 and "also outside the group: /World/Other" in warn[0]
    r = run_cli("retime", tmp_path / "root.usda", "--onto", "--target", "/World/Crowd", "--sketch",
                _sketch_file(shot, tmp_path), "--instances", "prototype")
    assert r.code == 0, r.err
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "root.pass-002.usda"))
    assert layer.GetAttributeAtPath(f"/Prototypes/Tree/{BRANCH}")
