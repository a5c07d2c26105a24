"""Small USD authoring helpers the built-in shots share (imported only inside a shot's ``build``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, Vt

TCPS = 24.0
INNER_LOOP_WARNING = "inner looping is deprecated"


def new_stage(doc: str, *, default_prim: str, start: float, end: float, up: str = "Y") -> Any:
    """An in-memory stage with the shots' metadata: 24 tcps/fps, start/end, up axis, metres."""
    stage = Usd.Stage.CreateInMemory()
    layer = stage.GetRootLayer()
    layer.documentation = doc
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up.upper() == "Z" else UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(TCPS)
    stage.SetFramesPerSecond(TCPS)
    stage.SetStartTimeCode(float(start))
    stage.SetEndTimeCode(float(end))
    root = UsdGeom.Xform.Define(stage, default_prim)
    stage.SetDefaultPrim(root.GetPrim())
    return stage


def save(stage: Any, path: str | Path) -> Path:
    """Write the stage's root layer to ``path`` (usda), replacing what was there."""
    p = Path(path)
    with Tf.DiagnosticTrap() as trap:
        ok = stage.GetRootLayer().Export(str(p))
        # usd-core 26.11's usda writer asks every spline for its (deprecated) inner-loop parameters and
        # warns, although our splines have no loops: drop only that warning, re-post any other.
        trap.EraseMatching(lambda d: INNER_LOOP_WARNING in str(d.commentary))
    if not ok:
        raise OSError(f"{p}: could not write the shot")
    return p


def keyed_translate(xformable: Any, times: Sequence[float] | np.ndarray, values: np.ndarray) -> Any:
    """Add a translate op with one time sample per (time, xyz)."""
    op = xformable.AddTranslateOp()
    for t, v in zip(times, np.asarray(values, dtype=np.float64).tolist()):
        op.Set(Gf.Vec3d(*v), float(t))
    return op


def static_translate(xformable: Any, value: Sequence[float]) -> Any:
    op = xformable.AddTranslateOp()
    op.Set(Gf.Vec3d(*map(float, value)))
    return op


def cube(stage: Any, path: str, *, size: Sequence[float], at: Sequence[float] = (0, 0, 0), color: Sequence[float] = (0.6, 0.6, 0.6)) -> Any:
    """A unit Cube scaled to ``size`` (full extents) and placed at ``at``: markers and props."""
    c = UsdGeom.Cube.Define(stage, path)
    c.CreateSizeAttr(1.0)
    c.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, color))]))
    static_translate(c, at)
    c.AddScaleOp().Set(Gf.Vec3f(*map(float, size)))
    return c


def sphere(stage: Any, path: str, *, radius: float, color: Sequence[float]) -> Any:
    s = UsdGeom.Sphere.Define(stage, path)
    s.CreateRadiusAttr(float(radius))
    s.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(-radius), Gf.Vec3f(radius)]))
    s.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, color))]))
    return s


def evenly_spaced(first: float, step: float, count: int) -> np.ndarray:
    """``count`` key times from ``first``, ``step`` frames apart: the 'arbitrary' timing of a blocked shot."""
    return float(first) + float(step) * np.arange(count, dtype=np.float64)


def custom_attr(prim: Any, name: str, type_name: Any) -> Any:
    return prim.CreateAttribute(name, type_name, custom=True)


__all__ = [
    "Sdf",
    "TCPS",
    "cube",
    "custom_attr",
    "evenly_spaced",
    "keyed_translate",
    "new_stage",
    "save",
    "sphere",
    "static_translate",
]
