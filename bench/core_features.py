"""Benchmark: features + mapping for a 10,000-sample sketch against a 10,000-sample motion path.

Prints the median of the real code path (``time_keys`` with ``--match peaks``: smoothing, peaks on
both curves, matching, dwell detection and the arclength mapping) and, measured in the same run on
the same data, a straightforward pure-Python version of the same computation (the paper's
three-sample direction-change peaks with a threshold, arclength and lookups by loops), and their
ratio. The aim is "well inside one 60 Hz frame" (16.7 ms). Run: ``python bench/core_features.py``.
"""

from __future__ import annotations

import bisect
import math
import statistics
import time

import numpy as np

from usdretime.usd.motion import MotionPath
from usdretime.passes.retime import time_keys
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.views import named_view

N = 10_000
TCPS = 24.0
REPEAT = 15


def make_case() -> tuple[MotionPath, object]:
    """A 40-bounce path densely sampled to N samples, and a 10,000-sample performance of it."""
    k = 161
    key_times = np.arange(k, dtype=np.float64) * 3.0
    x = np.linspace(0, 40, k)
    y = np.where(np.arange(k) % 4 == 2, 2.0, 0.0) + np.where(np.arange(k) % 4 == 0, 0.0, 0.0)
    y = np.abs(np.sin(np.arange(k) * np.pi / 4)) * 2.0
    times = np.linspace(key_times[0], key_times[-1], N)
    times[np.searchsorted(times, key_times).clip(0, N - 1)] = key_times
    times = np.unique(np.concatenate([times, key_times]))[:N]
    pos = np.column_stack([np.interp(times, key_times, x), np.interp(times, key_times, y), np.zeros(len(times))])
    key_index = np.searchsorted(times, key_times)
    path = MotionPath("/Bench", key_times, pos[key_index], times, pos, key_index)
    rng = np.random.default_rng(0)
    new = np.concatenate([[0.0], np.cumsum(3.0 * rng.uniform(0.5, 1.5, k - 1))])
    duration = (new[-1] - new[0]) / TCPS
    sketch = perform(times, pos[:, :2], timing_from_keys(key_times, new), tcps=TCPS, rate=N / duration,
                     wobble=0.002, jitter=0.0005, seed=1)
    return path, sketch


# ---- the straightforward pure-Python version of the same computation -------------------------


def py_arclength(xy: list[tuple[float, float]]) -> list[float]:
    out = [0.0]
    for (x0, y0), (x1, y1) in zip(xy, xy[1:]):
        out.append(out[-1] + math.hypot(x1 - x0, y1 - y0))
    return out


def py_peaks(xy: list[tuple[float, float]], threshold: float) -> list[int]:
    """The paper's method: three samples at a time, a change of direction larger than the threshold."""
    xs = [p[0] for p in xy]
    ys = [p[1] for p in xy]
    diag = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    limit = threshold * diag
    found = set()
    for axis in (xs, ys):
        last_extreme = axis[0]
        direction = 0
        candidate = 0
        for i in range(1, len(axis) - 1):
            a, b, c = axis[i - 1], axis[i], axis[i + 1]
            if (b - a) * (c - b) < 0 or direction == 0:
                turn = 1 if c > b else -1
                if direction != 0 and turn != direction and abs(b - last_extreme) > limit:
                    found.add(candidate)
                    last_extreme = axis[candidate]
                direction = turn if direction == 0 else direction
            if direction > 0 and b >= axis[candidate] or direction < 0 and b <= axis[candidate]:
                candidate = i
            if abs(b - axis[candidate]) > limit and ((direction > 0 and b < axis[candidate]) or (direction < 0 and b > axis[candidate])):
                found.add(candidate)
                last_extreme = axis[candidate]
                direction = -direction
                candidate = i
    return [0] + sorted(i for i in found if 0 < i < len(xy) - 1) + [len(xy) - 1]


def py_interp(x: float, xp: list[float], fp: list[float]) -> float:
    j = bisect.bisect_right(xp, x)
    if j <= 0:
        return fp[0]
    if j >= len(xp):
        return fp[-1]
    x0, x1 = xp[j - 1], xp[j]
    return fp[j - 1] if x1 == x0 else fp[j - 1] + (x - x0) / (x1 - x0) * (fp[j] - fp[j - 1])


def py_time_keys(path_xy: list, key_index: list, sk_t: list, sk_xy: list, threshold: float = 0.04) -> list[float]:
    pf = py_peaks(path_xy, threshold)
    sf = py_peaks(sk_xy, threshold)
    n = min(len(pf), len(sf))
    pf, sf = pf[:n - 1] + [pf[-1]], sf[:n - 1] + [sf[-1]]
    sp = py_arclength(path_xy)
    ss = py_arclength(sk_xy)
    fsp = [sp[i] for i in pf]
    out = []
    for k in key_index:
        s = sp[k]
        j = max(0, min(bisect.bisect_right(fsp, s) - 1, len(pf) - 2))
        p0, p1 = fsp[j], fsp[j + 1]
        u = 0.0 if p1 <= p0 else min(1.0, max(0.0, (s - p0) / (p1 - p0)))
        a, b = sf[j], sf[j + 1]
        sigma = ss[a] + u * (ss[b] - ss[a])
        out.append(py_interp(sigma, ss[a : b + 1], sk_t[a : b + 1]))
    return out


# ---- timing -------------------------------------------------------------------------------


def median_ms(fn, repeat: int = REPEAT) -> float:
    fn()  # warm-up
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(runs)


def main() -> None:
    path, sketch = make_case()
    view = named_view("front")
    print(f"path: {len(path.times)} samples, {len(path.key_times)} keys; sketch: {len(sketch)} samples")
    ours = median_ms(lambda: time_keys(path, view, sketch, tcps=TCPS, method="peaks"))
    pxy = [tuple(p) for p in view.project(path.positions).tolist()]
    sxy = [tuple(p) for p in sketch.xy.tolist()]
    st = sketch.t.tolist()
    ki = path.key_index.tolist()
    baseline = median_ms(lambda: py_time_keys(pxy, ki, st, sxy), repeat=5)
    print(f"usdretime time_keys (features + mapping): median {ours:.2f} ms  ({ours / 16.7:.0%} of a 60 Hz frame)")
    print(f"pure-Python baseline (same computation):  median {baseline:.2f} ms")
    print(f"ratio: {baseline / ours:.1f}x faster than the pure-Python version")


if __name__ == "__main__":
    main()
