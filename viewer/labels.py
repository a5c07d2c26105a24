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
    o = np.asarray(others, dtype=np.float64).reshape(-1, 4)
    w = np.minimum(rect[2], o[:, 2]) - np.maximum(rect[0], o[:, 0])
    h = np.minimum(rect[3], o[:, 3]) - np.maximum(rect[1], o[:, 1])
    return np.clip(w, 0.0, None) * np.clip(h, 0.0, None)


def segments_crossing(rect: np.ndarray, a: np.ndarray, b: np.ndarray) -> int:
    """How many of the segments a[i]→b[i] pass through ``rect`` (Liang–Barsky clipping, all segments at once)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    if not len(a):
        return 0
    d = b - a
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    ok = np.ones(len(a), dtype=bool)
    for p, q in ((-d[:, 0], a[:, 0] - rect[0]), (d[:, 0], rect[2] - a[:, 0]), (-d[:, 1], a[:, 1] - rect[1]), (d[:, 1], rect[3] - a[:, 1])):
        flat = np.abs(p) < 1e-12
        ok &= ~(flat & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(flat, 0.0, q / np.where(flat, 1.0, p))
        t0 = np.where(~flat & (p < 0), np.maximum(t0, r), t0)
        t1 = np.where(~flat & (p > 0), np.minimum(t1, r), t1)
    return int(np.count_nonzero(ok & (t0 <= t1)))


def candidates(anchor: Sequence[float], size: Sequence[float], preferred: Sequence[float], clear: float) -> np.ndarray:
    """Label centres to try around a marker at ``anchor``: ``preferred`` (an offset) first, then above, below, right,
    left and the diagonals, each far enough that the label keeps ``clear`` pixels from the marker's centre."""
    w, h = float(size[0]) / 2, float(size[1]) / 2
    p = np.asarray(anchor, dtype=np.float64)
    out = [p + np.asarray(preferred, dtype=np.float64)]
    for k in REACH:
        for d in DIRECTIONS:
            c = clear + GAP + 1.0
            reach = np.array([(c + w) * d[0], (c + h) * d[1]]) if d[0] and d[1] else d * (c + (w if d[0] else h))
            out.append(p + reach * k)
    return np.array(out)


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
    segs = [(pl[:-1], pl[1:]) for pl in (np.asarray(q, dtype=np.float64).reshape(-1, 2) for q in polylines) if len(pl) > 1]
    placed: list[np.ndarray] = []
    out = np.zeros_like(anchors)
    for i in range(len(anchors)):
        tries = candidates(anchors[i], sizes[i], preferred[i], clear)
        near = _near(segs, tries.min(axis=0) - sizes[i] - GAP, tries.max(axis=0) + sizes[i] + GAP)
        best, best_cost = tries[0], np.inf
        for c in tries:
            r = rect_at(c, sizes[i])
            grown = r + np.array([-GAP, -GAP, GAP, GAP])
            cost = float(overlap_area(grown, blocks).sum()) if len(blocks) else 0.0
            if placed:
                cost += float(overlap_area(grown, np.array(placed)).sum()) * 4.0  # labels on labels read worst
            cost += sum(segments_crossing(grown, a, b) for a, b in near) * 50.0
            if bounds is not None:
                inside = overlap_area(r, np.asarray(bounds, dtype=np.float64).reshape(1, 4))[0]
                cost += ((r[2] - r[0]) * (r[3] - r[1]) - inside) * 8.0
            if cost <= 0.0:
                best = c
                break
            if cost < best_cost:
                best, best_cost = c, cost
        out[i] = best
        placed.append(rect_at(best, sizes[i]))
    return out


def _near(segs: list[tuple[np.ndarray, np.ndarray]], lo: np.ndarray, hi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The segments whose bounding boxes meet the box lo..hi (a long stroke is tested only where the label may go)."""
    out = []
    for a, b in segs:
        keep = (np.minimum(a, b) <= hi).all(axis=1) & (np.maximum(a, b) >= lo).all(axis=1)
        if keep.any():
            out.append((a[keep], b[keep]))
    return out
