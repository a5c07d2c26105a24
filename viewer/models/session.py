"""Session: wires the models: pen-up → match → timing → preview; undo/redo of edits; what quitting must ask about.

Nothing is written until ``save`` is asked for, and no file is deleted that this session did not write.
A root that already holds passes is what is shown (and retimed), as ``retime --onto`` sees it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError, PrimError, UsdRetimeError
from usdretime.timing import TimingOptions
from usdretime.usd.motion import motion_path
from usdretime.passes.retime import retime
from usdretime.usd.views import View, resolve_view
from usdretime.viewer.models.capture import Capture
from usdretime.viewer.models.history import Edit, History
from usdretime.viewer.models.match import BACKWARDS_ADVICE, MatchModel, MatchResult
from usdretime.viewer.models.passes import PassesModel
from usdretime.viewer.models.playback import Playback
from usdretime.viewer.models.selection import Selection, TreeRow, group_tree
from usdretime.viewer.models.shot import ShotModel
from usdretime.viewer.models.takes import TakeRecord, Takes
from usdretime.viewer.words import viewer_words


@frozen_dataclass
class PenUpReport:
    """What one pen-up led to: the match result and how long it took from pen-up to a ready preview."""

    result: MatchResult
    seconds: float


class Session:
    """The viewer's whole state without GL: shot, selection, capture, match, playback, passes."""

    def __init__(self, shot: ShotModel, *, target: str | None = None, group: Sequence[str] | None = None,
                 view: str = "front", method: str | None = None, threshold: float | None = None,
                 out_dir: Path | None = None, joint: str | None = None) -> None:
        self.shot = shot
        self.selection = Selection()
        self.capture = Capture()
        self.match = MatchModel(method, threshold)
        self.playback = Playback(shot.start, shot.end, shot.tcps, shot.start)
        self.passes = PassesModel(shot.file, out_dir)
        self.history = History()
        self.takes = Takes()  # every take of the session and whether it is in a pass on disk
        self.journal: Any = None  # models.recovery.Journal when the window keeps one: takes not in a pass go there
        self.view_spec: Any = view  # the camera's view: where the next take is drawn
        self.sketch: Any = None
        self.take_view: Any = None  # the view the take was drawn and is matched in (camera moves keep it)
        self.take_world: Any = None  # (n, 3) world points of the take's samples, so it is drawn in the view's space
        self.options = TimingOptions()  # the CLI's --range/--blend/--snap/--ease
        self.path: Any = None  # the target's MotionPath
        self.rig: Any = None  # usdretime.usd.skel.Rig when the target is a Skeleton (its joint is acted out)
        self.saved_revision = 0
        self.timing_revision = 0
        self.message = ""
        if self.passes.exists and self.passes.entries():
            self.shot.reload(self.passes.open_root())  # show what the root shows: S stacks onto it
            self.message = f"showing {self.passes.root.name}: {len(self.passes.entries())} pass(es) over the shot"
        if target:
            self.selection.set_target(self.shot.stage, target)
            self.selection.joint = joint
        elif joint is not None:
            raise PrimError(f"--joint {joint} goes with a Skeleton --target")
        if group:
            self.selection.set_group(group)
        self._refresh_path()

    def _refresh_path(self) -> None:
        """The target's motion path; a Skeleton's is its joint's (the farthest-travelling one when none is chosen),
        with the joint written as the skeleton names it, as ``retime --joint`` records it."""
        sel = self.selection
        self.rig = None
        if not sel.target:
            self.path = None
            return
        from usdretime.usd.skel_types import is_skeleton  # no pxr.UsdSkel for a shot without skeletons

        prim = self.shot.stage.GetPrimAtPath(sel.target)
        if sel.joint is None and not is_skeleton(prim):
            self.path = motion_path(self.shot.stage, sel.target)
            return
        from usdretime.usd import skel

        self.rig = skel.rig(self.shot.stage, sel.target)
        if sel.joint is None:
            sel.joint = skel.farthest_joint(self.shot.stage, sel.target, self.view())[0]
        else:
            sel.joint = self.rig.joints[skel.resolve_joint(self.rig, sel.joint)]
        self.path = skel.joint_path(self.shot.stage, sel.target, sel.joint)

    def playback_bounds(self) -> tuple[float, float]:
        """The frames the preview can play: the shot's range, or the new timing's when a take matched."""
        t = self.timing
        if t is not None:
            return float(min(self.shot.start, t.warp(self.shot.start))), float(max(self.shot.end, t.warp(self.shot.end)))
        return self.shot.start, self.shot.end

    def bones(self, time: float) -> tuple[tuple[str, ...], Any, Any] | None:
        """A Skeleton target's joints at stage ``time``: (names, (J, 3) world positions, parent index per joint, -1 for
        a root); None when the target is no skeleton. What the viewer draws as bones and picks a joint from."""
        if self.rig is None:
            return None
        import numpy as np

        from usdretime.usd.skel import joint_world_positions

        pos = joint_world_positions(self.rig, np.array([float(time)]))[0]
        parents = np.asarray(self.rig.query.GetTopology().GetParentIndices(), dtype=np.int64)
        return self.rig.joints, pos, parents

    def set_joint(self, name: str) -> None:
        """Act out another joint of the Skeleton target; a take is kept and matched to the joint's path."""
        if self.rig is None:
            raise PrimError(f"{self.selection.target} is no Skeleton: a joint is chosen only on a Skeleton target")
        old = self.selection.joint
        self.selection.joint = name
        try:
            self._refresh_path()
        except UsdRetimeError:
            self.selection.joint = old
            self._refresh_path()
            raise
        if self.sketch is not None:
            self.match.reset_edits()  # marker edits belong to the old joint's path
            self._rematch(time.perf_counter())

    def group_tree(self) -> tuple[tuple[TreeRow, ...], tuple[str, ...]]:
        """``group_tree`` and the group's warnings for the panel, rebuilt only when the stage, target or group changed."""
        key = (id(self.shot.stage), self.selection.target, self.selection.group)
        if getattr(self, "_tree_key", None) != key:
            self._tree_key = key
            self._tree = group_tree(self.shot.stage, self.selection), tuple(self.selection.warnings(self.shot.stage))
        return self._tree

    def set_target(self, path: str) -> None:
        """Choose the target; a take is kept and matched to the new target's motion (undo goes back)."""
        self.selection.set_target(self.shot.stage, path)
        self._refresh_path()
        if self.sketch is not None:
            self.match.reset_edits()  # marker edits belong to the old target's path
            self._rematch(time.perf_counter())

    def view(self) -> Any:
        """The camera's core View (a named view, a camera prim, or the free camera's matrix): where a new take is drawn."""
        return self.view_spec if isinstance(self.view_spec, View) else resolve_view(self.shot.stage, self.view_spec)

    def match_view(self) -> Any:
        """The View the take is matched (and saved) in: the one it was drawn in, whatever the camera does since."""
        spec = self.take_view if self.sketch is not None and self.take_view is not None else self.view_spec
        return spec if isinstance(spec, View) else resolve_view(self.shot.stage, spec)

    @property
    def timing(self) -> Any:
        r = self.match.result
        return r.timing if r is not None else None

    @property
    def readings(self) -> Any:
        """Both readings of the take's uncertain start or end (models.readings.Readings), or None: it has one."""
        r = self.match.result
        return r.readings if r is not None else None

    @property
    def unsaved(self) -> bool:
        """The take on screen (matched or not) is in no pass on disk: quitting must ask first."""
        if self.sketch is None:
            return False
        rec = self.takes.find(self.sketch)
        return rec is None or not (rec.safe and self._on_root(rec))

    def take_record(self) -> TakeRecord | None:
        """The record of the take on screen (its state: drawn, saved as pass N, removed), or None."""
        return None if self.sketch is None else self.takes.find(self.sketch)

    def _on_root(self, rec: TakeRecord) -> bool:
        """Whether ``rec``'s pass is still a pass of the root, with its file on disk."""
        if rec.pass_path is None or not Path(rec.pass_path).exists():
            return False
        want = Path(rec.pass_path).resolve()
        return any(Path(e.path).resolve() == want for e in self.passes.entries())

    def write_journal(self, in_progress: Any = None) -> None:
        """Journal every take not in a pass on disk (and a stroke ``in_progress``); a failed write is said, not raised."""
        if self.journal is None:
            return
        if not self.journal.write([r for r in self.takes.records if not (r.safe and self._on_root(r))], in_progress):
            self.message = self.journal.error or self.message

    def take(self, sketch: Any, world: Any = None) -> PenUpReport:
        """A finished performance: match it, retime the keys, start the preview. Nothing is written.

        It is matched in the camera's view now, and stays in it; ``world`` are its samples' world points.
        """
        t0 = time.perf_counter()
        self.sketch = sketch
        self.take_view = self.view_spec
        self.take_world = world
        view = self.view_spec if isinstance(self.view_spec, (str, dict)) else {"matrix": [float(x) for x in self.view().matrix.reshape(-1)]}
        self.takes.add(sketch, view, self.selection.target, self.selection.joint)
        self.match.reset_edits()
        self.match.other_reading = False  # a new take is read as timed until the person chooses
        return self._rematch(t0)

    def switch_reading(self) -> bool:
        """E: read the take's uncertain start or end the other way (or back), matched again; False, with the reason in
        the status line, when the take has one reading or its other cannot be timed."""
        self.match.complete_readings()
        rd = self.readings
        if rd is None:
            self.message = "the take's start and end are not in doubt: it has one reading"
            return False
        if rd.other is None:
            self.message = f"the other reading cannot be timed: {rd.refused}"
            return False
        self.match.other_reading = not rd.using_other
        self._rematch(time.perf_counter())
        return True

    # -- undo/redo of session edits (plain data: models.history)
    def edit_state(self) -> Edit:
        """Everything the user edited in this session, as one value undo can return to."""
        sel, m = self.selection, self.match
        return Edit(self.sketch, self.take_view, self.take_world, sel.target, tuple(sel.group), sel.group_is_default,
                    m.method, m.threshold, None if m.path_edit is None else tuple(m.path_edit),
                    None if m.sketch_edit is None else tuple(m.sketch_edit), self.options, sel.joint, m.other_reading)

    def restore(self, e: Edit) -> None:
        """Go back to edit state ``e``: selection, options, the take and its marker edits, matched again."""
        sel, m = self.selection, self.match
        if e.target is not None and e.target != sel.target:
            sel.set_target(self.shot.stage, e.target)
        sel.group, sel.group_is_default = tuple(e.group), e.group_is_default
        sel.joint = e.joint
        m.method, m.threshold, self.options, m.other_reading = e.method, e.threshold, e.options, e.other_reading
        self._refresh_path()
        self.sketch, self.take_view, self.take_world = e.sketch, e.take_view, e.take_world
        if self.sketch is None:
            self.match.result = None
            self.match.reset_edits()
            self.playback.set_warp(None, self.shot.start, self.shot.end)
            return
        m.path_edit = None if e.path_edit is None else list(e.path_edit)
        m.sketch_edit = None if e.sketch_edit is None else list(e.sketch_edit)
        self._rematch(time.perf_counter())

    def undo_unsaves(self) -> TakeRecord | None:
        """The take whose save the next undo goes back over, while its pass is still on the root (undo asks then
        whether to remove that pass); else None."""
        h = self.history.undo_stack
        if not h or h[-1][0] != "save":
            return None
        rec = self.takes.find(h[-1][1].sketch)
        return rec if rec is not None and rec.safe and self._on_root(rec) else None

    def undo(self, *, remove_pass: bool = False) -> bool:
        """Ctrl+Z: the last session edit undone; False when there is none.

        Undoing a save brings its take back: with ``remove_pass`` its pass leaves the root (its file is deleted:
        this session wrote it) and the take is unsaved again; without, the pass stays and the take is shown as
        saved in it. A save whose pass was removed already just brings its take back, unsaved.
        """
        rec = self.undo_unsaves() if remove_pass else None
        got = self.history.undo(self.edit_state())
        if got is None:
            self.message = "nothing to undo (a saved pass is removed with Ctrl+Delete)"
            return False
        if rec is not None:
            self._remove_pass(rec.pass_number)
        self.restore(got[1])
        said = ""
        if got[0] == "save" and self.sketch is not None:
            r = self.takes.find(self.sketch)
            said = f" (the take is {r.said() if r is not None else 'not saved'})"
        self.message = f"undid {got[0]}{said}" + (f"; {self.message}" if self.sketch is not None else "")
        self.write_journal()
        return True

    def redo(self, *, accept_doubtful: bool = False) -> bool:
        """Ctrl+Shift+Z. Redoing a save writes the take's pass again when it is in none (or refuses, saying why);
        a take still saved as its pass is only put away again."""
        h = self.history.redo_stack
        if h and h[-1][0] == "save" and self.sketch is not None:
            rec = self.takes.find(self.sketch)
            if rec is None or not (rec.safe and self._on_root(rec)):
                label, after = h.pop()
                before = self.edit_state()
                try:
                    p = self.save(accept_doubtful=accept_doubtful or (rec is not None and rec.doubtful_accepted))
                except UsdRetimeError as e:
                    h.append((label, after))
                    self.message = f"cannot redo the save, nothing was written: {e}"
                    return False
                self.history.undo_stack.append(("save", before))  # the save cleared the history: it is undoable again
                self.message = f"redid save: wrote {p.name} again on {self.passes.root.name}"
                return True
        got = self.history.redo(self.edit_state())
        if got is None:
            self.message = "nothing to redo"
            return False
        self.restore(got[1])
        self.message = f"redid {got[0]}" + (f"; {self.message}" if self.sketch is not None else "")
        self.write_journal()
        return True

    def rematch(self) -> PenUpReport:
        """Match again after a method, threshold or feature edit (the retime updates live)."""
        return self._rematch(time.perf_counter())

    def _rematch(self, t0: float) -> PenUpReport:
        if self.path is None or self.sketch is None:
            raise PrimError("pick a target and act out its motion first")
        r = self.match.compute(self.path, self.match_view(), self.sketch, self.shot.tcps, self.options)
        self.timing_revision += 1
        if r.ok:
            self.playback.set_warp(r.timing.warp, self.shot.start, self.shot.end)
            self.playback.playing = True
            # what the CLI prints as warnings (an uncertain start, a hold not kept, an end left unmatched) is shown too
            self.message = self._matched_said(r)
        else:
            self.playback.set_warp(None, self.shot.start, self.shot.end)
            self.message = (f"{BACKWARDS_ADVICE}: " if r.backwards else "") + (r.error or "no match")
        return PenUpReport(r, time.perf_counter() - t0)

    @staticmethod
    def _matched_said(r: MatchResult) -> str:
        """The status line after a match: what matched, what the CLI would warn of, and the take's two readings."""
        said = "".join(f"; {w}" for w in r.timing.warnings)
        back = f"; {BACKWARDS_ADVICE}" if r.backwards else ""
        reading = f"; {r.readings.said()}" if r.readings is not None else ""
        return f"{r.counted()} by {r.timing.method}; playing the new timing{back}{said}{reading}"

    def check_doubt(self) -> bool:
        """Run the save's self-check on the timing shown, once (after its preview is up): a doubt is said at once,
        not only when S is pressed; an uncertain start or end's other reading is timed then too. True when it ran now."""
        r = self.match.result
        if r is None or not r.ok or r.checked:
            return False
        if self.match.complete_readings():  # the other reading of an uncertain start or end, drawn beside it now
            self.message = self._matched_said(self.match.result)
        r = self.match.check()
        if r is not None and r.doubtful:
            self.message = f"doubtful: {viewer_words(r.doubt or '')}; S asks before writing it"
        return True

    def save(self, path: Path | None = None, *, accept_doubtful: bool = False) -> Path:
        """Write the current timing as a pass on top of the root, then show the root.

        The pass is ``retime``'s on the stage shown (the root, when it has passes: ``retime --onto``);
        the match's correspondence is handed over only when the markers were edited (the CLI's --path-peaks), and
        the reading of an uncertain start or end in use (the CLI's --start/--end) with it.
        A timing retime's self-check doubts raises its DoubtfulResult unless ``accept_doubtful`` (the CLI's
        ``--accept-doubtful``): the viewer shows the reason and asks before writing it.
        """
        if self.timing is None or self.sketch is None:
            raise MatchError("there is no timing to save: act out the motion first")
        r = self.match.result
        corr = r.timing.correspondence if r.edited else None
        tp = retime(self.shot.stage, self.selection.target, self.sketch, group=list(self.selection.group),
                    view=self.match_view(), match=self.match.method, threshold=self.match.threshold,
                    correspondence=corr, shaping=self.options,
                    joint=self.selection.joint, accept_doubtful=accept_doubtful, **self.match.reading())
        p = self.passes.save(tp, path)
        newest = self.passes.newest()
        self.takes.saved(self.sketch, newest.number if newest is not None else 0, p, doubtful_accepted=accept_doubtful)
        self._show_root()
        self.saved_revision = self.timing_revision
        self.message = f"saved {p} on {self.passes.root}"
        self.write_journal()
        return p

    def remove_newest_pass(self) -> Any:
        """Take the newest pass out of the root and show what is left (a confirmed action, not an undo).

        Its file is deleted only when this session wrote it; any other stays on disk.
        """
        e, deleted = self.passes.remove_newest()
        if e is not None:
            lost = self.takes.removed_pass(e.path)
            self._reshow_keeping_take()
            kept = "deleted (this session wrote it)" if deleted else "kept on disk"
            back = "; its take is not saved now (Ctrl+Z brings it back, kept in the recovery journal)" if lost else ""
            self.message = f"removed pass {e.number} from {self.passes.root.name}; {e.path.name} {kept}{back}"
            self.write_journal()
        return e

    def _remove_pass(self, number: int | None) -> None:
        """Take pass ``number`` out of the root (its file deleted when this session wrote it) and show what is left."""
        if number is None:
            return
        e, _ = self.passes.remove(number)
        self.takes.removed_pass(e.path)
        self._reshow_keeping_take()

    def set_muted(self, number: int, muted: bool) -> None:
        """Mute or unmute a pass and show the root's new timing; a take on screen is kept, matched to it."""
        self.passes.set_muted(number, muted)
        self._reshow_keeping_take()

    def _reshow_keeping_take(self) -> None:
        """Show the root again after a mute or a removal; a take on screen stays and is matched to what it shows."""
        self.shot.reload(self.passes.open_root())
        self._check_target()
        self._refresh_path()
        self.playback = Playback(self.shot.start, self.shot.end, self.shot.tcps, self.shot.start,
                                 loop=self.playback.loop, ghost=self.playback.ghost)
        if self.sketch is not None:
            self._rematch(time.perf_counter())

    def _show_root(self) -> None:
        self.shot.reload(self.passes.open_root())
        self.playback = Playback(self.shot.start, self.shot.end, self.shot.tcps, self.shot.start,
                                 loop=self.playback.loop, ghost=self.playback.ghost)
        self._after_reload()

    def _check_target(self) -> None:
        if self.selection.target and not self.shot.stage.GetPrimAtPath(self.selection.target):
            raise UsdRetimeError(f"{self.selection.target}: not on the root's stage any more")

    def _after_reload(self) -> None:
        """After a save or a pass removal: the take is in the pass (or was not asked to stay)."""
        self._check_target()
        self._refresh_path()
        self.history.clear()  # the stage under the edits changed: undo goes back no further than a save
        self.sketch = self.take_view = self.take_world = None
        self.match.result = None
        self.match.reset_edits()
        self.playback.set_warp(None, self.shot.start, self.shot.end)
        self.saved_revision = self.timing_revision
