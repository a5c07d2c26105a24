"""End to end under Xvfb: the real viewer window driven by xdotool never loses work.

Ctrl+Z leaves a pass the CLI wrote on disk; removing a pass asks; a take survives a view change and an
orbit; Q with a take asks; a root that holds passes opens showing its timing and S stacks exactly what
``retime --onto`` stacks; a press on the panel changes no marker; a take drawn in the window moves with
the path when the camera zooms or the chart opens. Every step waits on the state the viewer logs
(``--log``: one JSON line per action), never on the clock.
"""

from __future__ import annotations

import dataclasses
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
from usdretime.cli import main as cli_main
from usdretime.sketch import read_sketch, write_sketch

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 640)


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _keys(root: Path, prim: str) -> list[float]:
    stage = Usd.Stage.Open(str(root))
    return list(stage.GetPrimAtPath(prim).GetAttribute("xformOp:translate").GetTimeSamples())


@pytest.fixture
def xdotool():
    need(shutil.which("xdotool") is not None, "xdotool is not installed")


def _ball_with_a_cli_pass(tmp_path: Path):
    """The ball, a pass over it written by `usdretime retime`, and a second, slower-then-faster take to view."""
    info, sketch_file = shots.build("ball", tmp_path)
    assert cli_main(["retime", str(info.file), "--target", info.target, "--sketch", str(sketch_file),
                     "-o", str(tmp_path / "ball.pass.usda")]) == 0
    sk = read_sketch(sketch_file)
    u = (sk.t - sk.t[0]) / (sk.t[-1] - sk.t[0])
    second = dataclasses.replace(sk, t=sk.t[0] + (sk.t[-1] - sk.t[0]) * u ** 1.3)
    write_sketch(tmp_path / "second.json", second)
    return info, tmp_path / "second.json"


def test_ctrl_z_keeps_a_cli_pass_a_take_survives_view_changes_q_asks_and_s_stacks_as_retime_onto(viewer_window, display, xdotool, tmp_path):
    info, second = _ball_with_a_cli_pass(tmp_path)
    cli_pass, root = tmp_path / "ball.pass.usda", tmp_path / "ball.retimed.usda"
    onto = tmp_path / "onto"  # the same files, for `retime --onto` to stack the same take on
    onto.mkdir()
    for f in ("ball.usda", "ball.pass.usda", "ball.retimed.usda", "second.json"):
        shutil.copy(tmp_path / f, onto / f)
    v = viewer_window([str(info.file), "--sketch", str(second)], tmp_path / "viewer.jsonl", display)
    try:
        ready = v.wait(lambda e: e["event"] == "ready", "ready")
        assert [p[0] for p in ready["passes"]] == [1]
        assert ready["key_times"] == pytest.approx(_keys(root, info.target))  # the root's timing, not the shot's
        assert ready["key_times"] != pytest.approx(_keys(info.file, info.target))
        assert ready["take"] and ready["unsaved"]
        _xdo("mousemove", "200", "300")  # the pointer over the window gives it the keyboard (no window manager)
        _xdo("key", "ctrl+z")
        e = v.action("undo")
        assert cli_pass.exists() and [p[0] for p in e["passes"]] == [1] and e["take"]
        _xdo("key", "ctrl+Delete")
        e = v.action("remove_pass")
        assert e["asking_remove"] and "stays on disk" in e["message"]
        _xdo("key", "Escape")
        e = v.action("disarm")
        assert not e["asking_remove"] and [p[0] for p in e["passes"]] == [1] and cli_pass.exists()
        _xdo("key", "2")
        e = v.action("view_side")
        assert e["view"] == "side" and e["take"] and e["matched"]  # the take stays, matched in its own view
        _xdo("mousedown", "3")
        _xdo("mousemove", "260", "320")
        _xdo("mouseup", "3")
        e = v.wait(lambda e: e["event"] == "camera" and e["how"] == "orbit", "the orbit's end")
        assert e["take"] and e["matched"]
        _xdo("key", "q")
        e = v.action("quit")
        assert e["asking_quit"] and not e["quit"]
        _xdo("key", "Escape")
        assert not v.action("disarm")["asking_quit"]
        _xdo("key", "s")
        e = v.action("save")
        assert [p[0] for p in e["passes"]] == [1, 2] and not e["take"]
        saved = Path(e["passes"][-1][1])
        assert saved.name == "ball.retimed.pass-002.usda" and saved.exists()
        _xdo("key", "q")  # nothing unsaved now: quits at once
        v.proc.wait(60)
        out = v.proc.stdout.read().decode()
        assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    finally:
        v.close()
    assert f"saved {saved}" in out  # where the work went, said on quit
    assert cli_pass.exists()
    assert cli_main(["retime", str(onto / "ball.retimed.usda"), "--onto", "--target", info.target,
                     "--sketch", str(onto / "second.json")]) == 0
    assert (onto / saved.name).exists()  # the same file naming
    ours, theirs = _keys(root, info.target), _keys(onto / "ball.retimed.usda", info.target)
    assert len(ours) == len(theirs) and np.allclose(ours, theirs, atol=1e-9)  # the same warp


def test_the_panel_stays_in_its_region_when_dragged_and_a_press_on_it_changes_no_marker(viewer_window, display, xdotool, tmp_path):
    info, sketch_file = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--sketch", str(sketch_file)], tmp_path / "viewer.jsonl", display)
    try:
        v.wait(lambda e: e["event"] == "ready", "ready")
        _xdo("mousemove", "200", "300")
        _xdo("key", "g")  # any action: its log line carries the panels' rects as last drawn
        e = v.action("ghost")
        deadline = time.monotonic() + 60  # every loop here is bounded: a viewer that never gets there fails, not hangs
        while not e["panels"] or e["panels"][0][3] < 100:  # its first frames size it
            assert time.monotonic() < deadline, ("the panel never sized", e["panels"])
            _xdo("key", "g")
            e = v.action("ghost")
        px, py, pw, ph = e["panels"][0]
        assert [px, py, pw, ph] == e["regions"]["panel"]  # the panel is its region
        # drag the panel by its title bar over the view: it stays where it is
        _xdo("mousemove", str(int(px + 60)), str(int(py + 8)))
        _xdo("mousedown", "1")
        for dx, dy in ((-100, 40), (-200, 80), (-300, 120), (-400, 150)):
            _xdo("mousemove", str(int(px + 60 + dx)), str(int(py + 8 + dy)))
            _xdo("key", "g")  # a frame between each step, so imgui sees the drag as a drag
            v.action("ghost")
        _xdo("mouseup", "1")
        _xdo("mousemove", "20", "20")
        for _ in range(3):
            _xdo("key", "g")
            after = v.action("ghost")
        assert after["panels"][0] == [px, py, pw, ph] and after["markers"] == e["markers"]
        # arrive and press at once inside the panel, as a pen does (imgui has not seen the pointer hover it), and drag
        x, y = int(px + pw / 2), int(py + ph - 40)
        _xdo("mousemove", str(x), str(y), "mousedown", "1")
        for k in range(1, 6):
            _xdo("mousemove", str(x - 40 * k), str(y - 10 * k))
        _xdo("mouseup", "1")
        v.wait(lambda e: e["event"] == "panel_press", "the press on the panel")
        _xdo("mousemove", "200", "300")
        _xdo("key", "g")
        after = v.action("ghost")
        assert after["markers"] == e["markers"]
        assert not any(x["event"] in ("take",) or (x["event"] == "action" and x["name"] in ("remove_feature", "target", "take"))
                       for x in v.events)
    finally:
        v.close()


def _similarity(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """Scale s and offset o with b ≈ s·a + o (least squares): how the camera moved the path on screen."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    s = float(np.sum((a - ca) * (b - cb)) / np.sum((a - ca) ** 2))
    return s, cb - s * ca


def test_a_take_drawn_in_the_window_moves_with_the_path_when_the_camera_zooms_and_the_chart_opens(viewer_window, display, xdotool, tmp_path):
    info, _ = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--arm"], tmp_path / "viewer.jsonl", display)
    try:
        v.wait(lambda e: e["event"] == "ready", "ready")
        _xdo("mousemove", "120", "420")
        _xdo("mousedown", "1")
        for k in range(1, 41):  # three bumps left to right
            _xdo("mousemove", str(120 + 12 * k), str(int(420 - 160 * abs(np.sin(k * np.pi / 13.3)))))
        _xdo("mouseup", "1")
        e = v.action("take")
        assert e["take"] and e["sketch_px"]
        sk0, path0 = np.array(e["sketch_px"]), np.array(e["path_px"])
        assert sk0[:, 0].min() == pytest.approx(120, abs=2) and sk0[:, 0].max() == pytest.approx(600, abs=2)
        _xdo("click", "5")  # the wheel: zoom
        e = v.wait(lambda e: e["event"] == "camera" and e["how"] == "scroll", "the zoom")
        sk1, path1 = np.array(e["sketch_px"]), np.array(e["path_px"])
        s, o = _similarity(path0, path1)
        assert abs(s - 1) > 0.05  # the camera did move the path
        assert np.max(np.abs(sk0 * s + o - sk1)) < 1.0  # and the take went with it
        _xdo("key", "c")
        e = v.action("chart")
        sk2, path2 = np.array(e["sketch_px"]), np.array(e["path_px"])
        s, o = _similarity(path1, path2)
        assert np.max(np.abs(path1 * s + o - path2)) < 1.0 and np.max(np.abs(sk1 * s + o - sk2)) < 1.0
        assert e["take"]
    finally:
        v.close()


@pytest.mark.parametrize("method", ["auto", "dp", "peaks"])
def test_the_numbered_markers_are_the_features_usdretime_peaks_prints(viewer_window, display, xdotool, tmp_path, capsys, method):
    info, sketch_file = shots.build("ball", tmp_path)
    capsys.readouterr()
    assert cli_main(["peaks", str(info.file), "--target", info.target, "--sketch", str(sketch_file), "--json"]) == 0
    peaks = json.loads(capsys.readouterr().out)
    v = viewer_window([str(info.file), "--sketch", str(sketch_file), "--match", method], tmp_path / "viewer.jsonl", display)
    try:
        v.wait(lambda e: e["event"] == "ready", "ready")
        _xdo("mousemove", "200", "300")
        _xdo("key", "g")
        e = v.action("ghost")
    finally:
        v.close()
    for curve in ("path", "sketch"):
        assert [(f["index"], f["kind"]) for f in e["features"][curve]] == [(f["index"], f["kind"]) for f in peaks[curve]]
        drawn = [m[1] for m in e["markers"] if m[0] == curve]
        assert drawn == list(range(len(peaks[curve])))  # numbered 0.. as peaks numbers them (-N in --path-peaks)
    assert len(peaks["path"]) < len(e["key_times"])  # keys are drawn as keys, not numbered as features


def test_a_built_in_shot_opens_into_the_out_folder_says_where_and_is_reused(display, tmp_path):
    out = tmp_path / "work"
    env = dict(os.environ, DISPLAY=display)
    cmd = [sys.executable, "-m", "usdretime.cli", "view", "ball", "--out", str(out), "--frames", "2", "--size", "320x240"]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    shot = out / "ball.usda"
    assert shot.exists() and f"the built-in shot ball is {shot}" in r.stdout and str(out / "ball.retimed.usda") in r.stdout
    stamp = shot.stat().st_mtime_ns
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert shot.stat().st_mtime_ns == stamp  # opened again, not rebuilt under passes made over it
