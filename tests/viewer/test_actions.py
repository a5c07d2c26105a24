"""Viewer actions without a window: every shortcut names an action, and quitting with unsaved timing asks first."""

from __future__ import annotations

import numpy as np

from usdretime.sketch import make_sketch
from usdretime.viewer.actions import SHORTCUTS, Controller, ViewState
from usdretime.viewer.camera import named_camera
from usdretime.viewer.models import Session, ShotModel


def controller(stage) -> Controller:
    s = Session(ShotModel(stage), target="/World/Dot")
    return Controller(s, ViewState(named_camera("front"), (800, 600)), project=lambda p: p[:, :2] * 100)


def test_every_shortcut_runs_an_action_that_exists(make_peak_stage):
    c = controller(make_peak_stage())
    for _, _, action, text in SHORTCUTS:
        assert hasattr(c, f"a_{action}") and text


def test_quitting_with_unsaved_timing_asks_and_discard_quits(make_peak_stage):
    c = controller(make_peak_stage())
    c.do("quit")
    assert c.v.quit  # nothing to lose: quits at once
    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    c.s.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))
    c.do("quit")
    assert c.v.asking_quit and not c.v.quit
    c.do("disarm")  # Esc: stay
    assert not c.v.asking_quit and not c.v.quit
    c.do("quit")
    c.do("discard_quit")
    assert c.v.quit


def test_threshold_and_method_keys_rematch_live(make_peak_stage):
    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    c.s.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))
    th = c.s.match.threshold
    c.do("threshold_up")
    assert c.s.match.threshold > th and c.s.timing is not None
    m = c.s.match.method
    c.do("method")
    assert c.s.match.method != m


def test_coincident_markers_share_one_label_and_a_click_picks_the_curve_under_the_pointer(make_peak_stage):
    from usdretime.viewer.geometry import _label, coincident

    c = np.array([[0.0, 0.0], [10.0, 0.0], [10.2, 0.1], [10.1, 0.0], [30.0, 0.0]])
    assert coincident(c, 4.0) == [[0], [1, 2, 3], [4]]
    assert _label([1, 2, 3]) == "1-3" and _label([2, 5]) == "2,5" and _label([4]) == "4"
    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    c.s.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))  # the sketch lies on the path's own shape
    path_px, sk_px = c.curves_px()
    apex = c.s.match.result.path_features[1].index
    # a point on the path's apex: the path's marker 1, though the sketch's marker there may be as near
    assert c.marker_at(tuple(path_px[apex])) == ("path", 1)


def test_the_panels_timing_options_give_retimes_timing_and_undo_and_refuse_as_the_cli_does(make_peak_stage):
    from usdretime.passes.retime import retime

    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    sketch = make_sketch(np.linspace(0, 1, 61) ** 1.4, x, 2 - np.abs(x - 1) * 2)
    c.s.take(sketch)
    whole = c.s.timing.new_key_times.copy()
    c.set_options("blend", blend=3.0)  # --blend without --range means nothing: one line, nothing changes
    assert "--blend needs --range" in c.s.message and c.s.options.blend == 0.0
    c.set_options("range", key_range=(11.0, 21.0))
    c.set_options("ease", ease=True)
    c.do("snap")
    o = c.s.options
    assert o.key_range == (11.0, 21.0) and o.ease and o.snap == 1.0 and c.s.timing is not None
    tp = retime(c.s.shot.stage, "/World/Dot", sketch, view=c.s.match_view(), match=c.s.match.method,
                threshold=c.s.match.threshold, shaping=o)
    assert np.allclose(c.s.timing.new_key_times, tp.timing.new_key_times, atol=1e-9)  # what `retime --range --ease --snap 1` gives
    assert not np.allclose(c.s.timing.new_key_times, whole)
    for _ in range(3):
        c.do("undo")
    assert not c.s.options.active() and np.allclose(c.s.timing.new_key_times, whole)


def test_a_doubtful_take_is_said_at_once_in_the_viewers_words_and_s_opens_a_confirm_that_writes_it_anyway(tmp_path, make_zigzag_shot):
    """retime's self-check doubts a circle acted for a zig-zag: said before S, with the keys that fix it (not the
    CLI's options); S opens a confirm and writes nothing; Y writes it anyway."""
    from usdretime.viewer.models import ShotModel as Shot

    shot = make_zigzag_shot(tmp_path / "zigzag.usda")
    s = Session(Shot.open(shot), target="/World/Ball")
    c = Controller(s, ViewState(named_camera("front"), (800, 600)), project=lambda p: p[:, :2] * 100)
    th = np.linspace(0, 2 * np.pi, 400)
    s.take(make_sketch(np.arange(400) / 120.0, 3 * np.cos(th), 3 * np.sin(th)))
    assert s.timing is not None  # the preview plays it: only writing is refused
    assert s.check_doubt() and s.match.result.doubtful and s.message.startswith("doubtful:")  # said before any S
    assert c.state_log()["doubtful"]
    before = sorted(p.name for p in tmp_path.iterdir())
    c.do("save")
    assert c.v.asking_doubt is not None and "nudged apart" in c.v.asking_doubt
    # keys, not CLI options; the matcher offered is the one that did not just run (auto used dp here)
    assert "--" not in c.v.asking_doubt and "try method peaks (M)" in c.v.asking_doubt
    assert all(ord(ch) < 256 for ch in c.v.asking_doubt)  # the panel's font draws every character
    assert sorted(p.name for p in tmp_path.iterdir()) == before and s.unsaved
    c.do("disarm")  # Esc: cancel, still nothing written
    assert c.v.asking_doubt is None and sorted(p.name for p in tmp_path.iterdir()) == before
    c.do("save")
    c.do("write_anyway")
    assert not s.unsaved and s.passes.root.exists() and any(p.name.endswith(".pass.usda") or ".pass" in p.name for p in tmp_path.iterdir())


def test_a_stroke_drawn_from_the_paths_end_to_its_start_is_called_backwards(make_peak_stage):
    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    c.s.take(make_sketch(np.linspace(0, 1, 61), x[::-1], (2 - np.abs(x - 1) * 2)[::-1]))  # the apex path, end first
    r = c.s.match.result
    assert r.backwards and "backwards" in c.s.message and c.state_log()["backwards"]
    c.s.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))
    assert not c.s.match.result.backwards and "backwards" not in c.s.message


def test_each_questions_buttons_and_keys_come_from_one_table(make_peak_stage):
    # the window answers a key with the action of the button that names it (and the button's other keys), and a
    # button is drawn for each action the keys give: no key without its button, no label naming another key
    from types import SimpleNamespace

    from usdretime.viewer.actions import ANSWERS
    from usdretime.viewer.app import App
    from usdretime.viewer.window import load_glfw

    glfw = load_glfw()
    c = controller(make_peak_stage())
    x = np.linspace(0, 2, 61)
    c.s.take(make_sketch(np.linspace(0, 1, 61), x, 2 - np.abs(x - 1) * 2))  # a take on screen: "save and quit" is offered
    app = SimpleNamespace(glfw=glfw, ctrl=c, state=c.v)
    assert App._question_keys(app) is None  # no question open
    opened = {"quit": {"asking_quit": True}, "doubt": {"asking_doubt": "why"}, "undo_save": {"asking_undo_save": object()},
              "remove": {"asking_remove": object()}}
    for name, fields in opened.items():
        c.v = ViewState(named_camera("front"), (800, 600), **fields)
        app.state = c.v
        assert c.question() == name and c.answers() == ANSWERS[name]
        keys = App._question_keys(app)
        assert keys == {getattr(glfw, f"KEY_{k}"): action for _, ks, action in ANSWERS[name] for k in ks}
        assert set(keys.values()) == {action for _, _, action in c.answers()}
    assert keys[glfw.KEY_Y] == "confirm_remove" and keys[glfw.KEY_ESCAPE] == "disarm"
    c.s.sketch = None  # no take on screen: the quit question neither shows "save and quit" nor answers S with it
    c.v = ViewState(named_camera("front"), (800, 600), asking_quit=True)
    app.state = c.v
    assert "save_quit" not in App._question_keys(app).values() and [a for _, _, a in c.answers()][0] == "keep_quit"
