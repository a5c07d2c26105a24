"""The GLFW pointer source under a real X server: XTest drives the pointer with logged send times."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usdretime.devices.pointer import PointerSource
from usdretime.devices.samples import StrokeRecorder, realtime_priority

pytestmark = pytest.mark.display
DRIVER = Path(__file__).with_name("xtest_driver.py")


def wait_mapped(src: PointerSource, timeout: float = 30.0) -> None:
    """Pump the window's events until the X server shows it mapped (viewable): the driver's pointer then lands on it."""
    import glfw
    from Xlib import X, display

    d = display.Display()
    try:
        win = d.create_resource_object("window", glfw.get_x11_window(src.window))
        deadline = time.monotonic() + timeout
        while win.get_attributes().map_state != X.IsViewable:
            assert time.monotonic() < deadline, f"the pointer window was not mapped within {timeout} s"
            src.pump(0.01)
        src.pump(0.01)  # the map and configure events reach GLFW: its window position is the server's
    finally:
        d.close()


def read_sent(log: Path, wx: int, wy: int) -> list[tuple[str, float, int, int, float]]:
    """The driver's log as (kind, send time, x, y in window pixels, time just before the send)."""
    sent = []
    for line in log.read_text().split("\n"):
        if line:
            kind, t, x, y, _, t_pre = line.split()
            sent.append((kind, float(t), int(x) - wx, int(y) - wy, float(t_pre)))
    return sent


def _capture(n: int, interval: float, tmp_path: Path) -> tuple[list, list[tuple[str, float, int, int, float]], PointerSource]:
    import glfw

    src = PointerSource(size=(700, 300))
    src.start()
    try:
        wait_mapped(src)
        wx, wy = glfw.get_window_pos(src.window)
        log = tmp_path / "sent.txt"
        driver = subprocess.Popen([sys.executable, str(DRIVER), str(wx + 50), str(wy + 150), str(n), str(interval), str(log)])
        was_rt = realtime_priority()  # best effort, as the driver: both ends punctual on a loaded machine
        samples = []
        try:
            deadline = time.monotonic() + 60
            while driver.poll() is None and time.monotonic() < deadline:
                src.pump(0.05)
                samples += src.drain()
            # the driver has exited after its last round trip: the server has sent every event; pump
            # until the release (the last one) is in
            deadline = time.monotonic() + 10
            while not (any(s.down for s in samples) and not samples[-1].down) and time.monotonic() < deadline:
                src.pump(0.01)
                samples += src.drain()
        finally:
            if was_rt:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        assert driver.wait(10) == 0
        return samples, read_sent(log, wx, wy), src
    finally:
        src.stop()


def test_pointer_stamps_follow_xtest_send_times(display: str, tmp_path: Path) -> None:
    samples, sent, src = _capture(400, 0.004, tmp_path)
    held_at = time.monotonic()
    h = src.extent[1]
    assert all(isinstance(s.x, float) and isinstance(s.y, float) for s in samples)
    # every motion sent while the button was down arrives once, at its position (y flipped), in order
    moves = [s for s in sent if s[0] == "motion"][1:]
    held = [s for s in samples if s.down]
    by_pos = {(s.x, s.y): s for s in held}
    missing = [(x, y) for _, _, x, y, _ in moves if (float(x), h - y) not in by_pos]
    assert not missing, f"{len(missing)} of {len(moves)} samples lost"
    got = [by_pos[(float(x), h - y)] for _, _, x, y, _ in moves]
    order = {(s.x, s.y): i for i, s in enumerate(held)}
    idx = [order[(float(x), h - y)] for _, _, x, y, _ in moves]
    assert idx == sorted(idx), "samples out of the order sent"
    stamps = np.array([s.t for s in got])
    assert np.all(np.diff(stamps) >= 0), "stamps go back in time"
    # on the senders' clock: no stamp before its event existed, none after this test held the samples (a wrong
    # clock or epoch fails one side); how many ms a stamp trails its send is bench/stamps.py's, beside the load
    pre = np.array([t_pre for *_, t_pre in moves])
    assert np.all(stamps >= pre), np.flatnonzero(stamps < pre)[:5]
    assert stamps.max() <= held_at, (stamps.max(), held_at)
    # one stroke, press to release
    rec = StrokeRecorder()
    rec.add(samples)
    assert len(rec.strokes) == 1 and len(rec.strokes[0]) >= len(moves)


def test_pointer_chains_an_existing_windows_callbacks(display: str) -> None:
    import glfw

    assert glfw.init()
    glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
    win = glfw.create_window(200, 100, "viewer", None, None)
    seen = []
    glfw.set_cursor_pos_callback(win, lambda w, x, y: seen.append((x, y)))
    src = PointerSource(window=win)
    src.start()
    assert src.extent == (200.0, 100.0)
    src._on_pos(win, 10.0, 30.0)  # what GLFW calls during poll_events
    [s] = src.drain()
    assert (s.x, s.y, s.down, s.source) == (10.0, 70.0, False, "mouse") and seen == [(10.0, 30.0)]
    src.stop()
    assert glfw.set_cursor_pos_callback(win, None) is not None  # the viewer's own callback is back
    glfw.destroy_window(win)
    glfw.terminate()


def test_a_left_press_the_gate_refuses_is_no_pen_down(display: str) -> None:
    import glfw

    assert glfw.init()
    glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
    win = glfw.create_window(200, 100, "viewer", None, None)
    armed = [False]
    src = PointerSource(window=win, gate=lambda mods: armed[0] and not mods & glfw.MOD_ALT)
    src.start()
    try:
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)  # not armed: a click, not a stroke
        assert not src.in_stroke
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        armed[0] = True
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, glfw.MOD_ALT)  # Alt-drag orbits
        assert not src.in_stroke
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, glfw.MOD_ALT)
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        assert src.in_stroke
        src._on_button(win, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        assert [s.down for s in src.drain()] == [False, False, False, False, True, False]
    finally:
        src.stop()
        glfw.destroy_window(win)
        glfw.terminate()


def test_the_pointer_binds_glfw_to_imgui_bundles_library_when_imported_first() -> None:
    code = (
        "from usdretime.devices.pointer import import_glfw; g = import_glfw(); "
        "from imgui_bundle import imgui; import glfw; "
        "libs = {l.split()[-1] for l in open('/proc/self/maps') if 'libglfw' in l}; "
        "print(g._glfw._name, len(libs))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout.split()
    assert "imgui_bundle" in out[0] and out[1] == "1"
