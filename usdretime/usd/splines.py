"""Retiming ``Ts`` splines through a piecewise-linear time warp without changing their shape.

A Bezier (or Hermite) segment stays the same curve under an affine change of time if its tangent
widths are scaled by the slope and its tangent slopes divided by it (the paper's Figure 5). The
warp is affine only between its knots, so a knot is first inserted wherever a warp knot falls
inside a spline segment (``Ts.Spline.Breakdown``, which preserves the shape), then every knot is
moved and its tangents on each side are scaled by the warp's slope on that side.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pxr import Ts

from usdretime.errors import InputError
from usdretime.timing import TimeWarp


def _is_held(extrapolation: Any) -> bool:

    return extrapolation.mode in (Ts.ExtrapHeld, Ts.ExtrapValueBlock)


def _pinned(extrapolation: Any, original: Any, edge: float, side: float) -> Any:
    """``extrapolation`` with a Linear mode replaced by Sloped at the slope it had (warp slope 1 outside)."""

    if extrapolation.mode != Ts.ExtrapLinear:
        return extrapolation
    pinned = Ts.Extrapolation(Ts.ExtrapSloped)
    pinned.slope = float(original.EvalDerivative(edge + side))
    return pinned


def warp_spline(spline: Any, warp: TimeWarp, where: str = "spline") -> Any:
    """A new spline whose value at ``warp(t)`` equals ``spline``'s value at ``t`` for every t."""

    if spline.IsEmpty() or warp.is_identity(0.0):
        return Ts.Spline(spline)
    if spline.HasExtrapolatingLoops():
        raise InputError(
            f"{where}: the spline loops beyond its knots, and a loop cannot follow a non-linear "
            "time warp; bake the loops into knots first (Ts.Spline.GetKnotsWithLoopsBaked) or "
            "leave this prim out of the group"
        )
    s = Ts.Spline(spline)
    # HasLoops without extrapolating loops means inner loops (asking HasInnerLoops prints a
    # deprecation warning); they are echoes of knots, so baking them keeps the shape exactly
    if s.HasLoops():
        s.BakeInnerLoops()
    times = list(s.GetKnots().keys())
    lo, hi = times[0], times[-1]
    pre_held = _is_held(s.GetPreExtrapolation())
    post_held = _is_held(s.GetPostExtrapolation())
    existing = set(times)
    for wk in warp.old.tolist():
        if wk in existing:
            continue
        inside = lo < wk < hi
        outside_moving = (wk < lo and not pre_held) or (wk > hi and not post_held)
        if inside or outside_moving:
            if not s.CanBreakdown(wk):
                raise InputError(f"{where}: cannot insert a knot at time {wk:g} to follow the warp")
            s.Breakdown(wk)
    out = Ts.Spline(s.GetValueTypeName())
    out.SetCurveType(s.GetCurveType())
    # Linear extrapolation takes its slope from the outer segment, whose slope the warp changes;
    # the warp itself has slope 1 out there, so pin the original slope explicitly (Sloped).
    out.SetPreExtrapolation(_pinned(s.GetPreExtrapolation(), spline, lo, -1.0))
    out.SetPostExtrapolation(_pinned(s.GetPostExtrapolation(), spline, hi, 1.0))
    knots = s.GetKnots()
    slopes = warp.slopes()
    old = warp.old
    for t in knots.keys():
        k = knots[t]
        left = float(slopes[int(np.searchsorted(old, t, side="left"))])
        right = float(slopes[int(np.searchsorted(old, t, side="right"))])
        k.SetTime(float(warp(t)))
        k.SetPreTanWidth(k.GetPreTanWidth() * left)
        k.SetPreTanSlope(k.GetPreTanSlope() / left)
        k.SetPostTanWidth(k.GetPostTanWidth() * right)
        k.SetPostTanSlope(k.GetPostTanSlope() / right)
        out.SetKnot(k)
    return out
