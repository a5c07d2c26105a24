"""A take's state (drawn / saved as pass N / its pass removed) through save, undo, redo and removal, headless on a
real shot file: the take list and the disk always agree; and the recovery journal holds exactly the takes in no pass."""

from __future__ import annotations

import json
import os
import stat

import numpy as np

from usdretime.sketch import make_sketch
from usdretime.viewer.actions import Controller, ViewState
from usdretime.viewer.camera import named_camera
from usdretime.viewer.models import Session, ShotModel
from usdretime.viewer.models.recovery import Journal, recovery_path


def one_peak_sketch(slow: float = 1.0):
    t = np.linspace(0, 1.5, 61) ** slow
    x = np.linspace(0, 2, 61)
    return make_sketch(t, x, 2 - np.abs(x - 1) * 2)


def controller(tmp_path, make_peak_stage) -> Controller:
    shot = tmp_path / "shot.usda"
    stage = make_peak_stage()
    stage.GetRootLayer().Export(str(shot))
    s = Session(ShotModel.open(shot), target="/World/Dot")
    s.journal = Journal(s.passes.root)
    c = Controller(s, ViewState(named_camera("front"), (800, 600)), project=lambda p: p[:, :2] * 100)
    c._keep_stage = stage
    return c


def on_disk(c: Controller) -> list[str]:
    """The pass files the root lists that exist."""
    return [e.path.name for e in c.s.passes.entries() if e.path.exists()]


def test_save_remove_undo_redo_leaves_the_take_list_and_the_disk_in_agreement(tmp_path, make_peak_stage):
    c = controller(tmp_path, make_peak_stage)
    s = c.s
    c.take(one_peak_sketch())
    assert [r.state for r in s.takes.records] == ["drawn"] and s.unsaved
    c.do("save")
    p = s.takes.records[0].pass_path
    assert [r.state for r in s.takes.records] == ["saved"] and on_disk(c) == [os.path.basename(p)]
    c.do("remove_pass")
    c.do("confirm_remove")  # Ctrl+Delete, Y: the pass file goes (this session wrote it)
    assert on_disk(c) == [] and not os.path.exists(p)
    assert [r.state for r in s.takes.records] == ["removed"]
    c.do("undo")  # the take comes back, not saved: nothing to ask, the pass is gone
    assert c.v.asking_undo_save is None and s.sketch is not None and s.unsaved
    c.do("redo")  # redo of the save writes the pass again
    assert [r.state for r in s.takes.records] == ["saved"] and len(on_disk(c)) == 1 and not s.unsaved
    assert os.path.exists(s.takes.records[0].pass_path)
    c.do("quit")
    assert c.v.quit and not c.v.asking_quit  # nothing is lost: quits at once
    s.write_journal()
    assert not s.journal.path.exists()  # no take needs the journal


def test_undo_of_a_save_asks_and_y_removes_the_pass_while_n_keeps_it(tmp_path, make_peak_stage):
    c = controller(tmp_path, make_peak_stage)
    s = c.s
    c.take(one_peak_sketch())
    c.do("save")
    p = s.takes.records[0].pass_path
    c.do("undo")
    assert c.v.asking_undo_save is not None and s.sketch is None and os.path.exists(p)  # asked; nothing done yet
    c.do("keep_undo_save")  # N: the pass stays, its take is shown, saved in it
    assert s.sketch is not None and not s.unsaved and os.path.exists(p) and on_disk(c) == [os.path.basename(p)]
    c.do("redo")  # the take is in its pass: redo only puts it away again, writing nothing
    assert s.sketch is None and len(s.passes.entries()) == 1
    c.do("undo")
    c.do("confirm_undo_save")  # Y: the pass leaves the root and its file is deleted
    assert not os.path.exists(p) and on_disk(c) == [] and s.unsaved
    assert [r.state for r in s.takes.records] == ["removed"]
    assert json.loads(s.journal.path.read_text())["takes"][0]["note"].startswith("not saved")
    c.do("redo")
    assert len(on_disk(c)) == 1 and not s.unsaved


def test_the_journal_holds_every_take_in_no_pass_and_reads_back(tmp_path, make_peak_stage):
    c = controller(tmp_path, make_peak_stage)
    s = c.s
    first, second = one_peak_sketch(), one_peak_sketch(1.3)
    c.take(first)
    s.write_journal()
    c.take(second)
    s.write_journal()
    back = Journal(s.passes.root).read()
    assert [len(r.sketch) for r in back] == [len(first), len(second)]
    assert np.allclose(back[1].sketch.t, second.t) and back[1].target == "/World/Dot"
    c.do("save")  # the second is in a pass: the journal keeps only the first
    assert [len(r.sketch) for r in Journal(s.passes.root).read()] == [len(first)]
    c.do("quit")
    assert c.v.asking_quit  # the first take is in no pass: quitting asks
    assert s.journal.path == tmp_path / "shot.retimed.recovery.json"


def test_the_journal_goes_to_the_state_folder_when_the_roots_folder_cannot_be_written(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    beside = recovery_path(tmp_path / "shot.retimed.usda")
    assert beside == tmp_path / "shot.retimed.recovery.json"
    gone = recovery_path(tmp_path / "not-there" / "shot.retimed.usda")  # a folder this user cannot write in
    assert gone.parent == tmp_path / "state" / "usdretime" and gone.name.startswith("shot.retimed-")
    assert gone != recovery_path(tmp_path / "elsewhere" / "shot.retimed.usda")  # one journal per root
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        if not os.access(folder, os.W_OK):  # (a superuser may write anywhere: then the case above stands for it)
            assert recovery_path(folder / "shot.retimed.usda").parent == tmp_path / "state" / "usdretime"
    finally:
        folder.chmod(stat.S_IRWXU)
