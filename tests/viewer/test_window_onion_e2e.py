"""End to end under Xvfb: the onion skin. In the real viewer window, driven by xdotool, O draws the group faintly at
the frames before and after the playhead: the built-in ball shows its red at more places than without it."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from support import need
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=10)


def _red(png: Path, view: list[float]) -> np.ndarray:
    """The view's pixels tinted by the ball's red (the ball, or a faint copy of it over the ground), as a mask."""
    from usdretime.viewer.png import read_png

    img = read_png(png)[:, :, :3].astype(int)
    x, y, w, h = (int(v) for v in view)
    r, g, b = (img[y:y + h, x:x + w, k] for k in range(3))
    return (r - g > 25) & (r - b > 20)


def _shown(tmp_path: Path, display: str, viewer_window, onion: bool) -> tuple[np.ndarray, dict]:
    info, _ = shots.build("ball", tmp_path)
    png = tmp_path / f"onion-{onion}.png"
    v = viewer_window([str(info.file), "--screenshot", str(png)], tmp_path / f"onion-{onion}.jsonl", display)
    v.wait(lambda e: e["event"] == "ready", "ready")
    _xdo("mousemove", "200", "300")
    _xdo("key", "--repeat", "12", "Right")  # into the shot, where there are frames on both sides
    e = v.wait(lambda e: e.get("name") == "step_fwd" and e["time"] >= 13, "the steps")
    if onion:
        _xdo("key", "o")
        e = v.action("onion")
    _xdo("key", "q")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    return _red(png, e["regions"]["view"]), e


def test_o_draws_the_onion_skin_around_the_playhead(viewer_window, display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    plain, e0 = _shown(tmp_path / "a", display, viewer_window, False)
    onion, e1 = _shown(tmp_path / "b", display, viewer_window, True)
    assert e0["onion"] == [] and len(e1["onion"]) == 6  # 3 frames before and 3 after
    assert e0["time"] == e1["time"] and plain.sum() > 100  # the same frame, the ball drawn
    assert (onion & ~plain).sum() > 50, "no faint copies around the ball"  # red where the ball was and will be
    assert (plain & ~onion).sum() <= 10  # and the ball itself where it was
