"""What the viewer shows, as overlay geometry in pixels: path, key dots, stroke, feature markers, timeline, chart.

Pure numpy (through ``geometry``); the window and ``usdretime render`` both build their overlays here,
so the offscreen picture is the window's picture.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.viewer import geometry as g

PATH = (0.42, 0.78, 1.0, 0.95)
KEY = (1.0, 0.86, 0.32, 1.0)
STROKE = (1.0, 0.42, 0.62, 0.95)
PATH_FEATURE = (0.35, 1.0, 0.55, 1.0)
SKETCH_FEATURE = (0.35, 1.0, 0.55, 1.0)
MISMATCH = (1.0, 0.3, 0.25, 1.0)
DOUBT = (1.0, 0.72, 0.2, 1.0)  # amber: matched, but the self-check (what a save runs) doubts it
PAIR = (1.0, 1.0, 1.0, 0.35)
OLD = (0.62, 0.64, 0.7, 1.0)
NEW = (1.0, 0.62, 0.2, 1.0)
OTHER = (0.78, 0.55, 1.0, 1.0)  # lilac: the keys under the reading not in use of an uncertain start or end
PANEL = (0.06, 0.065, 0.08, 1.0)  # the strips (chart, time slider) are regions of their own: nothing shows through
NOW = (1.0, 1.0, 1.0, 0.9)
BONE = (0.85, 0.9, 1.0, 0.8)
JOINT = (0.85, 0.9, 1.0, 1.0)
JOINT_CHOSEN = (1.0, 0.86, 0.32, 1.0)

KEY_RADIUS = 4.0
PATH_WIDTH = 2.0
MARKER_RADIUS = 9.0


def path_rows(path_px: np.ndarray, key_px: np.ndarray, *, ghost: bool = False) -> np.ndarray:
    """The motion path as a polyline and a dot at every key (far-apart dots read as fast)."""
    a = 0.35 if ghost else 1.0
    col = (*PATH[:3], PATH[3] * a)
    return g.concat([g.polyline(path_px, PATH_WIDTH, col), g.discs(key_px, KEY_RADIUS, (*KEY[:3], a))])


SPACING_TICK = 7.0  # pixels: a per-frame tick's length off the path


def spacing_rows(px: np.ndarray, tangents: np.ndarray, side: int, rgba: g.Color) -> np.ndarray:
    """A tick at each frame's point on the path, across it on ``side`` (+1 left of the motion, -1 right): the old
    timing's ticks on one side, the new one's on the other, so an ease reads as ticks bunching up."""
    if px is None or len(px) == 0:
        return g.EMPTY
    d = np.asarray(tangents, dtype=np.float64)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.where(n > 1e-9, d / np.where(n > 1e-9, n, 1.0), np.array([[1.0, 0.0]]))
    normal = np.column_stack([-d[:, 1], d[:, 0]]) * side
    return g.segments(px, px + normal * SPACING_TICK, 1.5, rgba)


def bone_rows(joints_px: np.ndarray, parents: np.ndarray, chosen: int | None) -> np.ndarray:
    """A skeleton at one time: a line from each joint to its parent, a dot at each joint, a ring on the chosen one."""
    if len(joints_px) == 0:
        return g.EMPTY
    kids = np.flatnonzero(parents >= 0)
    parts = [g.segments(joints_px[parents[kids]], joints_px[kids], 2.5, BONE)] if len(kids) else []
    parts.append(g.discs(joints_px, 3.5, JOINT))
    if chosen is not None:
        parts.append(g.rings(joints_px[chosen:chosen + 1], 6.0, 8.5, JOINT_CHOSEN))
    return g.concat(parts)


def stroke_rows(px: np.ndarray, pressure: np.ndarray | None = None, *, base: float = 1.5, gain: float = 5.0) -> np.ndarray:
    """The performance stroke, its width following pen pressure (a mouse draws at full pressure)."""
    if len(px) < 2:
        return g.EMPTY
    p = np.ones(len(px)) if pressure is None or len(pressure) != len(px) else np.clip(pressure, 0.0, 1.0)
    keep = decimate_for_display(px)
    return g.varying_polyline(px[keep], base + gain * p[keep], STROKE)


def decimate_for_display(px: np.ndarray, step: float = 0.75) -> np.ndarray:
    """Indices of the points to draw: the first, the last, and each point at least ``step`` pixels
    from the last one kept (a 100,000-sample sketch draws as a few thousand vertices). For display
    only: matching always uses every sample."""
    n = len(px)
    if n <= 2048:
        return np.arange(n)
    seg = np.hypot(*np.diff(px, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    bins = np.floor(arc / step).astype(np.int64)
    first = np.concatenate([[True], bins[1:] != bins[:-1]])
    first[-1] = True
    return np.flatnonzero(first)


LABEL_SIDE = 20.0  # pixels from a marker to its label's centre when nothing is in the way (path below, sketch above)


def match_rows(path_px: np.ndarray, path_features: Sequence[Any], sketch_px: np.ndarray | None,
               sketch_features: Sequence[Any], ok: bool, doubtful: bool = False,
               backdrop: np.ndarray | None = None, bounds: Sequence[float] | None = None) -> np.ndarray:
    """Numbered markers on both curves and a line joining each matched pair; red when they do not match, amber when
    the self-check doubts the match.

    Numbers are those of ``usdretime peaks`` and ``--path-peaks/--sketch-peaks`` (0 is the start). The labels are
    placed clear of both curves, every marker, each other and the ``backdrop`` rectangles (x0, y0, x1, y1) where
    a spot inside ``bounds`` is free.
    """
    pcol = (DOUBT if doubtful else PATH_FEATURE) if ok else MISMATCH
    scol = (DOUBT if doubtful else SKETCH_FEATURE) if ok else MISMATCH
    pf, sf = feature_spots(path_px, path_features, sketch_px, sketch_features)
    (p_at, s_at), _ = label_centers(path_px, pf, sketch_px, sf, backdrop, bounds)
    parts = [g.numbered_markers(pf, pcol, MARKER_RADIUS, numbers=range(len(pf)), label_at=p_at)]
    if sf is not None:
        if ok and len(sf) == len(pf):
            parts.insert(0, g.segments(pf, sf, 1.0, PAIR))
        parts.append(g.numbered_markers(sf, scol, MARKER_RADIUS, numbers=range(len(sf)), label_at=s_at))
    return g.concat(parts)


def feature_spots(path_px: np.ndarray, path_features: Sequence[Any], sketch_px: np.ndarray | None,
                  sketch_features: Sequence[Any]) -> tuple[np.ndarray, np.ndarray | None]:
    """The matched features' pixels on the path (F, 2) and on the sketch (None without a drawn sketch)."""
    pf = np.array([path_px[f.index] for f in path_features]).reshape(-1, 2)
    if sketch_px is None or not len(sketch_px):
        return pf, None
    return pf, np.array([sketch_px[min(f.index, len(sketch_px) - 1)] for f in sketch_features]).reshape(-1, 2)


def label_centers(path_px: np.ndarray, pf: np.ndarray, sketch_px: np.ndarray | None, sf: np.ndarray | None,
                  backdrop: np.ndarray | None = None, bounds: Sequence[float] | None = None
                  ) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
    """Where the path's and the sketch's feature labels go (one centre a labelled spot of ``g.marker_groups``), and
    every label's rectangle (x0, y0, x1, y1), the path's first. The last answer is kept: while the preview plays
    nothing it depends on moves, and each frame's overlays ask again."""
    from usdretime.viewer.labels import place_labels

    def raw(a: Any) -> Any:
        return None if a is None else np.ascontiguousarray(a, dtype=np.float64).tobytes()

    key = (raw(path_px), raw(pf), raw(sketch_px), raw(sf), raw(backdrop), None if bounds is None else tuple(bounds))
    if _LABELS_KEPT and _LABELS_KEPT[0] == key:
        return _LABELS_KEPT[1]
    sets = [(pf, -LABEL_SIDE)] + ([(sf, LABEL_SIDE)] if sf is not None else [])
    spots, sizes, pref, counts = [], [], [], []
    for centers, side in sets:
        at, labels = g.marker_groups(centers, MARKER_RADIUS, range(len(centers)))
        spots.append(at)
        sizes += [g.text_size(s, g.LABEL_HEIGHT) for s in labels]
        pref += [(0.0, side)] * len(labels)
        counts.append(len(labels))
    rings = np.concatenate([c for c, _ in sets]).reshape(-1, 2)
    blocks = [np.column_stack([rings - MARKER_RADIUS, rings + MARKER_RADIUS])]
    if backdrop is not None:
        blocks.append(np.asarray(backdrop, dtype=np.float64).reshape(-1, 4))
    lines = [path_px] + ([sketch_px] if sketch_px is not None else [])
    placed = place_labels(np.concatenate(spots).reshape(-1, 2), np.array(sizes).reshape(-1, 2), np.array(pref).reshape(-1, 2),
                          MARKER_RADIUS, lines, np.concatenate(blocks), bounds)
    half = np.array(sizes).reshape(-1, 2) / 2
    got = (placed[:counts[0]], placed[counts[0]:]), np.column_stack([placed - half, placed + half])
    _LABELS_KEPT[:] = [key, got]
    return got


_LABELS_KEPT: list = []  # label_centers' last (inputs, answer)


def place_sketch(sketch_xy: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray) -> np.ndarray:
    """Fit a sketch (any offset and scale) into the pixel box lo..hi keeping its aspect (the render command's stroke)."""
    xy = np.asarray(sketch_xy, dtype=np.float64)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, 1e-12)
    box = np.asarray(box_hi, dtype=np.float64) - np.asarray(box_lo, dtype=np.float64)
    s = float(np.min(box / span))
    centre = (np.asarray(box_lo) + np.asarray(box_hi)) / 2
    return (xy - (lo + hi) / 2) * s + centre


@frozen_dataclass
class Rect:
    """A pixel rectangle, origin bottom-left."""

    x: float
    y: float
    w: float
    h: float

    def tx(self, t: np.ndarray, t0: float, t1: float, pad: float = 28.0) -> np.ndarray:
        """Pixel x of times ``t`` on an axis from t0 (``pad`` in from the left) to t1 (``pad`` in from the right)."""
        span = (t1 - t0) or 1.0
        return self.x + pad + (np.asarray(t, dtype=np.float64) - t0) / span * (self.w - 2 * pad)

    def t_at(self, x: float, t0: float, t1: float, pad: float = 28.0) -> float:
        """The time at pixel x (``tx``'s inverse): where a press on the axis scrubs to."""
        return t0 + (float(x) - self.x - pad) / max(1.0, self.w - 2 * pad) * (t1 - t0)


def _ticks(xs: np.ndarray, y: float, half: float, width: float, rgba: g.Color) -> np.ndarray:
    xs = np.asarray(xs, dtype=np.float64)
    return g.rects(np.column_stack([xs - width / 2, np.full(len(xs), y - half)]), np.column_stack([xs + width / 2, np.full(len(xs), y + half)]), rgba)


TIMELINE_PAD = 44.0  # pixels left of the timeline's first frame: the rows' labels (OLD, NEW)
RULER = 18.0  # pixels: the frame ruler across the timeline's top


def nice_step(span: float, pixels: float, least: float = 44.0) -> float:
    """The frame step between numbered ticks: 1, 2, 5 × 10ⁿ, the smallest at least ``least`` pixels apart."""
    per_frame = pixels / max(span, 1e-9)
    for e in range(0, 9):
        for m in (1, 2, 5):
            step = m * 10.0 ** e
            if step * per_frame >= least:
                return step
    return 10.0 ** 9


def ruler_ticks(t0: float, t1: float, pixels: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Numbered frames, unnumbered (minor) frames, and the numbered step, for a ruler ``pixels`` wide over t0..t1."""
    step = nice_step(t1 - t0, pixels)
    major = np.arange(np.ceil(t0 / step) * step, t1 + 1e-9, step)
    per_frame = pixels / max(t1 - t0, 1e-9)
    minor_step = 1.0 if per_frame >= 5 else (step / 5 if step >= 5 else step)
    minor = np.arange(np.ceil(t0 / minor_step) * minor_step, t1 + 1e-9, minor_step)
    return major, minor, step


def timeline_row_ys(rect: Rect, other: bool = False) -> dict[str, float]:
    """The y (pixels, up) of the time slider's key rows: old and new, and ``other`` (the keys under the reading not in
    use of an uncertain start or end) below them when there is one."""
    below = rect.y + rect.h - RULER - rect.y  # the height under the ruler
    if not other:
        return {"old": rect.y + below * 0.68, "new": rect.y + below * 0.26}
    return {"old": rect.y + below * 0.78, "new": rect.y + below * 0.47, "other": rect.y + below * 0.16}


def timeline_rows(rect: Rect, old_keys: np.ndarray, new_keys: np.ndarray | None, now: float, t0: float, t1: float,
                  play: tuple[float, float] | None = None, other_keys: np.ndarray | None = None) -> np.ndarray:
    """The time slider as animators know it: a frame ruler with numbers, labelled rows of key ticks (OLD, the
    shot's; NEW, the take's; OTHER, the take's under the other reading of an uncertain start or end, when given),
    the playback range ``play`` brighter, and the playhead with its frame number."""
    pad = TIMELINE_PAD
    parts = [g.rects(np.array([[rect.x, rect.y]]), np.array([[rect.x + rect.w, rect.y + rect.h]]), PANEL)]
    top = rect.y + rect.h
    ruler_y = top - RULER
    ys = timeline_row_ys(rect, other_keys is not None)
    row_old, row_new = ys["old"], ys["new"]
    half = 5.0 if other_keys is None else 4.0  # three rows share the height two had
    x0, x1 = float(rect.tx(t0, t0, t1, pad)), float(rect.tx(t1, t0, t1, pad))
    if play is not None:
        a, b = (float(rect.tx(v, t0, t1, pad)) for v in play)
        parts.append(g.rects(np.array([[a, rect.y + 1]]), np.array([[b, ruler_y]]), (1.0, 1.0, 1.0, 0.05)))
    parts.append(g.rects(np.array([[x0, ruler_y - 0.5]]), np.array([[x1, ruler_y + 0.5]]), (*OLD[:3], 0.6)))
    major, minor, _ = ruler_ticks(t0, t1, x1 - x0)
    parts.append(_ticks(rect.tx(minor, t0, t1, pad), ruler_y + 2.0, 2.0, 1.0, (*OLD[:3], 0.55)))
    xm = rect.tx(major, t0, t1, pad)
    parts.append(_ticks(xm, ruler_y + 3.5, 3.5, 1.0, OLD))
    for x, f in zip(xm.tolist(), major.tolist()):
        parts.append(g.text(f"{f:.0f}", (x + 3, top - 5.5), 7.0, OLD, anchor="left"))
    rows = [(row_old, "old", OLD, old_keys), (row_new, "new", NEW, new_keys)]
    if other_keys is not None:
        rows.append((ys["other"], "other", OTHER, other_keys))
    for y, label, col, keys in rows:
        parts.append(g.text(label, (rect.x + 6, y), 7.0, col, anchor="left"))
        parts.append(g.rects(np.array([[x0, y - 0.5]]), np.array([[x1, y + 0.5]]), (*col[:3], 0.25)))
        if keys is not None:
            parts.append(_ticks(rect.tx(keys, t0, t1, pad), y, half, 2.0, col))
    x = float(rect.tx(now, t0, t1, pad))
    parts.append(g.rects(np.array([[x - 1.0, rect.y + 1]]), np.array([[x + 1.0, top - 1]]), NOW))
    label = f"{now:.0f}"
    w = len(label) * 4 * 1.6 + 6
    parts.append(g.rects(np.array([[x + 2, top - RULER + 1]]), np.array([[x + 2 + w, top - 1]]), (0.85, 0.3, 0.25, 1.0)))
    parts.append(g.text(label, (x + 5, top - RULER / 2), 8.0, (1, 1, 1, 1), anchor="left"))
    return g.concat(parts)


def speeds(path: Any, warp: Any | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Speed along the path (world units per frame) before and after: (t_old, v_old, t_new, v_new)."""
    t, p = path.times, path.positions
    dt = np.diff(t)
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.where(dt <= 0, 1.0, dt)
    tm = (t[:-1] + t[1:]) / 2
    if warp is None:
        return tm, v, None, None
    nt = np.asarray(warp(t), dtype=np.float64)
    ndt = np.diff(nt)
    vn = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.where(ndt <= 0, 1.0, ndt)
    return tm, v, (nt[:-1] + nt[1:]) / 2, vn


def _steps(t: np.ndarray, v: np.ndarray, t_edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A speed per dense interval as a staircase polyline (constant speed between samples)."""
    xs = np.repeat(t_edges, 2)[1:-1]
    ys = np.repeat(v, 2)
    return xs, ys


CHART_PAD = 64.0  # pixels at each end of the chart's time axis: the rows' labels
LEGEND = (("old timing", OLD), ("new timing", NEW))


@frozen_dataclass
class ChartGeometry:
    """Where the chart puts things: its time axis, the old and new key rows (what the hover read-out picks from)."""

    t0: float
    t1: float
    x_old: np.ndarray
    y_old: float
    x_new: np.ndarray | None
    y_new: float
    base: float  # the speed axis' zero
    top: float  # the speed axis' top (the fastest speed shown)


CHART_OUTLIER = 3.0  # the speed axis reaches this many times the new timing's upper quartile, never below the old's top


def speed_range(old: np.ndarray, new: np.ndarray | None) -> float:
    """The chart's speed axis top: the shot's own top speed, or more for the new timing, but not for its outliers
    (one key squeezed onto the next makes a speed far above the rest; it is clipped and said, not the scale)."""
    top = float(np.max(old)) if len(old) else 0.0
    if new is not None and len(new):
        top = max(top, min(float(np.max(new)), CHART_OUTLIER * float(np.percentile(new, 75))))
    return max(top, 1e-12)


def chart_geometry(rect: Rect, path: Any, timing: Any | None) -> ChartGeometry:
    """The chart's layout for ``path`` and ``timing``: one time axis for old and new keys."""
    old = path.key_times
    new = timing.new_key_times if timing is not None else None
    t0 = float(min(old[0], new[0] if new is not None else old[0]))
    t1 = float(max(old[-1], new[-1] if new is not None else old[-1]))
    top = rect.y + rect.h
    return ChartGeometry(t0, t1, rect.tx(old, t0, t1, CHART_PAD), top - 24, None if new is None else rect.tx(new, t0, t1, CHART_PAD),
                         top - 58, rect.y + 30, top - 84)


def chart_key_at(rect: Rect, path: Any, timing: Any | None, p: tuple[float, float], radius: float = 6.0) -> int | None:
    """The key whose old or new tick on the chart lies within ``radius`` pixels of ``p`` (y up), or None."""
    if not (rect.x <= p[0] <= rect.x + rect.w and rect.y <= p[1] <= rect.y + rect.h):
        return None
    cg = chart_geometry(rect, path, timing)
    best: tuple[float, int] | None = None
    for xs, y in ((cg.x_old, cg.y_old), (cg.x_new, cg.y_new)):
        if xs is None or abs(p[1] - y) > radius + 2:
            continue
        d = np.abs(xs - p[0])
        i = int(np.argmin(d))
        if d[i] <= radius and (best is None or d[i] < best[0]):
            best = (float(d[i]), i)
    return None if best is None else best[1]


def chart_rows(rect: Rect, path: Any, timing: Any | None, tcps: float = 24.0, hover: int | None = None,
               readings: tuple[np.ndarray, str, str] | None = None) -> np.ndarray:
    """The timing chart, read like a graph editor: old and new key ticks on one frame axis joined by lines, the
    speed along the path before and after (units/s) with its axis titles and scale, a legend; ``hover`` rings a key.
    ``readings``: an uncertain start or end's other key times (drawn as ghost ticks on the new row) and the words
    of the reading in use and of the other, which the legend says."""
    cg = chart_geometry(rect, path, timing)
    t0, t1, pad = cg.t0, cg.t1, CHART_PAD
    parts = [g.rects(np.array([[rect.x, rect.y]]), np.array([[rect.x + rect.w, rect.y + rect.h]]), PANEL)]
    xo = cg.x_old
    if cg.x_new is not None:
        parts.append(g.segments(np.column_stack([xo, np.full(len(xo), cg.y_old - 6)]),
                                np.column_stack([cg.x_new, np.full(len(cg.x_new), cg.y_new + 6)]), 1.0, (1, 1, 1, 0.28)))
        parts.append(_ticks(cg.x_new, cg.y_new, 6, 2.0, NEW))
        if readings is not None:  # the other reading's keys, as ghosts beside the new ones, on the same axis
            parts.append(_ticks(rect.tx(readings[0], t0, t1, pad), cg.y_new + 10, 3, 2.0, OTHER))
    parts.append(_ticks(xo, cg.y_old, 6, 2.0, OLD))
    parts.append(g.text("old keys", (rect.x + 6, cg.y_old), 7.0, OLD, anchor="left"))
    parts.append(g.text("new keys", (rect.x + 6, cg.y_new), 7.0, NEW, anchor="left"))
    if hover is not None:
        pts = [[xo[hover], cg.y_old]] + ([[cg.x_new[hover], cg.y_new]] if cg.x_new is not None else [])
        parts.append(g.rings(np.array(pts), 6.0, 8.0, NOW))
    # speed along the path, as staircases sharing one scale, in world units per second
    tm, v, tn, vn = speeds(path, timing.warp if timing is not None else None)
    v = v * tcps
    vn = vn * tcps if vn is not None else None
    vmax = speed_range(v, vn)
    base, top = cg.base, cg.top
    x0, x1 = float(rect.tx(t0, t0, t1, pad)), float(rect.tx(t1, t0, t1, pad))
    parts.append(g.rects(np.array([[x0, base - 0.5]]), np.array([[x1, base + 0.5]]), (*OLD[:3], 0.6)))  # frame axis
    parts.append(g.rects(np.array([[x0 - 0.5, base]]), np.array([[x0 + 0.5, top]]), (*OLD[:3], 0.6)))  # speed axis
    xs, ys = _steps(tm, v, path.times)
    parts.append(g.polyline(np.column_stack([rect.tx(xs, t0, t1, pad), base + ys / vmax * (top - base)]), 1.5, OLD))
    if vn is not None:
        xs2, ys2 = _steps(tn, vn, np.asarray(timing.warp(path.times)))
        parts.append(g.polyline(np.column_stack([rect.tx(xs2, t0, t1, pad), base + np.minimum(ys2, vmax) / vmax * (top - base)]), 2.0, NEW))
        if float(vn.max()) > vmax:  # an outlier of the take (a key squeezed onto the next) is clipped, and said
            parts.append(g.text(f"clipped: new speed peaks at {float(vn.max()):.3g}", (x1, top + 8), 7.0, NEW, anchor="right"))
    # axis titles and scales: frames along the bottom, speed up the left
    major, _, _ = ruler_ticks(t0, t1, x1 - x0)
    xm = rect.tx(major, t0, t1, pad)
    parts.append(_ticks(xm, base - 3, 3, 1.0, OLD))
    for x, f in zip(xm.tolist(), major.tolist()):
        parts.append(g.text(f"{f:.0f}", (x, base - 12), 7.0, OLD))
    parts.append(g.text("frame", (x1, base - 22), 7.0, OLD, anchor="right"))
    parts.append(g.text("speed (units/s)", (x0 + 6, top + 8), 7.0, OLD, anchor="left"))
    parts.append(g.text(f"{vmax:.3g}", (x0 - 4, top), 7.0, OLD, anchor="right"))
    parts.append(g.text("0", (x0 - 4, base), 7.0, OLD, anchor="right"))
    # the legend, beside the speed axis' title
    # with both readings the entries name them and sit closer, to fit the chart beside the panel (670 px at 1000 wide)
    legend = LEGEND if readings is None else (LEGEND[0], (readings[1], NEW), (f"E: {readings[2]}", OTHER))
    lx, y = x0 + (150 if readings is None else 100), top + 8
    for label, col in legend:
        parts.append(g.rects(np.array([[lx, y - 1.0]]), np.array([[lx + 18, y + 1.0]]), col))
        parts.append(g.text(label, (lx + 24, y), 7.0, col, anchor="left"))
        lx += 130.0 if readings is None else 24 + g.text_size(label, 7.0)[0] + 16
    return g.concat(parts)
