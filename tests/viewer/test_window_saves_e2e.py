"""End to end under Xvfb: saves that never lie. In the real viewer window driven by xdotool, save, remove the
pass, undo and redo leave the take list (logged) and the files on disk in agreement; and a SIGTERM with takes
in no pass loses none: they are in the recovery journal beside the root, and the next ``view`` offers them back.
Every step waits on the state the viewer logs (``--log``), never on the clock.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

from support import need
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


@pytest.fixture
def xdotool():
    need(shutil.which("xdotool") is not None, "xdotool is not installed")


def _on_disk(e: dict) -> list[str]:
    return [Path(p).name for _, p, _ in e["passes"] if Path(p).exists()]


def test_save_remove_undo_redo_in_the_window_leaves_the_disk_and_the_take_list_in_agreement(viewer_window, display, xdotool, tmp_path):
    info, sketch_file = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--sketch", str(sketch_file)], tmp_path / "viewer.jsonl", display)
    ready = v.wait(lambda e: e["event"] == "ready", "ready")
    assert ready["takes"] == [["drawn", None]] and ready["unsaved"]
    _xdo("mousemove", "200", "300")  # the pointer over the window gives it the keyboard (no window manager)
    _xdo("key", "s")
    e = v.action("save")
    saved = Path(e["passes"][-1][1])
    assert e["takes"] == [["saved", 1]] and _on_disk(e) == [saved.name]
    _xdo("key", "ctrl+Delete")
    assert v.action("remove_pass")["asking_remove"]
    _xdo("key", "y")
    e = v.action("confirm_remove")
    assert e["passes"] == [] and not saved.exists() and e["takes"] == [["removed", 1]]
    _xdo("key", "ctrl+z")  # the take comes back, in no pass
    e = v.action("undo")
    assert e["take"] and e["unsaved"] and not e["asking_undo_save"] and e["passes"] == []
    assert Path(e["journal"][0]).exists() and e["journal"][1] == 1  # and it is journalled
    _xdo("key", "ctrl+shift+z")  # redo of the save writes the pass again
    e = v.action("redo")
    assert e["takes"] == [["saved", e["passes"][-1][0]]] and not e["take"] and len(_on_disk(e)) == 1
    assert "redid save: wrote" in e["message"]
    _xdo("key", "ctrl+z")  # undo over a save whose pass is on the root asks
    e = v.action("undo")
    assert e["asking_undo_save"] and len(_on_disk(e)) == 1 and not e["take"]
    _xdo("key", "y")  # remove the pass: the file goes, the take is back
    e = v.action("confirm_undo_save")
    assert e["passes"] == [] and e["take"] and e["takes"][0][0] == "removed" and not any(tmp_path.glob("ball.retimed.pass-*.usda"))
    _xdo("key", "ctrl+shift+z")
    e = v.action("redo")
    written = _on_disk(e)
    assert len(written) == 1 and (tmp_path / written[0]).exists() and e["takes"] == [["saved", e["passes"][-1][0]]]
    _xdo("key", "q")  # every take is in a pass on disk: quits at once, and the journal is gone
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    assert not (tmp_path / "ball.retimed.recovery.json").exists()


def _drag(points) -> None:
    _xdo("mousemove", *map(str, points[0]))
    _xdo("mousedown", "1")
    for x, y in points[1:]:
        _xdo("mousemove", str(x), str(y))
    _xdo("mouseup", "1")


def test_a_sigterm_with_takes_in_no_pass_loses_none_and_the_next_view_offers_them(viewer_window, display, xdotool, tmp_path):
    info, _ = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file)], tmp_path / "viewer.jsonl", display)
    v.wait(lambda e: e["event"] == "ready", "ready")
    strokes = []
    for base, lift in ((420, 160), (470, 120)):  # two takes, the second drawn over the first (not from its start marker)
        pts = [(130 + 12 * k, int(base - lift * abs(np.sin(k * np.pi / 13.3)))) for k in range(41)]
        _drag(pts)
        v.action("take")
        take = v.wait(lambda e: e["event"] == "take", "the take")
        strokes.append(take["stroke"])
        v.wait(lambda e: e["event"] == "journal", "the take journalled")
    # a third take, long, still being drawn: it is journalled every second while the pen is down
    _xdo("mousemove", "150", "250")
    _xdo("mousedown", "1")
    try:
        for k in range(1, 2000):  # bounded: a viewer that never journals it fails below, not hangs
            _xdo("mousemove", str(150 + k % 300), str(250 + (k // 300) * 20 + k % 7))
            journals = [json.loads(line) for line in v.log.read_text().splitlines() if '"journal"' in line]
            if journals and journals[-1]["takes"] == 3:
                break
        assert journals[-1]["takes"] == 3, journals[-1]
        v.proc.send_signal(signal.SIGTERM)  # with the pen still down
        v.proc.wait(60)
    finally:
        _xdo("mouseup", "1")
    err = v.proc.stderr.read().decode()
    out = v.proc.stdout.read().decode()
    assert v.proc.returncode == 128 + signal.SIGTERM, err
    assert "stopped by SIGTERM" in err
    journal = tmp_path / "ball.retimed.recovery.json"
    assert journal.exists() and f"3 take(s) in no pass are kept in {journal}" in out
    doc = json.loads(journal.read_text())
    assert [len(t["sketch"]["samples"]) for t in doc["takes"][:2]] == [len(s) for s in strokes]
    assert doc["takes"][2]["note"] == "in progress when the viewer stopped" and len(doc["takes"][2]["sketch"]["samples"]) > 20
    # the next view of the shot offers them back: the newest on screen, all three in the take list
    w = viewer_window([str(info.file)], tmp_path / "again.jsonl", display)
    ready = w.wait(lambda e: e["event"] == "ready", "ready")
    assert ready["take"] and ready["unsaved"] and ready["takes"] == [["drawn", None]] * 3
    assert ready["message"].startswith("recovered 3 take(s)")
    assert len(ready["sketch_px"]) == len(doc["takes"][2]["sketch"]["samples"])
    # the second, drawn whole, is offered where it was drawn (its samples in window pixels)
    kept = np.array([s[1:3] for s in doc["takes"][1]["sketch"]["samples"]]) * doc["takes"][1]["sketch"]["info"]["scale"]
    drawn = np.array(strokes[1])[:, 1:]
    assert kept.shape == drawn.shape and np.abs(kept - drawn).max() <= 1e-6
