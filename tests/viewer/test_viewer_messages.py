"""What the viewer says, headless: the keys instead of CLI options, text its font draws, a status line that says
only the last action, the closest built-in names for a mistyped SHOT, features counted as ``peaks`` counts them,
and a chart axis that one outlier does not set."""

from __future__ import annotations

import numpy as np

from support import assert_one_line_error, run_cli
from usdretime.sketch import make_sketch
from usdretime.viewer.actions import Controller, ViewState
from usdretime.viewer.camera import named_camera
from usdretime.viewer.models import Session, ShotModel
from usdretime.viewer.picture import speed_range
from usdretime.viewer.words import renderable, viewer_words


def test_cli_options_become_the_keys_that_do_the_same_and_text_is_drawable():
    said = viewer_words("4 keys were nudged apart; try --match peaks or dp, or another --threshold \u2014 or write it anyway with --accept-doubtful")
    assert "--" not in said and "another method (M)" in said and "([ and ])" in said and "S, then Y" in said
    assert renderable("a \u2014 b \u2192 c \u2265 d \u2026") == "a - b -> c >= d ..."
    assert all(ord(ch) < 256 for ch in renderable("\u4e2d\u6587 \u2603"))


def test_a_mistyped_shot_names_the_closest_built_in_shots(tmp_path):
    run = run_cli("view", "balll", cwd=tmp_path)
    assert_one_line_error(run, 1, "balll: no such USD file, nor a built-in shot", "did you mean ball?")
    assert not list(tmp_path.iterdir())  # nothing built, nothing written


def test_the_status_line_says_only_what_the_last_action_did(make_peak_stage):
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot")
    c = Controller(s, ViewState(named_camera("front"), (800, 600)), project=lambda p: p[:, :2] * 100)
    x = np.linspace(0, 2, 61)
    c.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))
    assert s.message.startswith("matched 1 feature(s) between start and end (markers 0-2)")  # as `peaks` counts them
    c.do("undo")
    assert s.message.startswith("undid take")
    c.do("disarm")  # Esc
    assert s.message == ""
    c.do("quit")
    assert "undid" not in s.message


def test_the_chart_speed_axis_is_not_set_by_one_outlier():
    old = np.array([1.0, 2.0, 1.5, 1.0])
    bad = np.array([1.0, 1.2, 900.0, 1.1, 0.9, 1.3, 1.0, 1.2, 1.1, 1.0])
    assert speed_range(old, bad) < 10.0  # the outlier is clipped (and said on the chart), not the scale
    assert speed_range(old, np.array([1.0, 3.0, 2.5, 2.0])) == 3.0  # an honest faster take sets the top
    assert speed_range(old, None) == 2.0


def test_the_readme_viewer_section_lists_every_key_mouse_action_and_question_key():
    from support import REPO
    from usdretime.viewer.actions import MOUSE_HELP, QUESTION_HELP, SHORTCUTS
    from usdretime.viewer.ui import _key_label

    text = (REPO / "README.md").read_text()
    section = text[text.index("## The viewer"):text.index("## Input devices")]
    for key, mods, _, what in SHORTCUTS:
        assert f"**{_key_label(key, mods)}**" in section and what.replace("|", "/") in section, (key, mods)
    for what, text_ in MOUSE_HELP + QUESTION_HELP:
        assert f"| {what}" in section and text_ in section, what


def test_the_onion_skin_is_the_frames_around_the_playhead_inside_the_range_fading_with_distance():
    from usdretime.viewer.models import Playback

    pb = Playback(1.0, 30.0, 24.0, 2.0)
    assert pb.onion_times() == []  # off
    pb.onion, pb.onion_frames = True, 2
    frames = pb.onion_times()
    assert [t for t, _ in frames] == [4.0, 1.0, 3.0]  # 2 before is outside the range; farthest first
    assert frames[0][1] < frames[-1][1]  # farther is fainter
