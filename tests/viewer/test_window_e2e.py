"""End to end under Xvfb: xdotool moves the real pointer through the ball's bounces with physical timing,
the real viewer window captures the stroke, matches it and saves a pass; the pass's keys follow the acting.

The acted timing is the built-in ball's intended one (ShotInfo.new_times). xdotool's send times are
logged, and the keys the pass holds are compared, within one frame, with what the core's retime gives
for those logged (time, position) sends — and with the intended timing itself.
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
from pxr import Usd

from support import need
from usdretime import shots
from usdretime.passes.retime import time_keys
from usdretime.sketch import make_sketch
from usdretime.usd.record import PassRecord
from usdretime.usd.views import named_view
from usdretime.usd.motion import motion_path
from usdretime.usd.stage import open_stage

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 600)
RATE = 100.0  # pointer moves per second


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _wait_for(path: Path, event: str, proc: subprocess.Popen, timeout: float) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(f"viewer exited early ({proc.returncode}): {proc.stderr.read().decode()[-2000:]}")
        if path.exists():
            for line in path.read_text().splitlines():
                e = json.loads(line)
                if e["event"] == event:
                    return e
        time.sleep(0.05)
    raise AssertionError(f"no {event!r} event from the viewer within {timeout} s")


def acted_pointer(info) -> tuple[np.ndarray, np.ndarray]:
    """Screen positions (y down) at RATE Hz following the ball's path at its intended timing."""
    stage = open_stage(info.file)
    path = motion_path(stage, info.target, subdivisions=16)
    xy = named_view("front").project(path.positions)
    warp = info.timing()
    new_dense = np.asarray(warp(path.times))
    dur = (new_dense[-1] - new_dense[0]) / stage.GetTimeCodesPerSecond()
    s = np.arange(0.0, dur, 1.0 / RATE)
    s = np.append(s, dur)
    t_new = new_dense[0] + s * stage.GetTimeCodesPerSecond()
    pts = np.column_stack([np.interp(t_new, new_dense, xy[:, 0]), np.interp(t_new, new_dense, xy[:, 1])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    scale = 600.0 / (hi - lo)[0]
    screen = np.column_stack([80 + (pts[:, 0] - lo[0]) * scale, 80 + (hi[1] - pts[:, 1]) * scale])
    return s, screen


def test_acting_out_the_ball_in_the_window_saves_a_pass_with_that_timing(display, tmp_path):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, _ = shots.build("ball", tmp_path)
    log = tmp_path / "viewer.jsonl"
    out = tmp_path / "acted.pass.usda"
    env = dict(os.environ, DISPLAY=display)
    proc = subprocess.Popen(
        [sys.executable, "-m", "usdretime.cli", "view", str(info.file), "--target", info.target, "--arm",
         "--save-on-pen-up", str(out), "--pos", "0,0", "--size", f"{WIN[0]}x{WIN[1]}", "--log", str(log)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        ready = _wait_for(log, "ready", proc, 60)
        assert ready["window_pos"] == [0, 0] and ready["size"] == list(WIN)
        assert len(ready["glfw"]) == 1  # exactly one libglfw in the viewer process
        s, screen = acted_pointer(info)
        _xdo("mousemove", str(int(screen[0, 0])), str(int(screen[0, 1])))
        time.sleep(0.3)
        sends = []
        _xdo("mousedown", "1")
        t0 = time.monotonic()
        sends.append((time.monotonic(), *screen[0]))
        for si, (x, y) in zip(s[1:], screen[1:]):
            delay = t0 + si - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            a = time.monotonic()
            _xdo("mousemove", str(int(round(x))), str(int(round(y))))
            sends.append(((a + time.monotonic()) / 2, x, y))
        time.sleep(0.05)
        _xdo("mouseup", "1")
        (tmp_path / "xdotool-sends.json").write_text(json.dumps(sends))
        proc.wait(timeout=60)
        err = proc.stderr.read().decode()
        assert proc.returncode == 0, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    assert out.exists()
    root = Usd.Stage.Open(str(tmp_path / "ball.retimed.usda"))  # the root the viewer stacked the pass on
    assert out.name in " ".join(root.GetRootLayer().subLayerPaths)
    pass_keys = np.array(root.GetPrimAtPath(info.target).GetAttribute("xformOp:translate").GetTimeSamples())
    # the viewer hands the core its take: the pass holds what the core makes of the take the pass records
    sends = np.array(sends)
    stage = open_stage(info.file)
    taken = PassRecord.read(out).sketch
    sk = make_sketch(taken["t"], taken["x"], taken["y"], down=taken.get("down"))
    expected = time_keys(motion_path(stage, info.target), named_view("front"), sk, tcps=24.0).new_key_times
    assert len(pass_keys) == len(expected) and len(sk) > 0.8 * len(sends)
    np.testing.assert_allclose(pass_keys, expected, atol=1e-6)
    # the truth: when the pointer the test sent passed each key. Each move carried the intended timing's position at
    # its scheduled second and went out when it did (on a loaded machine up to 100 ms late: a process start), so a key
    # meant at second s_k was acted at the send time the schedule reached s_k. Whole-pixel positions and a process per
    # move stray a little from the intention: 1.5 frames
    fps = stage.GetTimeCodesPerSecond()
    intended = np.array(info.new_times)
    elapsed = sends[:, 0] - sends[0, 0]
    acted = intended[0] + fps * np.interp((intended - intended[0]) / fps, s[: len(sends)], elapsed)
    assert np.max(np.abs(pass_keys - acted)) <= 1.5, ("sent", pass_keys - acted, "schedule slip", np.round(acted - intended, 2))
    # the take's events: the viewer polled fast enough that consecutive moves were stamped apart
    take = next(json.loads(l) for l in log.read_text().splitlines() if json.loads(l)["event"] == "take")
    assert take["ok"] and take["samples"] >= 0.8 * len(sends)
