"""Fixtures of the viewer tests: small in-memory stages whose positions are simple enough to project by hand."""

from __future__ import annotations

import pytest
from pxr import Gf, Usd, UsdGeom, Vt


def peak_stage(with_cube: bool = True) -> Usd.Stage:
    """/World/Dot keyed (0,0,0)@1 → (1,2,0)@11 → (2,0,0)@21 (one y-max peak at the apex); a red cube at (-0.7,2,0)."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(21)
    UsdGeom.Xform.Define(stage, "/World")
    dot = UsdGeom.Xform.Define(stage, "/World/Dot")
    op = dot.AddTranslateOp()
    for t, p in ((1, (0, 0, 0)), (11, (1, 2, 0)), (21, (2, 0, 0))):
        op.Set(Gf.Vec3d(*p), t)
    if with_cube:
        cube = UsdGeom.Cube.Define(stage, "/World/Box")
        cube.CreateSizeAttr(0.4)
        cube.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(0.9, 0.1, 0.1)]))
        cube.AddTranslateOp().Set(Gf.Vec3d(-0.7, 2.0, 0.0))
    return stage


@pytest.fixture
def make_peak_stage():
    """The factory ``peak_stage`` as a fixture (test modules are imported by path, not as a package)."""
    return peak_stage
