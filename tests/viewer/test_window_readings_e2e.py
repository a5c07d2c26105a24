"""End to end under Xvfb: the person picks the other reading. The ball acted with a rest, then an ease in: where
the pen left its rest the noise cannot tell, so the real window draws the keys under both readings on the time
slider (the one in use on the NEW row, the other on its own row), E switches the take to the other reading (its
key times are then what ``retime(..., start=<the value the warning names>)`` gives), and S saves that reading.
Every step waits on the state the viewer logs (``--log``), never on the clock.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from support import HAND, need, perform_on
from usdretime import shots
from usdretime.passes.retime import retime
from usdretime.sketch import write_sketch
from usdretime.synth import Ease
from usdretime.usd.stage import open_stage
from usdretime.viewer.frame import TIMELINE_HEIGHT
from usdretime.viewer.words import viewer_words
from usdretime.viewer.picture import NEW, OTHER, TIMELINE_PAD, Rect, timeline_row_ys

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


@pytest.fixture
def rested_ball(tmp_path):
    """The built-in ball acted with a 0.35 s rest and then a smoothstep ease in: (shot info, stage, sketch, file)."""
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info = shots.build_shot("ball", tmp_path)
    stage = open_stage(info.file)
    sk = perform_on(stage, info.target, info.view, np.asarray(info.new_times, dtype=np.float64), seed=1, lead_in=0.35,
                    ease=Ease("smoothstep", "at once"), **HAND)
    return info, stage, sk, write_sketch(tmp_path / "rested.json", sk)


def _open(viewer_window, display, tmp_path, info, sketch, *extra: str):
    v = viewer_window([str(info.file), "--target", info.target, "--view", info.view, "--sketch", str(sketch), *extra],
                      tmp_path / "viewer.jsonl", display)
    v.wait(lambda e: e["event"] == "ready", "ready")
    e = v.wait(lambda e: e["event"] == "checked", "the self-check after the preview")
    _xdo("mousemove", "200", "300")  # the pointer over the window gives it the keyboard (no window manager)
    return v, e


def _drawn(img: np.ndarray, xs: np.ndarray, y: float, colour: tuple[float, ...]) -> float:
    """The share of ticks at ``xs`` on the row at ``y`` (pixels, up) drawn in ``colour`` in ``img`` (rows down)."""
    want = np.array(colour[:3]) * 255
    row = img.shape[0] - int(round(y))
    hits = [np.abs(img[row - 3:row + 4, max(0, int(round(x)) - 2):int(round(x)) + 3] - want).sum(axis=2).min() < 40 for x in xs]
    return float(np.mean(hits))


def test_an_uncertain_start_is_drawn_under_both_readings_on_the_time_slider(viewer_window, display, tmp_path, rested_ball):
    info, stage, sk, sketch = rested_ball
    png = tmp_path / "both.png"
    v, e = _open(viewer_window, display, tmp_path, info, sketch, "--screenshot", str(png))
    rd = e["readings"]
    assert rd is not None and [end for end, _ in rd["ends"]] == ["start"] and not rd["using_other"]
    assert rd["in_use"].startswith("start: ") and rd["not_in_use"].startswith("start: rest until ")
    said = viewer_words(e["message"])  # as the panel shows the status line
    assert "E switches to the other reading" in said and "E switches to that reading" in said and "--start" not in said
    _xdo("key", "e")
    e = v.action("reading")
    assert e["readings"]["using_other"] and e["readings"]["in_use"] == rd["not_in_use"]
    _xdo("key", "q")
    assert v.action("quit")["asking_quit"]
    _xdo("key", "k")
    e = v.action("keep_quit")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()
    from usdretime.viewer.png import read_png

    img = read_png(png)[:, :, :3].astype(int)
    x, _, w, _ = e["regions"]["timeline"]
    track = Rect(x, 0, w, TIMELINE_HEIGHT)
    keys = np.array(e["key_times"])
    t0, t1 = min(e["play_range"][0], keys[0]), max(e["play_range"][1], keys[-1])
    ys = timeline_row_ys(track, other=True)
    in_use = track.tx(np.array(e["new_key_times"]), t0, t1, TIMELINE_PAD)
    other = track.tx(np.array(e["readings"]["other_key_times"]), t0, t1, TIMELINE_PAD)
    assert not np.allclose(in_use, other)  # two readings, two places
    assert _drawn(img, in_use, ys["new"], NEW) >= 0.8  # the reading in use: the new row
    assert _drawn(img, other, ys["other"], OTHER) >= 0.8  # the other one: its own row below


def test_e_switches_an_uncertain_start_to_its_other_reading_and_back_and_s_saves_the_one_in_use(viewer_window, display, tmp_path,
                                                                                                 rested_ball):
    from pxr import Sdf

    info, stage, sk, sketch = rested_ball
    v, e = _open(viewer_window, display, tmp_path, info, sketch)
    (end, value), = e["readings"]["ends"]
    timed = retime(stage, info.target, sk, view=info.view)
    other = retime(stage, info.target, sk, view=info.view, **{end: value if value in ("first", "last") else float(value)})
    assert np.allclose(e["new_key_times"], timed.new_key_times)
    steps = e["undo"]
    _xdo("key", "e")
    e = v.action("reading")
    assert np.allclose(e["new_key_times"], other.new_key_times) and not np.allclose(e["new_key_times"], timed.new_key_times)
    assert np.allclose(e["readings"]["other_key_times"], timed.new_key_times)  # the timed reading is the one drawn beside
    assert e["undo"] == steps + 1  # the switch is one undo step
    _xdo("key", "e")  # and back
    e = v.action("reading")
    assert np.allclose(e["new_key_times"], timed.new_key_times) and not e["readings"]["using_other"]
    _xdo("key", "e")
    assert v.action("reading")["readings"]["using_other"]
    _xdo("key", "s")
    e = v.action("save")
    assert e["takes"] == [["saved", 1]]
    saved = Sdf.Layer.FindOrOpen(e["passes"][-1][1])
    compared = 0
    for spec_path in _sampled(other.layer):
        want = other.layer.ListTimeSamplesForPath(spec_path)
        assert saved.ListTimeSamplesForPath(spec_path) == want, spec_path
        for t in want:
            assert saved.QueryTimeSample(spec_path, t) == other.layer.QueryTimeSample(spec_path, t)
        compared += 1
    assert compared >= 1
    assert any(timed.layer.ListTimeSamplesForPath(p) != other.layer.ListTimeSamplesForPath(p) for p in _sampled(other.layer))
    _xdo("key", "q")
    v.proc.wait(60)
    assert v.proc.returncode == 0, v.proc.stderr.read().decode()


def _sampled(layer) -> list:
    """The paths of ``layer``'s attributes that hold time samples."""
    out: list = []
    layer.Traverse(layer.pseudoRoot.path, lambda p: out.append(p) if p.IsPropertyPath() and layer.GetNumTimeSamplesForPath(p) else None)
    return out
