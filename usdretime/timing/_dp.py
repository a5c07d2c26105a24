"""Dynamic-programming curve matching (``--match dp``): shape correspondence that survives tilt and open ends.

Both curves are resampled by arclength (so the pen's speed, rests and dwells do not weigh in: only
the shape does), the sketch is brought onto the path by a similarity transform — translation, scale
and rotation (Umeyama's least-squares fit, via numpy's SVD) — and a monotone dynamic time warping
of the aligned samples pairs every path sample with the sketch's. The warping is
``dtaidistance``'s C implementation (``dtw_ndim.warping_path``) when it can be imported, else
``usdretime.timing._dtw``'s pure-numpy one with the same semantics (a DCC's Python with only pxr, numpy and
scipy; ``WARPING`` says which is used): ``psi`` frees the sketch's ends, so a
sketch that starts early or overshoots is matched on the part that corresponds, and ``window`` bands
the search. Alignment and warping alternate on a coarse resampling; the full-resolution warping
then runs once inside a band measured from the coarse path (widened and re-run if the path touches
its edge), so time is O(n·band) and memory stays bounded by the band, not n·m.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError
from usdretime.timing._curve import arclength, interp_rows, rising
from usdretime.timing._stroke import END_SNAP

try:
    from dtaidistance import dtw_ndim
except ImportError:  # only pxr, numpy and scipy here (a DCC's Python): the numpy warping stands in
    dtw_ndim = None

WARPING = "dtaidistance" if dtw_ndim is not None else "numpy"
"""Which warping ``match_dp`` runs: ``"dtaidistance"`` (C, the default when installed) or ``"numpy"`` (``usdretime.timing._dtw``)."""

WARPINGS_RUN: Counter[str] = Counter()
"""How many warpings each implementation has run in this process (so a caller can tell which one did)."""

DEFAULT_SAMPLES = 400
"""Arclength samples per curve for the full-resolution warping (path and sketch each)."""

COARSE_SAMPLES = 100
"""Arclength samples per curve while the alignment is being found."""

OPEN_END = 0.3
"""Up to this fraction of the sketch's arclength may be left unmatched at each end (``psi``)."""

ALIGN_ROUNDS = 3
"""Alternations of (similarity fit, coarse warping) per starting rotation."""

START_ROTATIONS_DEG = (-30.0, 30.0)
"""Rotations the coarse alignment also starts from (the crops below start from Kabsch's)."""

START_CROPS = tuple((a, b) for a in (0.0, 0.1, 0.2) for b in (0.0, 0.1, 0.2))
"""(start, end) fractions of the sketch assumed extra when pairing it with the path by arclength."""

REFINE_REACH = 3
"""Segments either side of the warped match searched for the nearest sketch point."""

BAND_MARGIN = 0.04
"""Extra band (fraction of the longer curve) around the coarse path for the fine warping."""


@frozen_dataclass(eq=False)
class Similarity:
    """``x ↦ scale · x @ rotation.T + shift``: the map that lays the sketch onto the path."""

    rotation: np.ndarray
    scale: float
    shift: np.ndarray

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.scale * x @ self.rotation.T + self.shift

    @property
    def angle_deg(self) -> float:
        """The in-plane rotation (2D) or the total rotation angle (3D), degrees."""
        r = self.rotation
        if r.shape == (2, 2):
            return float(np.degrees(np.arctan2(r[1, 0], r[0, 0])))
        return float(np.degrees(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))


@frozen_dataclass(eq=False)
class DPMatch:
    """A dense monotone correspondence: path arclength ``path_s`` ↔ sketch arclength ``sketch_s`` (both 0..1).

    ``start``/``end`` are the sketch's normalized arclength where the path's start and end fall:
    what lies before ``start`` and after ``end`` is extra the performer drew, left unmatched.
    ``residual`` is the RMS distance of matched samples after alignment, in path-diagonal units.
    """

    path_s: np.ndarray
    sketch_s: np.ndarray
    align: Similarity
    residual: float
    samples: tuple[int, int]
    snap: tuple[float, float] = (END_SNAP, END_SNAP)  # (start, end): an end left unmatched by less than this
    # (normalized arclength) is the sketch's own end

    def sketch_at(self, s: np.ndarray | float) -> np.ndarray:
        """Sketch normalized arclength matched to path normalized arclength ``s`` (monotone interpolation)."""
        return np.interp(s, self.path_s, self.sketch_s)

    @property
    def start(self) -> float:
        return float(self.sketch_s[0])

    @property
    def end(self) -> float:
        return float(self.sketch_s[-1])

    def extra(self) -> str | None:
        """One sentence on the sketch's unmatched ends, or None when both ends were used."""
        parts = []
        if self.start > self.snap[0]:
            parts.append(f"starts {100 * self.start:.0f}% of its length before the path")
        if self.end < 1.0 - self.snap[1]:
            parts.append(f"runs {100 * (1 - self.end):.0f}% past the path's end")
        if not parts:
            return None
        return "the sketch " + " and ".join(parts) + "; that part was left unmatched"


def resample(xy: np.ndarray, n: int, s: np.ndarray | None = None) -> np.ndarray:
    """``n`` points evenly spaced by arclength along the polyline ``xy`` (k, d) whose arclength ``s`` may be known."""
    xy = np.asarray(xy, dtype=np.float64)
    s = arclength(xy) if s is None else s
    keep = rising(s)  # repeated points (rests) carry no shape
    s, pts = s[keep], xy[keep]
    if s[-1] <= 0:
        raise MatchError("--match dp: a curve has no length to match")
    u = np.linspace(0.0, s[-1], n)
    return interp_rows(u, s, pts)


def fit_similarity(src: np.ndarray, dst: np.ndarray) -> Similarity:
    """Least-squares similarity ``src → dst`` of paired points (Umeyama 1991), no reflection."""
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    var = float(np.sum(a * a)) / len(a)
    cov = b.T @ a / len(a)
    if cov.shape == (2, 2):
        # in the plane Umeyama's SVD has a closed form: the best proper rotation's angle and its trace (the SVD's
        # sum of singular values with the reflection sign), equal to it within 1e-14; np.linalg's SVD and two
        # determinants made a call 175 µs instead of 95, and dp's alignment makes 42 calls a pen-up
        c, s = cov[0, 0] + cov[1, 1], cov[1, 0] - cov[0, 1]
        norm = float(np.hypot(c, s))
        rot = np.array([[c, -s], [s, c]]) / norm if norm > 0 else np.eye(2)
        scale = max(norm / var if var > 0 else 1.0, 1e-6)
        return Similarity(rot, scale, mu_d - scale * mu_s @ rot.T)
    u, sig, vt = np.linalg.svd(cov)
    d = np.ones(len(sig))
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[-1] = -1.0  # the best proper rotation: a mirrored sketch is not a performance of this path
    rot = u @ np.diag(d) @ vt
    scale = float(np.sum(sig * d)) / var if var > 0 else 1.0
    scale = max(scale, 1e-6)
    return Similarity(rot, scale, mu_d - scale * mu_s @ rot.T)


def _rotation(deg: float, dim: int) -> np.ndarray:
    r = np.eye(dim)
    a = np.radians(deg)
    r[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return r


def _normalize(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    mu = x.mean(axis=0)
    rms = float(np.sqrt(np.mean(np.sum((x - mu) ** 2, axis=1))))
    return (x - mu) / rms, mu, rms


def _warp(p: np.ndarray, q: np.ndarray, psi: int, window: int | None = None) -> np.ndarray:
    """Monotone warping path (k, 2) of index pairs; the sketch ``q``'s ends are free for ``psi`` samples."""
    if WARPING == "numpy" or dtw_ndim is None:
        from usdretime.timing import _dtw as dtw  # deferred: only an install without dtaidistance's C code, or a test, runs it

        WARPINGS_RUN["numpy"] += 1
        return dtw.warping_path(p, q, window=int(window) if window else None, psi=(0, 0, psi, psi))
    kw = {"psi": (0, 0, psi, psi)} if psi > 0 else {}
    if window:
        kw["window"] = int(window)
    WARPINGS_RUN["dtaidistance"] += 1
    path = dtw_ndim.warping_path(p, q, use_c=True, **kw)
    return np.asarray(path, dtype=np.int64)


def refine(p: np.ndarray, q: np.ndarray, j: np.ndarray, reach: int = REFINE_REACH) -> np.ndarray:
    """Fractional sketch index of the point of ``q`` nearest to each ``p[i]``, within ``reach`` segments of ``j[i]``."""
    m = len(q)
    base = np.clip(np.round(j).astype(np.int64), 0, m - 1)
    offs = np.arange(-reach, reach)
    seg = np.clip(base[:, None] + offs[None, :], 0, m - 2)  # (n, 2·reach) segment starts
    a, b = q[seg], q[seg + 1]
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=2), 1e-300)
    u = np.clip(np.sum((p[:, None, :] - a) * ab, axis=2) / den, 0.0, 1.0)
    d2 = np.sum((a + u[..., None] * ab - p[:, None, :]) ** 2, axis=2)
    # prefer the warping's own neighbourhood on near-ties (a loop crossing itself)
    d2 = d2 + 1e-12 * np.abs(seg + u - j[:, None])
    k = np.argmin(d2, axis=1)
    rows = np.arange(len(p))
    return seg[rows, k] + u[rows, k]


def band_needed(path: np.ndarray, n: int, m: int) -> int:
    """The smallest dtaidistance ``window`` whose band holds every cell of ``path`` on an n×m grid."""
    d = path[:, 1] - path[:, 0]
    over = np.maximum(0, d - max(0, m - n))
    under = np.maximum(0, -d - max(0, n - m))
    return int(max(over.max(), under.max())) + 1


def _cost(p: np.ndarray, q: np.ndarray, path: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((p[path[:, 0]] - q[path[:, 1]]) ** 2, axis=1))))


def _align(p: np.ndarray, q: np.ndarray, psi: int) -> tuple[Similarity, np.ndarray, float]:
    """Alternate similarity fit and warping on coarse curves from several starts; keep the cheapest.

    Starts: the sketch's arclength paired with the path's, assuming it has no extra or some extra at
    either end (an extension in line with the path is otherwise a local minimum), and a few turns.
    """
    n, m = len(p), len(q)
    starts = []
    for a, b in START_CROPS:
        idx = np.round(np.linspace(a * (m - 1), (1.0 - b) * (m - 1), n)).astype(int)
        starts.append(fit_similarity(q[idx], p))
    starts += [Similarity(_rotation(a, p.shape[1]), 1.0, np.zeros(p.shape[1])) for a in START_ROTATIONS_DEG]
    best: tuple[Similarity, np.ndarray, float] | None = None
    for sim in starts:
        for _ in range(ALIGN_ROUNDS):
            path = _warp(p, sim(q), psi)
            sim = fit_similarity(q[path[:, 1]], p[path[:, 0]])
        path = _warp(p, sim(q), psi)
        cost = _cost(p, sim(q), path)
        if best is None or cost < best[2]:
            best = (sim, path, cost)
    assert best is not None
    return best


def match_dp(
    path_xy: np.ndarray,
    sketch_xy: np.ndarray,
    *,
    samples: int | tuple[int, int] = DEFAULT_SAMPLES,
    open_end: float = OPEN_END,
    coarse: int = COARSE_SAMPLES,
    lengths: tuple[np.ndarray, np.ndarray] | None = None,
) -> DPMatch:
    """The dense shape correspondence of a sketch to a path (any dimension, same for both).

    ``lengths``: the cumulative arclengths of the path and the sketch, when the caller has them already."""
    path_xy = np.asarray(path_xy, dtype=np.float64)
    sketch_xy = np.asarray(sketch_xy, dtype=np.float64)
    if path_xy.shape[1] != sketch_xy.shape[1]:
        raise MatchError(f"--match dp: the path is {path_xy.shape[1]}D but the sketch is {sketch_xy.shape[1]}D")
    n, m = (samples, samples) if isinstance(samples, int) else samples
    path_s, sketch_s = (None, None) if lengths is None else lengths
    p, _, p_rms = _normalize(resample(path_xy, n, path_s))
    q, _, _ = _normalize(resample(sketch_xy, m, sketch_s))

    # coarse: find the alignment
    cn, cm = min(coarse, n), min(coarse, m)
    pc, qc = p[np.round(np.linspace(0, n - 1, cn)).astype(int)], q[np.round(np.linspace(0, m - 1, cm)).astype(int)]
    sim, cpath, _ = _align(pc, qc, int(open_end * cm))

    # fine: one banded warping at full resolution over the part of the sketch the coarse path used
    # (plus a margin, whose ends stay free): psi's free ends must lie inside the band, so the open
    # ends are cropped first rather than left to a band as wide as psi
    scale_i, scale_j = (n - 1) / max(cn - 1, 1), (m - 1) / max(cm - 1, 1)
    coarse_fine = np.round(np.column_stack([cpath[:, 0] * scale_i, cpath[:, 1] * scale_j])).astype(np.int64)
    qa = sim(q)
    margin = max(3, int(np.ceil(BAND_MARGIN * max(n, m))))
    while True:
        lo = max(0, int(coarse_fine[0, 1]) - margin)
        hi = min(m - 1, int(coarse_fine[-1, 1]) + margin)
        crop = qa[lo : hi + 1]
        k = len(crop)
        psi = min(2 * margin, k // 3) if (lo > 0 or hi < m - 1 or open_end > 0) else 0
        shifted = coarse_fine - np.array([0, lo])
        window = max(band_needed(shifted, n, k), psi) + margin + 2
        full = window >= max(n, k)
        path = _warp(p, crop, psi, None if full else window)
        inside = full or band_needed(path, n, k) < window - 1
        ends_free = (lo == 0 or path[0, 1] > 0) and (hi == m - 1 or path[-1, 1] < k - 1)
        if (inside and ends_free) or (full and lo == 0 and hi == m - 1):
            break
        margin *= 2  # the path reached the edge of the band or of the crop: widen both and look again
    path = path + np.array([0, lo])
    residual = _cost(p, qa, path)
    # the alignment once more, on the fine warping's pairs: the coarse curves' fit alone left the ball eased at both
    # ends with a key 1.6 frames late and the walk a key a frame off; the pairs are kept (warping again with the
    # new alignment moved the open ends and made the dp suite worse: mean 0.27 -> 0.40 frame), and so is the
    # residual: fitted to the very pairs it is measured on, it would read a wrong shape as a closer one
    sim = fit_similarity(q[path[:, 1]], p[path[:, 0]])
    qa = sim(q)

    # one sketch arclength per path sample: the mean of the sketch samples warped onto it, then
    # refined to the nearest point of the sketch polyline near there (the warping's grid is coarser
    # than the keys need)
    counts = np.bincount(path[:, 0], minlength=n)
    sums = np.bincount(path[:, 0], weights=path[:, 1].astype(np.float64), minlength=n)
    sk = refine(p, qa, sums / np.maximum(counts, 1))
    sk = np.maximum.accumulate(sk) / (m - 1)
    ps = np.linspace(0.0, 1.0, n)
    # the path's norm is 1 RMS radius; report in path-diagonal units for a scale-free number
    diag = float(np.linalg.norm(path_xy.max(axis=0) - path_xy.min(axis=0)))
    return DPMatch(ps, sk, sim, residual * p_rms / max(diag, 1e-300), (n, m))
