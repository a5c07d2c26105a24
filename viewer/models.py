"""The viewer's state as small plain models with no GL (usdviewq's way), tested headless on in-memory stages.

    ShotModel     the stage shown (the shot, or its root once a pass is saved), its times
    Selection     target and group, picked from geometry, typed or checked in the prim tree; the CLI's default group
    Capture       arming, the stroke in progress (pen samples in window pixels, y up), the take
    MatchModel    method, threshold, the features on both curves (editable), the Timing or what went wrong
    Playback      the preview clock on the *new* timeline; the stage is read at the warp's inverse
    PassesModel   the passes of the root this session writes: save, undo the last, mute when stack.py has it
    Session       wires them: pen-up → match → timing → preview; what quitting must ask about

Only ``Session`` and ``PassesModel`` touch files, and only when asked to save.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from usdretime.errors import MatchError, PrimError, UsdRetimeError


# --------------------------------------------------------------------------- shot
class ShotModel:
    """The stage on screen and its time facts; ``file`` is the user's shot (never written)."""

    def __init__(self, stage: Any, file: str | os.PathLike[str] | None = None) -> None:
        from pxr import UsdGeom

        self.stage = stage
        self.file = Path(file) if file else None
        self.tcps = float(stage.GetTimeCodesPerSecond())
        self.start = float(stage.GetStartTimeCode())
        self.end = float(stage.GetEndTimeCode())
        self.up_axis = str(UsdGeom.GetStageUpAxis(stage))

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> "ShotModel":
        from usdretime.usd.stage import open_stage

        return cls(open_stage(path), path)

    def animated_prims(self) -> list[str]:
        """Prims whose own transform is keyed: the candidates for a target."""
        from usdretime.usd.motion import is_animated

        return [str(p.GetPath()) for p in self.stage.Traverse() if is_animated(p)]

    def reload(self, stage: Any) -> None:
        """Show another stage (the root after a save) with the same user shot behind it."""
        self.__init__(stage, self.file)


# --------------------------------------------------------------------------- selection
def target_for(stage: Any, prim_path: str) -> str | None:
    """The target a click on ``prim_path`` means: the nearest ancestor-or-self whose transform is keyed."""
    from usdretime.usd.motion import is_animated

    p = stage.GetPrimAtPath(prim_path)
    while p and p.IsValid() and not p.IsPseudoRoot():
        if is_animated(p):
            return str(p.GetPath())
        p = p.GetParent()
    return None


@dataclass
class Selection:
    """The target whose motion is acted out and the group the timing applies to (default as in the CLI)."""

    target: str | None = None
    group: tuple[str, ...] = ()
    group_is_default: bool = True

    def set_target(self, stage: Any, path: str) -> None:
        """Choose ``path`` as the target (it must have a motion path); the default group follows it."""
        from usdretime.usd.group import default_group
        from usdretime.usd.motion import motion_path

        motion_path(stage, path)  # raises PrimError with the reason when it cannot be a target
        self.target = str(stage.GetPrimAtPath(path).GetPath())
        if self.group_is_default or not self.group:
            self.group = tuple(default_group(stage, self.target))
            self.group_is_default = True

    def pick(self, stage: Any, prim_path: str | None) -> bool:
        """A click on geometry: take its nearest keyed ancestor as the target; False when nothing moves there."""
        if prim_path is None:
            return False
        t = target_for(stage, prim_path)
        if t is None:
            return False
        self.set_target(stage, t)
        return True

    def set_group(self, roots: Sequence[str]) -> None:
        self.group = tuple(roots)
        self.group_is_default = False

    def reset_group(self, stage: Any) -> None:
        """The CLI's default group for the target again."""
        from usdretime.usd.group import default_group

        if self.target:
            self.group = tuple(default_group(stage, self.target))
            self.group_is_default = True

    def toggle_root(self, stage: Any, path: str) -> str:
        """The prim tree's checkbox: make ``path`` a group root, or stop it being one; says what changed.

        A root added over existing ones takes them in (they lie under it); a prim already inside a root
        cannot be left out on its own (the group is whole subtrees); emptying the group restores the default.
        """
        from usdretime.usd.group import normalize_roots

        if path in self.group:
            rest = [r for r in self.group if r != path]
            if rest:
                self.set_group(rest)
            else:
                self.reset_group(stage)
            return f"group: {', '.join(self.group)}{' (the default)' if self.group_is_default else ''}"
        outer = next((r for r in self.group if _under(path, r)), None)
        if outer is not None:
            return f"{path} is inside the group root {outer}: uncheck {outer} to retime less"
        self.set_group(normalize_roots(stage, [*self.group, path]))
        return f"group: {', '.join(self.group)}"

    def state_of(self, path: str) -> str:
        """"root" for a group root, "inside" for a prim under one, "" for a prim the timing leaves alone."""
        if path in self.group:
            return "root"
        return "inside" if any(_under(path, r) for r in self.group) else ""

    def warnings(self, stage: Any) -> list[str]:
        """What the group leaves out that the target's world path depends on (the CLI's warnings)."""
        from usdretime.usd.group import group_warnings

        return group_warnings(stage, self.target, list(self.group)) if self.target else []


def _under(path: str, root: str) -> bool:
    return path.startswith(root.rstrip("/") + "/")


@dataclass(frozen=True)
class TreeRow:
    """One prim of the group panel's tree."""

    path: str
    name: str
    depth: int  # 0 for a child of the pseudo-root
    state: str  # Selection.state_of
    keyed: bool  # its own transform is keyed (a possible target)
    target: bool


def group_tree(stage: Any, selection: Selection) -> tuple[TreeRow, ...]:
    """The prim hierarchy depth-first, each prim with its place in the group: what the panel lists."""
    from usdretime.usd.motion import is_animated

    rows = []
    for p in stage.Traverse():
        path = str(p.GetPath())
        rows.append(TreeRow(path, p.GetName(), p.GetPath().pathElementCount - 1, selection.state_of(path),
                            bool(is_animated(p)), path == selection.target))
    return tuple(rows)


# --------------------------------------------------------------------------- capture
class Capture:
    """One take: armed by a key, pen-down starts the stroke, pen-up ends it and makes the Sketch.

    Samples are ``usdretime.devices.PenSample`` in window pixels, y up (a tablet's are mapped there).
    """

    def __init__(self) -> None:
        from usdretime.devices.samples import StrokeRecorder

        self._recorder_type = StrokeRecorder
        self.armed = False
        self.recorder = StrokeRecorder()
        self.last: tuple[Any, ...] = ()  # the finished stroke shown after pen-up
        self.revision = 0  # bumps when the stroke on screen changes (renderers re-upload then)

    def arm(self) -> None:
        self.armed = True
        self.recorder = self._recorder_type()

    def disarm(self) -> None:
        self.armed = False
        self.recorder.finish()

    @property
    def in_stroke(self) -> bool:
        return self.armed and self.recorder.in_stroke

    def feed(self, samples: Sequence[Any]) -> tuple[Any, ...] | None:
        """Take pen samples; return the stroke a pen-up completed (capture then disarms), else None."""
        if not self.armed or not samples:
            return None
        done = self.recorder.add(samples)
        if self.recorder.in_stroke or done:
            self.revision += 1
        if done:
            self.last = done[-1]
            self.armed = False
            return done[-1]
        return None

    def stroke(self) -> tuple[Any, ...]:
        """The stroke on screen: the one in progress, else the last finished one."""
        cur = self.recorder.current
        return cur if cur else self.last

    def points(self, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(n, 2) pixel positions and (n,) pressures of the stroke on screen, from sample ``start`` on."""
        s = self.stroke()[start:]
        if not s:
            return np.zeros((0, 2)), np.zeros(0)
        return np.array([(q.x, q.y) for q in s], dtype=np.float64), np.array([q.pressure for q in s], dtype=np.float64)


def stroke_to_sketch(stroke: Sequence[Any], extent: tuple[float, float], view: Any) -> Any:
    """The Sketch of a stroke in window pixels (the devices' own conversion, positions / max(extent))."""
    from usdretime.devices.samples import stroke_sketch

    return stroke_sketch(list(stroke), extent, view=view, info={"device": "viewer"})


# --------------------------------------------------------------------------- match
@dataclass(frozen=True, eq=False)
class MatchResult:
    """What the last match gave: the Timing (None on failure), the features on both curves, and the problem."""

    timing: Any  # usdretime.usd.retime.Timing | None
    path_features: tuple[Any, ...]
    sketch_features: tuple[Any, ...]
    error: str | None = None
    advice: str | None = None
    edited: bool = False
    seconds: float = 0.0  # how long the match took

    @property
    def ok(self) -> bool:
        return self.timing is not None


def available_methods() -> tuple[str, ...]:
    """The matching methods the core offers (``auto``/``dp`` appear when the matching work lands)."""
    from usdretime.usd.retime import METHODS

    return tuple(METHODS)


class MatchModel:
    """Method, threshold and feature edits; ``compute`` runs the core's ``time_keys`` (pure, no writes)."""

    def __init__(self, method: str | None = None, threshold: float | None = None) -> None:
        from usdretime.timing.features import DEFAULT_THRESHOLD

        self.method = method or available_methods()[0]
        self.threshold = DEFAULT_THRESHOLD if threshold is None else float(threshold)
        self.path_edit: list[Any] | None = None  # user-edited feature lists (None: found automatically)
        self.sketch_edit: list[Any] | None = None
        self.result: MatchResult | None = None

    def reset_edits(self) -> None:
        self.path_edit = self.sketch_edit = None

    def curves(self, path: Any, view: Any, sketch: Any) -> tuple[np.ndarray, np.ndarray]:
        """The two curves features live on: the projected path and the smoothed sketch (as the core uses them)."""
        from usdretime.timing.mapping import smooth

        return view.project(path.positions), smooth(sketch.t, sketch.xy)

    def compute(self, path: Any, view: Any, sketch: Any, tcps: float) -> MatchResult:
        """Match ``sketch`` to ``path`` in ``view``; a mismatch is a result that says what differs, not an exception."""
        import time as _time

        from usdretime.timing.editing import edited_correspondence
        from usdretime.timing.features import find_features
        from usdretime.usd.retime import time_keys

        t0 = _time.perf_counter()
        path_xy, sk_xy = self.curves(path, view, sketch)
        pf = self.path_edit if self.path_edit is not None else find_features(path_xy, self.threshold)
        sf = self.sketch_edit if self.sketch_edit is not None else find_features(sk_xy, self.threshold)
        edited = self.path_edit is not None or self.sketch_edit is not None
        try:
            corr = edited_correspondence(pf, sf) if edited else None  # the CLI's --path-peaks/--sketch-peaks way
            timing = time_keys(path, view, sketch, tcps=tcps, method=self.method, threshold=self.threshold, correspondence=corr)
        except UsdRetimeError as e:
            self.result = MatchResult(None, tuple(pf), tuple(sf), str(e), _advice(pf, sf), edited, _time.perf_counter() - t0)
            return self.result
        c = timing.correspondence
        self.result = MatchResult(timing, tuple(c.path), tuple(c.sketch), None, None, edited, _time.perf_counter() - t0)
        return self.result

    # -- peak editing (the paper's section 5), through the core's usdretime.timing.editing ----------------
    def _lists(self) -> tuple[list[Any], list[Any]]:
        r = self.result
        pf = list(self.path_edit if self.path_edit is not None else (r.path_features if r else ()))
        sf = list(self.sketch_edit if self.sketch_edit is not None else (r.sketch_features if r else ()))
        return pf, sf

    def remove(self, curve: str, number: int) -> None:
        """Remove feature ``number`` (numbered as ``usdretime peaks`` prints them) from "path" or "sketch"."""
        from usdretime.timing.editing import remove_feature

        self._set(curve, remove_feature(self._lists()[curve == "sketch"], number, CURVE_NAMES[curve]))

    def add(self, curve: str, index: int, xy: np.ndarray) -> None:
        """Add a feature at sample ``index`` of ``curve`` (its points ``xy``), kept in order along the curve."""
        from usdretime.timing.editing import add_feature

        self._set(curve, add_feature(xy, self._lists()[curve == "sketch"], index, CURVE_NAMES[curve]))

    def _set(self, curve: str, features: list[Any]) -> None:
        pf, sf = self._lists()
        self.path_edit, self.sketch_edit = (features, sf) if curve == "path" else (pf, features)


CURVE_NAMES = {"path": "the motion path", "sketch": "the sketch"}


def _advice(pf: Sequence[Any], sf: Sequence[Any]) -> str:
    """What to do about a mismatch, in the words of the markers on screen."""
    if len(pf) != len(sf):
        more = "sketch" if len(sf) > len(pf) else "motion path"
        return (
            f"{len(pf) - 2} peak(s) on the path, {len(sf) - 2} on the sketch: click a marker on the {more} to "
            "remove it, click the other curve to add one, or change the threshold ([ and ])"
        )
    for i, (a, b) in enumerate(zip(pf, sf)):
        if not set(a.kinds) & set(b.kinds):
            return f"marker {i} is a {a.kind} on the path but a {b.kind} on the sketch: sketch the same shape, or edit the markers"
    return "edit the markers or change the threshold"


# --------------------------------------------------------------------------- playback
@dataclass
class Playback:
    """The preview clock, on the new timeline; ``stage_time`` is where the stage is read (the warp's inverse)."""

    start: float = 0.0
    end: float = 1.0
    tcps: float = 24.0
    time: float = 0.0
    playing: bool = False
    loop: bool = True
    ghost: bool = True
    warp: Any = None  # the TimeWarp being previewed, or None (the shot's own timing)

    def set_warp(self, warp: Any, old_start: float, old_end: float) -> None:
        """Preview ``warp``: the timeline becomes the new range; the clock starts at its beginning."""
        self.warp = warp
        if warp is None:
            self.start, self.end = old_start, old_end
        else:
            self.start, self.end = float(warp(old_start)), float(warp(old_end))
        self.time = self.start

    def stage_time(self, t: float | None = None) -> float:
        """The stage time that shows new time ``t``: ``warp⁻¹(t)`` — the stage is read, never written."""
        t = self.time if t is None else t
        return float(self.warp.inverse()(t)) if self.warp is not None else float(t)

    def advance(self, seconds: float) -> None:
        """Move the clock by wall ``seconds`` when playing; loop or stop at the end."""
        if not self.playing:
            return
        self.time += seconds * self.tcps
        if self.time > self.end:
            if self.loop and self.end > self.start:
                self.time = self.start + (self.time - self.start) % (self.end - self.start)
            else:
                self.time, self.playing = self.end, False

    def scrub(self, t: float) -> None:
        self.time = min(max(float(t), self.start), self.end)

    def step(self, frames: float) -> None:
        self.scrub(self.time + frames)

    def toggle(self) -> None:
        if not self.playing and self.time >= self.end:
            self.time = self.start
        self.playing = not self.playing


# --------------------------------------------------------------------------- passes
class PassesModel:
    """The passes of the root this session writes, through the passes work's ``usdretime.passes.stack``.

    The root is ``<shot>.retimed.usda`` beside the shot (or in ``out_dir``), made on the first save;
    a shot that is itself a root is stacked onto directly.
    """

    def __init__(self, shot_file: Path | None, out_dir: Path | None = None) -> None:
        from usdretime.passes import stack

        self.shot_file = shot_file
        if shot_file is not None and stack.is_root(shot_file):
            self.root = Path(shot_file)
        else:
            base = out_dir or (shot_file.parent if shot_file else Path.cwd())
            self.root = Path(base) / f"{shot_file.stem if shot_file else 'shot'}.retimed.usda"
        self.revision = 0  # bumps on every change, so a panel knows to re-read

    @property
    def exists(self) -> bool:
        return self.root.exists()

    def entries(self) -> tuple[Any, ...]:
        """``stack.PassInfo`` for each pass, oldest first (empty before the first save)."""
        from usdretime.passes import stack

        return stack.describe(stack.load(self.root)) if self.exists else ()

    def save(self, tp: Any, path: Path | None = None) -> Path:
        """Write the timing pass and stack it as the root's strongest (the root is made on the first save)."""
        from usdretime.passes import stack

        if not self.exists:
            if self.shot_file is None:
                raise UsdRetimeError("the shot has no file to build a root on; open the shot from a file")
            p = Path(path) if path else self.root.parent / f"{self.root.stem}.pass-001.usda"
            entry = stack.start(self.root, self.shot_file, tp, p, force=path is not None)
        else:
            entry = stack.add(self.root, tp, path, force=path is not None)
        self.revision += 1
        return Path(entry.path)

    def set_muted(self, number: int, muted: bool) -> None:
        from usdretime.passes import stack

        (stack.mute if muted else stack.unmute)(self.root, number)
        self.revision += 1

    def undo_last(self) -> Any:
        """Take the newest pass out of the root and delete its file (the viewer made it)."""
        from usdretime.passes import stack

        if not self.exists or not stack.load(self.root).passes:
            return None
        e = stack.undo(self.root, delete=True)
        self.revision += 1
        return e

    def open_root(self) -> Any:
        """The composed root (live passes over the shot), freshly read."""
        from pxr import Sdf, Usd

        layer = Sdf.Layer.FindOrOpen(str(self.root))
        layer.Reload()
        for sub in layer.subLayerPaths:  # passes written since the last read
            found = Sdf.Layer.Find(layer.ComputeAbsolutePath(sub))
            if found is not None:
                found.Reload()
        return Usd.Stage.Open(layer)


# --------------------------------------------------------------------------- session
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
        from usdretime.usd.motion import motion_path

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
        from usdretime.usd.views import View, resolve_view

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
        import time as _time

        t0 = _time.perf_counter()
        self.sketch = sketch
        self.match.reset_edits()
        return self._rematch(t0)

    def rematch(self) -> PenUpReport:
        """Match again after a method, threshold or feature edit (the retime updates live)."""
        import time as _time

        return self._rematch(_time.perf_counter())

    def _rematch(self, t0: float) -> PenUpReport:
        import time as _time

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
        return PenUpReport(r, _time.perf_counter() - t0)

    def save(self, path: Path | None = None) -> Path:
        """Write the current timing as a pass on top of the root, then show the root."""
        from usdretime.usd.retime import retime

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
