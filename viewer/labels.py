"""Where the feature markers' number labels go: beside their marker, clear of the drawn curves, of each other and of
the backdrop's geometry where a free spot exists.

Pure numpy over pixel rectangles ``(x0, y0, x1, y1)`` (y up) and polylines: the overlay builders call it, the
tests call it with plain arrays. A label tries a few offsets around its marker in order (the preferred side first)
and takes the first whose rectangle is free; when none is, the one that covers the least.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

GAP = 3.0  # pixels kept between a label and what it avoids (a curve's width, a ring's edge)
DIRECTIONS = np.array([(0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (-1, 1), (1, -1), (-1, -1)], dtype=np.float64)
REACH = (1.0, 1.7)  # the candidates' distances, as multiples of the nearest spot clear of the marker


def rect_at(center: Sequence[float], size: Sequence[float]) -> np.ndarray:
    """The rectangle ``(x0, y0, x1, y1)`` of ``size`` (w, h) centred on ``center``."""
    cx, cy = float(center[0]), float(center[1])
    w, h = float(size[0]) / 2, float(size[1]) / 2
    return np.array([cx - w, cy - h, cx + w, cy + h])


def overlap_area(rect: np.ndarray, others: np.ndarray) -> np.ndarray:
    """The area ``rect`` shares with each of ``others`` (M, 4)."""
    return overlap_areas(np.asarray(rect, dtype=np.float64).reshape(1, 4), others)[0]


def overlap_areas(rects: np.ndarray, others: np.ndarray) -> np.ndarray:
    """The area each of ``rects`` (R, 4) shares with each of ``others`` (M, 4): (R, M)."""
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 1, 4)
    o = np.asarray(others, dtype=np.float64).reshape(1, -1, 4)
    w = np.minimum(r[..., 2], o[..., 2]) - np.maximum(r[..., 0], o[..., 0])
    h = np.minimum(r[..., 3], o[..., 3]) - np.maximum(r[..., 1], o[..., 1])
    return np.maximum(w, 0.0) * np.maximum(h, 0.0)


def candidates(anchor: Sequence[float], size: Sequence[float], preferred: Sequence[float], clear: float) -> np.ndarray:
    """Label centres to try around a marker at ``anchor``: ``preferred`` (an offset) first, then above, below, right,
    left and the diagonals, each far enough that the label keeps ``clear`` pixels (and GAP) from the marker's centre."""
    reach = (clear + GAP + 1.0) + np.asarray(size, dtype=np.float64) / 2
    around = (np.asarray(REACH)[:, None, None] * DIRECTIONS[None] * reach).reshape(-1, 2)
    return np.asarray(anchor, dtype=np.float64) + np.vstack([np.asarray(preferred, dtype=np.float64)[None], around])


def dense_points(polyline: np.ndarray, step: float = 2.0) -> np.ndarray:
    """The polyline's points with more put in so that none is farther than ``step`` pixels from the next: a rectangle
    a segment crosses holds one of them once grown by ``step``."""
    p = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p
    n = np.maximum(1, np.ceil(np.hypot(*np.diff(p, axis=0).T) / step)).astype(np.int64)
    seg = np.repeat(np.arange(len(p) - 1), n)
    f = (np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    return np.vstack([p[seg] + (p[seg + 1] - p[seg]) * f[:, None], p[-1:]])


def place_labels(anchors: np.ndarray, sizes: np.ndarray, preferred: np.ndarray, clear: float,
                 polylines: Sequence[np.ndarray] = (), obstacles: np.ndarray | None = None,
                 bounds: Sequence[float] | None = None) -> np.ndarray:
    """Centres (N, 2) for labels of ``sizes`` (N, 2) beside ``anchors`` (N, 2), placed in order, each clear of the
    ``polylines`` (the drawn curves), the ``obstacles`` rectangles (M, 4: markers, backdrop), the labels placed before
    it and the edges of ``bounds`` (x0, y0, x1, y1) — the first free candidate, else the least covered one.

    ``preferred`` (N, 2) is each label's offset from its marker when nothing is in the way."""
    anchors = np.asarray(anchors, dtype=np.float64).reshape(-1, 2)
    sizes = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)
    preferred = np.asarray(preferred, dtype=np.float64).reshape(-1, 2)
    blocks = np.asarray(obstacles, dtype=np.float64).reshape(-1, 4) if obstacles is not None else np.zeros((0, 4))
    pts = np.vstack([dense_points(q) for q in polylines] or [np.zeros((0, 2))])
    pts = pts[np.argsort(pts[:, 0], kind="stable")]  # by x: each label looks only at the points in its columns
    placed = np.zeros((0, 4))
    out = np.zeros_like(anchors)
    pad = np.array([-GAP, -GAP, GAP, GAP])
    box = np.asarray(bounds, dtype=np.float64).reshape(1, 4) if bounds is not None else None
    for i in range(len(anchors)):
        tries = candidates(anchors[i], sizes[i], preferred[i], clear)
        half = sizes[i] / 2
        rects = np.column_stack([tries - half, tries + half])
        grown = rects + pad
        cost = overlap_areas(grown, blocks).sum(axis=1) if len(blocks) else np.zeros(len(tries))
        if len(placed):
            cost += overlap_areas(grown, placed).sum(axis=1) * 4.0  # labels on labels read worst
        lo, hi = grown[:, :2].min(axis=0), grown[:, 2:].max(axis=0)
        cols = pts[np.searchsorted(pts[:, 0], lo[0]):np.searchsorted(pts[:, 0], hi[0], side="right")]
        near = cols[(cols[:, 1] >= lo[1]) & (cols[:, 1] <= hi[1])]  # a long stroke is tested only where the label may go
        if len(near):
            inside = ((near[None, :, 0] >= grown[:, None, 0]) & (near[None, :, 0] <= grown[:, None, 2])
                      & (near[None, :, 1] >= grown[:, None, 1]) & (near[None, :, 1] <= grown[:, None, 3]))
            cost += inside.sum(axis=1) * 50.0
        if box is not None:
            cost += (sizes[i][0] * sizes[i][1] - overlap_areas(rects, box)[:, 0]) * 8.0
        free = np.flatnonzero(cost <= 0.0)
        k = int(free[0]) if len(free) else int(np.argmin(cost))
        out[i] = tries[k]
        placed = np.vstack([placed, rects[k]])
    return out

