"""What cannot take an over is said and listed; the progress bar shows only where it should."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from support import perform_on, run_cli

from usdretime.cli.progress import progress_bar


def _instanced_shot(path: Path) -> None:
    """/World/Crowd moves; /World/Crowd/A is a plain prop, /World/Crowd/I0 and I1 are instances of a keyed asset."""
    from pxr import Gf, Usd, UsdGeom

    asset = Usd.Stage.CreateNew(str(path.parent / "prop.usda"))
    prop = UsdGeom.Xform.Define(asset, "/Prop")
    asset.SetDefaultPrim(prop.GetPrim())
    spin = UsdGeom.Xform.Define(asset, "/Prop/Spin").AddRotateYOp()
    for t in (1.0, 13.0, 25.0):
        spin.Set(float(t) * 10.0, t)
    asset.Save()
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    op = UsdGeom.Xform.Define(stage, "/World/Crowd").AddTranslateOp()
    for i, t in enumerate((1.0, 7.0, 13.0, 19.0, 25.0)):
        op.Set(Gf.Vec3d(i, 2.0 * (i % 2), 0), t)
    for name in ("I0", "I1"):
        p = stage.DefinePrim(f"/World/Crowd/{name}")
        p.GetReferences().AddReference("./prop.usda")
        p.SetInstanceable(True)
    stage.Save()


def test_instance_proxies_are_listed_with_their_instance_and_the_rest_is_retimed(tmp_path: Path) -> None:
    from pxr import Sdf, Usd

    from usdretime.sketch import write_sketch

    shot = tmp_path / "crowd.usda"
    _instanced_shot(shot)
    stage = Usd.Stage.Open(str(shot))
    write_sketch(tmp_path / "s.json", perform_on(stage, "/World/Crowd", "front", np.array([1.0, 5.0, 14.0, 18.0, 30.0]), rate=240.0))
    r = run_cli("retime", shot, "--target", "/World/Crowd", "--sketch", tmp_path / "s.json", "-o", tmp_path / "p.usda")
    assert r.code == 0, r.err
    for name in ("I0", "I1"):
        line = [l for l in r.err.splitlines() if f"/World/Crowd/{name}/Spin.xformOp:rotateY" in l]
        assert line and f"inside instance of /World/Crowd/{name}" in line[0] and "instanceable = false" in line[0]
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda"))
    assert layer.GetAttributeAtPath("/World/Crowd.xformOp:translate")
    assert not layer.GetPrimAtPath("/World/Crowd/I0/Spin")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_draws_only_for_big_passes_on_a_terminal_and_not_when_quiet() -> None:
    term = _Terminal()
    tick = progress_bar("retime", stream=term)(200_000)
    assert tick is not None
    for _ in range(4):
        tick(50_000)
    out = term.getvalue()
    assert "100%" in out and "200,000/200,000 samples" in out and out.endswith("\n")
    assert progress_bar(stream=_Terminal())(100_000) is None  # small: no bar
    assert progress_bar(stream=_Terminal(), quiet=True)(10**6) is None
    assert progress_bar(stream=io.StringIO())(10**6) is None  # not a terminal
