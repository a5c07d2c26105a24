"""``median`` and ``percentile`` with numpy's values, without numpy's NaN check.

``np.median`` and ``np.percentile`` look for NaNs through ``np.ma``, which numpy imports on that first call:
19 ms in a warm process, up to 95 ms in a fresh one, paid by every ``retime`` and by the viewer's first take.
The arrays here are finite (sketches and paths are validated on reading), so the check is left
out; the values are numpy's to the bit (the same partition and mean, the same virtual index and lerp), as
tests/core/test_signal.py checks on random inputs.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def median(a: np.ndarray, axis: int | None = None) -> Any:
    """``np.median(a, axis)`` (finite ``a``): the middle value, or the mean of the two middle values."""
    a = np.asanyarray(a)
    if axis is None:
        a, axis = a.ravel(), 0
    n = a.shape[axis]
    if n == 0:
        return np.mean(a, axis=axis)  # nan, with numpy's warning, as np.median gives
    h = n // 2
    part = np.partition(a, [h - 1, h] if n % 2 == 0 else [h], axis=axis)
    index = [slice(None)] * a.ndim
    index[axis] = slice(h, h + 1) if n % 2 else slice(h - 1, h + 1)
    return np.mean(part[tuple(index)], axis=axis)


def percentile(a: np.ndarray, q: float) -> Any:
    """``np.percentile(a, q)`` of a 1-D finite ``a`` (numpy's default, linear method)."""
    x = np.sort(np.asarray(a, dtype=np.float64).ravel())
    n = len(x)
    if n == 0:
        raise ValueError("percentile of an empty array")
    qf = np.true_divide(q, 100)
    virtual = (n - 1) * qf  # numpy's linear method: its virtual index, neighbours and lerp, step for step
    if virtual >= n - 1:
        lo = hi = n - 1
    else:
        lo = int(np.floor(virtual))
        hi = lo + 1
    gamma = virtual - np.floor(virtual)
    a0, b0 = x[lo], x[hi]
    d = b0 - a0
    return b0 - d * (1 - gamma) if gamma >= 0.5 else a0 + d * gamma
