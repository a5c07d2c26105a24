"""The target's motion path: world-space translation at every key time and densely between keys.

Key times are the union of the time samples and spline knots of the xformOps of the prim and its
ancestors (up to a ``!resetXformStack!``), so an animated parent counts. Positions are the
translation of the local-to-world matrix, evaluated with one ``UsdGeom.XformCache``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pxr import Usd, UsdGeom

from usdretime.frozen import frozen_dataclass
from usdretime.errors import PrimError
from usdretime.usd.stage import get_prim

MAX_DENSE = 40_000  # cap on dense samples; subdivisions per key interval shrink for long shots


@frozen_dataclass(eq=False)
class MotionPath:
    """A prim's world path: keys and a dense polyline (stage times, world positions)."""

    prim: str
    key_times: np.ndarray  # (k,)
    key_positions: np.ndarray  # (k, 3)
    times: np.ndarray  # (n,) dense, includes every key time
    positions: np.ndarray  # (n, 3)
    key_index: np.ndarray  # (k,) index of each key in the dense arrays

    @property
    def extent(self) -> float:
        """Bounding-box diagonal of the dense path (world units)."""
        return float(np.linalg.norm(self.positions.max(axis=0) - self.positions.min(axis=0)))


def xform_attributes(prim: Any) -> list[Any]:
    """The xformOp attributes that move ``prim`` in world space: its own and its ancestors'."""

    attrs: list[Any] = []
    p = prim
    while p and not p.IsPseudoRoot():
        xf = UsdGeom.Xformable(p)
        if xf:
            attrs.extend(op.GetAttr() for op in xf.GetOrderedXformOps())
            if xf.GetResetXformStack():
                break
        p = p.GetParent()
    return attrs


def spline_knot_times(attr: Any) -> list[float]:
    """Knot times of a ``Ts`` spline held by ``attr`` (empty when it holds none)."""
    if not attr.HasSpline():
        return []
    spline = attr.GetSpline()
    return [float(t) for t in spline.GetKnots().keys()] if not spline.IsEmpty() else []


def key_times_of(attrs: list[Any]) -> np.ndarray:
    """Union of time samples and spline knots of ``attrs``, sorted (stage time)."""

    times = set(Usd.Attribute.GetUnionedTimeSamples(attrs)) if attrs else set()
    for a in attrs:
        times.update(spline_knot_times(a))
    return np.array(sorted(times), dtype=np.float64)


def is_animated(prim: Any) -> bool:
    """Whether the prim's own xformOps vary in time."""

    xf = UsdGeom.Xformable(prim)
    if not xf:
        return False
    return any(op.GetAttr().ValueMightBeTimeVarying() or op.GetAttr().HasSpline() for op in xf.GetOrderedXformOps())


def world_positions(stage: Any, prim: Any, times: np.ndarray) -> np.ndarray:
    """World translation of ``prim`` at each stage time (n, 3), reusing one XformCache."""

    cache = UsdGeom.XformCache()
    out = np.empty((len(times), 3), dtype=np.float64)
    for i, t in enumerate(times.tolist()):
        cache.SetTime(t)
        out[i] = cache.GetLocalToWorldTransform(prim).ExtractTranslation()
    return out


MAX_COORD = 1e100  # world units; squared distances overflow float64 beyond this


def dense_times(key_times: np.ndarray, subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Key times with ``subdivisions`` evenly spaced samples per key interval; and each key's index."""
    k = len(key_times)
    sub = max(1, min(subdivisions, MAX_DENSE // max(1, k - 1)))
    frac = np.arange(sub) / sub
    starts = key_times[:-1, None] + (np.diff(key_times))[:, None] * frac[None, :]
    dense = np.concatenate([starts.reshape(-1), key_times[-1:]])
    key_index = np.arange(k) * sub
    return dense, key_index


MAX_TIME = 1e12  # time codes: beyond this, keys a frame apart are no longer distinct doubles after a retime


def _sample_source(prim: Any, t: float) -> str:
    """' (ATTR in LAYER)' for the attribute on ``prim`` or an ancestor with a time sample at ``t``, '' if none."""
    for attr in xform_attributes(prim):
        if t in attr.GetTimeSamples():
            layers = [spec.layer.identifier for spec in attr.GetPropertyStack() if spec.HasInfo("timeSamples")]
            return f" ({attr.GetPath()}{' in ' + layers[0] if layers else ''})"
    return ""


def motion_path(stage: Any, prim_path: str, *, subdivisions: int = 8) -> MotionPath:
    """The world-space motion path of the prim at ``prim_path``; errors when it has no animation."""


    prim = get_prim(stage, prim_path, "target")
    if not prim.IsA(UsdGeom.Xformable):
        raise PrimError(
            f"target {prim_path}: a {prim.GetTypeName() or 'typeless prim'} is not transformable; "
            "pick an Xform or a gprim that moves"
        )
    keys = key_times_of(xform_attributes(prim))
    if len(keys) < 2:
        raise PrimError(
            f"target {prim_path}: has {len(keys)} key(s) on its transform and its ancestors'; "
            "it needs at least two keys to be retimed"
        )
    if not np.all(np.isfinite(keys)):
        raise PrimError(f"target {prim_path}: a key time on its transform is not finite ({keys[~np.isfinite(keys)][0]:g}); fix that time sample")
    if np.max(np.abs(keys)) > MAX_TIME:
        t = float(keys[np.argmax(np.abs(keys))])
        raise PrimError(f"target {prim_path}: a key time on its transform is {t:g}{_sample_source(prim, t)}; time codes beyond "
                        f"±{MAX_TIME:g} carry no timing (neighbouring keys round together) — fix that time sample")
    times, key_index = dense_times(keys, subdivisions)
    positions = world_positions(stage, prim, times)
    if not np.all(np.isfinite(positions)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(positions), axis=1))[0])
        raise PrimError(f"target {prim_path}: its world position at time {times[bad]:g} is not finite")
    if np.max(np.abs(positions)) > MAX_COORD:  # found by fuzzing: distances overflow beyond this
        bad = int(np.flatnonzero(np.max(np.abs(positions), axis=1) > MAX_COORD)[0])
        raise PrimError(f"target {prim_path}: its world position at time {times[bad]:g} is beyond ±{MAX_COORD:g}; check its values and units")
    return MotionPath(
        prim=str(prim.GetPath()),
        key_times=keys,
        key_positions=positions[key_index].copy(),
        times=times,
        positions=positions,
        key_index=key_index,
    )
