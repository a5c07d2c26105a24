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
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]

H = 640  # the window's height (conftest.WINDOW): log pixels are y up, the screen's y down
TCPS = 24.0
SANITY = 0.1  # seconds a stamp may trail its send on a loaded machine (the device tests' bound)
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
    v = viewer_window([str(shot), "--target", "/World/Dot"], tmp_path / "viewer.jsonl", display)
    ready = v.wait(lambda e: e["event"] == "ready", "ready")
    assert ready["key_times"] == [k for k, _ in KEYS]
    path_px = ready["path_px"]
    _xdo("mousemove", *(str(int(round(c))) for c in _screen(path_px[0])))
    pressed = (time.monotonic(), 0.0)
    _xdo("mousedown", "1")
    pressed = (pressed[0], time.monotonic())  # the press went out between these (xdotool is a process)
    sends = act_path(path_px, 1.0)
    time.sleep(0.5)  # the acted hold: the mouse rests with the button held, and X sends nothing
    released = (time.monotonic(), 0.0)
    _xdo("mouseup", "1")
    released = (released[0], time.monotonic())
    take = v.wait(lambda e: e["event"] == "take", "the take")
    stroke = np.array(take["stroke"])  # (t on the monotonic clock, x, y) of every sample of the take
    t_last_move = sends[-1][0]
    # the take lasts to the release: its last sample within 50 ms of the release as sent (and after it no later
    # than the suite's stamp bound, SANITY: on a loaded machine the viewer may dispatch an event tens of ms late)
    assert released[0] - 0.05 <= stroke[-1, 0] <= released[1] + SANITY, (stroke[-1, 0] - np.array(released), "not to the release")
    resting = stroke[stroke[:, 0] > t_last_move + 0.02]
    assert len(resting) >= 10, f"only {len(resting)} samples while the mouse rested for 0.5 s"
    assert np.ptp(resting[:, 1:], axis=0).max() <= 1.0  # all where the pointer rests
    assert pressed[0] - 0.05 <= stroke[0, 0] <= pressed[1] + SANITY  # and from the press
    assert take["ok"], take["error"]
    new = np.array(take["new_key_times"])
    acted_hold = (stroke[-1, 0] - t_last_move) * TCPS  # frames the pointer rested before the release
    # the hold's last key is the release (within two frames), and the hold is timed by the rest, not collapsed to
    # the last move (how exactly the engine reads where a rest begins is the timing's own, bounded elsewhere)
    assert abs(new[-1] - (new[0] + (stroke[-1, 0] - stroke[0, 0]) * TCPS)) <= 2.0, new
    assert acted_hold / 2 <= new[-1] - new[-2] <= acted_hold + 2.0, (new, acted_hold)


def _drag(points: list[tuple[int, int]], button: str = "1") -> None:
    _xdo("mousemove", *map(str, points[0]))
    _xdo("mousedown", button)
    for x, y in points[1:]:
        _xdo("mousemove", str(x), str(y))
    _xdo("mouseup", button)


def test_a_drag_without_arming_is_a_take_a_click_edits_a_marker_and_navigation_is_alt_middle_and_wheel(
        viewer_window, display, xdotool, tmp_path):
    info, sketch_file = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--sketch", str(sketch_file)], tmp_path / "viewer.jsonl", display)
    ready = v.wait(lambda e: e["event"] == "ready", "ready")
    assert ready["take"] and ready["matched"]
    # a click (no drag) on a marker of the path removes that feature, as before: no take
    marker = next(m for m in ready["markers"] if m[0] == "path" and m[1] == 1)
    n_path = sum(1 for m in ready["markers"] if m[0] == "path")
    _xdo("mousemove", str(int(round(marker[2]))), str(int(round(H - marker[3]))))
    _xdo("click", "1")
    e = v.action("remove_feature")
    assert sum(1 for m in e["markers"] if m[0] == "path") == n_path - 1
    # a press and drag in the view, with nothing armed, is a take (three bumps, left to right)
    bumps = [(120 + 12 * k, int(420 - 160 * abs(np.sin(k * np.pi / 13.3)))) for k in range(41)]
    _drag(bumps)
    e = v.action("take")
    take = v.wait(lambda e: e["event"] == "take", "the take of a drag")
    assert take["samples"] >= 30
    sk = np.array(e["sketch_px"])
    assert e["take"] and sk[:, 0].min() == pytest.approx(120, abs=2) and sk[:, 0].max() == pytest.approx(600, abs=2)
    # Alt+drag orbits, the middle button pans, the wheel zooms: none of them is a take
    _xdo("keydown", "alt")
    try:
        _drag([(300, 300), (330, 310), (360, 320)])
    finally:
        _xdo("keyup", "alt")
    orbit = v.wait(lambda e: e["event"] == "camera", "the Alt+drag's camera move")
    assert orbit["how"] == "orbit"
    _drag([(300, 300), (340, 300), (380, 300)], button="2")
    assert v.wait(lambda e: e["event"] == "camera", "the middle drag")["how"] == "pan"
    _xdo("click", "4")
    zoom = v.wait(lambda e: e["event"] == "camera", "the wheel")
    assert zoom["how"] == "scroll" and zoom["take"]
    takes = [x for x in v.events if x["event"] == "take"]
    assert len(takes) == 1  # only the plain drag was a take
    assert np.array(zoom["sketch_px"]).shape == sk.shape  # and it is the one on screen
