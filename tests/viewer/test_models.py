"""The viewer's data models, headless on in-memory stages: selection, capture, match and edits, playback, passes."""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Usd

from usdretime.devices.samples import PenSample
from usdretime.errors import MatchError
from usdretime.sketch import make_sketch
from usdretime.viewer.models import Capture, Playback, Selection, Session, ShotModel, target_for


def one_peak_sketch(n: int = 61, peaks: int = 1) -> object:
    """A stroke shaped like the test path: up to an apex and down (``peaks`` bumps)."""
    t = np.linspace(0, 1.5, n)
    x = np.linspace(0, 2, n)
    y = np.abs(np.sin(np.pi * peaks * x / 2)) * 2
    return make_sketch(t, x, y)


def test_a_click_on_child_geometry_picks_its_keyed_ancestor(make_peak_stage):
    stage = make_peak_stage()
    from pxr import UsdGeom

    UsdGeom.Sphere.Define(stage, "/World/Dot/Geom")
    assert target_for(stage, "/World/Dot/Geom") == "/World/Dot"
    assert target_for(stage, "/World/Box") is None  # nothing keyed above the box
    sel = Selection()
    assert sel.pick(stage, "/World/Dot/Geom")
    assert sel.target == "/World/Dot" and sel.group == ("/World/Dot",)


def test_every_drag_is_a_take_without_arming_and_a_press_that_does_not_drag_is_a_click():
    cap = Capture()
    samples = [PenSample(0.01 * i, 10 + i, 20, 0.5, True) for i in range(10)] + [PenSample(0.1, 19, 20, 0.0, False)]
    assert cap.feed(samples[:5]) is None and cap.in_stroke
    stroke = cap.feed(samples[5:])
    assert stroke is not None and len(stroke) == 10 and cap.take_click() is None
    px, pressure = cap.points()
    assert px[0].tolist() == [10, 20] and pressure.tolist() == [0.5] * 10
    # the next drag is a take too; a press that moves less than a few pixels is a click where it was pressed
    still = [PenSample(1.0, 50, 60, 1.0, True), PenSample(1.01, 51, 61, 1.0, True), PenSample(1.02, 51, 61, 0.0, False)]
    assert cap.feed(still) is None and cap.take_click() == (50, 60) and cap.take_click() is None
    assert cap.points()[0][0].tolist() == [10, 20]  # the take stays on screen
    again = [PenSample(2.0 + 0.01 * i, 10, 20 + 3 * i, 1.0, True) for i in range(5)] + [PenSample(2.1, 10, 32, 0.0, False)]
    assert cap.feed(again) is not None


def test_a_take_matches_and_previews_without_writing(make_peak_stage):
    stage = make_peak_stage()
    before = stage.GetRootLayer().ExportToString()
    s = Session(ShotModel(stage), target="/World/Dot")
    rep = s.take(one_peak_sketch())
    assert rep.result.ok and s.unsaved
    new = s.timing.new_key_times
    assert new[0] == 1.0 and np.all(np.diff(new) > 0)
    # the preview clock runs on the new timeline and reads the stage at the warp's inverse
    s.playback.scrub(float(new[1]))
    assert s.playback.stage_time() == pytest.approx(11.0)
    assert stage.GetRootLayer().ExportToString() == before


def test_a_mismatch_says_what_differs_and_editing_fixes_it(make_peak_stage):
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot", method="peaks")
    rep = s.take(one_peak_sketch(121, peaks=2))  # two bumps on the sketch, one on the path
    assert not rep.result.ok
    assert "feature" in rep.result.error and "remove" in rep.result.advice
    assert len(rep.result.sketch_features) == len(rep.result.path_features) + 2  # two peaks and the valley between
    # remove the valley and the second peak from the sketch: now 3 and 3
    s.match.remove("sketch", 3)
    s.match.remove("sketch", 2)
    rep2 = s.rematch()
    assert rep2.result.ok and rep2.result.edited
    assert s.timing.method == "edited"


def test_viewer_edits_give_the_correspondence_the_cli_peaks_options_give(make_peak_stage):
    from usdretime.passes.retime import retime
    from usdretime.timing._editing import PeakEdits

    stage = make_peak_stage()
    sketch = one_peak_sketch(121, peaks=2)
    s = Session(ShotModel(stage), target="/World/Dot", method="peaks")
    s.take(sketch)
    s.match.remove("sketch", 3)  # as the markers are numbered on screen, which is as `usdretime peaks` prints
    s.match.remove("sketch", 2)
    path_xy, _ = s.match.curves(s.path, s.view(), s.sketch)
    s.match.add("path", 4, path_xy)
    s.match.remove("path", 1)  # the new feature at sample 4 is now number 1
    cli = retime(stage, "/World/Dot", sketch, view="front", match="peaks", threshold=s.match.threshold,
                 edits=PeakEdits(path="+i4 -1", sketch="-3 -2"), accept_doubtful=True).correspondence
    assert [f.index for f in s.match.path_edit] == [f.index for f in cli.path]
    assert [f.index for f in s.match.sketch_edit] == [f.index for f in cli.sketch]
    assert s.rematch().result.ok
    assert [f.index for f in s.timing.correspondence.sketch] == [f.index for f in cli.sketch]


def test_adding_a_feature_keeps_order_and_start_end_cannot_be_removed(make_peak_stage):
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot", method="peaks")
    s.take(one_peak_sketch())
    with pytest.raises(MatchError, match="feature 0 is the start"):
        s.match.remove("path", 0)
    path_xy, _ = s.match.curves(s.path, s.view(), s.sketch)
    s.match.add("path", 3, path_xy)
    idx = [f.index for f in s.match.path_edit]
    assert idx == sorted(idx) and 3 in idx
    with pytest.raises(MatchError, match="sample 3 is already a feature"):
        s.match.add("path", 3, path_xy)
    assert not s.rematch().result.ok  # 4 features on the path, 3 on the sketch


def test_playback_loops_on_the_new_range():
    pb = Playback(tcps=24.0)
    pb.start, pb.end, pb.time, pb.playing = 1.0, 25.0, 1.0, True
    pb.advance(1.5)  # 36 frames: once round the 24-frame loop, 12 in
    assert pb.time == pytest.approx(13.0)
    pb.loop = False
    pb.advance(1.0)
    assert pb.time == 25.0 and not pb.playing


def test_saving_writes_a_pass_under_a_root_and_removing_it_deletes_only_its_own_file(tmp_path, make_peak_stage):
    shot = tmp_path / "shot.usda"
    stage = make_peak_stage()  # keep the stage alive: its root layer dies with it
    stage.GetRootLayer().Export(str(shot))
    s = Session(ShotModel.open(shot), target="/World/Dot")
    s.take(one_peak_sketch())
    new = s.timing.new_key_times.copy()
    p = s.save()
    assert not s.unsaved and p.exists() and s.passes.root.exists()
    root = Usd.Stage.Open(str(s.passes.root))
    attr = root.GetPrimAtPath("/World/Dot").GetAttribute("xformOp:translate")
    assert np.allclose(attr.GetTimeSamples(), new)
    assert s.path.key_times.tolist() == pytest.approx(new.tolist())  # the session now shows the root
    # a second take stacks a second pass on top
    s.take(one_peak_sketch(61, peaks=1))
    p2 = s.save()
    assert [e.number for e in s.passes.entries()] == [1, 2]
    from pxr import Sdf

    assert Sdf.Layer.FindOrOpen(str(s.passes.root)).subLayerPaths[0].endswith(p2.name)
    s.remove_newest_pass()
    assert not p2.exists() and [e.number for e in s.passes.entries()] == [1]  # this session wrote it
    assert s.path.key_times.tolist() == pytest.approx(new.tolist())
    assert shot.read_text().count("timeSamples") == 1  # the user's shot is untouched


def test_muting_a_pass_in_the_session_shows_the_shot_timing_again(tmp_path, make_peak_stage):
    shot = tmp_path / "shot.usda"
    stage = make_peak_stage()
    stage.GetRootLayer().Export(str(shot))
    s = Session(ShotModel.open(shot), target="/World/Dot")
    s.take(one_peak_sketch())
    new = s.timing.new_key_times.copy()
    s.save()
    s.set_muted(1, True)
    assert s.path.key_times.tolist() == [1.0, 11.0, 21.0]
    assert s.passes.entries()[0].muted
    s.set_muted(1, False)
    assert s.path.key_times.tolist() == pytest.approx(new.tolist())


def test_the_prim_tree_shows_each_prims_place_in_the_group(make_peak_stage):
    from usdretime.viewer.models import group_tree

    s = Session(ShotModel(make_peak_stage()), target="/World/Dot")
    rows, warnings = s.group_tree()
    assert [(r.path, r.depth, r.state, r.keyed, r.target) for r in rows] == [
        ("/World", 0, "", False, False),
        ("/World/Dot", 1, "root", True, True),
        ("/World/Box", 1, "", False, False),
    ]
    assert warnings == ()
    assert group_tree(s.shot.stage, s.selection) == rows


def test_checking_prims_in_the_tree_chooses_the_group_and_emptying_it_restores_the_default(make_peak_stage):
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot")
    sel, stage = s.selection, s.shot.stage
    assert "/World/Box" in sel.toggle_root(stage, "/World/Box")
    assert sel.group == ("/World/Box", "/World/Dot") and not sel.group_is_default
    sel.toggle_root(stage, "/World")  # a root over both takes them in
    assert sel.group == ("/World",)
    assert [r.state for r in s.group_tree()[0]] == ["root", "inside", "inside"]  # the panel follows
    assert "uncheck /World" in sel.toggle_root(stage, "/World/Dot") and sel.group == ("/World",)
    assert "(the default)" in sel.toggle_root(stage, "/World")
    assert sel.group == ("/World/Dot",) and sel.group_is_default


def _shot_with_cli_pass(tmp_path, make_peak_stage):
    """A shot on disk and a pass over it written by `usdretime retime` (not by the viewer)."""
    from usdretime.cli import main
    from usdretime.sketch import write_sketch

    shot = tmp_path / "shot.usda"
    stage = make_peak_stage()
    stage.GetRootLayer().Export(str(shot))
    write_sketch(tmp_path / "take.json", one_peak_sketch())
    assert main(["retime", str(shot), "--target", "/World/Dot", "--sketch", str(tmp_path / "take.json"),
                 "-o", str(tmp_path / "shot.pass.usda")]) == 0
    return shot, stage


def _dot_keys(root) -> list[float]:
    stage = Usd.Stage.Open(str(root))  # held: the prim dies with its stage
    return list(stage.GetPrimAtPath("/World/Dot").GetAttribute("xformOp:translate").GetTimeSamples())


def test_removing_a_pass_the_session_did_not_write_keeps_its_file_and_undo_touches_no_file(tmp_path, make_peak_stage):
    shot, _stage = _shot_with_cli_pass(tmp_path, make_peak_stage)
    s = Session(ShotModel.open(shot), target="/World/Dot")
    files = sorted(p.name for p in tmp_path.iterdir())
    assert not s.undo() and sorted(p.name for p in tmp_path.iterdir()) == files  # nothing to undo: no file goes
    e = s.remove_newest_pass()
    assert e.number == 1 and (tmp_path / "shot.pass.usda").exists() and "kept on disk" in s.message
    assert s.passes.entries() == ()


def test_a_root_with_passes_opens_showing_its_timing_and_save_stacks_what_retime_onto_writes(tmp_path, make_peak_stage):
    import shutil

    from usdretime.cli import main
    from usdretime.sketch import write_sketch

    shot, _stage = _shot_with_cli_pass(tmp_path, make_peak_stage)
    root = tmp_path / "shot.retimed.usda"
    shown = _dot_keys(root)
    assert shown != [1.0, 11.0, 21.0]  # the CLI's pass moved the keys
    s = Session(ShotModel.open(shot), target="/World/Dot")
    assert s.path.key_times.tolist() == pytest.approx(shown)  # the root's timing, not the bare shot's
    second = one_peak_sketch(81)
    second = make_sketch(second.t ** 1.4, second.x, second.y)  # another timing
    s.take(second)
    other = tmp_path / "cli"
    other.mkdir()
    for f in ("shot.usda", "shot.pass.usda", "shot.retimed.usda"):
        shutil.copy(tmp_path / f, other / f)
    write_sketch(other / "second.json", second)
    p = s.save()
    assert main(["retime", str(other / "shot.retimed.usda"), "--onto", "--target", "/World/Dot",
                 "--sketch", str(other / "second.json")]) == 0
    assert p.name == "shot.retimed.pass-002.usda" and (other / p.name).exists()  # the same file naming
    ours, cli = _dot_keys(root), _dot_keys(other / "shot.retimed.usda")
    assert len(ours) == 3 and ours == pytest.approx(cli, abs=1e-9)  # the same warp


def test_undo_and_redo_walk_the_session_edits_and_a_new_target_keeps_the_take(make_peak_stage):
    from pxr import Gf, UsdGeom

    stage = make_peak_stage()
    other = UsdGeom.Xform.Define(stage, "/World/Other").AddTranslateOp()
    for t, p in ((1, (0, 0, 0)), (11, (1, 1, 0)), (21, (2, 0, 0))):
        other.Set(Gf.Vec3d(*p), t)
    s = Session(ShotModel(stage), target="/World/Dot")
    h = s.history

    def step(label, fn):
        before = s.edit_state()
        fn()
        assert h.record(label, before, s.edit_state())

    take = one_peak_sketch()
    step("take", lambda: s.take(take))
    th = s.match.threshold
    step("threshold", lambda: setattr(s.match, "threshold", th * 2))
    step("target", lambda: s.set_target("/World/Other"))
    assert s.sketch is take and s.selection.target == "/World/Other" and s.timing is not None  # kept, matched anew
    assert s.undo() and s.selection.target == "/World/Dot" and s.sketch is take
    assert s.undo() and s.match.threshold == th
    assert s.undo() and s.sketch is None and s.timing is None and not s.unsaved
    assert not s.undo()
    assert s.redo() and s.sketch is take and s.timing is not None
    assert s.redo() and s.match.threshold == th * 2
    step("method", lambda: setattr(s.match, "method", "peaks"))
    assert h.redo_stack == []  # a new edit after an undo clears redo


def test_the_pass_listing_is_kept_until_the_root_or_a_pass_file_changes_on_disk(tmp_path):
    from usdretime import shots
    from usdretime.cli import main as cli_main
    from usdretime.viewer.models.passes import PassesModel

    info, sketch = shots.build("ball", tmp_path)
    root = tmp_path / "ball.retimed.usda"
    assert cli_main(["retime", str(info.file), "--target", info.target, "--sketch", str(sketch),
                     "-o", str(tmp_path / "ball.retimed.pass-001.usda"), "--root", str(root)]) == 0
    model = PassesModel(root)
    first = model.entries()
    assert [e.number for e in first] == [1]
    assert model.entries() is first  # nothing changed: the same listing, not a new read of every record
    # a command beside the viewer stacks a second pass: the next ask shows it
    assert cli_main(["retime", str(root), "--onto", "--target", info.target, "--sketch", str(sketch)]) == 0
    second = model.entries()
    assert [e.number for e in second] == [1, 2] and not any(e.muted for e in second)
    assert cli_main(["passes", str(root), "mute", "2"]) == 0
    assert [e.muted for e in model.entries()] == [False, True]
    (tmp_path / "ball.retimed.pass-001.usda").unlink()  # a listed pass file goes away: the listing says so
    assert [e.exists for e in model.entries()] == [False, True]


def test_a_take_whose_start_the_noise_cannot_place_says_so_beside_the_match(tmp_path):
    # what retime prints as a warning (here: a rest before a 2 s ease, timed as the ease) is in the viewer's message
    from support import HAND, perform_on

    from usdretime.shots import build_shot
    from usdretime.synth import Ease

    info = build_shot("lyrics", tmp_path)
    shot = ShotModel.open(info.file)
    s = Session(shot, target=info.target, view=info.view)
    new = np.asarray(info.new_times, dtype=np.float64)
    sk = perform_on(shot.stage, info.target, info.view, new, seed=1, lead_in=0.3, ease=Ease("smoothstep", "at once"), **HAND)
    rep = s.take(sk)
    assert rep.result.ok
    assert "playing the new timing; the sketch's start is uncertain: the pen stayed within its noise" in s.message
    clear = perform_on(shot.stage, info.target, info.view, new, seed=1, lead_in=0.3, scale=0.6, jitter=0.0015)
    s.take(clear)
    assert s.message.endswith("playing the new timing"), s.message
