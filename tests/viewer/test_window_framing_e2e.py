"""End to end under Xvfb: the scene is framed in the space beside the panel, not under it.

The ball's path opens wholly left of the panel and centred in that space; F frames it there again once the
panel is drawn. The state is read from the viewer's --log, never waited for on the clock.
"""

from __future__ import annotations

import shutil
import subprocess
import time

import numpy as np
import pytest

from support import need
from usdretime import shots
from usdretime.viewer.ui import PANEL_WIDTH

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 640)  # conftest's WINDOW


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def test_the_path_is_framed_beside_the_panel_and_f_frames_it_there_again(display, tmp_path, viewer_window):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, _ = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file)], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "ready", "ready")
    px = np.array(e["path_px"])
    free = WIN[0] - PANEL_WIDTH  # the view: the window left of the side panel's region
    assert px[:, 0].max() < free - 4 and px[:, 0].min() > 4
    assert (px[:, 0].max() + px[:, 0].min()) / 2 == pytest.approx(free / 2, abs=2.0)
    _xdo("mousemove", "200", "300")
    _xdo("key", "g")
    e = v.action("ghost")
    deadline = time.monotonic() + 60  # bounded: a panel that never sizes fails the test, not the run
    while not e["panels"] or e["panels"][0][3] < 100:  # the panel's first frames size it
        assert time.monotonic() < deadline, ("the panel never sized", e["panels"])
        _xdo("key", "g")
        e = v.action("ghost")
    panel_x = e["panels"][0][0]
    _xdo("key", "f")
    px = np.array(v.action("frame")["path_px"])
    assert px[:, 0].max() < panel_x - 4
    assert (px[:, 0].max() + px[:, 0].min()) / 2 == pytest.approx(panel_x / 2, abs=2.0)
