"""Mapping the sketch's timing onto the keys (the paper's section 4.2), holds timed by the pen's dwell.

Per segment between matched features, a key's normalized arclength on the motion path picks the
sketch time stamp at the same normalized arclength of the matching sketch segment. Keys that share
a position (a hold) have no arclength between them, so they take the start and end of the pen's
dwell at that point instead. All functions here are pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from usdretime.timing.features import arclength, diagonal

DWELL_FLOOR = 0.05
"""The pen always counts as moving above this fraction of its own typical (75th-percentile) speed."""

DWELL_NOISE = 4.0
"""A resting pen moves at most this many jitters (see jitter) per speed window; chosen on the built-in shots."""

SPEED_WINDOW = 0.05
"""Seconds over which pen speed is measured on each side of a sample (keeps jitter from reading as motion)."""

SMOOTH_SECONDS = 0.035
"""Span (seconds) of the sketch smoothing before arclength, so sensor jitter does not add length."""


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


QUIET_JITTER = 0.02
"""Below this jitter (a fraction of the median step between samples) the sketch is not smoothed:
jitter that small adds (0.02)² = 0.04 % to the arclength, far less than smoothing costs at corners."""


def jitter(xy: np.ndarray) -> float:
    """Estimated sensor jitter (position noise) of a densely sampled stroke.

    The second difference of white noise of size e has size sqrt(6)·e, while a smooth stroke's
    second differences are tiny except at a few corners, which the median ignores.
    """
    if len(xy) < 4:
        return 0.0
    d2 = np.linalg.norm(xy[2:] - 2 * xy[1:-1] + xy[:-2], axis=1)
    return float(np.median(d2) / np.sqrt(6.0))


def axis_jitter(xy: np.ndarray) -> np.ndarray:
    """Sensor jitter per coordinate (a standard deviation): the median absolute second difference,
    over the normal distribution's 0.6745 (median of |N(0, 1)|) and the √6 by which differencing grows white noise."""
    if len(xy) < 4:
        return np.zeros(np.asarray(xy).shape[1])
    d2 = xy[2:] - 2 * xy[1:-1] + xy[:-2]
    return np.median(np.abs(d2), axis=0) / (0.6745 * np.sqrt(6.0))


def is_quiet(xy: np.ndarray) -> bool:
    """Whether a stroke's jitter is too small to be worth smoothing away (see QUIET_JITTER)."""
    if len(xy) < 4:
        return True
    step = float(np.median(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    return jitter(xy) < QUIET_JITTER * step


def smoothing_window(t: np.ndarray, xy: np.ndarray, seconds: float = SMOOTH_SECONDS) -> int:
    """Samples in the smoothing window :func:`smooth` uses on this stroke (1: it is left as it is)."""
    n = len(t)
    if n < 7 or seconds <= 0 or is_quiet(xy):
        return 1  # nothing to remove: the raw samples are the best track there is
    dt = float(np.median(np.diff(t)))
    window = max(5, int(round(seconds / dt)) | 1) if dt > 0 else 5
    return 1 if window >= n else window


def smoothing_shift(t: np.ndarray, xy: np.ndarray, window: int | None = None) -> int:
    """How many samples smoothing may move an extremum (1 when the stroke is not smoothed, see smooth)."""
    return max(1, (smoothing_window(t, xy) if window is None else window) // 2)


def smooth(t: np.ndarray, xy: np.ndarray, seconds: float = SMOOTH_SECONDS, window: int | None = None) -> np.ndarray:
    """Smooth a sketch with a Savitzky–Golay filter spanning about ``seconds`` (at least 5 samples).

    A local quadratic fit drops sensor jitter but keeps the corners at keys nearly sharp; a
    Gaussian of the same strength cut them by enough to mistime the keys just after a corner.
    """
    window = smoothing_window(t, xy, seconds) if window is None else window
    if window == 1:
        return xy.copy()
    return savgol_filter(xy, window, 2, axis=0, mode="interp")


def pen_speed(t: np.ndarray, xy: np.ndarray, window: float = SPEED_WINDOW) -> np.ndarray:
    """How fast the pen leaves each sample: the farthest it gets within ``window`` seconds, per second.

    Taken on each side of the sample and the smaller kept, so a dwell's edges fall where the pen
    really stops and starts. The farthest point, not the end point, so a pen that turns back within
    the window (up to an apex and down again) does not read as resting.
    """
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 0.0
    # at most n: a median spacing of 1e-46 s (found by fuzzing) must not overflow the window's reach
    reach = max(1, int(min(float(n), np.ceil(window / dt)))) if dt > 0 else 1
    far_fwd = np.zeros(n)
    far_bwd = np.zeros(n)
    cols = [np.ascontiguousarray(c) for c in np.asarray(xy).T]  # 2 or 3 coordinates
    for k in range(1, min(reach, n - 1) + 1):  # a loop over offsets, each step vectorized over samples
        d = sum((c[k:] - c[:-k]) ** 2 for c in cols)  # squared: one square root at the end
        np.maximum(far_fwd[:-k], d, out=far_fwd[:-k])
        np.maximum(far_bwd[k:], d, out=far_bwd[k:])
    far_fwd = np.sqrt(far_fwd)
    far_bwd = np.sqrt(far_bwd)
    idx = np.arange(n)
    fwd_span = t[np.minimum(idx + reach, n - 1)] - t
    bwd_span = t - t[np.maximum(idx - reach, 0)]
    fwd = np.where(fwd_span > 0.25 * window, far_fwd / np.maximum(fwd_span, 1e-9), np.inf)
    bwd = np.where(bwd_span > 0.25 * window, far_bwd / np.maximum(bwd_span, 1e-9), np.inf)
    return np.minimum(fwd, bwd)


def dwell_speed(
    t: np.ndarray,
    xy: np.ndarray,
    speed: np.ndarray,
    raw_xy: np.ndarray | None = None,
    floor: float = DWELL_FLOOR,
    window: int | None = None,
) -> float:
    """The speed below which the pen counts as resting: what its jitter explains, at least a floor.

    A pen at rest still shows its sensor noise, less of it the more samples smoothing averaged
    (calibrated at 120 Hz, a 5-sample window); and the floor is a fraction of the pen's own typical
    speed, so neither the sketch's size nor its length decides what counts as slow.
    """
    raw = raw_xy if raw_xy is not None else xy
    window = smoothing_window(t, raw) if window is None else window
    noise = DWELL_NOISE * jitter(raw) * np.sqrt(5.0 / max(window, 5)) / SPEED_WINDOW
    moving = speed[np.isfinite(speed)]
    typical = float(np.percentile(moving, 75)) if len(moving) else 0.0
    return max(floor * typical, noise)


def dwells(
    t: np.ndarray,
    xy: np.ndarray,
    s: np.ndarray,
    floor: float = DWELL_FLOOR,
    raw_xy: np.ndarray | None = None,
    window: int | None = None,
) -> list[Dwell]:
    """Runs of samples where the pen moves slower than its resting speed (see :func:`dwell_speed`)."""
    extent = diagonal(xy)
    if extent <= 0:
        return [Dwell(0, len(t) - 1, float(t[0]), float(t[-1]), 0.0)]
    speed = pen_speed(t, xy)
    slow = speed < dwell_speed(t, xy, speed, raw_xy, floor, window)
    if not slow.any():
        return []
    edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    out = []
    for a, b in zip(starts.tolist(), ends.tolist()):
        rest = np.median(xy[a : b + 1], axis=0)
        t0 = _edge_time(t, xy, rest, a, -1) if a > 0 else float(t[a])
        t1 = _edge_time(t, xy, rest, b, +1) if b < len(t) - 1 else float(t[b])
        if t1 <= t0:
            t0, t1 = float(t[a]), float(t[b])
        out.append(Dwell(a, b, t0, t1, float(s[(a + b) // 2])))
    return out


EDGE_WINDOW = 0.06
"""Seconds of motion next to a dwell that are fitted to find where the pen leaves or reaches it."""


def _edge_time(t: np.ndarray, xy: np.ndarray, rest: np.ndarray, edge: int, direction: int) -> float:
    """When the pen leaves (``direction`` +1) or reaches (-1) ``rest``, to a fraction of a sample.

    Speed windows flag a few milliseconds of motion as rest; fitting the distance from the rest
    position over the motion just outside the dwell with a line, and extrapolating it to zero,
    puts the edge where the moving pen really was at the rest position.
    """
    if direction > 0:
        sel = np.flatnonzero((t > t[edge]) & (t <= t[edge] + EDGE_WINDOW))
    else:
        sel = np.flatnonzero((t < t[edge]) & (t >= t[edge] - EDGE_WINDOW))
    if len(sel) < 3:
        return float(t[edge])
    d = np.linalg.norm(xy[sel] - rest, axis=1)
    tt = t[sel]
    slope, icpt = line_fit(tt, d[:, None])[:, 0]
    if direction * slope <= 0:
        return float(t[edge])
    te = -icpt / slope
    # the pen cannot have left before the dwell's last slow sample's neighbour, nor after the window
    lo, hi = (t[max(edge - 1, 0)], tt[-1]) if direction > 0 else (tt[0], t[min(edge + 1, len(t) - 1)])
    return float(np.clip(te, lo, hi))


def still_arclength(xy: np.ndarray, runs: list[Dwell]) -> np.ndarray:
    """Arclength along the sketch with nothing added while the pen dwells.

    A resting hand still drifts; over a long hold that drift adds length, and the keys after the
    hold would then be reached while the pen is still resting.
    """
    inc = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    for d in runs:
        inc[d.start : d.end] = 0.0
    return np.concatenate([[0.0], np.cumsum(inc)])


def track_parameter(raw: np.ndarray, track: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Arclength of each raw sample projected onto the smoothed track's tangent at the same index.

    Smoothing in time slides points along a straight stroke wherever the pen changes speed, so a
    key on that stroke would be reached early or late; projecting the raw samples onto the track
    keeps their place along it (exactly, on straight strokes) while dropping the jitter across it.
    Corners, where the tangent turns, are restored by :func:`with_corners`.
    """
    n = len(track)
    if n < 3:
        return s.copy()
    tangent = np.empty_like(track)
    tangent[1:-1] = track[2:] - track[:-2]
    tangent[0] = track[1] - track[0]
    tangent[-1] = track[-1] - track[-2]
    norm = np.linalg.norm(tangent, axis=1)
    tangent = tangent / np.where(norm > 0, norm, 1.0)[:, None]
    return s + np.einsum("ij,ij->i", raw - track, tangent)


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


def line_fit(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Least-squares line through (t, values) for each column: rows (slope, intercept).

    The closed form, because ``np.polyfit`` costs ~60 µs a call in set-up and this runs twice per
    feature on every pen-up.
    """
    tm = t.mean()
    dt = t - tm
    vm = values.mean(axis=0)
    denom = float(dt @ dt)
    slope = (dt @ (values - vm)) / denom if denom > 0 else np.zeros_like(vm)
    return np.vstack([slope, vm - slope * tm])


@dataclass(frozen=True, eq=False)
class Corners:
    """Sub-sample time of each feature and, for extrema, the corner point where the pen turned."""

    seconds: np.ndarray  # (m,)
    points: np.ndarray  # (m, 2); NaN for start and end
    skip: int  # samples either side of each feature that smoothing may have moved
    sigma: np.ndarray | None = None  # (m,) standard error of each fitted time from the jitter; inf where none was fitted


def feature_times(t: np.ndarray, raw_xy: np.ndarray, features: "list", skip: int = 1) -> Corners:
    """Sub-sample time and place of each extremum feature (start and end keep their sample time).

    Each side of an extremum is fitted with a line through the raw samples (least squares, so
    jitter averages out) and the extremum is where the two lines meet: exact for the corner that
    linear interpolation leaves at a key, and the apex of a symmetric round turn. ``skip`` samples
    on either side of the feature's index are left out, as the extremum lies somewhere among them.
    Each fitted time also gets its standard error: the sketch's jitter carried through both line fits
    to where they meet — large where the turn is shallow (the lines meet at a glancing angle).
    """
    secs = np.array([t[f.index] for f in features], dtype=np.float64)
    pts = np.full((len(features), raw_xy.shape[1]), np.nan)  # 2D, or 3D in the 3d view
    sigma = np.full(len(features), np.inf)
    noise = axis_jitter(raw_xy)
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 0.0
    width = max(3, int(round(EXTREMUM_FIT / dt))) if dt > 0 else 3
    for k, f in enumerate(features):
        kind = next((x for x in f.kinds if x[0] in "xyz" and x[1] == "-"), None)
        if kind is None:
            continue
        axis = "xyz".index(kind[0])
        sign = 1.0 if kind.endswith("max") else -1.0
        i = f.index
        left = np.arange(max(i - skip - width, 0), max(i - skip, 0))
        right = np.arange(min(i + skip + 1, n), min(i + skip + 1 + width, n))
        if len(left) < 2 or len(right) < 2:
            continue
        fl = line_fit(t[left], raw_xy[left])  # (2, 2): slope and intercept per coordinate
        fr = line_fit(t[right], raw_xy[right])
        m1, b1 = sign * fl[0, axis], sign * fl[1, axis]
        m2, b2 = sign * fr[0, axis], sign * fr[1, axis]
        if not (m1 > 0 > m2):
            continue  # not a turn on this scale: keep the sample time
        te = float(np.clip((b2 - b1) / (m1 - m2), t[max(i - skip - 1, 0)], t[min(i + skip + 1, n - 1)]))
        secs[k] = te
        pts[k] = 0.5 * ((fl[0] * te + fl[1]) + (fr[0] * te + fr[1]))
        # each line's value at te is off by noise·sqrt(1/n + (te - mean t)²/Sxx); te by their difference over the slopes'
        spread = sum(1.0 / len(tt) + (te - tt.mean()) ** 2 / float(np.sum((tt - tt.mean()) ** 2)) for tt in (t[left], t[right]))
        sigma[k] = float(noise[axis]) * np.sqrt(spread) / (m1 - m2)
    return Corners(secs, pts, skip, sigma)


def with_corners(t: np.ndarray, track: np.ndarray, s: np.ndarray, corners: Corners) -> tuple[np.ndarray, np.ndarray]:
    """Arclength along the track with each fitted corner put back where samples or smoothing cut it,
    and the arclength at each corner (NaN where a feature has none)."""
    out = s.copy()
    at = np.full(len(corners.seconds), np.nan)
    for k, (te, p) in enumerate(zip(corners.seconds.tolist(), corners.points)):
        if not np.all(np.isfinite(p)):
            continue
        lo = int(np.searchsorted(t, te, side="left")) - corners.skip
        hi = int(np.searchsorted(t, te, side="right")) + corners.skip - 1
        lo, hi = max(lo, 0), min(hi, len(t) - 1)
        if hi <= lo:
            continue
        a = float(np.linalg.norm(p - track[lo]))
        b = float(np.linalg.norm(track[hi] - p))
        at_corner = out[lo] + a
        new_hi = at_corner + b
        inner = np.arange(lo + 1, hi)
        out[inner] = np.interp(t[inner], [t[lo], te, t[hi]], [out[lo], at_corner, new_hi])
        out[hi:] += new_hi - out[hi]
        at[k] = at_corner
    return out, at


EXTREMUM_FIT = 0.025
"""Seconds of samples fitted on each side of an extremum to time it (see feature_times)."""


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
    feature_seconds: "np.ndarray | Corners | None" = None,
    raw_xy: np.ndarray | None = None,
    window: int | None = None,
    dwell_floor: float = DWELL_FLOOR,
    smoothed: bool = False,
) -> KeyTiming:
    """Sketch seconds for every key, from matched feature indices on both curves.

    ``path_xy`` is the dense projected path and ``key_index`` the keys' indices in it;
    ``path_features[i]`` (dense-path index) corresponds to ``sketch_features[i]`` (sketch index);
    ``key_times`` (old stage times) spread the inner keys of a hold in proportion;
    ``feature_seconds`` gives sub-sample times for the inner features (see :func:`feature_times`);
    with ``smoothed`` sketch positions, ``raw_xy`` (the unsmoothed ones) places samples along the track.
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
    if raw_xy is not None and window is None:
        window = smoothing_window(t, np.asarray(raw_xy, dtype=np.float64))
    runs = dwells(t, xy, arclength(xy), dwell_floor, raw_xy, window)
    ss = still_arclength(xy, runs)
    if raw_xy is not None:
        if window is not None and window > 1:
            ss = np.maximum.accumulate(track_parameter(np.asarray(raw_xy, dtype=np.float64), xy, ss))
    corners = feature_seconds if isinstance(feature_seconds, Corners) else None
    corner_s = None
    if corners is not None:
        ss, corner_s = with_corners(t, xy, ss, corners)
        ss = np.maximum.accumulate(ss)
        feature_seconds = corners.seconds
    runs = [Dwell(d.start, d.end, d.t0, d.t1, float(ss[d.start])) for d in runs]
    warnings: list[str] = []

    # The performer's rest before moving and after stopping is not part of the motion.
    t_first, t_last = float(t[sf[0]]), float(t[sf[-1]])  # a matcher may start the path mid-sketch
    if runs and runs[0].start == 0 and sf[0] == 0:
        sf[0] = runs[0].end
        t_first = runs[0].t1
    if runs and runs[-1].end == len(t) - 1 and sf[-1] == len(t) - 1:
        sf[-1] = max(runs[-1].start, sf[-2] if len(sf) > 1 else 0)
        t_last = runs[-1].t0
    sf = np.maximum.accumulate(sf)

    key_s = sp[key_index]
    seconds = np.empty(len(key_index), dtype=np.float64)
    feat_s = sp[pf]
    seg = np.clip(np.searchsorted(feat_s, key_s, side="right") - 1, 0, len(pf) - 2)
    # each feature's time on the sketch (sub-sample where known) and the arclength there
    ft = t[sf].astype(np.float64)
    ft[0], ft[-1] = t_first, t_last
    if feature_seconds is not None and len(ft) > 2:
        ft[1:-1] = np.asarray(feature_seconds, dtype=np.float64)[1:-1]
    ft = np.maximum.accumulate(ft)
    fs = np.interp(ft, t, ss)
    if corner_s is not None:
        fs = np.where(np.isfinite(corner_s), corner_s, fs)
    # every key at once: its normalized arclength in its path segment -> the same in the sketch's
    p0, p1 = feat_s[seg], feat_s[seg + 1]
    span = p1 - p0
    u = np.clip(np.divide(key_s - p0, span, out=np.zeros_like(key_s), where=span > 0), 0.0, 1.0)
    sigma = fs[seg] + u * (fs[seg + 1] - fs[seg])
    seconds[:] = np.clip(_arrival_time(sigma, ss, t), ft[seg], ft[seg + 1])
    # keys sitting exactly on a feature take the feature's time stamp
    on_feature = np.searchsorted(key_index, pf)
    for fi, ki in enumerate(on_feature):
        if ki < len(key_index) and key_index[ki] == pf[fi]:
            seconds[ki] = ft[fi]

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
