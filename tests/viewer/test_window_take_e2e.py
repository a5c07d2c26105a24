"""End to end under Xvfb: what a take is in the real viewer window, driven by xdotool.

A take is every instant from the press to the release: a mouse held still sends no events, and the
viewer samples its held position, so a take that ends on a rest lasts until the release and a shot that
ends on a hold gets that hold timed by it. Every drag in the view that does not start on a marker or a
handle is a take (no arming); a click still picks, and navigation is Alt+drag, the middle button and the wheel.
Every step waits on the state the viewer logs (``--log``), never on the clock.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom

from support import need

pytestmark = [pytest.mark.display, pytest.mark.slow]

H = 640  # the window's height (conftest.WINDOW): log pixels are y up, the screen's y down
TCPS = 24.0
KEYS = ((1, (0, 0, 0)), (13, (1, 1, 0)), (25, (2, 0, 0)), (37, (2, 0, 0)))  # a rise, a fall, then a half-second hold


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


@pytest.fixture
def xdotool():
    need(shutil.which("xdotool") is not None, "xdotool is not installed")


def ending_hold_shot(path: Path) -> Path:
    """/World/Dot rises and falls over a second (keys 1, 13, 25 at 24 fps), then holds still to key 37."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(TCPS)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(37)
    UsdGeom.Xform.Define(stage, "/World")
    op = UsdGeom.Xform.Define(stage, "/World/Dot").AddTranslateOp()
    for t, p in KEYS:
        op.Set(Gf.Vec3d(*p), t)
    stage.GetRootLayer().Save()
    return path


def _screen(px: list[float]) -> tuple[float, float]:
    return float(px[0]), float(H - px[1])


def act_path(path_px: list[list[float]], seconds: float, rate: float = 60.0) -> list[tuple[float, float, float]]:
    """Move the pointer along the path's pixels (y up) over ``seconds`` with the button held; the (send time, x, y) of each move."""
    pts = np.array([_screen(p) for p in path_px])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-9)
    steps = np.linspace(0.0, 1.0, int(seconds * rate) + 1)[1:]
    sends = []
    t0 = time.monotonic()
    for k, u in enumerate(steps, start=1):
        delay = t0 + k / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        x, y = np.interp(u, s, pts[:, 0]), np.interp(u, s, pts[:, 1])
        a = time.monotonic()
        _xdo("mousemove", str(int(round(x))), str(int(round(y))))
        sends.append(((a + time.monotonic()) / 2, float(x), float(y)))
    return sends


def test_a_mouse_held_still_before_the_release_is_sampled_to_the_release_and_times_the_ending_hold(
        viewer_window, display, xdotool, tmp_path):
    shot = ending_hold_shot(tmp_path / "hold.usda")
    v = viewer_window([str(shot), "--target", "/World/Dot", "--arm"], tmp_path / "viewer.jsonl", display)
    ready = v.wait(lambda e: e["event"] == "ready", "ready")
    assert ready["key_times"] == [k for k, _ in KEYS]
    path_px = ready["path_px"]
    _xdo("mousemove", *(str(int(round(c))) for c in _screen(path_px[0])))
    _xdo("mousedown", "1")
    t_press = time.monotonic()
    sends = act_path(path_px, 1.0)
    time.sleep(0.5)  # the acted hold: the mouse rests with the button held, and X sends nothing
    a = time.monotonic()
    _xdo("mouseup", "1")
    t_release = (a + time.monotonic()) / 2
    take = v.wait(lambda e: e["event"] == "take", "the take")
    stroke = np.array(take["stroke"])  # (t on the monotonic clock, x, y) of every sample of the take
    t_last_move = sends[-1][0]
    assert abs(stroke[-1, 0] - t_release) <= 0.05, (stroke[-1, 0] - t_release, "the take does not last to the release")
    resting = stroke[stroke[:, 0] > t_last_move + 0.02]
    assert len(resting) >= 10, f"only {len(resting)} samples while the mouse rested for 0.5 s"
    assert np.ptp(resting[:, 1:], axis=0).max() <= 1.0  # all where the pointer rests
    assert abs(stroke[0, 0] - t_press) <= 0.05  # and from the press
    assert take["ok"], take["error"]
    new = np.array(take["new_key_times"])
    acted_hold = (t_release - t_last_move) * TCPS  # frames the pointer rested before the release
    # the hold's last key is the release; the hold lasts as long as the rest (within two frames)
    assert abs(new[-1] - (new[0] + (stroke[-1, 0] - stroke[0, 0]) * TCPS)) <= 2.0, new
    assert abs((new[-1] - new[-2]) - acted_hold) <= 2.0, (new, acted_hold)
