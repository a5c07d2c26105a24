"""End to end under Xvfb: `usdretime view` with no SHOT opens a chooser of the built-in shots in its window. The log
names every built-in shot with its row's rectangle, the screenshot shows each name's text inside its row, and a
click on a name (xdotool) opens that shot in the same window, as `usdretime view NAME` would."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from support import need
from usdretime import shots
from usdretime.viewer.png import read_png

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=10)


def _click(x: float, y: float) -> None:
    _xdo("mousemove", str(int(x)), str(int(y)))
    _xdo("mousemove", str(int(x) + 1), str(int(y)))  # a move imgui sees before the press (hover, then click)
    _xdo("click", "1")


def test_view_with_no_shot_lists_every_built_in_shot_and_draws_each_name_in_its_row(viewer_window, display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    png = tmp_path / "chooser.png"
    v = viewer_window(["--out", str(tmp_path), "--screenshot", str(png)], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "chooser", "the chooser")
    assert e["names"] == shots.all_names()
    assert set(e["rects"]) == set(shots.all_names())
    _xdo("key", "Escape")  # nothing picked: the chooser closes, nothing is built
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()[-2000:]
    assert not list(tmp_path.glob("*.usda"))
    assert not any(x["event"] == "ready" for x in v.events)
    img = read_png(png).astype(int)
    tops = [e["rects"][n][1] for n in e["names"]]
    assert tops == sorted(tops) and len(set(tops)) == len(tops)  # one row each, in the list's order
    for name in e["names"]:
        x, y, w, h = e["rects"][name]
        row = img[int(y):int(y + h), int(x):int(x + w)]
        light = int((row.min(axis=2) > 170).sum())
        assert light >= 6 * len(name), (name, light)  # the name's letters are drawn inside its row


@pytest.mark.parametrize("name", ["lyrics", "skinned"])
def test_a_click_on_a_name_in_the_chooser_opens_that_built_in_shot(viewer_window, display, tmp_path, name):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    v = viewer_window(["--out", str(tmp_path)], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "chooser", "the chooser")
    wx, wy = e["window_pos"]
    x, y, w, h = e["rects"][name]
    _click(wx + x + w / 2, wy + y + h / 2)
    assert v.wait(lambda e: e["event"] == "chosen", "the pick")["name"] == name
    ready = v.wait(lambda e: e["event"] == "ready", "the shot opened")
    m = shots.SHOTS.get(name) or shots.CHARACTERS[name]
    assert ready["target"] == m.TARGET and ready["joint"] == getattr(m, "JOINT", None)
    assert ready["view"] == m.VIEW
    assert ready["size"] == e["size"]  # the same window, the shot in it
    assert (tmp_path / f"{name}.usda").exists()  # built where `view NAME --out DIR` builds it
    _xdo("key", "q")  # nothing acted: Q quits without asking
    v.proc.wait(60)
    out = v.proc.stdout.read().decode()
    assert v.proc.returncode == 0 and f"the built-in shot {name} is {tmp_path / (name + '.usda')}" in out, out


def test_the_keyboard_picks_in_the_chooser_too(viewer_window, display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    v = viewer_window(["--out", str(tmp_path)], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "chooser", "the chooser")
    wx, wy = e["window_pos"]
    _xdo("mousemove", str(wx + 600), str(wy + 500))  # the pointer over the window (it has the focus), on no row
    _xdo("key", "Down", "Down", "Return")
    assert v.wait(lambda e: e["event"] == "chosen", "the pick")["name"] == shots.all_names()[2]
    assert v.wait(lambda e: e["event"] == "ready", "the shot opened")["target"] == shots.SHOTS[shots.all_names()[2]].TARGET


def test_frames_ends_the_chooser_with_nothing_picked_and_its_screenshot_written(viewer_window, display, tmp_path):
    png = tmp_path / "chooser.png"
    v = viewer_window(["--out", str(tmp_path), "--frames", "3", "--screenshot", str(png)], tmp_path / "viewer.jsonl", display)
    v.wait(lambda e: e["event"] == "chooser", "the chooser")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()[-2000:]
    assert read_png(png).shape[:2] == (640, 1000)
    assert not list(tmp_path.glob("*.usda"))


def test_the_chooser_without_a_display_is_one_line_and_status_1(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "usdretime.cli", "view", "--out", str(tmp_path)], env=env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot open a window" in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not list(tmp_path.iterdir())
