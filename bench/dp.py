"""Bench the dp matcher: 2,000 × 2,000 samples, alignment included, against two baselines.

Prints the median time of ``usdretime.timing._dp.match_dp``; the ratio to dtaidistance's own full warping
path on the same aligned curves (measured in this run); the ratio to a straightforward O(n·m²)
dynamic programme (each cell minimising over a whole row of predecessors), measured on a smaller
size and extrapolated by n·m²; and the peak memory of one match (tracemalloc for Python buffers,
plus the process's peak RSS growth, which sees dtaidistance's C allocations). Then the pure-numpy
fallback that runs where dtaidistance is not installed (``usdretime.timing._dtw``, ``dp.WARPING = "numpy"``):
the whole matcher and the bare warping against dtaidistance's, on the same curves, with the
machine's load average beside them.

    python bench/dp.py [--n 2000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time
import tracemalloc

import numpy as np
from dtaidistance import dtw_ndim

import usdretime.timing._dp as dp
from usdretime.timing import _dtw as dtw
from usdretime.timing._dp import _normalize, match_dp, resample


def curves(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A bouncing path and a tilted, wobbly, early-starting performance of it, ``n`` samples each."""
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 1.0, n)
    path = np.column_stack([8 * u, np.abs(np.sin(4 * np.pi * u)) * (2.0 - 1.5 * u)])
    v = np.linspace(-0.1, 1.05, n)
    sk = np.column_stack([8 * v, np.abs(np.sin(4 * np.pi * np.clip(v, 0, 1))) * (2.0 - 1.5 * np.clip(v, 0, 1))])
    a = np.radians(20.0)
    sk = 0.7 * sk @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]).T + 0.01 * rng.standard_normal(sk.shape)
    return path, sk


def cubic_dp(p: np.ndarray, q: np.ndarray) -> float:
    """The O(n·m²) formulation: cell (i, j) takes the best of the whole previous row up to j."""
    n, m = len(p), len(q)
    d = np.linalg.norm(p[:, None, :] - q[None, :, :], axis=2)
    prev = np.cumsum(d[0])
    for i in range(1, n):
        row = np.empty(m)
        for j in range(m):  # deliberately the naive inner minimisation over every predecessor k ≤ j
            row[j] = d[i, j] + prev[: j + 1].min()
        prev = row
    return float(prev[-1])


def median_time(fn, repeat: int) -> float:
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--cubic-n", type=int, default=120)
    args = ap.parse_args()
    n = args.n
    path, sk = curves(n)

    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    ours = median_time(lambda: match_dp(path, sk, samples=n), args.repeat)
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    m = match_dp(path, sk, samples=n)
    p, _, _ = _normalize(resample(path, n))
    q = m.align(_normalize(resample(sk, n))[0])
    psi = int(0.3 * n)
    lib = median_time(lambda: dtw_ndim.warping_path(p, q, use_c=True, psi=(0, 0, psi, psi)), args.repeat)
    rss2 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

    c = args.cubic_n
    pc, qc = resample(path, c), resample(sk, c)
    cubic_small = median_time(lambda: cubic_dp(pc, qc), 1)
    cubic = cubic_small * (n / c) * (n / c) ** 2

    tracemalloc.start()
    match_dp(path, sk, samples=n)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    print(f"dp matcher, {n} x {n} samples (alignment included): median {1e3 * ours:.1f} ms over {args.repeat} runs")
    print(f"dtaidistance warping_path (full, psi) on the same aligned curves: median {1e3 * lib:.1f} ms -> ratio ours/dtaidistance {ours / lib:.2f}")
    print(f"O(n*m^2) formulation: {1e3 * cubic_small:.0f} ms at {c} x {c}, extrapolated to {n} x {n}: {cubic:.0f} s -> ratio ours/cubic {ours / cubic:.2e} (cubic is {cubic / ours:,.0f}x slower)")
    print(f"peak memory of one match: {peak / 2**20:.1f} MiB traced by tracemalloc (numpy buffers); "
          f"peak RSS growth while timing ours {max(rss1 - rss0, 0) / 1024:.1f} MiB, then dtaidistance's full matrix {max(rss2 - rss1, 0) / 1024:.1f} MiB more")

    # the fallback (no dtaidistance): same matcher, same curves, numpy warping
    fallback_repeat = max(1, args.repeat // 2)
    load0 = os.getloadavg()[0]
    dp.WARPING = "numpy"
    try:
        fb = median_time(lambda: match_dp(path, sk, samples=n), fallback_repeat)
        m_fb = match_dp(path, sk, samples=n)
    finally:
        dp.WARPING = "dtaidistance"
    fb_warp = median_time(lambda: dtw.warping_path(p, q, psi=(0, 0, psi, psi)), fallback_repeat)
    load1 = os.getloadavg()[0]
    same = float(np.max(np.abs(m_fb.sketch_s - m.sketch_s)))
    print(f"numpy fallback (no dtaidistance), dp matcher {n} x {n}: median {1e3 * fb:.1f} ms over {fallback_repeat} runs "
          f"-> ratio fallback/dtaidistance-backed {fb / ours:.2f}; same match within {same:.1e}")
    print(f"numpy fallback warping_path (full, psi) on the same aligned curves: median {1e3 * fb_warp:.1f} ms "
          f"-> ratio fallback/dtaidistance {fb_warp / lib:.2f}   (load average {load0:.2f} -> {load1:.2f} on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
