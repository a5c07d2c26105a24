"""End to end under Xvfb: the time slider as animators know it, in the real window.

A drag along the slider scrubs to the frame under the pointer (where the ruler numbers it), the controls at
its right end rewind, and the keys step, go to the end and play. Every step waits on the state the viewer logs, never on the clock.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from support import need
from usdretime import shots
from usdretime.viewer.frame import TIMELINE_CONTROLS, TIMELINE_HEIGHT, Layout
from usdretime.viewer.picture import TIMELINE_PAD, ruler_ticks

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 640)  # conftest's WINDOW


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _x_of(t: float, t0: float, t1: float) -> int:
    """Window pixel x of frame t on the slider, computed from the layout the viewer uses."""
    return int(round(float(Layout(WIN, timeline=True).timeline_track().tx(t, t0, t1, TIMELINE_PAD))))


def test_the_ruler_numbers_round_frames_no_closer_than_its_labels_need():
    major, minor, step = ruler_ticks(1.0, 127.0, 612.0)
    assert step == 10.0 and major[0] == 10.0 and major[-1] == 120.0  # ~4.9 px a frame: a number every 10
    assert np.all(np.diff(minor) == 2.0)  # too tight for a tick every frame: every 2
    major, minor, step = ruler_ticks(1.0, 24.0, 900.0)
    assert step == 2.0 and np.all(np.diff(minor) == 1.0)  # room for a tick on every frame


def test_dragging_the_time_slider_scrubs_and_its_buttons_step_play_and_hold_the_range(display, tmp_path, viewer_window):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, sketch = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file)], tmp_path / "viewer.jsonl", display)
    ready = v.wait(lambda e: e["event"] == "ready", "ready")
    t0, t1 = ready["play_range"][0], max(ready["play_range"][1], ready["key_times"][-1])
    y = WIN[1] - TIMELINE_HEIGHT // 2 + 8  # the slider's rows, below its ruler
    _xdo("mousemove", str(_x_of(20, t0, t1)), str(y))
    _xdo("mousedown", "1")
    _xdo("mousemove", str(_x_of(45, t0, t1)), str(y))
    _xdo("mousemove", str(_x_of(70, t0, t1)), str(y))
    _xdo("mouseup", "1")
    e = v.wait(lambda e: e["event"] == "scrub", "the scrub's end")
    assert e["time"] == pytest.approx(70, abs=0.6) and not e["playing"]  # the frame under the pointer, not the press's
    _xdo("mousemove", "300", "200")
    _xdo("key", "Right")
    assert v.action("step_fwd")["time"] == pytest.approx(e["time"] + 1)
    _xdo("key", "End")
    assert v.action("to_end")["time"] == pytest.approx(ready["play_range"][1])
    # the first of the controls at the slider's right end: back to the start
    _xdo("mousemove", str(WIN[0] - TIMELINE_CONTROLS + 14), str(WIN[1] - TIMELINE_HEIGHT + 14), "click", "1")
    e = v.action("rewind")
    assert e["time"] == pytest.approx(ready["play_range"][0])
    _xdo("mousemove", "300", "200")
    _xdo("key", "space")
    assert v.action("play")["playing"]
