"""End to end under Xvfb: a Skeleton target in the real viewer window, driven by xdotool.

``view --target SKELETON`` acts out the joint that travels farthest (as ``retime`` does) and ``--joint``
another; the skeleton's bones are drawn at the current time (their pixels move when the playhead steps);
a click near a drawn joint makes it the joint acted out, Ctrl+Z goes back, and the path shown is the one
``retime --joint`` reads. Every step waits on the state the viewer logs, never on the clock.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest

from support import need
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 640)  # conftest's WINDOW: the size Viewer opens


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _joint_keys(shot, target: str, joint: str) -> list[float]:
    """The key times of the joint's world path as the core (and so ``peaks``/``retime --joint``) reads them."""
    from usdretime.usd.skel import joint_path
    from usdretime.usd.stage import open_stage

    return joint_path(open_stage(shot), target, joint).key_times.tolist()


def test_a_skeleton_target_draws_its_bones_at_the_current_time_and_a_click_near_a_joint_picks_it(display, tmp_path, viewer_window):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, _ = shots.build("skinned", tmp_path)
    v = viewer_window([str(info.file), "--target", info.target, "--view", "side"], tmp_path / "viewer.jsonl", display)
    try:
        ready = v.wait(lambda e: e["event"] == "ready", "ready")
        assert ready["joint"] == "LeftFoot"  # no --joint: the one that travels farthest, as retime picks
        names = [j[0] for j in ready["joints_px"]]
        assert names == ["Hips", "Hips/Spine", "Hips/Spine/Head", "LeftFoot", "RightFoot"]
        inside = [(x, y) for _, x, y in ready["joints_px"] if 0 <= x <= WIN[0] and 0 <= y <= WIN[1]]
        assert len(inside) == 5  # the whole skeleton is framed, not only the foot's path
        _xdo("mousemove", "500", "300")
        for _ in range(24):  # the walk holds its first frames: step until the skeleton moves
            _xdo("key", "Right")
            e = v.action("step_fwd")
            if e["joints_px"] != ready["joints_px"]:
                break
        moved = np.array([j[1:] for j in e["joints_px"]]) - np.array([j[1:] for j in ready["joints_px"]])
        assert np.abs(moved).max() > 1.0  # the bones are drawn at the time shown, not at rest
        before = e  # the foot's path as drawn just before the click
        head = next(j for j in e["joints_px"] if j[0] == "Hips/Spine/Head")
        _xdo("mousemove", str(int(round(head[1] + 3))), str(int(round(WIN[1] - head[2] - 2))), "click", "1")
        e = v.action("joint")
        assert e["joint"] == "Hips/Spine/Head" and e["target"] == info.target
        assert e["key_times"] == pytest.approx(_joint_keys(info.file, info.target, "Head"))
        assert not np.allclose(e["path_px"], before["path_px"], atol=1.0)  # the head's path is drawn now, not the foot's
        _xdo("key", "ctrl+z")
        e = v.action("undo")
        assert e["joint"] == "LeftFoot" and e["key_times"] == pytest.approx(_joint_keys(info.file, info.target, "LeftFoot"))
    finally:
        v.close()


def test_view_joint_option_acts_out_that_joint_and_a_wrong_name_is_one_line(display, tmp_path, viewer_window):
    info, _ = shots.build("skinned", tmp_path)
    v = viewer_window([str(info.file), "--target", info.target, "--joint", "RightFoot"], tmp_path / "viewer.jsonl", display)
    try:
        assert v.wait(lambda e: e["event"] == "ready", "ready")["joint"] == "RightFoot"
    finally:
        v.close()
    r = subprocess.run([sys.executable, "-m", "usdretime.cli", "view", str(info.file), "--target", info.target,
                        "--joint", "Tail", "--frames", "1"], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Tail" in lines[0] and "LeftFoot" in lines[0], r.stderr
