"""Views: how a 3D motion path is projected into the 2D plane the user sketches in.

A view is one 4×4 world→clip matrix in USD's row-vector convention (``p' = [p, 1] · M``, then a
division by w), so named orthographic views, camera prims and the viewer's free camera are all the
same thing, and a pass made in any of them records its view as 16 numbers and can be re-made.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pxr import Gf, Sdf, Usd, UsdGeom

from usdretime.frozen import frozen_dataclass
from usdretime.errors import PrimError, UsageError

NAMED = ("front", "side", "top")
THREE_D = "3d"
"""The view of a 3D sketch (a tracked wand, a VR controller): world space as it is, no projection."""
VALUE = "value"
"""The view an attribute target is acted out in: its synthetic graph's own plane (usdretime.usd.targets)."""

# (right, up) world directions for each named view; Maya's conventions (DESIGN.md).
_Y_UP = {
    "front": ((1, 0, 0), (0, 1, 0)),
    "side": ((0, 0, -1), (0, 1, 0)),
    "top": ((1, 0, 0), (0, 0, -1)),
}
_Z_UP = {
    "front": ((1, 0, 0), (0, 0, 1)),
    "side": ((0, 1, 0), (0, 0, 1)),
    "top": ((1, 0, 0), (0, 1, 0)),
}


@frozen_dataclass(eq=False)
class View:
    """A projection into the sketch plane: ``name`` as the user gave it, ``matrix`` world→clip."""

    name: str
    matrix: np.ndarray  # (4, 4), row-vector convention
    perspective: bool = False
    dims: int = 2  # 3 for the 3d view: project keeps z

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project world points (n, 3) into the view plane (n, 2): x right, y up."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        h = p @ self.matrix[:3, :] + self.matrix[3, :]
        if self.perspective:
            w = h[:, 3:4]
            w = np.where(np.abs(w) < 1e-12, 1e-12, w)
            return h[:, :2] / w
        return h[:, : self.dims].copy()

    def spec(self) -> Any:
        """The JSON form recorded in a pass: the name for named views and cameras, else the matrix."""
        if self.name in NAMED or self.name in (THREE_D, VALUE) or self.name.startswith("/"):
            return self.name
        return {"matrix": [float(v) for v in self.matrix.reshape(-1)]}

    @property
    def right(self) -> np.ndarray:
        return self.matrix[:3, 0].copy()

    @property
    def up(self) -> np.ndarray:
        return self.matrix[:3, 1].copy()


def ortho_view(name: str, right: Any, up: Any) -> View:
    """An orthographic view whose screen x is ``right`` and screen y is ``up`` (world directions)."""
    r = np.asarray(right, dtype=np.float64)
    u = np.asarray(up, dtype=np.float64)
    m = np.eye(4)
    m[:3, 0] = r
    m[:3, 1] = u
    m[:3, 2] = np.cross(r, u)  # towards the viewer
    return View(name, m, perspective=False)


def three_d_view() -> View:
    """The 3d view: world positions unprojected, so a 3D sketch is matched against the 3D path."""
    return View(THREE_D, np.eye(4), perspective=False, dims=3)


def value_view() -> View:
    """The plane of an attribute's synthetic path (x across, y up; see usdretime.usd.targets)."""
    return ortho_view(VALUE, (1, 0, 0), (0, 1, 0))


def named_view(name: str, up_axis: str = "Y") -> View:
    """One of ``front``, ``side``, ``top`` on a stage whose up axis is ``up_axis`` ("Y" or "Z")."""
    table = _Z_UP if up_axis.upper() == "Z" else _Y_UP
    if name not in table:
        raise UsageError(f"unknown view {name!r}; use front, side, top, 3d or a camera prim path")
    return ortho_view(name, *table[name])


MAX_MATRIX = 1e6  # a world-to-clip matrix holds rotations, scales and offsets far below this


def matrix_view(values: Any, name: str = "matrix") -> View:
    """A view from 16 numbers (world→clip, row-vector convention); perspective when the last column is not (0,0,0,1)."""
    try:
        m = np.asarray(values, dtype=np.float64).reshape(4, 4)
    except (TypeError, ValueError):
        raise UsageError("a view matrix must be 16 numbers") from None
    if not np.all(np.isfinite(m)):
        raise UsageError("a view matrix must hold finite numbers")
    if np.max(np.abs(m)) > MAX_MATRIX:
        i = int(np.argmax(np.abs(m)))
        raise UsageError(f"a view matrix's number {i + 1} is {float(m.reshape(-1)[i]):g}; a view's numbers lie within "
                         f"±{MAX_MATRIX:g} (larger ones overflow the projection) — give a world-to-clip matrix")
    persp = not np.allclose(m[:, 3], [0, 0, 0, 1])
    return View(name, m, perspective=persp)


def camera_view(stage: Any, path: str, time: float | None = None) -> View:
    """The view through a ``UsdGeom.Camera`` prim at ``time`` (default: the stage's start)."""

    if not Sdf.Path.IsValidPathString(path):
        raise UsageError(f"view {path!r} is not a valid prim path")
    prim = stage.GetPrimAtPath(path)
    if not prim or not prim.IsValid():
        raise PrimError(f"view {path}: no such camera prim in the stage")
    if not prim.IsA(UsdGeom.Camera):
        raise PrimError(f"view {path}: prim is a {prim.GetTypeName() or 'typeless prim'}, not a Camera")
    t = Usd.TimeCode(stage.GetStartTimeCode() if time is None else time)
    cam = UsdGeom.Camera(prim).GetCamera(t)
    frustum = cam.frustum
    m = frustum.ComputeViewMatrix() * frustum.ComputeProjectionMatrix()
    mat = np.array(m, dtype=np.float64).reshape(4, 4)
    # clip x spans the width and y the height: scale x by the aspect so the plane is isotropic
    aspect = cam.aspectRatio if cam.aspectRatio > 0 else 1.0
    mat[:, 0] *= aspect
    persp = cam.projection == Gf.Camera.Perspective
    return View(path, mat, perspective=persp)


def resolve_view(stage: Any, spec: Any, time: float | None = None) -> View:
    """Resolve a view spec — a name, a camera prim path, ``{"matrix": [...]}`` or a View — on ``stage``."""
    if isinstance(spec, View):
        return spec
    if spec is None:
        spec = "front"
    if isinstance(spec, dict):
        if set(spec) != {"matrix"}:
            raise UsageError("a view given as an object must be {\"matrix\": [16 numbers]}")
        return matrix_view(spec["matrix"])
    if not isinstance(spec, str):
        raise UsageError(f"cannot use {spec!r} as a view")
    if spec.startswith("/"):
        return camera_view(stage, spec, time)
    if spec == THREE_D:
        return three_d_view()
    if spec == VALUE:
        return value_view()

    return named_view(spec, str(UsdGeom.GetStageUpAxis(stage)))
