"""Mapping the sketch's timing onto the keys (the paper's section 4.2), holds timed by the pen's dwell.

Per segment between matched features, a key's normalized arclength on the motion path picks the
sketch time stamp at the same normalized arclength of the matching sketch segment. Keys that share
a position (a hold) have no arclength between them, so they take the start and end of the pen's
dwell at that point instead. The stroke comes prepared (``usdretime.timing._stroke``) and the path
projected (``usdretime.timing._path``); all functions here are pure numpy.
"""

from __future__ import annotations


import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing._order import median  # np.median's value without the numpy.ma import
from usdretime.timing._curve import diagonal, line_fit, rising
from usdretime.timing._features import Correspondence, Feature
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import EDGE_WINDOW, REST_TREND_CHI2, Dwell, Stroke, still_trend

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
    t = stroke.t
    pf = np.array([f.index for f in correspondence.path], dtype=np.int64)
    sf = np.array([f.index for f in correspondence.sketch], dtype=np.int64)
    ss, corner_s = with_corners(t, stroke.track, stroke.parameter, times)
    ss = np.maximum.accumulate(ss)
    ft = _feature_seconds(stroke, sf, times.seconds)
    fs = np.where(np.isfinite(corner_s), corner_s, np.interp(ft, t, ss))  # the arclength at each feature
    seconds = _key_seconds(path, pf, ft, fs, ss, t)
    runs = [Dwell(d.start, d.end, d.t0, d.t1, float(ss[d.start])) for d in stroke.rests]
    warnings: list[str] = []
    for i, j in path.holds:
        t0, t1, said = _hold_span(path, stroke, seconds, (i, j), runs, ss)
        warnings.extend(said)
        old = np.asarray(path.key_times)[i : j + 1].astype(np.float64)
        frac = (old - old[0]) / (old[-1] - old[0])
        seconds[i : j + 1] = t0 + frac * (t1 - t0)
        if t1 > t0 and (i == 0 or j == len(seconds) - 1):
            warnings.extend(_short_end_hold(path, seconds, (i, j), "start" if i == 0 else "end"))
    seconds, nudged = strictly_increasing(seconds, t)
    if nudged:
        warnings.append(f"{len(nudged)} key(s) fell on the same instant and were nudged apart: {list(nudged)[:10]}")
    return KeyTiming(seconds, tuple(path.holds), tuple(nudged), tuple(warnings))


def _feature_seconds(stroke: Stroke, sf: np.ndarray, feature_seconds: np.ndarray) -> np.ndarray:
    """Each matched feature's time on the sketch (sub-sample where known, never going back), with the first and last
    moved off the performer's rest before moving and after stopping, which is not part of the motion."""
    t = stroke.t
    t_first, t_last = float(t[sf[0]]), float(t[sf[-1]])  # a matcher may start the path mid-sketch
    lead_in, lead_out = stroke.rest_before, stroke.rest_after
    if lead_in is not None and sf[0] == 0:
        sf[0] = lead_in.end
        t_first = stroke.moving_times[0]
    if lead_out is not None and sf[-1] == len(t) - 1:
        sf[-1] = max(lead_out.start, sf[-2] if len(sf) > 1 else 0)
        t_last = stroke.moving_times[1]
    sf = np.maximum.accumulate(sf)
    ft = t[sf].astype(np.float64)
    ft[0], ft[-1] = t_first, t_last
    if len(ft) > 2:
        ft[1:-1] = feature_seconds[1:-1]
    return np.maximum.accumulate(ft)


def _key_seconds(path: ProjectedPath, pf: np.ndarray, ft: np.ndarray, fs: np.ndarray, ss: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Every key at once: its normalized arclength in its path segment between features, carried to the same in the
    sketch's (features at ``ft`` seconds, ``fs`` arclength); a key sitting exactly on a feature takes its time stamp."""
    key_index = path.key_index
    key_s = path.arclength[key_index]
    feat_s = path.arclength[pf]
    seg = np.clip(np.searchsorted(feat_s, key_s, side="right") - 1, 0, len(pf) - 2)
    p0, p1 = feat_s[seg], feat_s[seg + 1]
    span = p1 - p0
    u = np.clip(np.divide(key_s - p0, span, out=np.zeros_like(key_s), where=span > 0), 0.0, 1.0)
    sigma = fs[seg] + u * (fs[seg + 1] - fs[seg])
    seconds = np.empty(len(key_index), dtype=np.float64)
    seconds[:] = np.clip(_arrival_time(sigma, ss, t), ft[seg], ft[seg + 1])
    on_feature = np.searchsorted(key_index, pf)
    for fi, ki in enumerate(on_feature):
        if ki < len(key_index) and key_index[ki] == pf[fi]:
            seconds[ki] = ft[fi]
    return seconds


def _hold_span(
    path: ProjectedPath, stroke: Stroke, seconds: np.ndarray, hold: tuple[int, int], runs: list[Dwell], ss: np.ndarray
) -> tuple[float, float, tuple[str, ...]]:
    """The sketch seconds the hold ``hold`` (keys i..j) spans, from the pen's stillness there, and what to say of it."""
    i, j = hold
    t = stroke.t
    last_key = len(seconds) - 1
    before = seconds[i - 1] if i > 0 else t[0]
    after = seconds[j + 1] if j + 1 < len(seconds) else t[-1]
    anchor = seconds[i]
    sigma = float(np.interp(anchor, t, ss))
    inside = 0 < i and j < last_key
    near = _near_dwells(stroke, hold, last_key, runs, (before, after, sigma), HOLD_REACH * ss[-1])
    said: list[str] = []
    found: HoldEdges | None = None
    t0 = t1 = anchor
    if near:
        # the longest stillness there: a sample or two where the leaving pen slows below the dwell's speed are
        # dwells too, a little further on and so nearer the anchor's arclength, but a near one a few ms long
        # must not stand in for the half-second plant of a foot beside it, so length comes before nearness
        ranked = sorted(near, key=lambda d: (min(d.t1, after) - max(d.t0, before), -abs(d.s - sigma)), reverse=True)
        t0, t1 = max(ranked[0].t0, before), min(ranked[0].t1, after)
        if inside:
            # inside the motion, the first of them where the pen really stays at one point
            found = next((e for e in (hold_edges(stroke, c, before, after) for c in ranked) if e is not None and e.still), None)
    if found is None and inside:
        found = hold_unseen(stroke, anchor, sigma, before, after)
    if found is not None:
        t0, t1 = found.t0, found.t1
        said.extend(_uncertain_hold(found, hold, path.tcps))
    if t1 <= t0:
        edge = " (the shot starts on it: keep the pen still from the press for the whole hold)" if i == 0 else (
            " (the shot ends on it: keep the pen still for the whole hold before lifting)" if j == last_key else "")
        said.append(f"hold at keys {i}..{j}: the pen did not stay at that point; the hold keeps no length{edge}")
    return float(t0), float(t1), tuple(said)


def _near_dwells(
    stroke: Stroke, hold: tuple[int, int], last_key: int, runs: list[Dwell], where: tuple[float, float, float], reach: float
) -> list[Dwell]:
    """The dwells that may be the hold's stillness: between its neighbouring keys' times and within ``reach`` of its
    arclength (``where``: before, after, arclength). A hold at the path's start (end) is the pen's stillness from the
    press (up to the lift): lifting ends it, and no stillness inside the motion stands in for it."""
    i, j = hold
    before, after, sigma = where
    if i == 0 or j == last_key:
        end_rest = stroke.rest_before if i == 0 else stroke.rest_after
        return [] if end_rest is None else [end_rest]
    return [d for d in runs if d.t1 >= before - 1e-9 and d.t0 <= after + 1e-9 and abs(d.s - sigma) <= reach]


HOLD_EDGE_CHI2 = REST_TREND_CHI2
"""A raw sample whose offset from a hold's point (per coordinate, over the pen's jitter, squared and summed) is at or
below this (the chi-square 99.9th percentile for 1, 2 or 3 coordinates) is one a still pen there explains."""

HOLD_EDGE_FRAMES = 1.0
"""A hold edge uncertain by more than this many frames is reported (see :func:`hold_edges`)."""


HOLD_STILL_SHARE = 0.5
"""A dwell is a hold's stillness only when the raw samples within the pen's noise of its point (:func:`hold_edges`) cover
at least this share of it: a slow creep the speed reads as a rest passes through its middle point and moves on."""

HOLD_UNSEEN_EDGES = 3.0
"""Stillness the rests missed (:func:`hold_unseen`) is a hold only when it spans at least three samples and lasts this
many times the time the pen takes to cross one noise deviation at its two edges, summed: a pen passing through a point
without stopping reaches and leaves it at one instant (the lines fitted either side meet there), give or take less than
that, a held pen for as long as it is held."""


@frozen_dataclass
class HoldEdges:
    """When the pen reached (``t0``) and left (``t1``) a hold's point, each uncertain by ``u0`` / ``u1`` seconds; the
    raw samples ``first`` to ``last`` are the stillness they bound."""

    t0: float
    t1: float
    u0: float
    u1: float
    first: int
    last: int
    still: bool  # whether the stillness covers at least HOLD_STILL_SHARE of the dwell it was grown from
    step: float  # the sample interval, the part of ``u0`` and ``u1`` that is not the pen's crossing of its noise


def hold_edges(stroke: Stroke, dwell: Dwell, before: float, after: float) -> HoldEdges | None:
    """Where the pen reached and left the point of ``dwell``, a rest inside the motion, between ``before`` and ``after``
    (the keys either side of the hold), or None where the raw samples cannot say.

    The stillness is the whole run of raw samples around the dwell that a still pen at the dwell's point explains (each
    within HOLD_EDGE_CHI2 of it at the pen's jitter; the run ends at the first two in a row that are not, and the
    dwell's own edge samples that are not are motion): the pen's speed, averaged over a window, stays high for a while
    after a fast arrival and drops below the resting speed on a slow one before the pen stops, so the dwell the speed
    finds can start late or early. Each edge is where a line
    fitted to the raw samples of the motion beyond the run (EDGE_WINDOW seconds of them, not past the next key) passes
    nearest the point, no earlier (later) than the last sample that was not there. Its uncertainty is the time the pen
    at that line's speed takes to cross one jitter deviation, plus one sample interval."""
    t, raw = stroke.t, stroke.raw
    n = len(t)
    if n < 4 or dwell.end <= dwell.start:
        return None
    dims = raw.shape[1]
    floor = 1e-9 * max(diagonal(raw), 1e-300)
    sigma = np.maximum(np.maximum(np.asarray(stroke.axis_jitter, dtype=np.float64), stroke.rounding / np.sqrt(dims)), floor)
    chi2 = HOLD_EDGE_CHI2.get(dims, HOLD_EDGE_CHI2[3])
    point = median(raw[dwell.start : dwell.end + 1], axis=0)
    # only the samples from the key before to the key after can be looked at (and one either side)
    lo = max(int(np.searchsorted(t, before, side="left")) - 1, 0)
    hi = min(int(np.searchsorted(t, after, side="right")) + 1, n)
    there = np.zeros(n, dtype=bool)
    there[lo:hi] = np.sum(((raw[lo:hi] - point) / sigma) ** 2, axis=1) <= chi2
    dt = float(median(np.diff(t)))
    still = _Stillness(t, raw, there, point, sigma, dt)
    middle = (dwell.start + dwell.end) // 2
    reach = _edge(still, dwell.start, -1, before, middle)
    leave = _edge(still, dwell.end, +1, after, middle)
    if reach is None or leave is None or not leave[0] > reach[0]:
        return None
    covered = min(leave[2], dwell.end) - max(reach[2], dwell.start) + 1
    return HoldEdges(reach[0], leave[0], reach[1], leave[1], reach[2], leave[2],
                     covered >= HOLD_STILL_SHARE * (dwell.end - dwell.start + 1), dt)


def hold_unseen(stroke: Stroke, anchor: float, s: float, before: float, after: float) -> HoldEdges | None:
    """The longest stillness between ``before`` and ``after`` (the keys either side of a hold) that the rests missed:
    under heavy jitter a hold's speed need not fall below the resting speed, and its arclength then grows with the
    jitter, so the matched time ``anchor`` (arclength ``s``) can lie anywhere near it. Every third sample there, with
    its neighbours, stands in for a dwell (:func:`hold_edges`, its point then taken again over the whole stillness
    found); a stillness counts only when its raw samples show no trend (``stroke.still_trend`` at the pen's jitter)
    and it is long enough (HOLD_UNSEEN_EDGES). None where none does."""
    t = stroke.t
    if len(t) < 4:
        return None
    lo = max(int(np.searchsorted(t, before, side="right")), 1)
    hi = min(int(np.searchsorted(t, after, side="left")) - 1, len(t) - 2)
    best: HoldEdges | None = None
    k = lo
    while k <= hi:
        edges = hold_edges(stroke, Dwell(k - 1, k + 1, float(t[k - 1]), float(t[k + 1]), s), before, after)
        if edges is not None and edges.last > edges.first:
            run = Dwell(edges.first, edges.last, float(t[edges.first]), float(t[edges.last]), s)
            edges = hold_edges(stroke, run, before, after)
        if (edges is not None and edges.last - edges.first >= 2
                and edges.t1 - edges.t0 >= HOLD_UNSEEN_EDGES * (edges.u0 + edges.u1 - 2.0 * edges.step)
                and (best is None or edges.t1 - edges.t0 > best.t1 - best.t0)
                and still_trend(t, stroke.raw, np.asarray(stroke.axis_jitter, dtype=np.float64), edges.t0, edges.t1, 0.0)):
            best = edges
        k = max(k + 3, edges.last + 1) if edges is not None else k + 3  # the next samples past this stillness
    return best


@frozen_dataclass(eq=False)
class _Stillness:
    """What :func:`hold_edges` knows of one dwell: the stroke's times and raw samples, which samples a still pen at the
    dwell's ``point`` explains (``there``), the pen's jitter per coordinate and the sample interval ``dt``."""

    t: np.ndarray
    raw: np.ndarray
    there: np.ndarray
    point: np.ndarray
    sigma: np.ndarray
    dt: float


def _edge(still: _Stillness, at: int, direction: int, bound: float, middle: int) -> tuple[float, float, int] | None:
    """One edge of :func:`hold_edges`, from the dwell's sample ``at`` outwards in ``direction`` (-1: where the pen
    reached the point, +1: where it left), not past time ``bound`` nor the dwell's middle sample ``middle``: its time
    and uncertainty (seconds), and the stillness's last sample on that side. The dwell's own edge samples where the pen
    is not at the point (a slow approach the speed read as rest) are motion; else the stillness runs on outwards."""
    t, raw, there, point = still.t, still.raw, still.there, still.point
    n = len(t)
    k = at
    while not there[k] and direction * (k - middle) > 0:
        k -= direction  # the dwell's own edge samples, where the pen was not (or no longer) at the point
    if k == at:
        while 0 <= k + direction < n and direction * (t[k + direction] - bound) < 0:
            nxt = k + direction
            if not there[nxt] and not (0 <= nxt + direction < n and there[nxt + direction]):
                break
            k = nxt
    out = k + direction  # the first sample beyond the stillness
    if not (0 <= out < n):
        return None
    mid = float(t[middle])
    if direction < 0:
        lo, hi = max(float(t[out]) - EDGE_WINDOW, bound), float(t[out])
    else:
        lo, hi = float(t[out]), min(float(t[out]) + EDGE_WINDOW, bound)
    sel = np.flatnonzero((t >= lo) & (t <= hi) & ~there)
    if len(sel) < 3:
        return None
    fit = line_fit(t[sel], raw[sel])  # (2, dims): velocity and position at t = 0
    v = fit[0]
    vv = float(v @ v)
    if not vv > 0 or direction * float((point - (fit[1] + v * t[out])) @ v) >= 0:
        return None  # no motion, or none toward (away from) the point
    te = float((point - fit[1]) @ v / vv)  # where the fitted line passes nearest the point
    # not before (after) the last sample that was not there, nor past the dwell's middle
    te = float(np.clip(te, t[out], mid)) if direction < 0 else float(np.clip(te, mid, t[out]))
    along = float(np.sqrt(np.sum((v * still.sigma) ** 2) / vv))  # the jitter along the motion
    return te, along / np.sqrt(vv) + still.dt, k


def _uncertain_hold(edges: HoldEdges, hold: tuple[int, int], tcps: float) -> tuple[str, ...]:
    """A line when an edge of ``hold`` is uncertain by more than HOLD_EDGE_FRAMES frames."""
    i, j = hold
    said = [f"crept {way} the point at about its noise (uncertain by {u * tcps:.1f} frames)"
            for way, u in (("onto", edges.u0), ("off", edges.u1)) if u * tcps > HOLD_EDGE_FRAMES]
    if not said:
        return ()
    which = "start and end" if len(said) == 2 else "start" if edges.u0 * tcps > HOLD_EDGE_FRAMES else "end"
    return (f"hold at keys {i}..{j} (sketch {edges.t0:.3f}-{edges.t1:.3f} s): the pen {' and '.join(said)}, so the hold's "
            f"{which} may be more than a frame off: arrive at and leave the hold's point at speed, or check keys {i}..{j}",)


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
