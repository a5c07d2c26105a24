"""Both readings of an uncertain start, headless: the models time the take under each (as ``retime`` with the
``--start`` value its warning names times it), E puts the take under the other and back as one undo step, S saves
the one in use, a new take is read as timed, and a take with one reading draws and says nothing more."""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Usd

from support import HAND, perform_on
from usdretime.passes.retime import retime
from usdretime.shots import build_shot
from usdretime.sketch import make_sketch
from usdretime.synth import Ease
from usdretime.viewer.actions import Controller, ViewState
from usdretime.viewer.camera import named_camera
from usdretime.viewer.frame import other_reading
from usdretime.viewer.models import Session, ShotModel
from usdretime.viewer.models.readings import edge_words, value_words
from usdretime.viewer.picture import CHART_PAD, OTHER, Rect, chart_geometry, chart_rows, timeline_rows
from usdretime.viewer.words import viewer_words
from usdretime.timing._onset import Edge


def acted_ball(tmp_path, **performance):
    """A Controller on the built-in ball with a take acted as ``performance`` says (``perform``'s lead_in, lead_out,
    ease), matched and checked as the window does once its preview is up: (controller, info, sketch)."""
    info = build_shot("ball", tmp_path)
    shot = ShotModel.open(info.file)
    s = Session(shot, target=info.target, view=info.view, out_dir=tmp_path)
    sk = perform_on(shot.stage, info.target, info.view, np.asarray(info.new_times, dtype=np.float64), seed=1, **performance, **HAND)
    c = Controller(s, ViewState(named_camera(info.view), (1000, 640)), project=lambda p: p[:, :2] * 100)
    c.take(sk)
    s.check_doubt()  # what the window runs once the preview is up: the check, and the other reading's timing
    return c, info, sk


@pytest.fixture
def rested(tmp_path):
    """The ball acted with a 0.35 s rest then a smoothstep ease in: a start the noise cannot place."""
    return acted_ball(tmp_path, lead_in=0.35, ease=Ease("smoothstep", "at once"))


def _given(value: str):
    return value if value in ("first", "last") else float(value)


def test_an_uncertain_start_is_timed_under_both_readings_as_retime_times_each(rested):
    c, info, sk = rested
    s = c.s
    timed = retime(s.shot.stage, info.target, sk, view=info.view)
    rd = s.readings
    assert rd is not None and rd.ends == timed.timing.other_ends and [end for end, _ in rd.ends] == ["start"]
    (end, value), = rd.ends
    other = retime(s.shot.stage, info.target, sk, view=info.view, **{end: _given(value)})
    assert np.allclose(s.timing.new_key_times, timed.new_key_times)
    assert np.allclose(rd.unchosen.new_key_times, other.new_key_times)  # drawn beside the keys in use
    assert not np.allclose(other.new_key_times, timed.new_key_times)
    assert rd.words() == (rd.timed_words, f"start: rest until {float(value):.2f} s")
    assert s.message.endswith(f"; {rd.said()}") and "E switches to the other reading" in s.message
    keys, in_use, not_in_use = other_reading(s)
    assert np.allclose(keys, other.new_key_times) and (in_use, not_in_use) == rd.words()


def test_e_puts_the_take_under_the_other_reading_and_back_as_undoable_steps(rested):
    c, info, sk = rested
    s = c.s
    timed = s.timing.new_key_times.copy()
    (end, value), = s.readings.ends
    other = retime(s.shot.stage, info.target, sk, view=info.view, **{end: _given(value)}).new_key_times
    steps = len(s.history.undo_stack)
    c.do("reading")
    assert np.allclose(s.timing.new_key_times, other) and s.readings.other_in_use
    assert np.allclose(s.readings.unchosen.new_key_times, timed)  # the timed reading is now the one beside
    assert s.match.reading() == {"start": _given(value), "end": "auto"}
    assert "(the other reading, chosen); E goes back to the timed one" in s.message
    assert len(s.history.undo_stack) == steps + 1
    assert np.allclose(s.playback.warp(s.path.key_times), other)  # the preview plays the reading in use
    assert s.check_doubt() and s.match.result.checked  # the self-check runs on it, as S's would
    c.do("reading")
    assert np.allclose(s.timing.new_key_times, timed) and not s.readings.other_in_use
    c.do("undo")
    assert np.allclose(s.timing.new_key_times, other) and s.readings.other_in_use
    c.do("undo")
    assert np.allclose(s.timing.new_key_times, timed)
    c.do("redo")
    assert np.allclose(s.timing.new_key_times, other)


def test_s_saves_the_reading_in_use(rested):
    c, info, sk = rested
    s = c.s
    (end, value), = s.readings.ends
    other = retime(s.shot.stage, info.target, sk, view=info.view, **{end: _given(value)})
    c.do("reading")
    p = s.save()
    root = Usd.Stage.Open(str(s.passes.root))
    attr = root.GetPrimAtPath(info.target).GetAttribute("xformOp:translate")
    assert np.allclose(attr.GetTimeSamples(), other.new_key_times), p


def test_a_pen_up_times_one_reading_before_its_preview_and_the_other_once_the_preview_is_up(rested):
    c, info, sk = rested
    s = c.s
    again = perform_on(s.shot.stage, info.target, info.view, np.asarray(info.new_times, dtype=np.float64), seed=1,
                       lead_in=0.35, ease=Ease("smoothstep", "at once"), **HAND)
    c.take(again)
    rd = s.readings
    assert rd.pending and rd.other is None and other_reading(s) is None  # the preview waits for one timing only
    assert "the other reading (start: rest until " in s.message and s.message.endswith(") is being timed")
    assert s.check_doubt() and not s.readings.pending and s.readings.other is not None
    assert other_reading(s) is not None and "E switches to the other reading" in s.message


def test_a_new_take_is_read_as_timed_until_the_person_chooses(rested):
    c, info, sk = rested
    c.do("reading")
    assert c.s.readings.other_in_use
    again = perform_on(c.s.shot.stage, info.target, info.view, np.asarray(info.new_times, dtype=np.float64), seed=1,
                       lead_in=0.35, ease=Ease("smoothstep", "at once"), **HAND)
    c.take(again)
    assert c.s.readings is not None and not c.s.readings.other_in_use and not c.s.match.other_reading


def test_a_take_with_one_reading_draws_no_other_row_and_e_only_says_so(make_peak_stage):
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot")
    c = Controller(s, ViewState(named_camera("front"), (800, 600)), project=lambda p: p[:, :2] * 100)
    x = np.linspace(0, 2, 61)
    c.take(make_sketch(np.linspace(0, 1.5, 61), x, 2 - np.abs(x - 1) * 2))  # up to the apex and down, from the press
    before = s.timing.new_key_times.copy()
    steps = len(s.history.undo_stack)
    assert s.readings is None and other_reading(s) is None
    c.do("reading")
    assert s.message == "the take's start and end are not in doubt: it has one reading"
    assert len(s.history.undo_stack) == steps and np.array_equal(s.timing.new_key_times, before)


def test_the_time_slider_draws_the_other_readings_row_only_when_there_is_one():
    rect = Rect(0, 0, 700, 58)
    old, new, other = np.array([1.0, 10, 20]), np.array([1.0, 12, 22]), np.array([1.0, 8, 18])
    one = timeline_rows(rect, old, new, 5.0, 1.0, 30.0)
    assert not np.any(np.all(np.isclose(one[:, 2:6], OTHER), axis=1))  # no clutter on a certain take
    both = timeline_rows(rect, old, new, 5.0, 1.0, 30.0, other_keys=other)
    lilac = both[np.all(np.isclose(both[:, 2:6], OTHER), axis=1)]
    for x in rect.tx(other, 1.0, 30.0, 44.0):
        assert np.any(np.abs(lilac[:, 0] - x) <= 1.01), x  # a tick at every key of the other reading


def test_the_words_of_each_reading_and_the_warning_in_the_viewers_words():
    assert edge_words("start", Edge(0.42, 50, 2.0, True), 0.0, 3.0) == "start: rest until 0.42 s"
    assert edge_words("start", Edge(0.0, 0, 2.0, False), 0.0, 3.0) == "start: from the first sample"
    assert edge_words("end", Edge(2.5, 300, 2.0, True), 0.0, 3.0) == "end: rest from 2.50 s"
    assert edge_words("end", Edge(3.0, 360, 2.0, False), 0.0, 3.0) == "end: to the last sample"
    assert value_words("start", "first") == "start: from the first sample"
    assert value_words("start", "0.258") == "start: rest until 0.26 s"
    assert value_words("end", "last") == "end: to the last sample"
    said = viewer_words("the sketch's start is uncertain: ...; --start 0.258 times that reading, or act the start again")
    assert said == "the sketch's start is uncertain: ...; E switches to that reading, or act the start again"
    assert viewer_words("try --end last") == "try the other reading (E)"


def test_the_chart_draws_the_other_readings_keys_as_ghost_ticks_and_names_both_readings_inside_it(rested):
    c, info, sk = rested
    s = c.s
    rect = Rect(0, 58, 670, 190)  # the chart beside the panel in the smallest window (1000 wide)
    keys, in_use, other = other_reading(s)
    rows = chart_rows(rect, s.path, s.timing, s.shot.tcps, None, (keys, in_use, other))
    lilac = rows[np.all(np.isclose(rows[:, 2:6], OTHER), axis=1)]
    cg = chart_geometry(rect, s.path, s.timing)
    for x in rect.tx(keys, cg.t0, cg.t1, CHART_PAD):
        assert np.any(np.abs(lilac[:, 0] - x) <= 1.01), x
    assert rows[:, 0].max() <= rect.x + rect.w  # the legend naming both readings fits the chart
    assert not np.any(np.all(np.isclose(chart_rows(rect, s.path, s.timing, s.shot.tcps)[:, 2:6], OTHER), axis=1))


def test_an_uncertain_end_switches_as_an_uncertain_start_does_and_s_saves_it(tmp_path):
    # the ball acted easing out, then resting 0.35 s before the lift: where the motion ends the noise cannot tell
    c, info, sk = acted_ball(tmp_path, lead_out=0.35, ease=Ease("at once", "smoothstep"))
    s = c.s
    (end, value), = s.readings.ends
    assert end == "end" and s.readings.words()[1] == f"end: rest from {float(value):.2f} s"
    other = retime(s.shot.stage, info.target, sk, view=info.view, end=_given(value))
    c.do("reading")
    assert np.allclose(s.timing.new_key_times, other.new_key_times) and s.match.reading() == {"start": "auto", "end": _given(value)}
    s.save()
    root = Usd.Stage.Open(str(s.passes.root))
    attr = root.GetPrimAtPath(info.target).GetAttribute("xformOp:translate")
    assert np.allclose(attr.GetTimeSamples(), other.new_key_times)
