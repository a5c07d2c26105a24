"""The viewer's pen stamps while a stroke is drawn.

The real viewer runs under Xvfb at 1280×720 on a built-in shot, armed, and the XTest driver of the
devices tests (python-xlib; each event's send time logged after its flush, plus a round trip) presses,
moves 300 times 4 ms apart and releases over the viewport. The take the viewer logs holds every
sample of the stroke with its stamp: none may be lost, positions are the window's (floats, y up),
in the order sent, and each stamp lies between the moment its event was handed to Xlib and a sanity
bound after its send, while the frames of the stroke are being drawn. (The millisecond figures,
median ≤ 1 ms and 99th percentile ≤ 4 ms, are measured by bench/stamps.py with the machine's load
beside them: on a loaded machine they measure the machine.) The screen, grabbed from the X server before the
press and while the button is still held, shows the stroke along the sent positions and the rest of
the picture unchanged — what the frames that draw only the stroke's new segments must keep.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import need

from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]
DRIVER = Path(__file__).parents[1] / "devices" / "xtest_driver.py"
POS, SIZE = (20, 30), (1280, 720)
N, INTERVAL = 300, 0.004


def _events(log: Path) -> list[dict]:
    if not log.exists():
        return []
    out = []
    for line in log.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:  # a line being written
            break
    return out


def _wait_for(log: Path, event: str, proc: subprocess.Popen, timeout: float) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for e in _events(log):
            if e["event"] == event:
                return e
        if proc.poll() is not None:
            raise AssertionError(f"viewer exited early ({proc.returncode}): {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.05)
    raise AssertionError(f"no {event!r} event from the viewer within {timeout} s")


def _add_backdrop(shot_file: Path, n: int) -> None:
    """A static n×n-quad grid behind the shot (2·n² triangles), so that a whole frame is slow to draw."""
    from pxr import Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(str(shot_file))
    up = UsdGeom.GetStageUpAxis(stage)
    u, v = np.meshgrid(np.linspace(-60.0, 60.0, n + 1), np.linspace(-60.0, 60.0, n + 1))
    depth = np.full(u.shape, -30.0)
    pts = np.stack([u, v, depth] if up == UsdGeom.Tokens.y else [u, depth, v], axis=-1).reshape(-1, 3)
    i = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].reshape(-1)
    quads = np.stack([i, i + 1, i + n + 2, i + n + 1], axis=1).reshape(-1)
    mesh = UsdGeom.Mesh.Define(stage, "/Backdrop")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(n * n, 4, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(quads.astype(np.int32)))
    stage.Save()


def _stamps(shot: str, display: str, tmp_path: Path, env_extra: dict | None = None, backdrop: int = 0) -> tuple[np.ndarray, list, dict, dict]:
    """(stamp − send per held event, the take's stroke, the viewer's log by event, the driven run) for one take."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    info, _ = shots.build(shot, tmp_path / shot)
    if backdrop:
        _add_backdrop(info.file, backdrop)
    log, out = tmp_path / "viewer.jsonl", tmp_path / "take.pass.usda"
    env = dict(os.environ, DISPLAY=display, **(env_extra or {}))
    proc = subprocess.Popen(
        [sys.executable, "-m", "usdretime.cli", "view", str(info.file), "--target", info.target, "--arm",
         "--save-on-pen-up", str(out), "--pos", f"{POS[0]},{POS[1]}", "--size", f"{SIZE[0]}x{SIZE[1]}", "--log", str(log)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        ready = _wait_for(log, "ready", proc, 90)
        wx, wy = ready["window_pos"]
        assert ready["size"] == list(SIZE)
        _wait_for(log, "back_buffer", proc, 60)  # the frame loop runs: the stroke starts on it
        sent_log = tmp_path / "sent.txt"
        x0, y0 = wx + 300, wy + 380  # over the viewport, clear of the panel on the right
        snap = tmp_path / "screen"
        driver = subprocess.run([sys.executable, str(DRIVER), str(x0), str(y0), str(N), str(INTERVAL), str(sent_log), str(snap)],
                                env=env, timeout=90)
        assert driver.returncode == 0
        take = _wait_for(log, "take", proc, 60)
        proc.wait(timeout=60)  # --save-on-pen-up quits after the preview (a take that does not match exits 1)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    events = {e["event"]: e for e in _events(log)}
    sent = [line.split() for line in sent_log.read_text().splitlines() if line]
    # the stroke: the press and every motion while the button is held, in window pixels, y up
    held = [(float(t), float(int(x) - wx), float(SIZE[1] - (int(y) - wy))) for kind, t, x, y, _, _ in sent if kind in ("press", "motion")][1:]
    pre = np.array([float(r[5]) for r in sent if r[0] in ("press", "motion")][1:])
    assert len(held) == N + 1
    stroke = take["stroke"]
    by_pos = {}
    for t, x, y in stroke:
        by_pos.setdefault((x, y), t)
    missing = [(x, y) for _, x, y in held if (x, y) not in by_pos]
    assert not missing, f"{len(missing)} of {len(held)} samples lost: {missing[:5]}"
    moved = [q for k, q in enumerate(stroke) if k == 0 or q[1:] != stroke[k - 1][1:]]  # a sample of the pointer at rest repeats its place
    assert len(moved) == len(held), (len(moved), len(held))
    err = np.array([by_pos[(x, y)] - t for t, x, y in held])
    lag = np.array([float(r[4]) - float(r[1]) for r in sent if r[0] in ("press", "motion")][1:])
    run = {"held": held, "window": (wx, wy), "lag": lag, "pre": pre - np.array([t for t, _, _ in held]), "order": [list(by_pos).index((x, y)) for _, x, y in held],
           "before": np.load(f"{snap}.before.npy"), "during": np.load(f"{snap}.held.npy")}
    return err, stroke, events, run


def _report(shot: str, err: np.ndarray, events: dict, lag: np.ndarray) -> str:
    a = np.abs(err) * 1e3
    sf = events.get("stroke_frames", {})
    frames = np.array(sf.get("seconds", []))
    f = frames * 1e3 if len(frames) else np.zeros(1)
    whole = np.median(sf["whole_before"]) * 1e3 if sf.get("whole_before") else float("nan")
    return (f"viewer stamps on {shot}: {len(a)} samples, |error| median {np.median(a):.3f} ms, p90 {np.percentile(a, 90):.3f}, "
            f"p99 {np.percentile(a, 99):.3f}, max {a.max():.3f}; X server's own lag p99 {np.percentile(lag, 99) * 1e3:.3f} ms; "
            f"stroke frames {len(frames)} ({sf.get('incremental', 0)} drew only new segments), "
            f"median {np.median(f):.2f} ms, p95 {np.percentile(f, 95):.2f} ms (whole frames before it {whole:.1f} ms); "
            f"load {os.getloadavg()[0]:.1f}")


# How many ms a stamp trails its send, and how slow the heavy shot's whole frames are, are bench/stamps.py's
# (with the load beside them): on a busy 2-core machine they judge the machine. Here the stamps are held
# by order on the senders' clock, which still catches a wrong clock or epoch.
HEAVY = 700  # backdrop quads a side: ~1M triangles, whole frames of 30-40 ms on llvmpipe


@pytest.mark.parametrize("shot, backdrop", [("ball", 0), ("character", 0), ("ball", HEAVY)])
def test_viewer_stamps_follow_the_sends_while_the_stroke_is_drawn(shot: str, backdrop: int, display: str, tmp_path: Path) -> None:
    err, stroke, events, run = _stamps(shot, display, tmp_path, backdrop=backdrop)
    read_at = time.monotonic()
    print(_report(f"{shot}{f' + {2 * backdrop**2} backdrop triangles' if backdrop else ''}", err, events, run["lag"]))
    assert all(isinstance(x, float) and isinstance(y, float) for _, x, y in stroke)
    assert run["order"] == sorted(run["order"]), "samples out of the order sent"
    assert np.all(np.diff(err + np.array([t for t, _, _ in run["held"]])) >= 0), "stamps go back in time"
    assert np.all(err >= run["pre"]), "a stamp before its event was sent"
    stamps = err + np.array([t for t, _, _ in run["held"]])
    assert stamps.max() <= read_at, "a stamp after this test read the take"
    frames = events["stroke_frames"]["seconds"]
    assert len(frames) >= 5  # the stroke was drawn while the pen was down (1.2 s of it), not only after pen-up
    if backdrop:
        assert events["stroke_frames"]["whole_before"], "no whole frame of the heavy shot was drawn before the stroke"


STROKE_RGB = np.array([244, 103, 152])  # picture.STROKE at its alpha over the background


def _stroke_mask(held: list, window: tuple[int, int], shape: tuple[int, int], radius: int) -> np.ndarray:
    """Screen pixels within ``radius`` of a sent position (window pixels, y up)."""
    m = np.zeros(shape, dtype=bool)
    for _, x, y in held:
        sx, sy = int(window[0] + x), int(window[1] + SIZE[1] - y)
        m[max(0, sy - radius) : sy + radius + 1, max(0, sx - radius) : sx + radius + 1] = True
    return m


def test_viewer_shows_the_stroke_over_the_unchanged_picture_while_the_pen_is_down(display: str, tmp_path: Path) -> None:
    _, _, events, run = _stamps("ball", display, tmp_path)
    before, during, (wx, wy) = run["before"].astype(int), run["during"].astype(int), run["window"]
    near = lambda img, x, y: np.abs(img[y - 1 : y + 2, x - 1 : x + 2] - STROKE_RGB).max(axis=2).min()  # noqa: E731
    on = [near(during, int(wx + x), int(wy + SIZE[1] - y)) for _, x, y in run["held"]]
    was = [near(before, int(wx + x), int(wy + SIZE[1] - y)) for _, x, y in run["held"]]
    assert np.mean(np.array(on) <= 16) >= 0.98, np.percentile(on, [50, 90, 99])  # the stroke is on screen everywhere it went
    assert np.mean(np.array(was) <= 16) <= 0.05  # and was not before the press
    window = np.zeros(before.shape[:2], dtype=bool)
    window[wy : wy + SIZE[1], wx : wx + SIZE[0]] = True
    away = window & ~_stroke_mask(run["held"], (wx, wy), before.shape[:2], 12)
    same = np.all(before[away] == during[away], axis=1)
    assert same.mean() >= 0.999, f"{(~same).sum()} pixels away from the stroke changed while it was drawn"
    renderer = events["ready"]["renderer"]
    need("llvmpipe" in renderer, f"a swap that keeps the back buffer is Mesa llvmpipe's (CI's renderer); this is {renderer}")
    # Mesa's software rasterizer keeps the back buffer: the stroke's frames draw only what is new
    assert events["back_buffer"]["kept"] is True
    sf = events["stroke_frames"]
    assert sf["incremental"] >= 0.8 * len(sf["seconds"]), sf
