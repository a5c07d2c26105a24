"""A sketch's stroke prepared once for timing: jitter, smoothing, pen speed, the pen's rests, still arclength,
the track parameter and the moving span — the one place where a stroke's start and end are decided.

:func:`prepare_stroke` computes each of these once; the matchers (peaks, dp, auto, taps) and the key
mapping read them from the :class:`Stroke` instead of deriving them again from loose arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import field, replace
from typing import Any, TypeVar

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing._order import median, percentile  # np.median's value without the numpy.ma import
from usdretime.timing._curve import arclength, diagonal, line_fit, normalized
from usdretime.timing._features import Feature, features_of
from usdretime.timing._onset import FIRST_PHASE, SLOW_FIRST_PHASE, Motion, fit_motion
from usdretime.timing._rests import quantized_rest_mask, quantum, rounding_noise
from usdretime.timing._signal import savgol_filter  # numpy: scipy.signal costs ~2 s to import

_T = TypeVar("_T")

DWELL_FLOOR = 0.05
"""The pen always counts as moving above this fraction of its own typical (75th-percentile) speed."""

DWELL_NOISE = 4.0
"""A resting pen moves at most this many jitters (see jitter) per speed window; chosen on the built-in shots."""

DWELL_CALIBRATION_WINDOW = 5
"""Smoothing window (samples, at 120 Hz) DWELL_NOISE was calibrated at: a wider one averages more jitter away."""

TYPICAL_SPEED_PERCENTILE = 75
"""The pen's typical moving speed is this percentile of its speeds (see DWELL_FLOOR)."""

SPEED_WINDOW = 0.05
"""Seconds over which pen speed is measured on each side of a sample (keeps jitter from reading as motion)."""

SHORT_SPEED_SPAN = 0.25
"""A speed measured over less than this fraction of SPEED_WINDOW (at the stroke's ends) is not a speed: infinite."""

SMOOTH_SECONDS = 0.035
"""Span (seconds) of the sketch smoothing before arclength, so sensor jitter does not add length."""

MIN_SMOOTH_WINDOW = 5
"""The narrowest smoothing window (samples): a quadratic fit over fewer keeps the jitter."""

MIN_SMOOTHED_SAMPLES = 7
"""A stroke with fewer samples is left as it is."""

QUIET_JITTER = 0.02
"""Below this jitter (a fraction of the median step between samples) the sketch is not smoothed:
jitter that small adds (0.02)² = 0.04 % to the arclength, far less than smoothing costs at corners."""

MEDIAN_ABS_NORMAL = 0.6745
"""The median of |N(0, 1)|: a median absolute deviation over this is a standard deviation."""

EDGE_WINDOW = 0.06
"""Seconds of motion next to a dwell that are fitted to find where the pen leaves or reaches it."""

END_SNAP = 0.01
"""A path end matched within this fraction of the sketch's length from the sketch's end is that end."""

MIN_SPAN_STEPS = 4
"""A moving span shorter than this many steps (or a stroke of fewer than MIN_SPAN_STEPS + 1 samples) is the whole stroke."""


@frozen_dataclass
class Dwell:
    """A stretch of sketch samples ``[start, end]`` where the pen stays put, from ``t0`` (reached) to ``t1`` (left)."""

    start: int
    end: int
    t0: float
    t1: float
    s: float  # arclength at the dwell


def jitter(xy: np.ndarray) -> float:
    """Estimated sensor jitter (position noise) of a densely sampled stroke.

    The second difference of white noise of size e has size sqrt(6)·e, while a smooth stroke's
    second differences are tiny except at a few corners, which the median ignores.
    """
    if len(xy) < 4:
        return 0.0
    d2 = np.linalg.norm(xy[2:] - 2 * xy[1:-1] + xy[:-2], axis=1)
    return float(median(d2) / np.sqrt(6.0))


def axis_jitter(xy: np.ndarray) -> np.ndarray:
    """Sensor jitter per coordinate (a standard deviation): the median absolute second difference,
    over MEDIAN_ABS_NORMAL and the √6 by which differencing grows white noise."""
    if len(xy) < 4:
        return np.zeros(np.asarray(xy).shape[1])
    d2 = xy[2:] - 2 * xy[1:-1] + xy[:-2]
    return median(np.abs(d2), axis=0) / (MEDIAN_ABS_NORMAL * np.sqrt(6.0))


def _quiet(xy: np.ndarray, noise: float) -> bool:
    """Whether jitter ``noise`` is too small beside the stroke's median step to be worth smoothing away."""
    if len(xy) < 4:
        return True
    step = float(median(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    return noise < QUIET_JITTER * step


def is_quiet(xy: np.ndarray) -> bool:
    """Whether a stroke's jitter is too small to be worth smoothing away (see QUIET_JITTER)."""
    return _quiet(xy, jitter(xy)) if len(xy) >= 4 else True


def _window(t: np.ndarray, quiet: bool, seconds: float = SMOOTH_SECONDS) -> int:
    """Samples in a smoothing window spanning about ``seconds`` of ``t`` (1: leave the stroke as it is)."""
    n = len(t)
    if n < MIN_SMOOTHED_SAMPLES or seconds <= 0 or quiet:
        return 1  # nothing to remove: the raw samples are the best track there is
    dt = float(median(np.diff(t)))
    window = max(MIN_SMOOTH_WINDOW, int(round(seconds / dt)) | 1) if dt > 0 else MIN_SMOOTH_WINDOW
    return 1 if window >= n else window


def smoothing_window(t: np.ndarray, xy: np.ndarray, seconds: float = SMOOTH_SECONDS) -> int:
    """Samples in the smoothing window :func:`smooth` uses on this stroke (1: it is left as it is), as the engine
    smooths it (:func:`prepare_stroke`: wider for a move slower than its jitter, see :func:`smoothing`)."""
    if len(t) < MIN_SMOOTHED_SAMPLES or seconds <= 0:
        return 1
    t = np.asarray(t, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64)
    if seconds != SMOOTH_SECONDS:
        return _window(t, is_quiet(xy), seconds)
    return smoothing(t, xy, jitter(xy)).window


def smoothing_shift(window: int) -> int:
    """How many samples smoothing over ``window`` samples may move an extremum (1 when the stroke is not smoothed)."""
    return max(1, window // 2)


def _savgol(xy: np.ndarray, window: int) -> np.ndarray:
    """``xy`` through a quadratic Savitzky–Golay filter of ``window`` samples (a copy when the window is 1)."""
    if window == 1:
        return xy.copy()
    return savgol_filter(xy, window, 2, axis=0)


def smooth(t: np.ndarray, xy: np.ndarray, seconds: float = SMOOTH_SECONDS, window: int | None = None) -> np.ndarray:
    """Smooth a sketch with a Savitzky–Golay filter spanning about ``seconds`` (at least 5 samples).

    A local quadratic fit drops sensor jitter but keeps the corners at keys nearly sharp; a
    Gaussian of the same strength cut them by enough to mistime the keys just after a corner.
    """
    return _savgol(xy, smoothing_window(t, xy, seconds) if window is None else window)


def pen_speed(t: np.ndarray, xy: np.ndarray, window: float = SPEED_WINDOW) -> np.ndarray:
    """How fast the pen leaves each sample: the farthest it gets within ``window`` seconds, per second.

    Taken on each side of the sample and the smaller kept, so a dwell's edges fall where the pen
    really stops and starts. The farthest point, not the end point, so a pen that turns back within
    the window (up to an apex and down again) does not read as resting.
    """
    n = len(t)
    dt = float(median(np.diff(t))) if n > 1 else 0.0
    # at most n: a median spacing of 1e-46 s (found by fuzzing) must not overflow the window's reach
    reach = max(1, int(min(float(n), np.ceil(window / dt)))) if dt > 0 else 1
    far_fwd = np.zeros(n)
    far_bwd = np.zeros(n)
    cols = [np.ascontiguousarray(c) for c in np.asarray(xy).T]  # 2 or 3 coordinates
    d, part = np.empty(max(n - 1, 0)), np.empty(max(n - 1, 0))  # reused for every offset: a long stroke's speed in a few arrays
    for k in range(1, min(reach, n - 1) + 1):  # a loop over offsets, each step vectorized over samples
        dk, pk = d[: n - k], part[: n - k]
        dk.fill(0.0)
        for c in cols:  # squared: one square root at the end
            np.subtract(c[k:], c[:-k], out=pk)
            np.multiply(pk, pk, out=pk)
            dk += pk
        np.maximum(far_fwd[:-k], dk, out=far_fwd[:-k])
        np.maximum(far_bwd[k:], dk, out=far_bwd[k:])
    del d, part, cols
    np.sqrt(far_fwd, out=far_fwd)
    np.sqrt(far_bwd, out=far_bwd)
    for far, span in ((far_fwd, _reach_span(t, reach, +1)), (far_bwd, _reach_span(t, reach, -1))):
        short = span <= SHORT_SPEED_SPAN * window
        np.divide(far, np.maximum(span, 1e-9, out=span), out=far)
        far[short] = np.inf
    return np.minimum(far_fwd, far_bwd, out=far_fwd)


def _reach_span(t: np.ndarray, reach: int, direction: int) -> np.ndarray:
    """Seconds from each sample to the one ``reach`` samples on (``direction`` +1) or back (-1), or to the stroke's end."""
    n = len(t)
    span = np.empty(n)
    r = min(reach, n - 1)
    if direction > 0:
        span[: n - r] = t[r:] - t[: n - r]
        span[n - r :] = t[-1] - t[n - r :]
    else:
        span[r:] = t[r:] - t[: n - r]
        span[:r] = t[:r] - t[0]
    return span


def resting_speed(
    speed: np.ndarray, noise: float, window: int, floor: float = DWELL_FLOOR, speed_window: float = SPEED_WINDOW
) -> float:
    """The speed below which the pen counts as resting: what its jitter ``noise`` explains, at least a floor.

    A pen at rest still shows its sensor noise, less of it the more samples smoothing (``window``)
    averaged; and the floor is a fraction of the pen's own typical speed, so neither the sketch's size
    nor its length decides what counts as slow.
    """
    moving_noise = DWELL_NOISE * noise * np.sqrt(DWELL_CALIBRATION_WINDOW / max(window, DWELL_CALIBRATION_WINDOW)) / speed_window
    return max(floor * typical_speed(speed), moving_noise)


def typical_speed(speed: np.ndarray) -> float:
    """The pen's typical moving speed: the TYPICAL_SPEED_PERCENTILE of its finite speeds (0 if none)."""
    moving = speed[np.isfinite(speed)]
    return float(percentile(moving, TYPICAL_SPEED_PERCENTILE)) if len(moving) else 0.0


SLOW_MOVE_SHARE = 0.33
"""Where the jitter a resting pen shows within SPEED_WINDOW explains the pen's typical speed (three quarters of the
stroke would read as rest), the speed is measured over a window wide enough to bring that down to this share of the
typical speed: a slow, steady move (a camera move acted at its real speed, 17 px/s under 0.5 px of jitter) gets
further than any jitter over a longer time, while over 50 ms the whole stroke would read as one rest."""

SLOW_SPEED_SHARE = 1.0
"""A stroke is a slow move when a still pen's jitter within SPEED_WINDOW explains more than this share of its typical speed."""

SLOW_MOVE_MAX_WINDOW = 0.5
"""The widest speed window (seconds) so taken: a rest shorter than it can no longer be told from the move around it."""


SLOW_SMOOTH_NOISES = 16.0
"""A move slower than its jitter (see SLOW_SPEED_SHARE) is smoothed over the time its typical speed takes to cross
this many jitter deviations: over 35 ms, 0.5 px of jitter on a 17 px/s camera move is most of the track's length,
which then grows with time, not distance (dp would read the dolly as 5 % longer than its path); over 0.36 s its
keys land within 0.4-0.6 frame on average."""

SLOW_SMOOTH_MAX = 1.0
"""The widest smoothing (seconds) a slow move gets."""


@frozen_dataclass(eq=False)
class Smoothing:
    """How a stroke is smoothed: the window (samples), the track, its speed, and for a move slower than its jitter
    (``slow``) the speed window (seconds) its rests are told over and the smoothing window its rest speed assumes;
    and the span (seconds) of the track dp may match by shape instead (``Stroke.wider_shape``; 0: none)."""

    window: int
    track: np.ndarray
    speed: np.ndarray
    speed_window: float = SPEED_WINDOW
    noise_window: int = 1
    slow: bool = False
    shape_seconds: float = 0.0


def smoothing(t: np.ndarray, raw: np.ndarray, noise: float) -> Smoothing:
    """The stroke's smoothing: over SMOOTH_SECONDS, or, where a still pen's jitter within SPEED_WINDOW explains the
    pen's typical speed (a slow, steady move: three quarters of it would read as rest), over the time it takes to
    cross SLOW_SMOOTH_NOISES jitter deviations, with its rests told over a speed window wide enough to bring the
    jitter's share to SLOW_MOVE_SHARE of that speed. Any other stroke keeps SMOOTH_SECONDS, and the time its pen
    takes to cross those deviations is kept for dp (``shape_seconds``, see ``Stroke.wider_shape``)."""
    window = _window(t, _quiet(raw, noise)) if len(t) >= MIN_SMOOTHED_SAMPLES else 1
    track = _savgol(raw, window)
    speed = pen_speed(t, track)
    limit = resting_speed(speed, noise, window)
    typical = typical_speed(speed)
    if window == 1 or not typical > 0:
        return Smoothing(window, track, speed, noise_window=window)
    crossing = min(SLOW_SMOOTH_NOISES * noise / typical, SLOW_SMOOTH_MAX)
    if not limit > SLOW_SPEED_SHARE * typical:  # rests and features as for any stroke; dp may try the wider track
        return Smoothing(window, track, speed, noise_window=window, shape_seconds=crossing)
    wide = min(SPEED_WINDOW * limit / (SLOW_MOVE_SHARE * typical), SLOW_MOVE_MAX_WINDOW)
    slow_window = max(_window(t, False, crossing), window)
    track = _savgol(raw, slow_window) if slow_window != window else track
    return Smoothing(slow_window, track, pen_speed(t, track, wide), wide, window, True)


def find_rests(t: np.ndarray, s: np.ndarray, noise: float, smoothed: Smoothing, raw: np.ndarray | None = None) -> list[Dwell]:
    """Runs of samples where the pen on the smoothed track (arclength ``s``) moves slower than its resting speed.

    ``noise`` is the raw stroke's jitter and ``smoothed`` the stroke's smoothing (:func:`smoothing`: its track, the
    pen's speed on it and the windows both were taken over; see :func:`resting_speed`). A quantized stroke (``raw``
    in whole pixels, see :mod:`usdretime.timing._rests`) rests where it repeats one position for longer than its
    local trend takes to cross a pixel, however slowly it moves elsewhere. Off a grid, a run slower than the resting
    speed is a rest only where its raw samples are noise around one point (:func:`still_trend`): a slow, steady move
    is motion at any speed.
    Each rest's edge times are where the moving pen really left or reached it (see :func:`edge_time`).
    """
    track = smoothed.track
    if diagonal(track) <= 0:
        return [Dwell(0, len(t) - 1, float(t[0]), float(t[-1]), 0.0)]
    q = quantum(raw) if raw is not None else None
    limit = 0.0
    if q is not None:
        slow = quantized_rest_mask(t, np.asarray(raw, dtype=np.float64), q)
    else:
        speed = smoothed.speed
        limit = resting_speed(speed, noise, smoothed.noise_window, speed_window=smoothed.speed_window)
        slow = speed < limit
    if not slow.any():
        return []
    edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    sigma = axis_jitter(np.asarray(raw, dtype=np.float64)) if raw is not None and q is None else None
    out = []
    for a, b in zip(starts.tolist(), ends.tolist()):
        rest = median(track[a : b + 1], axis=0)
        t0 = edge_time(t, track, rest, a, -1) if a > 0 else float(t[a])
        t1 = edge_time(t, track, rest, b, +1) if b < len(t) - 1 else float(t[b])
        if t1 <= t0:
            t0, t1 = float(t[a]), float(t[b])
        if sigma is not None and raw is not None and not still_trend(t, raw, sigma, t0, t1, limit):
            continue  # slower than the resting speed, but moving: a slow move, not a rest
        out.append(Dwell(a, b, t0, t1, float(s[(a + b) // 2])))
    return out


REST_TREND_CHI2 = {1: 10.83, 2: 13.82, 3: 16.27}
"""A stretch's fitted trend (a velocity per coordinate, each over its standard error at the pen's jitter, squared and
summed) above this (the chi-square distribution's 99.9th percentile for the stroke's 1, 2 or 3 coordinates) is told
from zero: the pen moves. A still pen's trend passes 999 times in 1,000, so a true rest is rarely lost."""


def trend_window(sigma: float, speed: float, rate: float, chi2: float) -> float:
    """The seconds over which a trend at ``speed`` is told from zero (``chi2``) under white noise ``sigma`` at ``rate``
    samples a second, and at least the time it takes to cross one noise deviation: the slope of a line fitted over W
    seconds of N = rate·W samples has a standard error of sigma·√(12/N)/W."""
    if not (speed > 0 and rate > 0 and sigma > 0):
        return 0.0
    told = (np.sqrt(chi2 * 12.0 / rate) * sigma / speed) ** (2.0 / 3.0)
    return float(max(told, sigma / speed))


def still_trend(t: np.ndarray, raw: np.ndarray, sigma: np.ndarray, t0: float, t1: float, limit: float) -> bool:
    """Whether the raw samples from ``t0`` to ``t1`` are noise around one fixed point: the trend of a line fitted over
    them (less EDGE_WINDOW at each end, at most a quarter of them, where the pen creeps in and out), widened (about
    their middle) to the time over which a pen at the resting speed ``limit`` would be told from
    still (:func:`trend_window`), cannot be told from zero at the pen's per-coordinate jitter ``sigma``.

    A speed below ``limit`` alone is no rest: under jitter a slow, steady move falls below it in many short stretches
    (the ball acted over 100 s, at 0.02 % jitter and 1,000 Hz: over a thousand of them, a fifth of its length), and a
    rest's length is dropped from the still arclength. A noise-free stroke (``sigma`` 0) keeps what the speed says."""
    if not np.all(sigma > 0) or len(t) < 3:
        return True
    dims = raw.shape[1]
    chi2 = REST_TREND_CHI2.get(dims, REST_TREND_CHI2[3])
    rate = (len(t) - 1) / float(t[-1] - t[0]) if t[-1] > t[0] else 0.0
    edge = min(EDGE_WINDOW, 0.25 * (t1 - t0))  # where the pen creeps in and out, slower than the resting speed
    half = 0.5 * max(t1 - t0 - 2 * edge, trend_window(float(np.linalg.norm(sigma)), limit, rate, chi2))
    mid = 0.5 * (t0 + t1)
    lo, hi = int(np.searchsorted(t, mid - half, side="left")), int(np.searchsorted(t, mid + half, side="right"))
    if hi - lo < 3:
        return True  # too few samples to see a trend: the speed decides
    tt = t[lo:hi]
    dt = tt - tt.mean()
    stt = float(dt @ dt)
    if not stt > 0:
        return True
    slope = line_fit(tt, raw[lo:hi])[0]
    return float(np.sum(slope**2 * stt / sigma**2)) <= chi2


def edge_time(t: np.ndarray, xy: np.ndarray, rest: np.ndarray, edge: int, direction: int) -> float:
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


DIVIDER_NOISES = 4.0
""":func:`divided_arclength` steps along the track with dividers this many deviations of the noise its points keep apart."""

PROJECTED_DIVIDER_NOISES = 16.0
"""On a stroke slow for its noise (``Stroke.projected``) :func:`divided_arclength` places its knots this many point-noise
deviations apart along the projected length: a chord that long carries (1/16)² of the jitter's length, and knots placed
so are not drawn out early by the noise, as the first sample the noise takes beyond the dividers' opening is."""


def point_noise(window: int) -> float:
    """How much of white noise of deviation 1 each point of a track smoothed over ``window`` samples keeps."""
    if window <= 1:
        return 1.0
    impulse = np.zeros((4 * window + 1, 1))
    impulse[2 * window] = 1.0
    return float(np.sqrt(np.sum(_savgol(impulse, window) ** 2)))


def divided_arclength(xy: np.ndarray, noise: float, window: int = 1, along: np.ndarray | None = None) -> np.ndarray:
    """Cumulative arclength of the track ``xy`` (smoothed over ``window`` samples from a stroke of jitter ``noise``)
    measured with dividers: from each knot to the first sample DIVIDER_NOISES point-noise deviations away (or, given the
    track's projected length ``along``, knots PROJECTED_DIVIDER_NOISES deviations apart along it), each sample between
    two knots placed in proportion to its own arclength. Summed step by step, the jitter a track keeps adds
    length wherever the pen is slow for its noise (at the top of a bounce acted over 10 s the length there doubled);
    over steps several deviations long it adds almost none. A stroke with no noise keeps its own arclength."""
    s0 = arclength(xy)
    n = len(xy)
    step = DIVIDER_NOISES * noise * point_noise(window)
    if not step > 0 or n < 3:
        return s0
    if along is not None:
        kn = np.flatnonzero(np.diff(np.floor(along / (PROJECTED_DIVIDER_NOISES / DIVIDER_NOISES * step))) > 0) + 1
        kn = np.concatenate([[0], kn, [] if len(kn) and kn[-1] == n - 1 else [n - 1]]).astype(np.int64)
        return _through_knots(xy, s0, kn)
    knots = [0]
    k = 0
    while True:  # a walk over knots, each search ahead vectorized (in chunks that double)
        j, chunk, found = k + 1, 16, -1
        while j < n:
            hit = np.flatnonzero(np.linalg.norm(xy[j : j + chunk] - xy[k], axis=1) >= step)
            if len(hit):
                found = j + int(hit[0])
                break
            j += chunk
            chunk *= 2
        if found < 0:
            break
        knots.append(found)
        k = found
    if knots[-1] != n - 1:
        knots.append(n - 1)
    return _through_knots(xy, s0, np.asarray(knots))


def _through_knots(xy: np.ndarray, s0: np.ndarray, kn: np.ndarray) -> np.ndarray:
    """The chords' arclength through knots ``kn`` of ``xy``, each sample between two knots placed in proportion to its
    own arclength ``s0``."""
    ks = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy[kn], axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(s0[kn]) > 0])
    return np.interp(s0, s0[kn][keep], ks[keep])


TANGENT_NOISES = 16.0
""":func:`projected_arclength` takes each step's direction from a chord at least this many point-noise deviations long:
shorter, its own noise turns the direction and the projection loses (1/16)² of the length, evenly where the pen is slow."""

PROJECTION_BLOCK = 65536
"""Steps :func:`projected_arclength` directs at once: a million-sample stroke's directions in a few small arrays."""


def projected_arclength(xy: np.ndarray, noise: float, window: int = 1) -> np.ndarray:
    """Cumulative arclength of the track ``xy`` (smoothed over ``window`` samples from a stroke of jitter ``noise``)
    with each step projected onto the stroke's direction there: the chord from ``h`` samples before the step to ``h``
    after, ``h`` the fewest (doubling from ``window``, so the chord's noise is not the step's own) that make it
    TANGENT_NOISES point-noise deviations long. Summed as lengths, the steps carry the jitter's length wherever the pen
    is slow for its noise (the ball acted over 60 s at 1,000 Hz: 94 % more than its path); projected, the jitter adds
    about as much as it takes away (the same take: within 0.3 % of the path's). Never decreasing: a step back within
    the noise is taken up by the next ones forward."""
    n = len(xy)
    need = TANGENT_NOISES * noise * point_noise(window)
    if not need > 0 or n < 3:
        return arclength(xy)
    out = np.zeros(n)
    for lo in range(0, n - 1, PROJECTION_BLOCK):  # blocks of steps, each vectorized
        i = np.arange(lo, min(lo + PROJECTION_BLOCK, n - 1))
        step = xy[i + 1] - xy[i]
        tangent = np.zeros_like(step)
        todo = np.arange(len(i))
        h = max(int(window), 1)
        while len(todo):
            chord = xy[np.minimum(i[todo] + 1 + h, n - 1)] - xy[np.maximum(i[todo] - h, 0)]
            norm = np.linalg.norm(chord, axis=1)
            take = (norm >= need) | (h >= n)
            tangent[todo[take]] = chord[take] / np.where(norm[take] > 0, norm[take], 1.0)[:, None]
            todo = todo[~take]
            h *= 2
        out[i + 1] = np.einsum("ij,ij->i", step, tangent)
    np.cumsum(out, out=out)
    return np.maximum.accumulate(out, out=out)


SLOW_LENGTH_SAMPLES = 1.0
"""A stroke is slow for its noise (:func:`slow_for_noise`) where its pen takes more than this many samples at its typical
speed to move one deviation of its noise: there a typical step is shorter than the jitter, whose length the track's own
arclength keeps (the ball acted over 20-100 s at 1,000 Hz: 14-94 % of its length). Below, the track's own arclength is
kept: the accuracy and matching suites' strokes reach 0.56 and the lyrics eased in under a hand's jitter 0.87, and they
are timed closer on it (their end and overrun readings are measured on it)."""


def slow_for_noise(t: np.ndarray, resolution: float) -> bool:
    """Whether a stroke of times ``t`` and timing resolution ``resolution`` (seconds, :func:`timing_resolution`) moves
    slowly for its noise: its pen takes more than SLOW_LENGTH_SAMPLES samples to move one deviation of it."""
    if len(t) < 2 or not t[-1] > t[0]:
        return False
    rate = (len(t) - 1) / float(t[-1] - t[0])
    return resolution * rate > SLOW_LENGTH_SAMPLES


def span_length(track: np.ndarray, noise: float, window: int, projected: bool) -> np.ndarray:
    """The moving span's arclength dp matches by: the track's ``projected_arclength`` on a stroke slow for its noise
    (``projected``), its own arclength on any other."""
    return projected_arclength(track, noise, window) if projected else arclength(track)


def divided(stroke: "Stroke") -> "Stroke":
    """The stroke with its moving span's arclength measured with dividers (:func:`divided_arclength`), for a second
    reading of dp's match: its shape, resampled by that length, carries no length the jitter added."""
    shape = stroke.divided_shape
    return replace(stroke, span_arclength=shape.span_arclength, span_normalized=shape.span_normalized, dividers=False,
                   _shapes=[], _divided=[], _features={}, _matches={})


def as_drawn(stroke: "Stroke") -> "Stroke":
    """The stroke matched by dp on its track's own arclength only (never on the length measured with dividers): the
    self-check's second reading where dp's match took the divided length."""
    return replace(stroke, dividers=False, _shapes=[], _divided=[], _features={}, _matches={})


def still_arclength(xy: np.ndarray, runs: tuple[Dwell, ...] | list[Dwell]) -> np.ndarray:
    """Arclength along the sketch with nothing added while the pen dwells.

    A resting hand still drifts; over a long hold that drift adds length, and the keys after the
    hold would then be reached while the pen is still resting. Only the rests drop length
    (:func:`find_rests`: a slow move is no rest).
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
    Corners, where the tangent turns, are restored by ``mapping.with_corners``.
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


def with_motion_ends(rests: tuple[Dwell, ...] | list[Dwell], motion: Motion, t: np.ndarray, s: np.ndarray) -> tuple[Dwell, ...]:
    """``rests`` with the performer's rest before moving and after stopping put where the fitted onset and
    offset (``usdretime.timing._onset``) say, not where the pen's speed crosses a threshold: a slow start or a
    slow stop is motion, and a rest found reaching into the motion is no end rest. Rests inside stay, and so
    does a rest over the whole stroke (a sketch with no motion)."""
    n = len(t)
    if any(d.start == 0 and d.end == n - 1 for d in rests):
        return tuple(rests)
    first = max(motion.onset.index, 1) if motion.onset.rested else 0  # first moving sample
    last = min(motion.offset.index, n - 2) if motion.offset.rested else n - 1
    out = [d for d in rests if d.start >= first and d.end <= last and not (d.start == 0 or d.end == n - 1)]
    if motion.onset.rested:
        out.insert(0, Dwell(0, first - 1, float(t[0]), motion.onset.time, float(s[(first - 1) // 2])))
    if motion.offset.rested:
        out.append(Dwell(last + 1, n - 1, motion.offset.time, float(t[-1]), float(s[(last + n) // 2])))
    return tuple(out)


def moving_span(rests: tuple[Dwell, ...] | list[Dwell], n: int) -> tuple[int, int]:
    """First and last of ``n`` sketch samples between the performer's rest before moving and after stopping."""
    if n < MIN_SPAN_STEPS + 1:
        return 0, n - 1
    a = rests[0].end if rests and rests[0].start == 0 else 0
    b = rests[-1].start if rests and rests[-1].end == n - 1 else n - 1
    return (a, b) if b - a >= MIN_SPAN_STEPS else (0, n - 1)


@frozen_dataclass(eq=False)
class Shape:
    """A track of the stroke as dp matches it by shape (``Stroke.shape``, ``Stroke.wider_shape``): smoothed over ``window`` samples,
    its arclength over the moving span and that normalized."""

    window: int
    track: np.ndarray
    span_arclength: np.ndarray
    span_normalized: np.ndarray


@frozen_dataclass(eq=False)
class Stroke:
    """A sketch's stroke, prepared once (:func:`prepare_stroke`): everything the matchers and the key mapping read.

    ``raw`` are the samples in the view's dimensions, ``track`` the same smoothed over ``window`` samples
    where the pen is jittery; ``arclength`` runs along the track, ``still`` is that arclength with nothing
    added while the pen rests, and ``parameter`` is where each sample lies along the track (``still``, with
    the raw samples projected onto the track when it was smoothed). ``span`` is the moving span between
    the rest before moving and the rest after stopping, ``span_arclength`` the track's own arclength over it (its
    projected arclength on a stroke slow for its noise: ``projected``, see :func:`span_length`).
    """

    t: np.ndarray
    raw: np.ndarray
    down: np.ndarray | None
    window: int
    track: np.ndarray
    jitter: float
    axis_jitter: np.ndarray
    arclength: np.ndarray
    normalized: np.ndarray
    rests: tuple[Dwell, ...]
    still: np.ndarray
    parameter: np.ndarray
    span: tuple[int, int]
    span_arclength: np.ndarray
    span_normalized: np.ndarray
    motion: Motion | None = None
    resolution: float = 0.0  # seconds the pen takes at its typical speed to move one noise deviation (see timing_resolution)
    rounding: float = 0.0  # the noise a grid's rounding puts in ``raw`` (``rests.rounding_noise``; 0 off a grid)
    shape_seconds: float = 0.0  # the span of the smoothing of the wider track dp may match (``wider_shape``; 0: none)
    first_phase: float = FIRST_PHASE  # the noise deviations of motion ``motion``'s end fits read (onset.fit_motion)
    projected: bool = False  # whether span_arclength is projected_arclength (the pen slow for its noise: slow_for_noise)
    dividers: bool = True  # whether dp may match the moving span on its length measured with dividers (divided_shape)
    _shapes: list[Shape | None] = field(default_factory=list, repr=False)
    _divided: list[Shape] = field(default_factory=list, repr=False)
    _features: dict[float, list[Feature]] = field(default_factory=dict, repr=False)
    _matches: dict[tuple[str, float], tuple[Any, Any]] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def shape(self) -> Shape:
        """The stroke's own track as dp matches it by shape."""
        return Shape(self.window, self.track, self.span_arclength, self.span_normalized)

    @property
    def wider_shape(self) -> Shape | None:
        """The raw samples smoothed over the time the pen's typical speed takes to cross SLOW_SMOOTH_NOISES jitter
        deviations, where that is wider than the stroke's own smoothing (None elsewhere, and for a slow move, smoothed
        so already); made when first asked for. Over SMOOTH_SECONDS the jitter adds length, more where the pen is
        slower, and dp can read that as an overrun (see ``matching._dp_correspondence``)."""
        if not self._shapes:
            window = _window(self.t, False, self.shape_seconds) if self.shape_seconds > 0 else 1
            if window <= self.window:
                self._shapes.append(None)
            else:
                a, b = self.span
                track = _savgol(self.raw, window)
                s = arclength(track[a : b + 1])
                self._shapes.append(Shape(window, track, s, normalized(s)))
        return self._shapes[0]

    @property
    def divided_shape(self) -> Shape:
        """The stroke's own track with its moving span's arclength measured with dividers (:func:`divided_arclength`),
        which carries almost none of the length the jitter adds where the pen is slow for its noise; made when first
        asked for."""
        if not self._divided:
            a, b = self.span
            along = self.span_arclength if self.projected else None
            s = divided_arclength(self.track[a : b + 1], self.jitter, self.window, along)
            self._divided.append(Shape(self.window, self.track, s, normalized(s)))
        return self._divided[0]

    @property
    def shift(self) -> int:
        """How many samples the smoothing may have moved an extremum (see :func:`smoothing_shift`)."""
        return smoothing_shift(self.window)

    @property
    def rest_before(self) -> Dwell | None:
        """The performer's rest before moving (a rest at the first sample), or None."""
        return self.rests[0] if self.rests and self.rests[0].start == 0 else None

    @property
    def rest_after(self) -> Dwell | None:
        """The performer's rest after stopping (a rest at the last sample), or None."""
        return self.rests[-1] if self.rests and self.rests[-1].end == len(self.t) - 1 else None

    @property
    def moving_times(self) -> tuple[float, float]:
        """When the motion starts and ends: where the pen leaves its rest before (else the first sample) and
        reaches its rest after (else the last): the sketch times the path's start and end are mapped to."""
        before, after = self.rest_before, self.rest_after
        return (before.t1 if before is not None else float(self.t[0]), after.t0 if after is not None else float(self.t[-1]))

    def matched(self, kind: str, path: Any, threshold: float, compute: Callable[[], _T]) -> _T:
        """``compute()``'s match of this stroke to ``path`` at ``threshold``, computed once per path and threshold:
        auto's choice, the self-check and its peaks-against-dp figure each ask for dp's match of the same pair."""
        known = self._matches.get((kind, threshold))
        if known is None or known[0] is not path:
            known = (path, compute())
            self._matches[(kind, threshold)] = known
        got: _T = known[1]  # what compute() gave for this kind: the cache holds one kind's result per key
        return got

    def features(self, threshold: float) -> list[Feature]:
        """The track's features (``features.find_features``) at ``threshold``, found once per threshold."""
        if threshold not in self._features:
            self._features[threshold] = features_of(self.track, self.normalized, threshold)
        return list(self._features[threshold])


def prepare_stroke(t: np.ndarray, raw: np.ndarray, down: np.ndarray | None = None) -> Stroke:
    """The stroke of a sketch's times ``t`` and samples ``raw`` (n, 2) or (n, 3), each quantity computed once."""
    t = np.asarray(t, dtype=np.float64)
    raw = np.asarray(raw, dtype=np.float64)
    noise = jitter(raw)
    smoothed = smoothing(t, raw, noise)
    window, track = smoothed.window, smoothed.track
    s = arclength(track)
    rounding = rounding_noise(raw)
    phase = SLOW_FIRST_PHASE if smoothed.slow else FIRST_PHASE
    motion = fit_motion(t, raw, phase, rounding)
    rests = with_motion_ends(find_rests(t, s, noise, smoothed, raw), motion, t, s)
    still = still_arclength(track, rests)
    parameter = np.maximum.accumulate(track_parameter(raw, track, still)) if window > 1 else still
    a, b = moving_span(rests, len(t))
    resolution = timing_resolution(max(noise, rounding), smoothed.speed)
    # a move slower than its jitter is smoothed over the time it takes to cross its noise already (see smoothing); a
    # grid's rounding is no white jitter (the pen repeats a pixel for many samples), which the projection assumes
    projected = window > 1 and not smoothed.slow and not rounding and slow_for_noise(t, resolution)
    span_s = span_length(track[a : b + 1], noise, window, projected)
    return Stroke(
        t=t,
        raw=raw,
        down=None if down is None else np.asarray(down, dtype=np.float64),
        window=window,
        track=track,
        jitter=noise,
        axis_jitter=axis_jitter(raw),
        arclength=s,
        normalized=normalized(s),
        rests=rests,
        still=still,
        parameter=parameter,
        span=(a, b),
        span_arclength=span_s,
        span_normalized=normalized(span_s),
        motion=motion,
        resolution=resolution,
        projected=projected,
        rounding=rounding,
        shape_seconds=smoothed.shape_seconds,
        first_phase=phase,
    )


def with_motion(stroke: Stroke, motion: Motion) -> Stroke:
    """``stroke`` with its motion's start and end read as ``motion`` says (``usdretime.timing._ends``): its rests
    before and after, still arclength, parameter and moving span follow; the rests inside stay where they are."""
    t = stroke.t
    rests = with_motion_ends(stroke.rests, motion, t, stroke.arclength)
    still = still_arclength(stroke.track, rests)
    parameter = np.maximum.accumulate(track_parameter(stroke.raw, stroke.track, still)) if stroke.window > 1 else still
    a, b = moving_span(rests, len(t))
    span_s = span_length(stroke.track[a : b + 1], stroke.jitter, stroke.window, stroke.projected)
    return replace(
        stroke, rests=rests, still=still, parameter=parameter, span=(a, b), span_arclength=span_s,
        span_normalized=normalized(span_s), motion=motion, _shapes=[], _divided=[], _features={}, _matches={},
    )


COARSE_FRAMES = 0.3
"""A stroke whose timing resolution (:func:`timing_resolution`) exceeds this many frames is said to be coarse
(:func:`coarse_timing`): the accuracy and matching suites' strokes reach 0.19 (seeds 1-6 of the accuracy matrix) and
0.11; a camera move acted at its real speed reaches 0.45 under 0.1 % jitter, and is timed 0.6 frame off on average."""


def coarse_timing(stroke: "Stroke", frame: float, key_seconds: np.ndarray | None = None) -> tuple[str, ...]:
    """A line when the stroke's timing cannot be read finer than COARSE_FRAMES frames of ``frame`` seconds, and, for a
    stroke slow for its noise (``Stroke.projected``), one when a key inside it (at sketch ``key_seconds``) is passed
    too slowly to be timed within a frame (:func:`slow_keys`)."""
    frames = stroke.resolution / frame if frame > 0 else 0.0
    lines: tuple[str, ...] = ()
    if frames > COARSE_FRAMES:
        lines = (f"the sketch's timing is coarse: at its typical speed the pen takes {frames:.2f} frames to move as far "
                 f"as its noise ({noise_kind(stroke)}), so keys may be off by about that; zoom the view in so the "
                 "motion covers more of the screen, or use a steadier pen",)
    if key_seconds is None or not stroke.projected or not frame > 0:
        return lines
    slow = slow_keys(stroke, np.asarray(key_seconds, dtype=np.float64)) / frame
    worst = int(np.argmax(slow)) if len(slow) else 0
    if len(slow) and slow[worst] > 1.0:
        lines += (f"key {worst} may be off by about {slow[worst]:.1f} frames: the pen passes it so slowly for its noise "
                  f"({noise_kind(stroke)}) that its place along the stroke is read only that finely; act that part "
                  "faster, or zoom the view in so the motion covers more of the screen",)
    return lines


KEY_SPEED_WINDOW = 0.1
"""Seconds on each side of a key over which :func:`slow_keys` measures how fast the pen passes it."""

KEY_NOISE_SPREAD = 2.5
"""How many of its own noise crossings (the time the pen takes to move one deviation of its track's noise there) a
key of a stroke slow for its noise lands within: the ball acted 4-12 times slower than keyed at 120 and 1,000 Hz puts
its worst key 2-3 crossings off."""


def slow_keys(stroke: "Stroke", key_seconds: np.ndarray) -> np.ndarray:
    """How far off (seconds) each key at sketch ``key_seconds`` may be read where the pen passes it slowly: KEY_NOISE_SPREAD
    times the time the pen takes there (its progress along the moving span's length over KEY_SPEED_WINDOW on each side)
    to move one deviation of its track's noise. The first and last keys, timed by the stroke's ends, get 0."""
    a, b = stroke.span
    t, s = stroke.t[a : b + 1], stroke.span_arclength
    out = np.zeros(len(key_seconds))
    if len(key_seconds) < 3 or len(t) < 2:
        return out
    inner = key_seconds[1:-1]
    speed = (np.interp(inner + KEY_SPEED_WINDOW, t, s) - np.interp(inner - KEY_SPEED_WINDOW, t, s)) / (2 * KEY_SPEED_WINDOW)
    noise = stroke.jitter * point_noise(stroke.window)
    with np.errstate(divide="ignore"):
        out[1:-1] = np.where(speed > 0, KEY_NOISE_SPREAD * noise / speed, np.inf)
    return out


def noise_kind(stroke: "Stroke") -> str:
    """What limits a stroke's timing resolution, in words: the pixel rounding or the jitter (on a grid, across it)."""
    if not stroke.rounding:
        return "its jitter"
    return "its pixels' rounding" if stroke.rounding > stroke.jitter else "its jitter across whole pixels"


def timing_resolution(noise: float, speed: np.ndarray) -> float:
    """How finely (seconds) the stroke's timing can be read: the time its typical speed takes to move one deviation
    of its ``noise`` (the caller's: the jitter or, in whole pixels, the rounding, a quantum over √12 per coordinate,
    whichever is more). A fast stroke's is far below a frame; a slow move in whole pixels or under heavy jitter
    cannot be timed finer."""
    typical = typical_speed(speed)
    return noise / typical if typical > 0 else 0.0
