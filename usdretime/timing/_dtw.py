"""A pure-numpy banded DTW warping path with dtaidistance's exact semantics, for installs without its C library.

Hand-written on purpose: ``usdretime.timing._dp`` uses ``dtaidistance.dtw_ndim.warping_path(use_c=True)``
whenever it can be imported (it is several times faster); this exists only so the core runs where
only pxr, numpy and scipy are available (a DCC's Python, ``pip install --no-deps``). It reproduces
what dtaidistance 2.5's C code (``dtw_warping_path_ndim``: ``dtw_warping_paths_ndim`` then
``dtw_best_path``) computes for the options dp uses, decision for decision, so the same curves give
the same path:

- cost: squared Euclidean distance per cell, summed over dimensions in order; cumulative cost
  ``W[i, j] = cost + min(W[i-1, j-1], W[i-1, j], W[i, j-1])`` with no penalty, on a 1-based matrix
  whose row 0 and column 0 are the start (``W[0, 0..psi_2b] = 0`` and ``W[0..psi_1b, 0] = 0``:
  the begin relaxation), every other border cell infinite;
- ``window``: row ``i`` (0-based) holds columns ``max(0, i - max(0, n-m) - w + 1)`` up to, not
  including, ``min(m, i + max(0, m-n) + w)``, ``w`` clipped to ``max(n, m)``; cells outside are infinite;
- end relaxation: the smallest of the last ``psi_1e + 1`` cells of the last column and of the last
  ``psi_2e + 1`` cells of the last row (strictly smaller wins, scanning from the corner, so on a tie
  the cell nearest the corner); the column wins only when strictly smaller than the row; cells of
  the last row past that end are set to -1 — one cell to the left of that when the matrix is
  unbanded and ``n > m``, as dtaidistance's compact layout does (see ``_Layout``);
- backtrack, comparing the squared cumulative costs themselves (not their square roots, which can
  merge two costs one ulp apart into a tie): start at the corner, or if it is -1 at the last row's
  last cell that is not, or if that is next to the corner at the last column's last cell that is
  not; stop on row 0, column 0 or a -1 cell; each cell met is on the path; step diagonally when the
  diagonal is <= both the left and the upper cell, else left when left <= up, else up.

Checked against dtaidistance 2.5.1's ``warping_path(use_c=True)`` on random, integer (exact ties) and
near-tie curves, banded and not, with and without ``psi`` (``tests/core/test_dp_fallback.py``). Not
reproduced: a ``window`` narrower than ``psi + 2``, where dtaidistance's end scan reads outside its
row (dp always bands wider than its free ends); here cells outside the band are simply infinite.

The cumulative costs are computed one anti-diagonal at a time (every cell of an anti-diagonal
depends only on the two before it), so each step is a handful of numpy operations over the band
and the arithmetic is the same, operation for operation, as the C loop's. Memory is the band.
"""

from __future__ import annotations

import math

import numpy as np

INF = math.inf


class _Layout:
    """Where dtaidistance keeps each cell in its compact (banded) matrix: row ``ii``'s slot for column ``jj``.

    Only its psi marking depends on this: it writes -1 into fixed slots of the last row (or of the
    last slot of the rows after the end in the last column), and in some layouts those slots are
    not the cells right after the chosen end. Emulated so the fallback marks the same cells.
    """

    def __init__(self, n: int, m: int, window: int | None) -> None:
        self.n, self.m = n, m
        w = max(n, m) if not window else min(int(window), max(n, m))
        ldiff, ldiffr = abs(n - m), max(0, n - m)
        self.width = m + 1 if not window else min(m + 1, ldiff + 2 * w + 1)
        left = min(w + ldiffr, n + 1)
        right = max(n + 1 - w - ldiffr, 0) if w + ldiffr <= n else 0
        self.ri2, self.ri3 = min(n, left), min(n, max(left, right))
        self.dec = 1 if w != m else 0  # its last-row marking steps one slot back unless the window is m

    def shift(self, ii: int) -> int:
        """slot - column for matrix row ``ii`` (1-based)."""
        ri = ii - 1
        if ri < self.ri2:  # rows stored from column 0
            return 0
        if ri < self.ri3:  # rows that slide one column per row
            return -1 - (ri - self.ri2)
        return 2 - (1 + self.ri3 - self.ri2) - 1 if self.ri2 != self.ri3 else 0

    def marked_row(self, mic: int) -> set[tuple[int, int]]:
        """Cells set to -1 when the end is (n, mic): ``m - mic`` slots ending at ``width - 1 - dec`` of the last row."""
        sh = self.shift(self.n)
        first, last = self.width - (self.m - mic) - self.dec, self.width - 1 - self.dec
        return {(self.n, slot - sh) for slot in range(first, last + 1)}

    def marked_column(self, mir: int) -> set[tuple[int, int]]:
        """Cells set to -1 when the end is (mir, m): the last slot of each row after ``mir``."""
        return {(ii, self.width - 1 - self.shift(ii)) for ii in range(mir + 1, self.n + 1)}


def warping_path(  # noqa: C901 - the DTW recurrence's hot loop, kept whole so it stays one tight pass
    s1: np.ndarray,
    s2: np.ndarray,
    *,
    window: int | None = None,
    psi: tuple[int, int, int, int] = (0, 0, 0, 0),
) -> np.ndarray:
    """The warping path (k, 2) of index pairs from ``s1`` (n, d) to ``s2`` (m, d), as dtaidistance gives it.

    ``psi`` is ``(psi_1b, psi_1e, psi_2b, psi_2e)``: how many samples at the begin/end of ``s1`` and
    of ``s2`` may be skipped; ``window`` bands the search (None: no band).
    """
    a = np.ascontiguousarray(s1, dtype=np.float64)
    b = np.ascontiguousarray(s2, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if b.ndim == 1:
        b = b[:, None]
    n, m = len(a), len(b)
    if n == 0 or m == 0:
        return np.zeros((0, 2), dtype=np.int64)
    psi_1b, psi_1e, psi_2b, psi_2e = (int(x) for x in psi)
    w = max(n, m) if not window else min(int(window), max(n, m))
    ldiffr, ldiffc = max(0, n - m), max(0, m - n)

    # Anti-diagonal kk (= ii + jj, 1-based cells) holds band rows lo[kk]..hi[kk]; it is stored in one
    # flat array as a segment over rows lo-1..hi+1: the two extra cells are the diagonal's neighbours
    # outside the band (infinite) or on the border (row 0, column 0), so every step reads plain slices.
    kks = np.arange(n + m + 1)
    lo = np.maximum.reduce([np.ones_like(kks), kks - m, (kks - ldiffc - w) // 2 + 1])
    hi = np.minimum.reduce([np.full_like(kks, n), kks - 1, (kks - 1 + ldiffr + w) // 2])
    hi = np.maximum(hi, lo - 1)  # an empty diagonal (only kk = 0, 1) keeps its border cells
    seg = hi - lo + 3
    start = np.concatenate([[0], np.cumsum(seg)[:-1]])
    flat = np.full(int(seg.sum()), INF)
    base = lo - 1  # the row of each segment's first cell
    row0 = base == 0  # the segment starts on row 0: W[0, kk]
    flat[start[row0]] = np.where(kks[row0] <= psi_2b, 0.0, INF)
    col0 = hi + 1 == kks  # the segment ends on column 0: W[kk, 0]
    flat[start[col0] + seg[col0] - 1] = np.where(kks[col0] <= psi_1b, 0.0, INF)

    lo_l, hi_l, base_l, start_l = lo.tolist(), hi.tolist(), base.tolist(), start.tolist()
    chunk = max(1, (1 << 16) // max(1, int(seg.max())))  # diagonals per batch of costs (bounded temporaries)
    for k0 in range(2, n + m + 1, chunk):
        k1 = min(n + m + 1, k0 + chunk)
        lens = hi[k0:k1] - lo[k0:k1] + 1
        offs = np.concatenate([[0], np.cumsum(lens)])
        offs_l = offs.tolist()
        ii = np.repeat(lo[k0:k1] - offs[:-1], lens) + np.arange(offs[-1])
        jj = np.repeat(kks[k0:k1], lens) - ii
        cost = np.zeros(len(ii))
        for d in range(a.shape[1]):  # dimension by dimension, in order, as the C loop adds them
            diff = a[ii - 1, d] - b[jj - 1, d]
            cost = cost + diff * diff if d else diff * diff
        for kk in range(k0, k1):
            L = hi_l[kk] - lo_l[kk] + 1
            if L <= 0:
                continue
            r = lo_l[kk]
            c = offs_l[kk - k0]
            out = flat[start_l[kk] + 1 : start_l[kk] + 1 + L]
            s1 = start_l[kk - 1] - base_l[kk - 1]
            s2 = start_l[kk - 2] - base_l[kk - 2]
            np.minimum(flat[s1 + r : s1 + r + L], flat[s2 + r - 1 : s2 + r - 1 + L], out=out)  # left, diagonal
            np.minimum(out, flat[s1 + r - 1 : s1 + r - 1 + L], out=out)  # up
            np.add(cost[c : c + L], out, out=out)

    def cell(ii: int, jj: int) -> float:
        if ii == 0:
            return 0.0 if jj <= psi_2b else INF
        if jj == 0:
            return 0.0 if ii <= psi_1b else INF
        kk = ii + jj
        if kk > n + m or not lo_l[kk] <= ii <= hi_l[kk]:
            return INF
        return float(flat[start_l[kk] + ii - base_l[kk]])

    # end relaxation: the cheapest end among the last psi_1e + 1 cells of the last column and the
    # last psi_2e + 1 cells of the last row (scanning from the corner, strictly smaller wins)
    marked: set[tuple[int, int]] = set()
    if psi_1e or psi_2e:
        mir_value, mir = INF, 0
        for ii in range(n, max(n - psi_1e - 1, 0), -1) if psi_1e else ():
            v = cell(ii, m)
            if v < mir_value:
                mir_value, mir = v, ii
        mic_value, mic = INF, 0
        for jj in range(m, max(m - psi_2e - 1, 0), -1) if psi_2e else ():
            v = cell(n, jj)
            if v < mic_value:
                mic_value, mic = v, jj
        layout = _Layout(n, m, window)
        marked = layout.marked_column(mir) if mir_value < mic_value else layout.marked_row(mic)

    def score(ii: int, jj: int) -> float:
        return -1.0 if (ii, jj) in marked else cell(ii, jj)

    path_i: list[int] = []
    path_j: list[int] = []
    ii, jj = n, m
    if (ii, jj) in marked:  # the corner was relaxed away: start from the last unmarked cell of the last row...
        while jj > 0 and (ii, jj) in marked:
            jj -= 1
        if jj >= m - 1:  # ...unless that is next to the corner: then from the last unmarked cell of the last column
            ii, jj = n, m
            while ii > 0 and (ii, jj) in marked:
                ii -= 1
    while ii > 0 and jj > 0:
        if (ii, jj) in marked:  # dtaidistance stops where its path meets a relaxed cell
            break
        path_i.append(ii - 1)
        path_j.append(jj - 1)
        d, left, up = score(ii - 1, jj - 1), score(ii, jj - 1), score(ii - 1, jj)
        if d <= left and d <= up:
            ii, jj = ii - 1, jj - 1
        elif left <= up:
            jj -= 1
        else:
            ii -= 1
    out = np.column_stack([path_i[::-1], path_j[::-1]]).astype(np.int64)
    return out
