"""Session: wires the models: pen-up → match → timing → preview; what quitting must ask about.

Nothing is written until ``save`` is asked for.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from usdretime.errors import MatchError, PrimError
from usdretime.usd.motion import motion_path
from usdretime.usd.retime import retime
from usdretime.usd.views import View, resolve_view
from usdretime.viewer.models.capture import Capture
from usdretime.viewer.models.match import MatchModel, MatchResult
from usdretime.viewer.models.passes import PassesModel
from usdretime.viewer.models.playback import Playback
from usdretime.viewer.models.selection import Selection, TreeRow, group_tree
from usdretime.viewer.models.shot import ShotModel


@dataclass(frozen=True)
class PenUpReport:
    """What one pen-up led to: the match result and how long it took from pen-up to a ready preview."""

    result: MatchResult
    seconds: float


class Session:
    """The viewer's whole state without GL: shot, selection, capture, match, playback, passes."""

    def __init__(self, shot: ShotModel, *, target: str | None = None, group: Sequence[str] | None = None,
                 view: str = "front", method: str | None = None, threshold: float | None = None,
                 out_dir: Path | None = None) -> None:
        self.shot = shot
        self.selection = Selection()
        self.capture = Capture()
        self.match = MatchModel(method, threshold)
        self.playback = Playback(shot.start, shot.end, shot.tcps, shot.start)
        self.passes = PassesModel(shot.file, out_dir)
        self.view_spec: Any = view
        self.sketch: Any = None
        self.path: Any = None  # the target's MotionPath
        self.saved_revision = 0
        self.timing_revision = 0
        self.message = ""
        if target:
            self.selection.set_target(shot.stage, target)
        if group:
            self.selection.set_group(group)
        self._refresh_path()

    def _refresh_path(self) -> None:
        self.path = motion_path(self.shot.stage, self.selection.target) if self.selection.target else None

    def group_tree(self) -> tuple[tuple[TreeRow, ...], tuple[str, ...]]:
        """``group_tree`` and the group's warnings for the panel, rebuilt only when the stage, target or group changed."""
        key = (id(self.shot.stage), self.selection.target, self.selection.group)
        if getattr(self, "_tree_key", None) != key:
            self._tree_key = key
            self._tree = group_tree(self.shot.stage, self.selection), tuple(self.selection.warnings(self.shot.stage))
        return self._tree

    def set_target(self, path: str) -> None:
        self.selection.set_target(self.shot.stage, path)
        self._refresh_path()
        self.forget_take()

    def forget_take(self) -> None:
        """Drop the current sketch and match (a new target or view makes them meaningless)."""
        self.sketch = None
        self.match.result = None
        self.match.reset_edits()
        self.playback.set_warp(None, self.shot.start, self.shot.end)
        self.capture.last = ()
        self.capture.revision += 1
        self.saved_revision = self.timing_revision

    def view(self) -> Any:
        """The core View the match is made in (a named view, a camera prim, or the free camera's matrix)."""
        return self.view_spec if isinstance(self.view_spec, View) else resolve_view(self.shot.stage, self.view_spec)

    @property
    def timing(self) -> Any:
        r = self.match.result
        return r.timing if r is not None else None

    @property
    def unsaved(self) -> bool:
        """A timing exists that has not been saved as a pass: quitting must ask first."""
        return self.timing is not None and self.timing_revision != self.saved_revision

    def take(self, sketch: Any) -> PenUpReport:
        """A finished performance: match it, retime the keys, start the preview. Nothing is written."""
        t0 = time.perf_counter()
        self.sketch = sketch
        self.match.reset_edits()
        return self._rematch(t0)

    def rematch(self) -> PenUpReport:
        """Match again after a method, threshold or feature edit (the retime updates live)."""
        return self._rematch(time.perf_counter())

    def _rematch(self, t0: float) -> PenUpReport:
        if self.path is None or self.sketch is None:
            raise PrimError("pick a target and act out its motion first")
        r = self.match.compute(self.path, self.view(), self.sketch, self.shot.tcps)
        self.timing_revision += 1
        if r.ok:
            self.playback.set_warp(r.timing.warp, self.shot.start, self.shot.end)
            self.playback.playing = True
            self.message = f"matched {len(r.path_features)} features ({r.timing.method}); playing the new timing"
        else:
            self.playback.set_warp(None, self.shot.start, self.shot.end)
            self.message = r.error or "no match"
        return PenUpReport(r, time.perf_counter() - t0)

    def save(self, path: Path | None = None) -> Path:
        """Write the current timing as a pass on top of the root, then show the root."""
        if self.timing is None or self.sketch is None:
            raise MatchError("there is no timing to save: act out the motion first")
        r = self.match.result
        corr = r.timing.correspondence
        tp = retime(self.shot.stage, self.selection.target, self.sketch, group=list(self.selection.group),
                    view=self.view(), match=self.match.method, threshold=self.match.threshold, correspondence=corr)
        p = self.passes.save(tp, path)
        self._show_root()
        self.saved_revision = self.timing_revision
        self.message = f"saved {p.name} on {self.passes.root.name}"
        return p

    def undo_last_pass(self) -> Any:
        """Remove the newest pass from the root (and its file) and show what is left."""
        e = self.passes.undo_last()
        if e is not None:
            self._show_root()
            self.message = f"removed pass {e.number} ({e.path.name})"
        return e

    def set_muted(self, number: int, muted: bool) -> None:
        self.passes.set_muted(number, muted)
        self._show_root()

    def _show_root(self) -> None:
        self.shot.reload(self.passes.open_root())
        self._after_reload()

    def _after_reload(self) -> None:
        self._refresh_path()
        self.sketch = None
        self.match.result = None
        self.match.reset_edits()
        self.playback.set_warp(None, self.shot.start, self.shot.end)
        self.saved_revision = self.timing_revision
