"""Mapping the sketch's timing onto the keys (the paper's section 4.2), holds timed by the pen's dwell.

Per segment between matched features, a key's normalized arclength on the motion path picks the
sketch time stamp at the same normalized arclength of the matching sketch segment. Keys that share
a position (a hold) have no arclength between them, so they take the start and end of the pen's
dwell at that point instead. All functions here are pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from usdretime.features import arclength, diagonal

DWELL_SPEED = 0.15
"""The pen dwells where it moves slower than this fraction of the sketch's extent per second."""

SPEED_WINDOW = 0.05
"""Half-width (seconds) of the window over which pen speed is measured (keeps jitter from reading as motion)."""

SMOOTH_SECONDS = 0.012
"""Gaussian smoothing of the sketch (seconds) before arclength, so sensor jitter does not add length."""


@dataclass(frozen=True)
class Dwell:
    """A stretch of sketch samples ``[start, end]`` where the pen stays put."""

    start: int
    end: int
    t0: float
    t1: float
    s: float  # arclength at the dwell


@dataclass(frozen=True, eq=False)
class KeyTiming:
    """Sketch seconds for each key, which keys were holds, and which had to be nudged apart."""

    seconds: np.ndarray
    holds: tuple[tuple[int, int], ...]
    nudged: tuple[int, ...]
    warnings: tuple[str, ...]


def smooth(t: np.ndarray, xy: np.ndarray, seconds: float = SMOOTH_SECONDS) -> np.ndarray:
    """Gaussian-smooth a sketch in time (sigma ``seconds``, in samples at the median rate)."""
    if len(t) < 5 or seconds <= 0:
        return xy.copy()
    dt = float(np.median(np.diff(t)))
    sigma = seconds / dt if dt > 0 else 0.0
    if sigma < 0.3:
        return xy.copy()
    return gaussian_filter1d(xy, sigma=sigma, axis=0, mode="nearest")


def pen_speed(t: np.ndarray, xy: np.ndarray, window: float = SPEED_WINDOW) -> np.ndarray:
    """Pen speed at each sample: the smaller of its speed over the last and over the next ``window`` seconds.

    One-sided windows put a dwell's edges where the pen really stops and starts (a centred window
    would end a rest half a window early); taking the smaller keeps moving samples fast on both sides.
    """
    def one_side(offset: float) -> np.ndarray:
        other = np.clip(t + offset, t[0], t[-1])
        q = np.column_stack([np.interp(other, t, xy[:, 0]), np.interp(other, t, xy[:, 1])])
        span = np.abs(other - t)
        speed = np.linalg.norm(q - xy, axis=1) / np.maximum(span, 1e-9)
        return np.where(span > 0.25 * window, speed, np.inf)  # too little time on this side to tell

    return np.minimum(one_side(-window), one_side(window))


def dwells(t: np.ndarray, xy: np.ndarray, s: np.ndarray, fraction: float = DWELL_SPEED) -> list[Dwell]:
    """Runs of samples where the pen moves slower than ``fraction`` × extent per second."""
    extent = diagonal(xy)
    if extent <= 0:
        return [Dwell(0, len(t) - 1, float(t[0]), float(t[-1]), 0.0)]
    slow = pen_speed(t, xy) < fraction * extent
    if not slow.any():
        return []
    edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    out = []
    for a, b in zip(starts.tolist(), ends.tolist()):
        out.append(Dwell(a, b, float(t[a]), float(t[b]), float(s[(a + b) // 2])))
    return out


def hold_runs(key_xy: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """Runs ``(i, j)``, j > i, of consecutive keys at the same view position (within ``tol``)."""
    same = np.linalg.norm(np.diff(key_xy, axis=0), axis=1) <= tol
    runs = []
    i = 0
    k = len(key_xy)
    while i < k - 1:
        if same[i]:
            j = i
            while j < k - 1 and same[j]:
                j += 1
            runs.append((i, j))
            i = j
        else:
            i += 1
    return runs


def _arrival_time(sigma: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Time at which the sketch first reaches arclength ``sigma`` (np.interp over strictly rising arclength)."""
    keep = np.concatenate([[True], np.diff(s) > 0])
    return np.interp(sigma, s[keep], t[keep])


def map_keys(
    path_xy: np.ndarray,
    key_index: np.ndarray,
    path_features: np.ndarray,
    sketch_t: np.ndarray,
    sketch_xy: np.ndarray,
    sketch_features: np.ndarray,
    *,
    key_times: np.ndarray | None = None,
    dwell_fraction: float = DWELL_SPEED,
    smoothed: bool = False,
) -> KeyTiming:
    """Sketch seconds for every key, from matched feature indices on both curves.

    ``path_xy`` is the dense projected path and ``key_index`` the keys' indices in it;
    ``path_features[i]`` (dense-path index) corresponds to ``sketch_features[i]`` (sketch index);
    ``key_times`` (old stage times) spread the inner keys of a hold in proportion.
    """
    path_xy = np.asarray(path_xy, dtype=np.float64)
    key_index = np.asarray(key_index, dtype=np.int64)
    pf = np.asarray(path_features, dtype=np.int64)
    sf = np.asarray(sketch_features, dtype=np.int64).copy()
    t = np.asarray(sketch_t, dtype=np.float64)
    xy = np.asarray(sketch_xy, dtype=np.float64)
    if not smoothed:
        xy = smooth(t, xy)
    sp = arclength(path_xy)
    ss = arclength(xy)
    runs = dwells(t, xy, ss, dwell_fraction)
    warnings: list[str] = []

    # The performer's rest before moving and after stopping is not part of the motion.
    if runs and runs[0].start == 0 and sf[0] == 0:
        sf[0] = runs[0].end
    if runs and runs[-1].end == len(t) - 1 and sf[-1] == len(t) - 1:
        sf[-1] = max(runs[-1].start, sf[-2] if len(sf) > 1 else 0)
    sf = np.maximum.accumulate(sf)

    key_s = sp[key_index]
    seconds = np.empty(len(key_index), dtype=np.float64)
    feat_s = sp[pf]
    seg = np.clip(np.searchsorted(feat_s, key_s, side="right") - 1, 0, len(pf) - 2)
    for j in np.unique(seg):
        sel = np.flatnonzero(seg == j)
        p0, p1 = feat_s[j], feat_s[j + 1]
        a, b = sf[j], sf[j + 1]
        u = np.clip((key_s[sel] - p0) / (p1 - p0), 0.0, 1.0) if p1 > p0 else np.zeros(len(sel))
        sigma = ss[a] + u * (ss[b] - ss[a])
        seconds[sel] = _arrival_time(sigma, ss[a : b + 1], t[a : b + 1]) if b > a else t[a]
    # keys sitting exactly on a feature take the feature's time stamp
    on_feature = np.searchsorted(key_index, pf)
    for fi, ki in enumerate(on_feature):
        if ki < len(key_index) and key_index[ki] == pf[fi]:
            seconds[ki] = t[sf[fi]]

    extent = diagonal(path_xy)
    holds = hold_runs(path_xy[key_index], 1e-7 * max(extent, 1e-300))
    reach = 0.05 * ss[-1]  # a dwell further than this along the sketch belongs to another point
    for i, j in holds:
        before = seconds[i - 1] if i > 0 else t[0]
        after = seconds[j + 1] if j + 1 < len(seconds) else t[-1]
        anchor = seconds[i]
        sigma = float(np.interp(anchor, t, ss))
        near = [d for d in runs if d.t1 >= before - 1e-9 and d.t0 <= after + 1e-9 and abs(d.s - sigma) <= reach]
        if near:
            d = min(near, key=lambda d: (abs(d.s - sigma), abs(0.5 * (d.t0 + d.t1) - anchor)))
            t0, t1 = max(d.t0, before), min(d.t1, after)
        else:
            t0 = t1 = anchor
        if t1 <= t0:
            warnings.append(
                f"hold at keys {i}..{j}: the pen did not stay at that point; the hold keeps no length"
            )
        old = (key_index if key_times is None else np.asarray(key_times))[i : j + 1].astype(np.float64)
        frac = (old - old[0]) / (old[-1] - old[0])
        seconds[i : j + 1] = t0 + frac * (t1 - t0)

    seconds, nudged = strictly_increasing(seconds, t)
    if nudged:
        warnings.append(f"{len(nudged)} key(s) fell on the same instant and were nudged apart: {list(nudged)[:10]}")
    return KeyTiming(seconds, tuple(holds), tuple(nudged), tuple(warnings))


def strictly_increasing(seconds: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """Push keys that do not come after their predecessor just past it (a tiny, reported nudge)."""
    out = seconds.copy()
    span = max(float(t[-1] - t[0]), 1e-6)
    eps = 1e-6 * span
    nudged = []
    for i in range(1, len(out)):  # a scan, not vectorizable: each nudge can push the next key
        if out[i] <= out[i - 1]:
            out[i] = out[i - 1] + eps
            nudged.append(i)
    return out, tuple(nudged)


def to_stage_times(
    seconds: np.ndarray, old_keys: np.ndarray, tcps: float, *, fit: bool = False
) -> np.ndarray:
    """Sketch seconds → stage time codes: the first key keeps its time; ``fit`` also keeps the last."""
    rel = seconds - seconds[0]
    if fit:
        span = rel[-1]
        return old_keys[0] + rel / span * (old_keys[-1] - old_keys[0])
    return old_keys[0] + rel * tcps
