"""Partial retime (``--range START:END``): only the keys inside the range take the sketch's timing.

The sketch is matched to the sub-path between the first and last key inside the range. Its warp
through those keys already ripples (slope 1 after the last key: later keys shift by the change in
duration); ``--no-ripple`` fits the new timing into the old range; ``--blend FRAMES`` bends the warp
inside each end of the range so its slope meets the neighbouring timing's (1) without a jump::

    old   0 ---- 12 ===[24 ---- 36 ---- 48]=== 60        [ ] the range, = outside
    new   0 ---- 12 ===[24 -- 31 ------ 45]=== 57        ripple: 60 -> 57 (the range got 3 shorter)
"""

from __future__ import annotations

import dataclasses

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import InputError, MatchError, UsageError
from usdretime.timing._features import Correspondence
from usdretime.timing._path import ProjectedPath
from usdretime.timing._warp import TimeWarp

BLEND_CELLS = 64  # linear pieces per blend window: slope steps between them stay a few % of the change


@frozen_dataclass
class KeyRange:
    """The keys ``first..last`` (indices, inclusive) of a target that lie inside ``--range start:end``."""

    start: float
    end: float
    first: int
    last: int


def parse_range(text: str) -> tuple[float, float]:
    """``START:END`` in frames (stage time codes) → (start, end); a usage error names the form."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        start, end = float(parts[0]), float(parts[1])
    except ValueError:
        raise UsageError(f"--range {text!r}: write START:END in frames, e.g. --range 24:72") from None
    if not (np.isfinite(start) and np.isfinite(end)) or end <= start:
        raise UsageError(f"--range {text!r}: END must be a number after START")
    return start, end


def keys_in_range(key_times: np.ndarray, start: float, end: float, prim: str) -> KeyRange:
    """The target's keys inside ``[start, end]``; errors when the range misses the animation or holds < 2 keys."""
    k = np.asarray(key_times, dtype=np.float64)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(k))))
    inside = np.flatnonzero((k >= start - tol) & (k <= end + tol))
    where = f"--range {start:g}:{end:g}"
    if end < k[0] - tol or start > k[-1] + tol:
        raise InputError(f"{where} lies outside the animation of {prim} (keys {k[0]:g}..{k[-1]:g}); pick a range inside it")
    if len(inside) < 2:
        held = f" (at {k[inside[0]]:g})" if len(inside) else ""
        raise InputError(f"{where} holds {len(inside)} key(s) of {prim}{held}; a partial retime needs at least two — widen the range")
    return KeyRange(float(start), float(end), int(inside[0]), int(inside[-1]))


def sub_path(path: ProjectedPath, r: KeyRange) -> ProjectedPath:
    """The part of the projected path from key ``r.first`` to key ``r.last`` (dense samples included)."""
    return path.between(r.first, r.last)


def shift_path_features(corr: Correspondence, offset: int) -> Correspondence:
    """The correspondence with its path features indexed in the whole dense path, not the sub-path."""
    path = tuple(dataclasses.replace(f, index=f.index + offset) for f in corr.path)
    return Correspondence(path=path, sketch=corr.sketch, method=corr.method)


def check_blend(frames: float, r: KeyRange, key_times: np.ndarray) -> None:
    """Refuse a blend window that is not positive or longer than half the range's keyed span."""
    a, b = float(key_times[r.first]), float(key_times[r.last])
    if not (frames > 0 and np.isfinite(frames)):
        raise UsageError(f"--blend {frames:g}: the blend window must be a positive number of frames")
    if 2 * frames > b - a + 1e-9:
        raise UsageError(
            f"--blend {frames:g} is larger than half the range's keys {a:g}..{b:g} ({b - a:g} frames); "
            f"the windows at both ends would overlap — use at most --blend {(b - a) / 2:g}"
        )


def blend(warp: TimeWarp, frames: float) -> TimeWarp:
    """``warp`` bent inside both ends of its knots so its slope runs smoothly to 1 at each end.

    The values at the ends and at ``frames`` inside them are kept; in between the slope is the
    smoothstep mix of 1 and the warp's own slope, times ``exp(c·sin²)`` with ``c`` solved so the
    window's duration is unchanged — positive, so the blend can never run backwards.
    """
    a, b = float(warp.old[0]), float(warp.old[-1])
    left = _window(warp, a, a + frames, outer_is_low=True)
    right = _window(warp, b - frames, b, outer_is_low=False)
    mid = (warp.old > a + frames) & (warp.old < b - frames)
    old = np.concatenate([left[0], warp.old[mid], right[0]])
    new = np.concatenate([left[1], warp.new[mid], right[1]])
    old, keep = np.unique(old, return_index=True)
    return TimeWarp(old, new[keep])


def _window(warp: TimeWarp, lo: float, hi: float, *, outer_is_low: bool) -> tuple[np.ndarray, np.ndarray]:
    """Knots (old, new) of the blended warp over ``[lo, hi]``; the outer end is where the slope is 1."""
    inner_knots = warp.old[(warp.old > lo) & (warp.old < hi)]
    grid = np.union1d(np.linspace(lo, hi, BLEND_CELLS + 1), inner_knots)
    mid = 0.5 * (grid[1:] + grid[:-1])
    width = np.diff(grid)
    x = (mid - lo) / (hi - lo)
    depth = x if outer_is_low else 1.0 - x  # 0 at the range's end, 1 at the window's inner edge
    w = depth * depth * (3.0 - 2.0 * depth)
    own = np.asarray([warp.slope_at(float(m)) for m in mid])
    base = (1.0 - w) + w * own
    bump = np.sin(np.pi * x) ** 2
    target = float(warp(hi)) - float(warp(lo))
    c = _solve_scale(base * width, bump, target, lo, hi)
    steps = base * width * np.exp(c * bump)
    new = float(warp(lo)) + np.concatenate([[0.0], np.cumsum(steps)])
    new[-1] = float(warp(hi))
    return grid, new


def _solve_scale(area: np.ndarray, bump: np.ndarray, target: float, lo: float, hi: float) -> float:
    """The ``c`` with ``Σ area·exp(c·bump) = target`` (the sum rises with ``c``), by bisection."""

    def f(c: float) -> float:
        return float(np.sum(area * np.exp(c * bump))) - target

    lo_c, hi_c = -1.0, 1.0
    while f(lo_c) > 0 and lo_c > -600:
        lo_c *= 2
    while f(hi_c) < 0 and hi_c < 600:
        hi_c *= 2
    if f(lo_c) > 0 or f(hi_c) < 0:
        raise MatchError(f"--blend: cannot bend the timing over {lo:g}..{hi:g} smoothly; try a wider --blend")
    for _ in range(200):
        m = 0.5 * (lo_c + hi_c)
        if f(m) < 0:
            lo_c = m
        else:
            hi_c = m
        if hi_c - lo_c < 1e-13:
            break
    return 0.5 * (lo_c + hi_c)
