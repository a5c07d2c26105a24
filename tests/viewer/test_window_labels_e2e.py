"""End to end under Xvfb: the lyrics shot's feature labels sit clear of its word bars. The real viewer window opens
the built-in lyrics shot with its sketch, logs every label's rectangle and the backdrop's (the word bars), and its
screenshot shows no bar pixel inside any label's rectangle, while the bars are drawn where the log says."""

from __future__ import annotations

import numpy as np
import pytest


from usdretime import shots
from usdretime.shots import lyrics
from usdretime.viewer.png import read_png

pytestmark = [pytest.mark.display, pytest.mark.slow]
WINDOW = (1000, 640)  # the window size the viewer_window fixture opens


def _bar_pixels(img: np.ndarray) -> np.ndarray:
    """Where the word bars' light grey is (the labels are green, the ticks darker, the path blue)."""
    c = img.astype(int)
    return (c.min(axis=2) >= 175) & (c.max(axis=2) - c.min(axis=2) <= 20)


def _rows_cols(rect: list[float]) -> tuple[slice, slice]:
    """A log rectangle (x0, y0, x1, y1, y up) as the screenshot's rows and columns (y down)."""
    x0, y0, x1, y1 = rect
    return slice(int(np.floor(WINDOW[1] - y1)), int(np.ceil(WINDOW[1] - y0))), slice(int(np.floor(x0)), int(np.ceil(x1)))


def test_no_feature_label_of_the_lyrics_shot_overlaps_a_word_bar(viewer_window, display, tmp_path):
    info, sketch = shots.build("lyrics", tmp_path)
    png = tmp_path / "lyrics.png"
    v = viewer_window([str(info.file), "--sketch", str(sketch), "--frames", "20", "--screenshot", str(png)],
                      tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "labels", "the labels' rectangles")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()[-2000:]
    rects, bars = np.array(e["rects"]), np.array(e["backdrop"])
    assert len(bars) == len(lyrics.LINE.split())  # one bar a word: the backdrop is the words, not the cursor
    assert len(rects) >= 2 * 9  # path and sketch labels, at least one a word
    for r in rects:
        w = np.minimum(r[2], bars[:, 2]) - np.maximum(r[0], bars[:, 0])
        h = np.minimum(r[3], bars[:, 3]) - np.maximum(r[1], bars[:, 1])
        assert not ((w > 0) & (h > 0)).any(), (r, bars[(w > 0) & (h > 0)])
    img = read_png(png)
    grey = _bar_pixels(img)
    for b in bars:
        rows, cols = _rows_cols(b)
        assert grey[rows, cols].mean() > 0.5, b  # the bars are drawn where the log puts them
    for r in rects:
        rows, cols = _rows_cols(r)
        assert not grey[rows, cols].any(), (r, int(grey[rows, cols].sum()))
