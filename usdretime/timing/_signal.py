"""``find_peaks`` with prominence, ``peak_prominences`` and the Savitzky–Golay filter, in numpy.

Hand-written on purpose: any import from ``scipy.signal`` costs ~2 s on scipy 1.17 (it pulls in
scipy.stats, scipy.interpolate and scipy.optimize), which every ``usdretime`` command, the viewer's
start and every CLI test would pay for these three functions. They give scipy.signal's results
(tests/core/test_signal.py checks them against scipy to 1e-12 on random inputs; scipy stays a test
dependency for that): the same peaks, plateau midpoints and prominences exactly, the same filter
values to rounding.
"""

from __future__ import annotations

import numpy as np


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``x`` as scipy.signal finds them: a sample higher than both
    neighbours, or the middle (rounded down) of a flat top higher than the samples either side.
    The first and last samples, and flat tops touching them, are never maxima."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    d = np.diff(x)
    # runs of equal samples: each run's start index and value; a maximum is a run higher than
    # the run before and after it, neither run touching an end
    starts = np.flatnonzero(np.concatenate(([True], d != 0)))
    ends = np.concatenate((starts[1:] - 1, [n - 1]))
    v = x[starts]
    if len(v) < 3:
        return np.zeros(0, dtype=np.intp)
    top = (v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])
    s, e = starts[1:-1][top], ends[1:-1][top]
    return ((s + e) // 2).astype(np.intp)


def _nearest_greater_min(h: np.ndarray, g: np.ndarray) -> np.ndarray:
    """For each k, the minimum of ``g[q+1..k]`` where q < k is the nearest index with ``h[q] > h[k]``
    (q = -1 if none). Pointer jumping in numpy: each element's pointer leaps over the range its
    pointee already covers, so the loop runs a few dozen vectorised rounds, not one per element."""
    m = len(h)
    prev = np.arange(-1, m - 1)
    low = g.copy()
    active = np.flatnonzero(prev >= 0)
    while len(active):
        p = prev[active]
        jump = h[p] <= h[active]
        active, p = active[jump], p[jump]
        low[active] = np.minimum(low[active], low[p])
        prev[active] = prev[p]
        active = active[prev[active] >= 0]
    return low


def _all_prominences(x: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """Prominences of ``peaks``, which must be all of ``x``'s local maxima in order.

    Between two neighbouring turning points (the maxima and the two ends) ``x`` falls then rises, so
    its highest sample there is an end of the stretch and its lowest is the stretch's minimum: a
    peak's left base is the lowest stretch minimum back to the nearest turning point higher than it
    (scipy walks sample by sample; this walks stretch by stretch, with the same result)."""
    n = len(x)
    turns = np.concatenate(([0], peaks, [n - 1]))
    h = x[turns]
    gaps = np.minimum.reduceat(x, turns[:-1])  # gaps[k] = min x[turns[k] .. turns[k+1]-1]
    gaps = np.minimum(gaps, x[turns[1:]])  # .. turns[k+1] inclusive
    left = _nearest_greater_min(h, np.concatenate(([h[0]], gaps)))
    right = _nearest_greater_min(h[::-1], np.concatenate(([h[-1]], gaps[::-1])))[::-1]
    inner = slice(1, len(turns) - 1)
    return h[inner] - np.maximum(left[inner], right[inner])


def peak_prominences(x: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """scipy.signal.peak_prominences(x, peaks)[0]: for each index, its height above the higher of
    the lowest samples on each side before the signal rises above it (or ends)."""
    x = np.asarray(x, dtype=np.float64)
    peaks = np.asarray(peaks, dtype=np.intp)
    n = len(x)
    if len(peaks) and (peaks.min() < 0 or peaks.max() >= n):
        raise ValueError(f"peak index out of range for {n} samples")
    out = np.empty(len(peaks))
    for k, p in enumerate(peaks.tolist()):
        out[k] = x[p] - max(_side_min(x, p, -1), _side_min(x, p, 1))
    return out


def _side_min(x: np.ndarray, p: int, step: int) -> float:
    """The lowest sample from ``p`` towards one end (step -1: left, 1: right) before one higher than
    ``x[p]``; looked for in doubling chunks so a near stop costs little and a far one O(distance)."""
    n, top = len(x), x[p]
    width, edge = 64, p
    while True:
        if step < 0:
            lo = max(0, edge - width)
            above = np.flatnonzero(x[lo:edge] > top)
            if len(above):
                return float(x[lo + above[-1] + 1 : p + 1].min())
            if lo == 0:
                return float(x[: p + 1].min())
            edge = lo
        else:
            hi = min(n, edge + 1 + width)
            above = np.flatnonzero(x[edge + 1 : hi] > top)
            if len(above):
                return float(x[p : edge + 1 + above[0]].min())
            if hi == n:
                return float(x[p:].min())
            edge = hi - 1
        width *= 2


def find_peaks(x: np.ndarray, prominence: float) -> np.ndarray:
    """scipy.signal.find_peaks(x, prominence=prominence)[0]: the local maxima whose prominence is at
    least ``prominence``."""
    x = np.asarray(x, dtype=np.float64)
    peaks = local_maxima(x)
    if not len(peaks):
        return peaks
    return peaks[_all_prominences(x, peaks) >= prominence]


def savgol_filter(x: np.ndarray, window_length: int, polyorder: int, axis: int = 0) -> np.ndarray:
    """scipy.signal.savgol_filter(x, window_length, polyorder, axis=axis, mode="interp") for an odd
    window: a least-squares polynomial of ``polyorder`` over each window of samples, evaluated at its
    middle; the first and last half-windows take the polynomial fitted to the first / last window."""
    if window_length % 2 == 0 or window_length < 1:
        raise ValueError(f"window_length must be odd and positive, not {window_length}")
    if polyorder >= window_length:
        raise ValueError("polyorder must be less than window_length")
    x = np.moveaxis(np.asarray(x, dtype=np.float64), axis, 0)
    n = x.shape[0]
    if window_length > n:
        raise ValueError("If mode is 'interp', window_length must be less than or equal to the size of x.")
    half = window_length // 2
    offsets = np.arange(-half, half + 1, dtype=np.float64)
    basis = offsets ** np.arange(polyorder + 1).reshape(-1, 1)
    target = np.zeros(polyorder + 1)
    target[0] = 1.0
    coeffs = np.linalg.lstsq(basis, target, rcond=None)[0]  # the value at the middle, as weights
    y = np.empty_like(x)
    flat = x.reshape(n, -1)
    out = y.reshape(n, -1)
    windows = np.lib.stride_tricks.sliding_window_view(flat, window_length, axis=0)  # (n-w+1, m, w)
    out[half : n - half] = windows @ coeffs
    pos = np.arange(window_length)
    for start, rows in ((0, slice(0, half)), (n - window_length, slice(n - half, n))):
        fit = np.polyfit(pos, flat[start : start + window_length], polyorder)
        at = pos[rows.start - start : rows.stop - start]
        out[rows] = np.polyval(fit, at.reshape(-1, 1))
    return np.moveaxis(y, 0, axis)
