"""End to end under Xvfb: a skinned character looks like one. In the real viewer window, driven by xdotool, the
built-in skinned walk's mesh is deformed by UsdSkel's skinning at the time shown: its pixels at the playback's start
and at its end differ where the legs swing, and the panel names the joint acted out.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from support import need

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _mesh_pixels(png: Path, view: list[float]) -> np.ndarray:
    """The view region's pixels of the body's blue (lit between 0.25 and 0.75 of its display colour), as a mask."""
    from usdretime.viewer.png import read_png

    img = read_png(png)[:, :, :3].astype(int)
    x, y, w, h = (int(v) for v in view)
    r, g, b = (img[y:y + h, x:x + w, k] for k in range(3))
    return (b > 110) & (b - r > 45) & (b - g > 30) & (g < 150)


def _shown_at(key: str, tmp_path: Path, display: str, viewer_window, name: str) -> tuple[np.ndarray, dict]:
    png = tmp_path / f"{name}.png"
    v = viewer_window(["skinned", "--out", str(tmp_path), "--screenshot", str(png)], tmp_path / f"{name}.jsonl", display)
    v.wait(lambda e: e["event"] == "ready", "ready")
    _xdo("mousemove", "200", "300")
    _xdo("key", key)
    e = v.action({"Home": "rewind", "End": "to_end"}[key])
    _xdo("key", "q")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    return _mesh_pixels(png, e["regions"]["view"]), e


def test_the_skinned_mesh_deforms_with_the_time_shown(viewer_window, display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    start, e0 = _shown_at("Home", tmp_path, display, viewer_window, "start")
    end, e1 = _shown_at("End", tmp_path, display, viewer_window, "end")
    assert e0["time"] != e1["time"] and e0["joint"] == "LeftFoot"
    assert start.sum() > 3000 and end.sum() > 3000  # the body is drawn at both times
    moved = (start ^ end).sum()
    assert moved > 0.1 * start.sum(), (moved, start.sum())  # the legs swing: the mesh is not in its bind pose
