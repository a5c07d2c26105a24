"""Features of a 2D curve — the paper's "peaks" — and their in-order correspondence.

A feature is a local extremum of the curve's horizontal or vertical coordinate whose prominence is
at least ``threshold`` × the curve's own bounding-box diagonal (so the sketch's scale does not
matter), plus the start and the end. Extrema that fall within a small arclength of each other (a
corner that is both an x-max and a y-min) are one feature with several kinds.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError
from usdretime.timing._matchers import DEFAULT_THRESHOLD as DEFAULT_THRESHOLD  # defined where the CLI reads it without numpy
from usdretime.timing._curve import arclength, diagonal, normalized
from usdretime.timing._signal import find_peaks, peak_prominences  # numpy: scipy.signal costs ~2 s to import


MERGE_FRACTION = 0.015
"""Extrema closer than this fraction of the curve's arclength are one feature."""

AXES = (("x", 0), ("y", 1), ("z", 2))
"""Coordinates whose extrema are peaks; a 2D curve uses x and y, a 3D one (the 3d view) all three."""


@frozen_dataclass
class Feature:
    """One feature: its sample index on the curve, its kinds, and its normalized arclength 0..1."""

    index: int
    kinds: tuple[str, ...]
    s: float

    @property
    def kind(self) -> str:
        return "+".join(self.kinds)

    def to_dict(self) -> dict:
        return {"index": self.index, "kind": self.kind, "s": round(self.s, 9)}


def extrema(xy: np.ndarray, threshold: float) -> list[tuple[int, str]]:
    """(index, kind) of every x/y (and z, in 3D) maximum and minimum with prominence ≥ threshold × diagonal."""
    diag = diagonal(xy)
    if diag <= 0:
        return []
    prominence = threshold * diag
    found: list[tuple[int, str]] = []
    for name, axis in AXES[: xy.shape[1]]:
        v = xy[:, axis]
        k = coarse_step(v, prominence)
        for sign, suffix in ((1.0, "max"), (-1.0, "min")):
            peaks = prominent_peaks(sign * v, prominence, k)
            found.extend((int(i), f"{name}-{suffix}") for i in _merge_ties(sign * v, peaks, prominence))
    found.sort()
    return found


COARSE_SAMPLES = 2000
"""Above this many samples, peak candidates are looked for on every k-th sample first (see prominent_peaks)."""


def coarse_step(v: np.ndarray, prominence: float) -> int:
    """The largest k ≤ n / COARSE_SAMPLES for which ``v`` changes by at most prominence/4 over k samples."""
    k = max(1, len(v) // COARSE_SAMPLES)
    while k > 1 and float(np.max(np.abs(v[k:] - v[:-k]))) > 0.25 * prominence:
        k //= 2
    return k


def prominent_peaks(v: np.ndarray, prominence: float, k: int | None = None) -> np.ndarray:
    """Indices of the maxima of ``v`` whose prominence is at least ``prominence``, at full resolution.

    ``find_peaks`` computes a prominence for every local maximum, and a long jittery stroke has
    thousands of them. Candidates are therefore found on every k-th sample at half the prominence
    (k small enough that ``v`` changes by at most a quarter of it between kept samples, so no real
    peak can fall below the halved bar), moved to the full-resolution maximum near them, and kept
    only if their full-resolution prominence (``peak_prominences``) reaches the bar.
    """
    n = len(v)
    k = coarse_step(v, prominence) if k is None else k
    if k == 1:
        return find_peaks(v, prominence)
    coarse = find_peaks(v[::k], 0.5 * prominence) * k
    if not len(coarse):
        return coarse
    lo = np.maximum(coarse - k, 0)
    win = np.lib.stride_tricks.sliding_window_view(np.pad(v, (0, 2 * k + 1), constant_values=-np.inf), 2 * k + 1)
    cand = np.unique(lo + np.argmax(win[lo], axis=1))
    cand = cand[(cand > 0) & (cand < n - 1)]
    if not len(cand):
        return cand
    prom = peak_prominences(v, cand)
    return cand[prom >= prominence]


def _merge_ties(v: np.ndarray, peaks: np.ndarray, prominence: float) -> list[int]:
    """One peak for each run of peaks with no real dip between them.

    ``find_peaks`` gives two equally high maxima full prominence each, even when the curve barely
    dips between them (a dwell sampled at whole tablet units); they are one feature, at their middle.
    """
    if len(peaks) < 2:
        return [int(i) for i in peaks]
    dips = np.minimum.reduceat(v, peaks)[:-1]  # lowest point between each peak and the next
    tie = np.minimum(v[peaks[:-1]], v[peaks[1:]]) - dips < prominence
    out: list[list[int]] = [[int(peaks[0])]]
    for i, joined in zip(peaks[1:].tolist(), tie.tolist()):
        if joined:
            out[-1].append(i)
        else:
            out.append([i])
    return [int(round((g[0] + g[-1]) / 2)) for g in out]


def find_features(xy: np.ndarray, threshold: float = DEFAULT_THRESHOLD) -> list[Feature]:
    """The curve's features in order along it: start, the thresholded extrema, end."""
    xy = np.asarray(xy, dtype=np.float64)
    return features_of(xy, normalized(arclength(xy)) if len(xy) else np.zeros(0), threshold)


def features_of(xy: np.ndarray, norm: np.ndarray, threshold: float) -> list[Feature]:
    """:func:`find_features` of a curve whose normalized arclength ``norm`` (0..1) is already known."""
    n = len(xy)
    tol = MERGE_FRACTION
    raw = extrema(xy, threshold)
    groups: list[list[tuple[int, str]]] = []
    for i, kind in raw:
        if norm[i] <= tol or norm[i] >= 1.0 - tol:
            continue  # an extremum at the very start or end is that end, already a feature
        if groups and norm[i] - norm[groups[-1][0][0]] <= tol:
            groups[-1].append((i, kind))
        else:
            groups.append([(i, kind)])
    out = [Feature(0, ("start",), 0.0)]
    for g in groups:
        idx = int(round(np.mean([i for i, _ in g])))
        kinds = tuple(sorted({k for _, k in g}))
        out.append(Feature(idx, kinds, float(norm[idx])))
    out.append(Feature(n - 1, ("end",), 1.0))
    return out


@frozen_dataclass
class Correspondence:
    """Matched features: ``path[i]`` corresponds to ``sketch[i]``; both start with start, end with end."""

    path: tuple[Feature, ...]
    sketch: tuple[Feature, ...]
    method: str = "peaks"

    def __post_init__(self) -> None:
        if len(self.path) != len(self.sketch) or len(self.path) < 2:
            raise MatchError("a correspondence needs the same number (≥ 2) of features on both curves")

    def pairs(self) -> list[tuple[int, int]]:
        return [(p.index, q.index) for p, q in zip(self.path, self.sketch)]

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "path": [f.to_dict() for f in self.path],
            "sketch": [f.to_dict() for f in self.sketch],
        }


def _kinds_agree(a: Feature, b: Feature) -> bool:
    return bool(set(a.kinds) & set(b.kinds))


def match_peaks(
    path: Sequence[Feature], sketch: Sequence[Feature], *, threshold: float | None = None
) -> Correspondence:
    """Match features in order; counts and kinds must agree, else a MatchError that says how."""
    hint = "try a different --threshold" + (f" (now {threshold:g})" if threshold is not None else "")
    if len(path) != len(sketch):
        raise MatchError(
            f"--match peaks: the motion path has {len(path) - 2} feature(s) between start and end "
            f"({_kinds(path)}) but the sketch has {len(sketch) - 2} ({_kinds(sketch)}); {hint}, "
            "or edit the features"
        )
    for i, (a, b) in enumerate(zip(path, sketch)):
        if not _kinds_agree(a, b):
            raise MatchError(
                f"--match peaks: feature {i} is a {a.kind} on the motion path but a {b.kind} on the "
                f"sketch; sketch the same shape in the same view, {hint}, or edit the features"
            )
    return Correspondence(tuple(path), tuple(sketch), "peaks")


def _kinds(features: Sequence[Feature]) -> str:
    inner = [f.kind for f in features[1:-1]]
    if not inner:
        return "none"
    if len(inner) > 8:
        return ", ".join(inner[:8]) + ", …"
    return ", ".join(inner)


def features_agree(path: Sequence[Feature], sketch: Sequence[Feature]) -> bool:
    """Whether the two feature lists can be matched in order (same count, kinds agree)."""
    return len(path) == len(sketch) and all(_kinds_agree(a, b) for a, b in zip(path, sketch))
