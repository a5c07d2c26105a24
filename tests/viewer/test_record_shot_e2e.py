"""``usdretime record --shot`` end to end under Xvfb: the stroke is drawn over the target's path in the viewer.

The recording runs in the real viewer window (armed), driven by XTest: the window shows the shot's path
before the press and the stroke on top of it while the button is held, and the first stroke is written
as the sketch, every sample where it was sent, with the view it was drawn in and what was traced.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from support import need
from usdretime.devices.samples import HOLD_PERIOD
from usdretime.sketch import read_sketch

pytestmark = [pytest.mark.display, pytest.mark.slow]
DRIVER = Path(__file__).parents[1] / "devices" / "xtest_driver.py"
SIZE = (1000, 640)


def test_record_on_a_shot_draws_the_path_to_trace_and_writes_the_first_stroke(display: str, tmp_path: Path) -> None:
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    from usdretime.viewer.picture import STROKE

    env = dict(os.environ, DISPLAY=display)
    out = tmp_path / "traced.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "usdretime.cli", "record", "--shot", "ball", "--device", "mouse", "-o", str(out),
         "--pos", "0,0", "--size", f"{SIZE[0]}x{SIZE[1]}"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        # the window is up once X shows it; the viewer is armed from its first frame
        subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", "usdretime"], env=env,
                       check=True, timeout=60, capture_output=True)
        n, x0, y0 = 300, 100, 300
        snap = tmp_path / "screen"
        driver = subprocess.run([sys.executable, str(DRIVER), str(x0), str(y0), str(n), "0.004", str(tmp_path / "sent.txt"), str(snap)],
                                env=env, timeout=60)
        assert driver.returncode == 0
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    assert proc.returncode == 0, stderr.decode()
    said = stdout.decode()
    assert f"the built-in shot ball is {tmp_path / 'ball.usda'}" in said
    read_at = time.monotonic()
    sk = read_sketch(out)
    assert f"recorded {len(sk.t)} samples" in said and str(out) in said
    sent = [line.split() for line in (tmp_path / "sent.txt").read_text().splitlines() if line]
    held = [(int(x), int(y)) for kind, _, x, y, *_ in sent if kind in ("press", "motion")][1:]
    # the driver moves a pixel a step; a sample of the pointer resting (before the release) repeats its place
    moved = np.r_[True, np.any(np.diff(sk.xy, axis=0) != 0, axis=1)]
    assert moved.sum() == len(held) == n + 1
    want = np.array([(x / SIZE[0], (SIZE[1] - y) / SIZE[0]) for x, y in held])  # window pixels / max(extent), y up
    assert np.allclose(sk.xy[moved], want, atol=1e-12)
    # the take lasts to the release: its last sample is the release's own (stamped after the driver's clock read
    # before sending it), or a sample of the resting pointer at most HOLD_PERIOD before it; none after the read
    release = next(float(pre) for kind, _t, _x, _y, _, pre in sent if kind == "release")
    assert release - HOLD_PERIOD <= sk.t[-1] + sk.info["t0_monotonic"] <= read_at, (release, sk.t[-1] + sk.info["t0_monotonic"], read_at)
    assert sk.view == "front" and sk.info["device"] == "mouse" and sk.info["target"] == "/World/Ball"
    # the screen: the path (and its key dots) is there before the press; the stroke lies over it while held
    before = np.load(snap.with_name("screen.before.npy"))[: SIZE[1], : SIZE[0]].astype(int)
    after = np.load(snap.with_name("screen.held.npy"))[: SIZE[1], : SIZE[0]].astype(int)
    xs, ys = np.array(held).T
    pink = np.round(np.array(STROKE[:3]) * 255).astype(int)
    on_stroke = np.abs(after[ys, xs] - pink).sum(axis=1) < 90
    assert on_stroke.mean() >= 0.9, f"{(~on_stroke).sum()} of {len(xs)} stroke positions are not drawn as the stroke"
    assert not (np.abs(before[ys, xs] - pink).sum(axis=1) < 90).any(), "the stroke was on screen before the press"
    left = before[:, : SIZE[0] // 2]  # the path is framed left of the panel: its lines and dots are bright on the dark ground
    assert (left.sum(axis=2) > 450).sum() > 200, "no path drawn to trace"


def test_record_with_target_but_no_shot_is_a_usage_error(tmp_path: Path) -> None:
    from support import assert_one_line_error, run_cli

    run = run_cli("record", "--device", "mouse", "-o", "s.json", "--target", "/World/Ball", cwd=tmp_path)
    assert_one_line_error(run, 2, "--target and --joint need --shot")
    assert not (tmp_path / "s.json").exists()
