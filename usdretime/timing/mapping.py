"""Mapping the sketch's timing onto the keys (the paper's section 4.2), holds timed by the pen's dwell.

Per segment between matched features, a key's normalized arclength on the motion path picks the
sketch time stamp at the same normalized arclength of the matching sketch segment. Keys that share
a position (a hold) have no arclength between them, so they take the start and end of the pen's
dwell at that point instead. The stroke comes prepared (``usdretime.timing.stroke``) and the path
projected (``usdretime.timing.path``); all functions here are pure numpy.
"""

from __future__ import annotations


import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing.order import median  # np.median's value without the numpy.ma import
from usdretime.timing.curve import line_fit, rising
from usdretime.timing.features import Correspondence, Feature
from usdretime.timing.path import ProjectedPath
from usdretime.timing.stroke import Dwell, Stroke

HOLD_REACH = 0.05
"""A dwell further than this fraction of the sketch's (still) arclength from a hold's place belongs to another point."""

NUDGE = 1e-6
"""Keys that fall on one instant are pushed apart by this fraction of the sketch's duration."""


@frozen_dataclass(eq=False)
class KeyTiming:
    """Sketch seconds for each key, which keys were holds, and which had to be nudged apart."""

    seconds: np.ndarray
    holds: tuple[tuple[int, int], ...]
    nudged: tuple[int, ...]
    warnings: tuple[str, ...]


@frozen_dataclass(eq=False)
class Corners:
    """Sub-sample time of each feature and, for extrema, the corner point where the pen turned."""

    seconds: np.ndarray  # (m,)
    points: np.ndarray  # (m, 2); NaN for start and end
    skip: int  # samples either side of each feature that smoothing may have moved
    sigma: np.ndarray | None = None  # (m,) standard error of each fitted time from the jitter; inf where none was fitted

    @classmethod
    def times_only(cls, seconds: np.ndarray, dims: int) -> "Corners":
        """Feature times a matcher already knows (sub-sample), with no corner point to put back on the track."""
        seconds = np.asarray(seconds, dtype=np.float64)
        return cls(seconds, np.full((len(seconds), dims), np.nan), 1)


def feature_times(stroke: Stroke, features: list[Feature] | tuple[Feature, ...]) -> Corners:
    """Sub-sample time and place of each extremum feature of the stroke (start and end keep their sample time).

    Each side of an extremum is fitted with a line through the raw samples (least squares, so
    jitter averages out) and the extremum is where the two lines meet: exact for the corner that
    linear interpolation leaves at a key, and the apex of a symmetric round turn. The samples the
    smoothing may have moved (``stroke.shift``) on either side of the feature's index are left out,
    as the extremum lies somewhere among them. Each fitted time also gets its standard error: the
    sketch's jitter carried through both line fits to where they meet — large where the turn is
    shallow (the lines meet at a glancing angle). An extremum the lines do not meet at (a flat top, or one
    side still) keeps its sample time, uncertain over the samples within the jitter of its extreme value.
    """
    t, raw_xy, skip = stroke.t, stroke.raw, stroke.shift
    secs = np.array([t[f.index] for f in features], dtype=np.float64)
    pts = np.full((len(features), raw_xy.shape[1]), np.nan)  # 2D, or 3D in the 3d view
    sigma = np.full(len(features), np.inf)
    noise = stroke.axis_jitter
    n = len(t)
    dt = float(median(np.diff(t))) if n > 1 else 0.0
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
            # not a turn on this scale: the sample time, uncertain over the samples within the jitter of the extremum
            sigma[k] = _flat_spread(t, sign * raw_xy[:, axis], i, skip + width, float(noise[axis]), dt)
            continue
        te = float(np.clip((b2 - b1) / (m1 - m2), t[max(i - skip - 1, 0)], t[min(i + skip + 1, n - 1)]))
        secs[k] = te
        pts[k] = 0.5 * ((fl[0] * te + fl[1]) + (fr[0] * te + fr[1]))
        # each line's value at te is off by noise·sqrt(1/n + (te - mean t)²/Sxx); te by their difference over the slopes'
        spread = sum(1.0 / len(tt) + (te - tt.mean()) ** 2 / float(np.sum((tt - tt.mean()) ** 2)) for tt in (t[left], t[right]))
        sigma[k] = float(noise[axis]) * np.sqrt(spread) / (m1 - m2)
    return Corners(secs, pts, skip, sigma)


def _flat_spread(t: np.ndarray, v: np.ndarray, i: int, reach: int, noise: float, dt: float) -> float:
    """Standard deviation of where an extremum lies (seconds) when no corner fits: the samples near ``i`` within two
    jitter deviations of the largest ``v`` there, taken as equally likely (a uniform spread over their times, at
    least one sample step ``dt``)."""
    lo, hi = max(i - reach, 0), min(i + reach + 1, len(t))
    near = v[lo:hi]
    top = t[lo:hi][near >= near.max() - 2.0 * noise]
    return max(float(top.max() - top.min()), dt) / np.sqrt(12.0)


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
    keep = rising(s)
    return np.interp(sigma, s[keep], t[keep])


def map_keys(path: ProjectedPath, stroke: Stroke, correspondence: Correspondence, times: Corners) -> KeyTiming:
    """Sketch seconds for every key of ``path``, from the matched features of ``correspondence``.

    ``times`` gives the features' sketch times (sub-sample where a matcher or :func:`feature_times` knows
    them) and the corners to put back on the smoothed track; the inner keys of a hold are spread in
    proportion to their old stage times.
    """
    key_index = path.key_index
    pf = np.array([f.index for f in correspondence.path], dtype=np.int64)
    sf = np.array([f.index for f in correspondence.sketch], dtype=np.int64)
    t, xy = stroke.t, stroke.track
    sp = path.arclength
    ss, corner_s = with_corners(t, xy, stroke.parameter, times)
    ss = np.maximum.accumulate(ss)
    feature_seconds = times.seconds
    runs = [Dwell(d.start, d.end, d.t0, d.t1, float(ss[d.start])) for d in stroke.rests]
    warnings: list[str] = []

    # The performer's rest before moving and after stopping is not part of the motion.
    t_first, t_last = float(t[sf[0]]), float(t[sf[-1]])  # a matcher may start the path mid-sketch
    lead_in, lead_out = stroke.rest_before, stroke.rest_after
    if lead_in is not None and sf[0] == 0:
        sf[0] = lead_in.end
        t_first = stroke.moving_times[0]
    if lead_out is not None and sf[-1] == len(t) - 1:
        sf[-1] = max(lead_out.start, sf[-2] if len(sf) > 1 else 0)
        t_last = stroke.moving_times[1]
    sf = np.maximum.accumulate(sf)

    key_s = sp[key_index]
    seconds = np.empty(len(key_index), dtype=np.float64)
    feat_s = sp[pf]
    seg = np.clip(np.searchsorted(feat_s, key_s, side="right") - 1, 0, len(pf) - 2)
    # each feature's time on the sketch (sub-sample where known) and the arclength there
    ft = t[sf].astype(np.float64)
    ft[0], ft[-1] = t_first, t_last
    if len(ft) > 2:
        ft[1:-1] = feature_seconds[1:-1]
    ft = np.maximum.accumulate(ft)
    fs = np.interp(ft, t, ss)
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

    holds = path.holds
    reach = HOLD_REACH * ss[-1]
    last_key = len(seconds) - 1
    for i, j in holds:
        before = seconds[i - 1] if i > 0 else t[0]
        after = seconds[j + 1] if j + 1 < len(seconds) else t[-1]
        anchor = seconds[i]
        sigma = float(np.interp(anchor, t, ss))
        near = [d for d in runs if d.t1 >= before - 1e-9 and d.t0 <= after + 1e-9 and abs(d.s - sigma) <= reach]
        end_rest = lead_in if i == 0 else lead_out if j == last_key else None
        if i == 0 or j == last_key:
            # a hold at the path's start (end) is the pen's stillness from the press (up to the lift): lifting ends
            # it, and no stillness inside the motion stands in for it
            near = [] if end_rest is None else [end_rest]
        if near:
            # the longest stillness there: a sample or two where the leaving pen slows below the dwell's speed are
            # dwells too, a little further on and so nearer the anchor's arclength, but a near one a few ms long
            # must not stand in for the half-second plant of a foot beside it, so length comes before nearness
            d = max(near, key=lambda d: (min(d.t1, after) - max(d.t0, before), -abs(d.s - sigma)))
            t0, t1 = max(d.t0, before), min(d.t1, after)
        else:
            t0 = t1 = anchor
        if t1 <= t0:
            edge = " (the shot starts on it: keep the pen still from the press for the whole hold)" if i == 0 else (
                " (the shot ends on it: keep the pen still for the whole hold before lifting)" if j == last_key else "")
            warnings.append(f"hold at keys {i}..{j}: the pen did not stay at that point; the hold keeps no length{edge}")
        old = np.asarray(path.key_times)[i : j + 1].astype(np.float64)
        frac = (old - old[0]) / (old[-1] - old[0])
        seconds[i : j + 1] = t0 + frac * (t1 - t0)
        if t1 > t0 and (i == 0 or j == last_key):
            warnings.extend(_short_end_hold(path, seconds, (i, j), "start" if i == 0 else "end"))

    seconds, nudged = strictly_increasing(seconds, t)
    if nudged:
        warnings.append(f"{len(nudged)} key(s) fell on the same instant and were nudged apart: {list(nudged)[:10]}")
    return KeyTiming(seconds, tuple(holds), tuple(nudged), tuple(warnings))


SHORT_END_HOLD = 0.25
"""A hold at the path's start or end timed shorter than this share of its keyed length, at the pace the rest of the
take keeps (its other keys' new span over their old), is reported: the pen was lifted (or put down) almost as it
reached the hold's place, or the recording lost the stillness (a source that sends nothing while the pen is still)."""


def _short_end_hold(path: ProjectedPath, seconds: np.ndarray, hold: tuple[int, int], end: str) -> tuple[str, ...]:
    """A line when the hold ``hold`` at the path's ``end`` is timed far shorter than the take's pace keeps it."""
    i, j = hold
    old = np.asarray(path.key_times, dtype=np.float64) * (1.0 / path.tcps)
    others = (j, len(old) - 1) if end == "start" else (0, i)
    old_other, new_other = old[others[1]] - old[others[0]], seconds[others[1]] - seconds[others[0]]
    if not (old_other > 0 and new_other > 0):
        return ()
    kept = (seconds[j] - seconds[i]) / (old[j] - old[i]) / (new_other / old_other)
    if kept >= SHORT_END_HOLD:
        return ()
    frames = (seconds[j] - seconds[i]) * path.tcps
    where = "from the press" if end == "start" else "before the lift"
    return (f"hold at keys {i}..{j} {end}s the shot, and the pen was still {where} for only {frames:.1f} frames, {kept:.0%} "
            f"of the hold at the take's pace: keep the pen down and still for the whole hold (if you did, the recording "
            f"lost the stillness)",)


def strictly_increasing(seconds: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """Push keys that do not come after their predecessor just past it (a tiny, reported nudge)."""
    out = seconds.copy()
    span = max(float(t[-1] - t[0]), 1e-6)
    eps = NUDGE * span
    nudged = []
    for i in range(1, len(out)):  # a scan, not vectorizable: each nudge can push the next key
        if out[i] <= out[i - 1]:
            out[i] = out[i - 1] + eps
            nudged.append(i)
    return out, tuple(nudged)


def to_stage_times(seconds: np.ndarray, old_keys: np.ndarray, tcps: float, *, fit: bool = False) -> np.ndarray:
    """Sketch seconds → stage time codes: the first key keeps its time; ``fit`` also keeps the last."""
    rel = seconds - seconds[0]
    if fit:
        span = rel[-1]
        return old_keys[0] + rel / span * (old_keys[-1] - old_keys[0])
    return old_keys[0] + rel * tcps
