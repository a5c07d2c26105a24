"""End to end under Xvfb: a layout that never hides a control. The real viewer window, driven by xdotool, logs
its fixed regions (view, side panel, chart, time slider, transport) and each control's rectangle; at 1000×640 and,
resized, at 1600×1000, no region overlaps another, every control lies inside its region, and the screenshot shows
each control's label inside its rectangle. Toggling the chart keeps the camera: the path stays where it was.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from support import need
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]

PANEL_CONTROLS = ("method [M]", "threshold [ ]", "save pass [S]", "remove newest pass [Ctrl+Del]", "undo [Ctrl+Z]", "redo [Ctrl+Shift+Z]", "chart [C]")
TRANSPORT_CONTROLS = ("|<", "<", "play", ">", ">|", "start", "end")


def _xdo(*args: str) -> str:
    return subprocess.run(["xdotool", *args], check=True, timeout=10, capture_output=True, text=True).stdout


def _events(log: Path) -> list[dict]:
    text = log.read_text() if log.exists() else ""
    return [json.loads(line) for line in text.splitlines()[: text.count("\n")]]


def _wait(log: Path, proc: subprocess.Popen, pred, what: str, after: int = 0, timeout: float = 60) -> tuple[int, dict]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        evs = _events(log)
        for i in range(after, len(evs)):
            if pred(evs[i]):
                return i + 1, evs[i]
        if proc.poll() is not None:
            raise AssertionError(f"viewer exited ({proc.returncode}) before {what}: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.02)
    raise AssertionError(f"no {what} within {timeout} s")


def _overlap(a, b) -> float:
    w = min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0])
    h = min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1])
    return max(0.0, w) * max(0.0, h)


def _inside(inner, outer) -> bool:
    return (inner[0] >= outer[0] - 0.5 and inner[1] >= outer[1] - 0.5 and inner[0] + inner[2] <= outer[0] + outer[2] + 0.5
            and inner[1] + inner[3] <= outer[1] + outer[3] + 0.5)


def _check_layout(e: dict, size: tuple[int, int]) -> None:
    regions = e["regions"]
    assert set(regions) == {"view", "panel", "chart", "timeline", "transport"}, regions
    names = sorted(regions)
    for i, a in enumerate(names):
        assert _inside(regions[a], (0, 0, *size)), (a, regions[a], size)
        for b in names[i + 1:]:
            assert _overlap(regions[a], regions[b]) == 0, (a, regions[a], b, regions[b])
    controls = e["controls"]
    for label in PANEL_CONTROLS:
        assert _inside(controls[label], regions["panel"]), (label, controls[label], regions["panel"])
    for label in TRANSPORT_CONTROLS:
        assert _inside(controls[label], regions["transport"]), (label, controls[label], regions["transport"])


def _labels_drawn(png: Path, controls: dict) -> None:
    """In the screenshot, every control's rectangle holds its label: light text pixels on the darker button."""
    from usdretime.viewer.png import read_png

    img = read_png(png)[:, :, :3].astype(int)
    for label in PANEL_CONTROLS + TRANSPORT_CONTROLS:
        x, y, w, h = (int(round(v)) for v in controls[label])
        inside = img[y + 2:y + h - 2, x + 2:x + w - 2]
        light = (inside.min(axis=2) > 170).sum()
        assert light >= 6, (label, light, controls[label])


def test_no_region_or_control_overlaps_at_1000x640_and_resized_to_1600x1000_and_the_chart_keeps_the_camera(display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, sketch_file = shots.build("ball", tmp_path)
    log, png = tmp_path / "viewer.jsonl", tmp_path / "shot.png"
    env = dict(os.environ, DISPLAY=display)
    proc = subprocess.Popen([sys.executable, "-m", "usdretime.cli", "view", str(info.file), "--sketch", str(sketch_file),
                             "--pos", "0,0", "--size", "1000x640", "--log", str(log), "--screenshot", str(png)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        seen, ready = _wait(log, proc, lambda e: e["event"] == "ready", "ready")
        _xdo("mousemove", "200", "300")
        _xdo("key", "c")  # the chart opens: the camera keeps its framing, the path stays put
        seen, e = _wait(log, proc, lambda e: e.get("name") == "chart", "the chart", seen)
        assert np.abs(np.array(e["path_px"]) - np.array(ready["path_px"])).max() < 0.5
        _xdo("key", "g")
        seen, e = _wait(log, proc, lambda e: e.get("name") == "ghost" and e["controls"], "a frame's controls", seen)
        _check_layout(e, (1000, 640))
        win = _xdo("search", "--name", "usdretime").split()[0]
        _xdo("windowsize", win, "1600", "1000")
        seen, _ = _wait(log, proc, lambda e: e["event"] == "resize" and e["size"] == [1600, 1000], "the resize", seen)
        for _ in range(3):  # a frame at the new size, then the controls it drew
            _xdo("key", "g")
            seen, e = _wait(log, proc, lambda e: e.get("name") == "ghost", "a frame at 1600x1000", seen)
        _check_layout(e, (1600, 1000))
        _xdo("key", "q")
        seen, _ = _wait(log, proc, lambda e: e.get("name") == "quit", "the quit question", seen)
        _xdo("key", "d")
        proc.wait(60)
        assert proc.returncode == 0, proc.stderr.read().decode()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    _labels_drawn(png, e["controls"])
