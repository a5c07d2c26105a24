"""Targets beyond a prim's translation: one vertex of a mesh, a scalar attribute, and the 3D view.

Each gives the same :class:`~usdretime.usd.motion.MotionPath` a moving prim gives, so matching, mapping
and the warp downstream do not know the difference:

- ``PRIM`` with ``point=N``: the world path of vertex N (the prim's local-to-world applied to its
  points, either of which may be animated), so a spinning or scaling object can be acted out.
- ``PRIM.ATTR`` or ``PRIM.ATTR[i]``: a synthetic path for a value with no place in space — x is the
  key's original time (the graph a curve editor draws: constant speed in the *original* timing),
  y the value; its peaks are the value's minima and maxima. It is acted out in its own ``value``
  view, about twice as wide as tall (:data:`VALUE_ASPECT`).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from pxr import Sdf, UsdGeom

from usdretime.frozen import frozen_dataclass
from usdretime.errors import PrimError, UsageError
from usdretime.usd.motion import MotionPath, dense_times, key_times_of, motion_path, xform_attributes
from usdretime.usd.views import VALUE, View, resolve_view, value_view
from usdretime.usd.stage import get_prim
from usdretime.usd.skel_types import may_be_character
from usdretime.errors import SketchError

VALUE_ASPECT = 2.0
"""Width / height of an attribute's synthetic path (time across, value up), like a curve editor's graph."""

SCALAR_TYPES = ("float", "double", "GfHalf", "int", "int64_t", "unsigned int", "uint64_t", "unsigned char")
VECTOR_TYPE = re.compile(r"^GfVec([234])[fdhi]$")
CHANNEL = re.compile(r"^(?P<attr>.+?)\[(?P<i>-?\d+)\]$")


@frozen_dataclass
class Target:
    """What was acted out: a prim, optionally one of its points, or one of its attributes (and channel)."""

    prim: str
    attribute: str | None = None
    channel: int | None = None
    point: int | None = None
    joint: str | None = None  # a joint of a Skeleton target (usdretime.usd.skel)

    @property
    def name(self) -> str:
        """The target as the user writes it (``/Lamp.intensity``, ``/Lamp.color[1]``, ``/Ball``)."""
        if self.attribute is None:
            return self.prim
        return f"{self.prim}.{self.attribute}" + ("" if self.channel is None else f"[{self.channel}]")


def parse_target(text: str, point: int | None = None, joint: str | None = None) -> Target:
    """``PRIM``, ``PRIM.ATTR`` or ``PRIM.ATTR[i]``; ``point`` (a vertex index) or ``joint`` only goes with a prim."""

    if point is not None and point < 0:
        raise UsageError(f"--point {point}: a vertex index is 0 or more")
    if joint is not None and point is not None:
        raise UsageError(f"--joint {joint} and --point {point}: act out a joint of a Skeleton or a vertex of a mesh, not both")
    if not isinstance(text, str) or "." not in text.rsplit("/", 1)[-1]:
        return Target(text, point=point, joint=joint)
    if joint is not None:
        raise UsageError(f"--joint goes with a Skeleton target, not the attribute {text}")
    m = CHANNEL.match(text)
    base, channel = (m.group("attr"), int(m.group("i"))) if m else (text, None)
    if not Sdf.Path.IsValidPathString(base) or not base.startswith("/") or not Sdf.Path(base).IsPropertyPath():
        raise UsageError(f"target {text!r} is not PRIM, PRIM.ATTR or PRIM.ATTR[i] (like /World/Lamp.intensity)")
    if point is not None:
        raise UsageError(f"--point goes with a prim target, not the attribute {text}")
    p = Sdf.Path(base)
    return Target(str(p.GetPrimPath()), p.name, channel)


def point_path(stage: Any, prim_path: str, index: int, *, subdivisions: int = 8) -> MotionPath:
    """The world path of vertex ``index`` of a PointBased prim: its transform and its points, both maybe animated."""


    prim = get_prim(stage, prim_path, "target")
    if not prim.IsA(UsdGeom.PointBased):
        raise PrimError(
            f"target {prim_path} --point {index}: a {prim.GetTypeName() or 'typeless prim'} has no points; "
            "--point needs a Mesh or another PointBased prim"
        )
    pts_attr = UsdGeom.PointBased(prim).GetPointsAttr()
    keys = key_times_of(xform_attributes(prim) + [pts_attr])
    if len(keys) < 2:
        raise PrimError(
            f"target {prim_path} --point {index}: its transform and points have {len(keys)} key(s); "
            "at least two are needed to be retimed"
        )
    times, key_index = dense_times(keys, subdivisions)
    local = _vertex(pts_attr, index, times, prim_path)
    cache = UsdGeom.XformCache()
    world = np.empty_like(local)
    for i, t in enumerate(times.tolist()):
        cache.SetTime(t)
        m = np.array(cache.GetLocalToWorldTransform(prim), dtype=np.float64).reshape(4, 4)
        h = np.append(local[i], 1.0) @ m  # USD's row-vector convention
        world[i] = h[:3] / h[3]
    if not np.all(np.isfinite(world)):
        raise PrimError(f"target {prim_path} --point {index}: its world position is not finite at some time")
    if float(np.ptp(world, axis=0).max()) <= 1e-9 * max(1.0, float(np.abs(world).max())):
        at = ", ".join(f"{v:g}" for v in world[0])
        raise PrimError(
            f"target {prim_path} --point {index}: vertex {index} stays at ({at}) at every time (it lies on "
            "the rotation axis or nothing moves it); pick another vertex or another target"
        )
    return MotionPath(str(prim.GetPath()), keys, world[key_index].copy(), times, world, key_index)


def _vertex(pts_attr: Any, index: int, times: np.ndarray, prim_path: str) -> np.ndarray:
    """Local position of vertex ``index`` at each time; an index past the points at any time is an error."""
    samples = pts_attr.GetTimeSamples()
    probe = [float(t) for t in samples] if samples else [float(times[0])]
    sizes = [len(pts_attr.Get(t) or []) for t in probe]
    if min(sizes) == 0:
        raise PrimError(f"target {prim_path} --point {index}: the prim has no points authored")
    if index >= min(sizes):
        have = f"{sizes[0]} points (0..{sizes[0] - 1})" if len(set(sizes)) == 1 else f"as few as {min(sizes)} points at some time"
        raise PrimError(f"target {prim_path} --point {index}: out of range; the prim has {have}")
    if not samples:
        return np.repeat(np.asarray(pts_attr.Get(float(times[0]))[index], dtype=np.float64)[None, :], len(times), axis=0)
    return np.array([pts_attr.Get(t)[index] for t in times.tolist()], dtype=np.float64)


def attribute_values(stage: Any, target: Target, times: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The attribute's key times (samples and spline knots) and its value at ``times`` (default: at the keys)."""

    prim = get_prim(stage, target.prim, "target")
    attr = prim.GetAttribute(target.attribute)
    if not attr or not attr.IsValid():
        raise PrimError(f"target {target.name}: {target.prim} has no attribute {target.attribute!r}")
    tn = attr.GetTypeName()
    cpp = tn.cppTypeName
    vec = VECTOR_TYPE.match(cpp)
    if tn.isArray or (cpp not in SCALAR_TYPES and not vec):
        raise PrimError(
            f"target {target.name}: a {tn} attribute cannot be acted out; use a float, double, half or int, "
            "or one channel of a vector or colour as ATTR[i]"
        )
    if vec and target.channel is None:
        n = int(vec.group(1))
        raise UsageError(f"target {target.name}: a {tn} has {n} channels; pick one as {target.name}[i], i in 0..{n - 1}")
    if not vec and target.channel is not None:
        raise UsageError(f"target {target.name}: a {tn} is a single value; leave out [{target.channel}]")
    if vec and target.channel is not None and not 0 <= target.channel < int(vec.group(1)):  # None was refused above
        raise UsageError(f"target {target.name}: channel {target.channel} is out of range; a {tn} has channels 0..{int(vec.group(1)) - 1}")
    keys = key_times_of([attr])
    if len(keys) < 2:
        raise PrimError(f"target {target.name}: has {len(keys)} key(s); it needs at least two time samples or spline knots")
    at = keys if times is None else times
    values = np.empty(len(at), dtype=np.float64)
    for i, t in enumerate(at.tolist()):
        v = attr.Get(t)
        values[i] = float(v if target.channel is None else v[target.channel])
    return keys, values


def attribute_path(stage: Any, target: Target, *, subdivisions: int = 8) -> MotionPath:
    """The synthetic path of a scalar attribute: x = original time across, y = value up (see module doc)."""
    keys, _ = attribute_values(stage, target)
    times, key_index = dense_times(keys, subdivisions)
    _, values = attribute_values(stage, target, times)
    if not np.all(np.isfinite(values)):
        raise PrimError(f"target {target.name}: its value is not finite at time {times[~np.isfinite(values)][0]:g}")
    lo, hi = float(values.min()), float(values.max())
    if hi - lo <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        raise PrimError(
            f"target {target.name}: its value is {lo:g} at every key; an attribute that never changes has no "
            "timing to act out — pick one that does"
        )
    x = VALUE_ASPECT * (times - times[0]) / (times[-1] - times[0])
    y = (values - lo) / (hi - lo)
    pos = np.column_stack([x, y, np.zeros_like(x)])
    return MotionPath(target.name, keys, pos[key_index].copy(), times, pos, key_index)


@frozen_dataclass(eq=False)
class TargetMotion:
    """A resolved target: its motion path, the view it is acted out in, and what to tell the user."""

    target: Target
    path: MotionPath
    view: View
    warnings: tuple[str, ...] = ()


def target_motion(
    stage: Any, target: str, *, view: Any = None, sketch_view: Any = None, point: int | None = None, joint: str | None = None
) -> TargetMotion:
    """Resolve ``target`` (see :func:`parse_target`) and its view: ``view`` as asked, else the sketch's, else front.

    An attribute is always acted out in its own ``value`` view; asking for another is an error.
    """
    spec = parse_target(target, point, joint)
    if spec.attribute is not None:
        if view is not None and not (isinstance(view, str) and view == VALUE):
            raise UsageError(
                f"--view {view if isinstance(view, str) else 'matrix'}: the attribute {spec.name} is acted out on its own "
                "value graph (time across, value up); leave out --view"
            )
        return TargetMotion(spec, attribute_path(stage, spec), value_view())
    warnings: list[str] = []
    if view is None:
        view = sketch_view if sketch_view is not None and sketch_view != VALUE else "front"
    elif sketch_view is not None and sketch_view != view and not isinstance(view, View):
        warnings.append(f"the sketch says it was drawn in view {sketch_view!r}; using {view!r} as asked")
    if isinstance(view, str) and view == VALUE:
        raise UsageError(f"--view {VALUE} is for attribute targets (PRIM.ATTR); {spec.name} is a prim: use front, side, top, 3d or a camera")
    v = resolve_view(stage, view)

    skel = None
    if spec.joint is not None or may_be_character(get_prim(stage, spec.prim, "target")):
        from usdretime.usd.skel import skel_motion  # deferred: pxr.UsdSkel only for a prim that can be a character

        skel = skel_motion(stage, spec, v)
    if skel is not None:
        path, spec, said = skel
        return TargetMotion(spec, path, v, tuple(warnings) + said)
    path = point_path(stage, spec.prim, spec.point) if spec.point is not None else motion_path(stage, spec.prim)
    return TargetMotion(spec, path, v, tuple(warnings))


def sketch_points(sketch: Any, view: View) -> np.ndarray:
    """The sketch's samples in the view's dimensions: (x, y), or (x, y, z) for the 3d view (which needs z)."""

    if view.dims == 3:
        if sketch.z is None:
            raise SketchError("--view 3d needs a sketch with a z column (a tracked wand, a VR controller); this one is 2D")
        return np.column_stack([sketch.x, sketch.y, sketch.z])
    return sketch.xy
