"""Small measures of a sampled curve (n, d) shared by the whole timing engine: arclength, its 0..1 form,
the strictly-rising samples an interpolation may use, bounding-box size, line fits and key holds."""

from __future__ import annotations

import numpy as np

HOLD_TOLERANCE = 1e-7
"""Consecutive keys closer than this fraction of the path's diagonal sit at one position: a hold."""


def arclength(xy: np.ndarray) -> np.ndarray:
    """Cumulative arclength along a polyline (n, d), starting at 0."""
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def normalized(s: np.ndarray) -> np.ndarray:
    """A cumulative arclength as 0..1 (uniform when the curve has no length)."""
    return s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, len(s))


def normalized_arclength(xy: np.ndarray) -> np.ndarray:
    """Arclength 0..1 at every sample (uniform when the curve has no length)."""
    return normalized(arclength(xy))


def rising(s: np.ndarray) -> np.ndarray:
    """Mask of the samples where ``s`` (non-decreasing) strictly rises, the first kept: what ``np.interp`` may invert."""
    return np.concatenate([[True], np.diff(s) > 0])


def diagonal(xy: np.ndarray) -> float:
    """The bounding-box diagonal of a curve."""
    if not len(xy):
        return 0.0
    # column by column: numpy's axis-0 reductions over an (n, 2) array are ~12x slower
    return float(np.sqrt(sum((float(c.max()) - float(c.min())) ** 2 for c in np.asarray(xy).T)))


def hold_tolerance(xy: np.ndarray) -> float:
    """How close two keys of the curve ``xy`` must sit to be one position (see HOLD_TOLERANCE)."""
    return HOLD_TOLERANCE * max(diagonal(xy), 1e-300)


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


def path_holds(xy: np.ndarray, key_index: np.ndarray) -> list[tuple[int, int]]:
    """Runs ``(i, j)`` of consecutive keys between which the dense path ``xy`` stays put (see HOLD_TOLERANCE).

    Judged by the arclength of the dense path between the keys, not by the keys' own positions: two keys at
    one place with motion between them (a loop, a full turn) are an ordinary segment, not a hold.
    """
    s = arclength(np.asarray(xy, dtype=np.float64))
    return hold_runs(s[np.asarray(key_index)][:, None], hold_tolerance(xy))


def interp_rows(x: np.ndarray | float, xp: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``np.interp`` of each coordinate of ``points`` (k, d), sampled at ``xp`` (k,), at ``x``: the points (…, d) there."""
    return np.stack([np.interp(x, xp, points[:, d]) for d in range(points.shape[1])], axis=-1)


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
