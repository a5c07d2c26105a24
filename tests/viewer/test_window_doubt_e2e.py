"""End to end under Xvfb: doubt in the viewer's words. A circle acted for a zig-zag matches, but retime's
self-check doubts it: the real window says so at once (the "checked" state and amber markers on screen, before
any S), in keys rather than CLI options, and S opens a confirm that writes nothing until Y.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from support import need
from usdretime.sketch import make_sketch, write_sketch

pytestmark = [pytest.mark.display, pytest.mark.slow]

AMBER = np.array([255, 184, 51])  # picture.DOUBT


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def test_a_doubtful_take_is_drawn_doubtful_at_once_and_s_asks_before_writing(viewer_window, display, tmp_path, make_zigzag_shot):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    shot = make_zigzag_shot(tmp_path / "zigzag.usda")
    th = np.linspace(0, 2 * np.pi, 400)
    write_sketch(tmp_path / "circle.json", make_sketch(np.arange(400) / 120.0, 3 * np.cos(th), 3 * np.sin(th)))
    png = tmp_path / "doubt.png"
    v = viewer_window([str(shot), "--target", "/World/Ball", "--sketch", str(tmp_path / "circle.json"), "--screenshot", str(png)],
                      tmp_path / "viewer.jsonl", display)
    v.wait(lambda e: e["event"] == "ready", "ready")
    e = v.wait(lambda e: e["event"] == "checked", "the self-check after the preview")
    assert e["doubtful"] and e["matched"] and e["message"].startswith("doubtful:")
    assert "try method peaks (M)" in e["message"] and "--" not in e["message"]  # the keys that fix it (the matcher that did not run), not CLI options
    markers = e["markers"]
    _xdo("mousemove", "200", "300")
    _xdo("key", "s")
    e = v.action("save")
    assert e["asking_doubt"] and "--" not in e["asking_doubt"] and e["passes"] == []
    assert not list(tmp_path.glob("*.retimed*.usda"))  # nothing written while it asks
    _xdo("key", "Escape")
    assert v.action("disarm")["asking_doubt"] is None
    _xdo("key", "q")
    assert v.action("quit")["asking_quit"]
    _xdo("key", "k")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    assert not list(tmp_path.glob("*.pass-*.usda"))
    from usdretime.viewer.png import read_png

    img = read_png(png)[:, :, :3].astype(int)
    h = img.shape[0]
    amber = [np.abs(img[max(0, int(h - y) - 9):int(h - y) + 10, max(0, int(x) - 9):int(x) + 10] - AMBER).sum(axis=2).min() < 60
             for _, _, x, y in markers]
    assert np.mean(amber) >= 0.8, f"{sum(amber)} of {len(markers)} markers drawn amber"
