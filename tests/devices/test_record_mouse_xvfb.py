"""``usdretime record --device mouse`` end to end under Xvfb: its own window, a stroke driven by XTest with logged sends."""

from __future__ import annotations

import os
import re
import selectors
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usdretime.devices.samples import HOLD_PERIOD
from usdretime.sketch import read_sketch

pytestmark = pytest.mark.display
DRIVER = Path(__file__).with_name("xtest_driver.py")
POS, SIZE = (120, 90), (640, 360)


def _line(proc: subprocess.Popen, timeout: float) -> str:
    """The record command's first stderr line (it says where its window is), or fail without hanging."""
    sel = selectors.DefaultSelector()
    sel.register(proc.stderr, selectors.EVENT_READ)
    if not sel.select(timeout):
        raise AssertionError(f"usdretime record said nothing within {timeout} s")
    return proc.stderr.readline().decode()


@pytest.mark.slow
def test_record_mouse_writes_the_driven_stroke_with_its_send_times(display: str, tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    env = dict(os.environ, DISPLAY=display)
    proc = subprocess.Popen(
        [sys.executable, "-m", "usdretime.cli", "record", "--device", "mouse", "-o", str(out), "--wait", "20",
         "--pos", f"{POS[0]},{POS[1]}", "--size", f"{SIZE[0]}x{SIZE[1]}"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        said = _line(proc, 30)
        m = re.search(r"at (-?\d+),(-?\d+) size (\d+)x(\d+)", said)
        assert m, said
        wx, wy, w, h = map(int, m.groups())
        assert (wx, wy, w, h) == (*POS, *SIZE)
        log = tmp_path / "sent.txt"
        n = 300
        snap = tmp_path / "screen"
        driver = subprocess.run([sys.executable, str(DRIVER), str(wx + 40), str(wy + 200), str(n), "0.004", str(log), str(snap)],
                                env=env, timeout=60)
        assert driver.returncode == 0
        stdout, stderr = proc.communicate(timeout=30)
        assert proc.returncode == 0, stderr.decode()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    sk = read_sketch(out)
    assert f"recorded {len(sk.t)} samples" in stdout.decode()
    sent = [line.split() for line in log.read_text().splitlines() if line]
    # the stroke: the press and every motion while the button is held (the release ends it)
    held = [(float(t), int(x) - wx, int(y) - wy, float(pre)) for kind, t, x, y, _, pre in sent if kind in ("press", "motion")][1:]
    assert len(held) == n + 1
    # the driver moves a pixel a step; a sample of the pointer resting (before the release) repeats its place
    moved = np.r_[True, np.any(np.diff(sk.xy, axis=0) != 0, axis=1)]
    assert moved.sum() == n + 1
    scale = max(SIZE)  # positions / max(extent), y up
    want = np.array([(x / scale, (h - y) / scale) for _, x, y, _ in held])
    assert np.allclose(sk.xy[moved], want, atol=1e-12), np.abs(sk.xy[moved] - want).max()  # every move, in order, where it was sent
    read_at = time.monotonic()
    every = np.asarray(sk.t) + sk.info["t0_monotonic"]
    # the rest before the release is in the take, up to the release: its last sample is the release's own, or a
    # sample of the resting pointer at most HOLD_PERIOD before it (a release that soon after adds no sample)
    release = next(float(p) for kind, _t, _x, _y, _, p in sent if kind == "release")
    assert release - HOLD_PERIOD <= every[-1] <= read_at, (release, every[-1], read_at)
    assert len(sk.t) > n + 1, "the pointer resting before the release was not sampled"
    stamps = every[moved]
    pre = np.array([p for *_, p in held])
    assert np.all(np.diff(stamps) >= 0), "stamps go back in time"
    # one monotonic clock for all processes: no stamp before its event existed (the driver's clock before the
    # send), none after this test read the take (a wrong clock, epoch or t0 fails one side); how many ms a
    # stamp trails its send is bench/stamps.py's, beside the load
    assert np.all(stamps >= pre), np.flatnonzero(stamps < pre)[:5]
    assert stamps.max() <= read_at, (stamps.max(), read_at)
    _assert_the_window_showed_the_ink(snap, (wx, wy, w, h), [(x, y) for _, x, y, _ in held])


def _assert_the_window_showed_the_ink(snap: Path, window: tuple[int, int, int, int], stroke: list[tuple[int, int]]) -> None:
    """Before the press the window is bare paper; with the button held, ink lies on the stroke and nowhere else."""
    from usdretime.viewer.record_window import GROUND

    wx, wy, w, h = window
    before = np.load(snap.with_name(snap.name + ".before.npy"))[wy:wy + h, wx:wx + w].astype(int)
    held = np.load(snap.with_name(snap.name + ".held.npy"))[wy:wy + h, wx:wx + w].astype(int)
    paper = np.round(np.array(GROUND[:3]) * 255).astype(int)
    assert np.abs(before - paper).max() <= 2, "the window is not bare paper before the stroke"
    dark = np.abs(held - paper).sum(axis=2) > 120
    xs, ys = np.array(stroke).T  # window pixels, y down (as the screen is)
    assert dark[ys, xs].mean() >= 0.95, f"{(~dark[ys, xs]).sum()} of {len(xs)} stroke positions show no ink"
    on = np.argwhere(dark)  # (row, col) of every inked pixel
    near = np.zeros(dark.shape, dtype=bool)
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            near[np.clip(ys + dy, 0, h - 1), np.clip(xs + dx, 0, w - 1)] = True
    stray = [tuple(rc) for rc in on if not near[rc[0], rc[1]]]
    assert not stray, f"{len(stray)} inked pixels away from the stroke: {stray[:5]}"

