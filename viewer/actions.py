"""Every viewer action, its keyboard shortcut and its help line, over the Session and the camera — no GL.

The window maps keys and clicks to ``Controller.do(name)``; the panels call the same names, so
every button has a shortcut and the help overlay (``?``) is generated from ``SHORTCUTS``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from usdretime.errors import UsdRetimeError
from usdretime.timing import DoubtfulResult
from usdretime.viewer.camera import Camera, named_camera, prim_camera
from usdretime.viewer.frame import frame_positions, spacing_times
from usdretime.viewer.models.match import available_methods
from usdretime.viewer.models.selection import target_for
from usdretime.viewer.words import viewer_words

# (key as GLFW names it, modifiers, action, help)
SHORTCUTS: tuple[tuple[str, str, str, str], ...] = (
    ("R", "", "arm", "ready to take (always: every drag in the view is a take; R stays for old habits)"),
    ("ESCAPE", "", "disarm", "drop the stroke being drawn / close the help or a question"),
    ("SPACE", "", "play", "play or pause the preview"),
    ("L", "", "loop", "loop the preview"),
    ("G", "", "ghost", "ghost the original timing"),
    ("O", "", "onion", "onion skin: the group at N frames before and after the playhead (N in the panel)"),
    ("LEFT", "", "step_back", "one frame back"),
    ("RIGHT", "", "step_fwd", "one frame on"),
    ("HOME", "", "rewind", "to the start of the playback range"),
    ("END", "", "to_end", "to the end of the playback range"),
    ("1", "", "view_front", "front view"),
    ("2", "", "view_side", "side view"),
    ("3", "", "view_top", "top view"),
    ("4", "", "view_persp", "free perspective camera"),
    ("5", "", "view_camera", "next camera prim of the shot"),
    ("F", "", "frame", "frame the target's path"),
    ("EQUAL", "", "zoom_in", "zoom in (or scroll)"),
    ("MINUS", "", "zoom_out", "zoom out (or scroll)"),
    ("TAB", "", "next_target", "next keyed prim as the target"),
    ("P", "", "pick", "pick the target under the pointer (or click it)"),
    ("PAGE_UP", "", "group_up", "widen the group to the parent prim"),
    ("PAGE_DOWN", "", "group_default", "the default group again"),
    ("M", "", "method", "next matching method"),
    ("LEFT_BRACKET", "", "threshold_down", "lower the peak threshold"),
    ("RIGHT_BRACKET", "", "threshold_up", "raise the peak threshold"),
    ("X", "", "remove_feature", "remove the marker under the pointer (or click it)"),
    ("A", "", "add_feature", "add a feature on the curve under the pointer (or shift-click)"),
    ("U", "", "reset_features", "undo feature edits: find features again"),
    ("S", "", "save", "save the timing as a pass on top of the root"),
    ("Z", "CTRL+SHIFT", "redo", "redo the last undone edit (a save is written again, or refused saying why)"),
    ("Z", "CTRL", "undo", "undo the last edit of this session (take, markers, threshold, method, target, group, reading); "
     "over a save it asks whether to remove that pass"),
    ("DELETE", "CTRL", "remove_pass", "remove the newest pass from the root (asks; deletes its file only if this session wrote it)"),
    ("C", "", "chart", "show the timing chart"),
    ("N", "", "snap", "snap the new key times to whole frames (the CLI's --snap 1)"),
    ("E", "", "reading", "an uncertain start or end (both readings on the time slider): switch to the other reading, "
     "or back (the CLI's --start/--end)"),
    ("T", "", "spacing", "per-frame spacing ticks on the path: old timing (grey) and new (orange)"),
    ("SLASH", "SHIFT", "help", "this help"),
    ("H", "", "help", "this help"),
    ("Q", "", "quit", "quit (asks first while a take is in no pass: S saves, K keeps it for the next view, D discards)"),
)
MOUSE_HELP = (
    ("left drag", "a take: act out the motion (not from a marker, a joint or a panel)"),
    ("alt + left drag", "orbit (or right drag)"),
    ("middle drag", "pan (or alt + middle, shift + right drag)"),
    ("wheel", "zoom"),
    ("click marker", "remove that feature"),
    ("shift-click curve", "add a feature there"),
    ("click geometry/path", "pick the target"),
    ("click a joint", "act out that joint (a Skeleton target)"),
    ("drag the time slider", "scrub"),
    ("ctrl+N", "mute / unmute pass N"),
)
QUESTION_HELP = (  # the keys of the questions the viewer asks (each also has its buttons)
    ("Y / Enter", "yes: remove the pass; undo a save and remove its pass; write a doubtful timing anyway"),
    ("N", "no: keep the pass (undo a save but keep it); cancel a doubtful save"),
    ("S / K / D", "quitting with takes in no pass: save the one on screen / keep them for the next view / discard them"),
    ("Esc", "cancel the question"),
)
# each question's answers, in button order: (button label, keys as GLFW names them, action); the first key is the
# one the button names ("remove [Y]"), the others answer the same (Enter for yes, N for no)
ANSWERS: dict[str, tuple[tuple[str, tuple[str, ...], str], ...]] = {
    "quit": (("save and quit", ("S",), "save_quit"), ("keep for the next view", ("K", "Q"), "keep_quit"),
             ("discard", ("D",), "discard_quit"), ("stay", ("ESCAPE",), "disarm")),
    "doubt": (("write it anyway", ("Y", "ENTER"), "write_anyway"), ("cancel", ("ESCAPE", "N"), "disarm")),
    "undo_save": (("remove the pass, take back", ("Y", "ENTER"), "confirm_undo_save"), ("keep the pass", ("N",), "keep_undo_save"),
                  ("cancel", ("ESCAPE",), "disarm")),
    "remove": (("remove", ("Y", "ENTER"), "confirm_remove"), ("keep", ("ESCAPE", "N"), "disarm")),
}
PICK_RADIUS = 8.0  # pixels
NOT_EDITS = frozenset({"undo", "redo", "confirm_undo_save", "keep_undo_save"})  # they move through the history, not onto it
MERGED = frozenset({"threshold_down", "threshold_up", "zoom_in", "zoom_out"})  # a run of these is one undo step


def _view_name(spec: Any) -> str:
    return spec if isinstance(spec, str) else "the free camera"


@dataclass
class ViewState:
    """What the window shows apart from the session: camera, strips, overlays, the quit question."""

    camera: Camera
    size: tuple[int, int]
    chart: bool = False
    help: bool = False
    asking_quit: bool = False
    asking_remove: Any = None  # the PassEntry the "remove pass?" question is about
    asking_doubt: str | None = None  # the reason a save's self-check doubts the timing: the confirm is open
    asking_undo_save: Any = None  # the TakeRecord whose save an undo would go back over (its pass still on the root)
    discard: bool = False  # the person chose to discard the takes not in a pass (the recovery journal goes too)
    quit: bool = False
    pointer: tuple[float, float] = (0.0, 0.0)  # window pixels, y up
    regions: Any = None  # {name: (x, y from the top-left, w, h)} of the window's fixed regions (frame.Layout.regions)
    controls: Any = None  # {label: (x, y from the top-left, w, h)} of each panel control as last drawn
    handles: Any = None  # (n, 2) pixels of the markers and joints as last drawn: a press there picks, not takes
    panels: tuple[tuple[float, float, float, float], ...] = ()  # the panels' rects last drawn (x, y from top-left, w, h)
    shift: bool = False
    spacing: bool = True  # per-frame spacing ticks on the path (old timing and new)
    chart_hover: int | None = None  # the key whose chart tick the pointer is over (its old → new frame is read out)
    revision: int = 0  # bumps when the cached backdrop must be redrawn


class Controller:
    """Runs actions on a Session and a ViewState; ``project`` and ``pick_mesh`` come from the window."""

    def __init__(self, session: Any, state: ViewState, *, project: Callable[[np.ndarray], np.ndarray],
                 pick_mesh: Callable[[tuple[float, float]], str | None] = lambda p: None,
                 frame: Callable[[], None] = lambda: None) -> None:
        self.s = session
        self.v = state
        self.project = project
        self.pick_mesh = pick_mesh
        self.frame_cb = frame
        self.cameras = [str(p.GetPath()) for p in session.shot.stage.Traverse() if p.GetTypeName() == "Camera"]
        self.log: Callable[[dict], None] = lambda e: None
        self.logging = False  # whether actions log the state after them (the window's --log)

    def dirty(self) -> None:
        self.v.revision += 1

    def on_panel(self, p: tuple[float, float]) -> bool:
        """Whether window point ``p`` (y up) lies on a panel: a press there is the panel's, whatever imgui last saw."""
        x, y = p[0], self.v.size[1] - p[1]
        return any(rx <= x <= rx + rw and ry <= y <= ry + rh for rx, ry, rw, rh in self.v.panels)

    def do(self, name: str) -> None:
        """Run action ``name``; a problem becomes the status message, never an exception in the loop.

        Whatever it changed of the session's edits is one undo step (undo and redo themselves excepted).
        """
        fn = getattr(self, f"a_{name}", None)
        if fn is None:
            raise KeyError(f"no viewer action {name!r}")
        self.edit(name, fn, merge=name in MERGED)

    def edit(self, label: str, fn: Callable[..., Any], *args: Any, merge: bool = False) -> None:
        """Run ``fn(*args)`` as one undoable step named ``label`` (``merge``: a run of them is one, as a slider drag)."""
        before = self.s.edit_state()
        self.s.message = ""  # the status line says what this action did, never what an earlier one did
        try:
            fn(*args)
        except UsdRetimeError as e:
            self.s.message = str(e)
        if label not in NOT_EDITS:
            self.s.history.record(label, before, self.s.edit_state(), merge=merge)
        self.dirty()
        if self.logging:
            self.log({"event": "action", "name": label, **self.state_log()})

    def state_log(self) -> dict:
        """What the tests wait on: the session's state after an action, as plain values."""
        s, r = self.s, self.s.match.result
        return {"target": s.selection.target, "joint": s.selection.joint, "joints_px": [list(j) for j in self.joints_px()],
                "group": list(s.selection.group), "take": s.sketch is not None,
                "unsaved": s.unsaved, "matched": bool(r is not None and r.ok), "asking_quit": self.v.asking_quit,
                "asking_remove": self.v.asking_remove is not None, "asking_doubt": self.v.asking_doubt,
                "doubtful": bool(r is not None and r.doubtful), "backwards": bool(r is not None and r.backwards),
                "asking_undo_save": self.v.asking_undo_save is not None,
                "quit": self.v.quit, "message": s.message,
                "takes": [[r.state, r.pass_number] for r in s.takes.records],
                "journal": None if s.journal is None else [str(s.journal.path), s.journal.written],
                "view": s.view_spec if isinstance(s.view_spec, str) else "free", "undo": len(s.history.undo_stack),
                "redo": len(s.history.redo_stack), "method": s.match.method, "threshold": s.match.threshold,
                "passes": [[e.number, str(e.path), e.muted] for e in s.passes.entries()],
                "regions": self.v.regions, "controls": self.v.controls,
                "key_times": s.path.key_times.tolist() if s.path is not None else None,
                "new_key_times": s.timing.new_key_times.tolist() if s.timing is not None else None,
                "readings": self.readings_log(),
                "options": s.options.to_record(), "time": s.playback.time, "playing": s.playback.playing,
                "onion": [t for t, _ in s.playback.onion_times()], "play_range": [s.playback.start, s.playback.end],
                **self.picture_log()}

    def readings_log(self) -> dict | None:
        """Both readings of an uncertain start or end as plain values (None: the take has one reading)."""
        rd = self.s.readings
        if rd is None:
            return None
        other = rd.unchosen
        return {"ends": [list(e) for e in rd.ends], "using_other": rd.other_in_use, "in_use": rd.words()[0],
                "not_in_use": rd.words()[1], "said": rd.said(), "refused": rd.refused, "pending": rd.pending,
                "other_key_times": None if other is None else other.new_key_times.tolist()}

    def picture_log(self) -> dict:
        """Where the path, the take and the markers are in window pixels (y up), and the panels' rects."""
        path_px, sk_px = self.curves_px()
        r = self.s.match.result
        markers = []
        if r is not None:
            for curve, feats, px in (("path", r.path_features, path_px), ("sketch", r.sketch_features, sk_px)):
                if px is not None:
                    markers += [[curve, i, *px[min(f.index, len(px) - 1)].tolist()] for i, f in enumerate(feats)]
        spacing: dict[str, Any] = {"shown": self.v.spacing, "old": None, "new": None}
        if self.s.path is not None:
            old_t, new_t = spacing_times(self.s.path, self.s.timing)
            spacing["old_times"] = old_t.tolist()
            spacing["new_times"] = None if new_t is None else new_t.tolist()
            spacing["old"] = self.project(frame_positions(self.s.path, old_t)).tolist()
            spacing["new"] = None if new_t is None else self.project(frame_positions(self.s.path, new_t)).tolist()
        return {"path_px": None if path_px is None else path_px.tolist(), "spacing": spacing,
                "sketch_px": None if sk_px is None else sk_px.tolist(),
                "markers": markers, "panels": [list(p) for p in self.v.panels], "size": list(self.v.size),
                "features": None if r is None else {"path": [f.to_dict() for f in r.path_features],
                                                    "sketch": [f.to_dict() for f in r.sketch_features]}}

    def take(self, sketch: Any, world: Any = None) -> Any:
        """A finished take from the window: matched at once, one undoable step."""
        out: list[Any] = []
        self.edit("take", lambda: out.append(self.s.take(sketch, world)))
        return out[0] if out else None

    def set_method(self, method: str) -> None:
        """The panel's method list: the same step as M."""
        def go() -> None:
            self.s.match.method = method
            self._rematch()

        self.edit("method", go)

    def set_threshold(self, th: float) -> None:
        """The panel's slider: one undo step per drag."""
        def go() -> None:
            self.s.match.threshold = float(th)
            self.s.match.reset_edits()
            self._rematch()

        self.edit("threshold", go, merge=True)

    # -- capture and preview
    def a_arm(self) -> None:
        self.s.capture.arm()
        if not self.s.message:  # what the viewer already says (a recovered take, a match) stays
            self.s.message = "drag in the view to act out the motion at the speed you imagine (no need to press R)"

    def a_disarm(self) -> None:
        v = self.v
        if v.help or v.asking_quit or v.asking_remove is not None or v.asking_undo_save is not None or v.asking_doubt is not None:
            v.help = v.asking_quit = False
            v.asking_remove = v.asking_undo_save = v.asking_doubt = None
            self.s.message = ""
            return
        self.s.capture.disarm()

    def a_play(self) -> None:
        self.s.playback.toggle()

    def a_loop(self) -> None:
        self.s.playback.loop = not self.s.playback.loop

    def a_ghost(self) -> None:
        self.s.playback.ghost = not self.s.playback.ghost

    def a_onion(self) -> None:
        self.s.playback.onion = not self.s.playback.onion

    def a_step_back(self) -> None:
        self.s.playback.playing = False
        self.s.playback.step(-1)

    def a_step_fwd(self) -> None:
        self.s.playback.playing = False
        self.s.playback.step(1)

    def a_rewind(self) -> None:
        self.s.playback.scrub(self.s.playback.start)

    def a_to_end(self) -> None:
        self.s.playback.playing = False
        self.s.playback.scrub(self.s.playback.end)

    def set_play_range(self, start: float, end: float) -> None:
        """The time slider's start/end fields: the frames played, inside the timing's own range, start before end."""
        pb = self.s.playback
        lo, hi = self.s.playback_bounds()
        start, end = min(max(float(start), lo), hi), min(max(float(end), lo), hi)
        if end - start < 1.0:
            self.s.message = f"the playback range needs start before end (within {lo:g}-{hi:g})"
            return
        pb.start, pb.end = start, end
        pb.scrub(pb.time)
        self.dirty()

    # -- views
    def _set_camera(self, cam: Camera, spec: Any) -> None:
        """Another view: the next take is drawn in it; the take on screen stays matched in its own view."""
        self.v.camera = cam
        self.s.view_spec = spec
        if self.s.sketch is not None and spec != self.s.take_view:
            self.s.message = f"view {spec}: the take stays matched in the view it was drawn in ({_view_name(self.s.take_view)})"
        self.frame_cb()

    def a_view_front(self) -> None:
        self._set_camera(named_camera("front", self.s.shot.up_axis), "front")

    def a_view_side(self) -> None:
        self._set_camera(named_camera("side", self.s.shot.up_axis), "side")

    def a_view_top(self) -> None:
        self._set_camera(named_camera("top", self.s.shot.up_axis), "top")

    def a_view_persp(self) -> None:
        cam = replace(self.v.camera, mode="persp", prim_matrix=None)
        self.v.camera = cam
        self.sync_free_view()
        self.frame_cb()

    def a_view_camera(self) -> None:
        if not self.cameras:
            self.s.message = "the shot has no camera prims"
            return
        cur = self.s.view_spec if isinstance(self.s.view_spec, str) else None
        nxt = self.cameras[(self.cameras.index(cur) + 1) % len(self.cameras)] if cur in self.cameras else self.cameras[0]
        self._set_camera(prim_camera(self.s.shot.stage, nxt, self.v.camera), nxt)

    def sync_free_view(self) -> None:
        """In the free camera the match is made in its own projection: record it as a matrix view."""
        from usdretime.usd.views import matrix_view

        if self.v.camera.mode != "persp":
            return
        aspect = self.v.size[0] / max(1, self.v.size[1])
        m = self.v.camera.world_to_clip(aspect).copy()
        m[:, 0] *= aspect  # isotropic view plane, as the core's camera views
        self.s.view_spec = matrix_view(m.reshape(-1))  # the take on screen keeps its own view (Session.take_view)

    def a_frame(self) -> None:
        self.frame_cb()

    def a_zoom_in(self) -> None:
        self.v.camera = self.v.camera.zoom(0.85)
        self.sync_free_view()

    def a_zoom_out(self) -> None:
        self.v.camera = self.v.camera.zoom(1 / 0.85)
        self.sync_free_view()

    # -- selection
    def a_next_target(self) -> None:
        anim = self.s.shot.animated_prims()
        if not anim:
            return
        cur = self.s.selection.target
        nxt = anim[(anim.index(cur) + 1) % len(anim)] if cur in anim else anim[0]
        self.s.set_target(nxt)
        self.frame_cb()

    def a_pick(self) -> None:
        self.click(self.v.pointer, pick_only=True)

    def a_group_up(self) -> None:
        g = self.s.selection.group
        if not g:
            return
        parent = g[0].rsplit("/", 1)[0]
        if parent:
            self.s.selection.set_group([parent])
            self.s.message = f"group: {parent}"

    def a_group_default(self) -> None:
        self.s.selection.reset_group(self.s.shot.stage)

    def toggle_group(self, path: str) -> None:
        """The prim tree's checkbox for ``path`` (one undo step)."""
        def go() -> None:
            self.s.message = self.s.selection.toggle_root(self.s.shot.stage, path)

        self.edit("group", go)

    # -- match
    def a_method(self) -> None:
        ms = available_methods()
        self.s.match.method = ms[(ms.index(self.s.match.method) + 1) % len(ms)] if self.s.match.method in ms else ms[0]
        self._rematch()

    def a_threshold_down(self) -> None:
        self.s.match.threshold = max(0.005, self.s.match.threshold / 1.25)
        self.s.match.reset_edits()
        self._rematch()

    def a_threshold_up(self) -> None:
        self.s.match.threshold = min(0.5, self.s.match.threshold * 1.25)
        self.s.match.reset_edits()
        self._rematch()

    def a_reset_features(self) -> None:
        self.s.match.reset_edits()
        self._rematch()

    def _rematch(self) -> None:
        if self.s.sketch is not None:
            rep = self.s.rematch()
            self.log({"event": "rematch", "ok": rep.result.ok, "seconds": rep.seconds})

    def curves_px(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The path and the sketch in window pixels (where the markers are drawn)."""
        path_px = self.project(self.s.path.positions) if self.s.path is not None else None
        return path_px, self.sketch_px()

    def sketch_px(self) -> np.ndarray | None:
        """The take in window pixels: its world points through the camera (it lives in the view's space)."""
        if self.s.sketch is not None and self.s.take_world is not None:
            return self.project(self.s.take_world)
        return sketch_pixels(self.s, self.sketch_box())

    def sketch_box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Where a sketch loaded from a file is drawn: the path's own box lifted above it (the paper's Figure 2)."""
        above = room_above(self.s, self.v.camera)
        if above is None:
            return None
        px = self.project(above)
        return px.min(axis=0), px.max(axis=0)

    def marker_at(self, p: tuple[float, float]) -> tuple[str, int] | None:
        """The marker a click at ``p`` means: on the curve under the pointer (the nearer curve), its nearest marker.

        Where a path and a sketch marker overlap, the curve the pointer is on decides, not the marker drawn last.
        """
        r = self.s.match.result
        if r is None:
            return None
        path_px, sk_px = self.curves_px()
        q = np.asarray(p, dtype=np.float64)
        best = None  # (distance to the curve, distance to the marker, curve, number)
        for curve, feats, px in (("path", r.path_features, path_px), ("sketch", r.sketch_features, sk_px)):
            if px is None or not len(px) or not feats:
                continue
            d_marker = [float(np.hypot(*(px[min(f.index, len(px) - 1)] - q))) for f in feats]
            i = int(np.argmin(d_marker))
            if d_marker[i] > PICK_RADIUS * 1.5:
                continue
            d_curve = float(np.min(np.hypot(*(px - q).T)))
            cand = (d_curve, d_marker[i], curve, i)
            if best is None or cand[:2] < best[:2]:
                best = cand
        return None if best is None else (best[2], best[3])

    def a_remove_feature(self) -> None:
        m = self.marker_at(self.v.pointer)
        if m is None:
            self.s.message = "no feature marker under the pointer"
            return
        self.s.match.remove(*m)
        self._rematch()

    def a_add_feature(self) -> None:
        if self.s.sketch is None:
            return
        path_px, sk_px = self.curves_px()
        path_xy, sk_xy = self.s.match.curves(self.s.path, self.s.view(), self.s.sketch)
        best = None
        for curve, px, xy in (("path", path_px, path_xy), ("sketch", sk_px, sk_xy)):
            if px is None:
                continue
            d = np.hypot(*(px - np.asarray(self.v.pointer)).T)
            i = int(np.argmin(d))
            if d[i] <= PICK_RADIUS and (best is None or d[i] < best[0]):
                best = (float(d[i]), curve, i, xy)
        if best is None:
            self.s.message = "point at the path or the stroke to add a feature there"
            return
        self.s.match.add(best[1], best[2], best[3])
        self._rematch()

    # -- passes
    def a_save(self) -> None:
        """S: save the take as a pass; a timing the self-check doubts opens a confirm with the reason (Y writes it
        anyway, Esc cancels) and writes nothing until then."""
        try:
            p = self.s.save()
        except DoubtfulResult as e:
            self.v.asking_doubt = viewer_words(e.check.message())
            self.s.message = f"doubtful: {self.v.asking_doubt}; Y writes it anyway, Esc cancels"
            self.log({"event": "doubtful", "reason": str(e)})
            return
        self.log({"event": "save", "pass": str(p)})
        self.v.asking_quit = False

    def a_write_anyway(self) -> None:
        """Y to the doubtful save's confirm: write the timing the self-check doubts, as the person decided."""
        if self.v.asking_doubt is None:
            return
        self.v.asking_doubt = None
        p = self.s.save(accept_doubtful=True)
        self.log({"event": "save", "pass": str(p), "doubtful": True})
        self.v.asking_quit = False

    def a_undo(self) -> None:
        """Ctrl+Z; going back over a save whose pass is still on the root asks first whether to remove that pass."""
        rec = self.s.undo_unsaves()
        if rec is not None:
            self.v.asking_undo_save = rec
            self.s.message = (f"undo the save of pass {rec.pass_number} ({Path(rec.pass_path or '').name})? Y removes the pass "
                              "and deletes its file (this session wrote it), and the take is back to save again; "
                              "N keeps the pass and shows its take; Esc does nothing")
            return
        self.s.undo()
        self.frame_cb()

    def a_confirm_undo_save(self) -> None:
        """Y to "undo the save?": the pass leaves the root (its file deleted), its take is back, unsaved."""
        self._answer_undo_save(remove_pass=True)

    def a_keep_undo_save(self) -> None:
        """N to "undo the save?": the pass stays on disk; its take is shown again, saved in it."""
        self._answer_undo_save(remove_pass=False)

    def _answer_undo_save(self, *, remove_pass: bool) -> None:
        if self.v.asking_undo_save is None:
            return
        self.v.asking_undo_save = None
        self.s.undo(remove_pass=remove_pass)
        self.frame_cb()

    def a_redo(self) -> None:
        self.s.redo()
        self.frame_cb()

    def a_remove_pass(self) -> None:
        """Ask before taking the newest pass out of the root (Y or Enter removes, Esc keeps it)."""
        e = self.s.passes.newest()
        if e is None:
            self.s.message = "the root has no passes to remove"
            return
        self.v.asking_remove = e
        mine = e.path.resolve() in self.s.passes.written
        self.s.message = (f"remove pass {e.number} ({e.path.name}) from the root? Y removes, Esc keeps it; "
                          + ("its file is deleted (this session wrote it)" if mine else "its file stays on disk"))

    def a_confirm_remove(self) -> None:
        if self.v.asking_remove is None:
            return
        self.v.asking_remove = None
        self.s.remove_newest_pass()

    def toggle_mute(self, number: int) -> None:
        infos = {i.number: i for i in self.s.passes.entries()}
        if number in infos:
            try:
                self.s.set_muted(number, not infos[number].muted)
            except UsdRetimeError as e:
                self.s.message = str(e)
            self.dirty()

    # -- window
    def a_chart(self) -> None:
        """C: show or hide the chart under the view; the camera keeps its framing (the path does not move)."""
        from usdretime.viewer.frame import CHART_HEIGHT, TIMELINE_HEIGHT

        h = self.v.size[1] - TIMELINE_HEIGHT  # the view's height without the chart
        old, new = (h, h - CHART_HEIGHT) if not self.v.chart else (h - CHART_HEIGHT, h)
        self.v.camera = self.v.camera.keep_top(old, new)
        self.v.chart = not self.v.chart
        self.sync_free_view()

    def a_snap(self) -> None:
        o = self.s.options
        self._set_options(replace(o, snap=None if o.snap is not None else 1.0))
        self.s.message = ("new keys snap to whole frames; " if o.snap is None else "new keys unsnapped; ") + self.s.message

    def set_options(self, label: str, **changes: Any) -> None:
        """The panel's timing options (the CLI's --range, --no-ripple, --blend, --snap, --ease): one undoable step."""
        self.edit(label, self._set_options, replace(self.s.options, **changes), merge=label == "blend")

    def _set_options(self, options: Any) -> None:
        """Take ``options`` (refused with the CLI's one line when they mean nothing) and match the take again."""
        options.check()
        self.s.options = options
        if self.s.sketch is not None:
            self.s.rematch()  # a range that does not fit is the match result's message, as in the CLI

    def hover_text(self) -> str | None:
        """The read-out for the chart key under the pointer: its number, old frame and new frame."""
        i, path, t = self.v.chart_hover, self.s.path, self.s.timing
        if i is None or path is None or i >= len(path.key_times):
            return None
        old = float(path.key_times[i])
        if t is None:
            return f"key {i}: frame {old:g}"
        new = float(t.new_key_times[i])
        return f"key {i}: frame {old:g} -> {new:.2f} ({new - old:+.2f})"

    def a_reading(self) -> None:
        """E: the take's uncertain start or end read the other way, or back; the preview, keys, check and S follow."""
        self.s.switch_reading()

    def a_spacing(self) -> None:
        self.v.spacing = not self.v.spacing

    def a_help(self) -> None:
        self.v.help = not self.v.help

    def question(self) -> str | None:
        """The question open (a key of ``ANSWERS``), or None: the one whose buttons are drawn and whose keys count."""
        v = self.v
        if v.asking_quit:
            return "quit"
        if v.asking_doubt is not None:
            return "doubt"
        if v.asking_undo_save is not None:
            return "undo_save"
        if v.asking_remove is not None:
            return "remove"
        return None

    def answers(self) -> tuple[tuple[str, tuple[str, ...], str], ...]:
        """The open question's answers as its buttons show them and its keys give them: "save and quit" only while the
        take on screen is in no pass (there is nothing to save otherwise)."""
        name = self.question()
        if name is None:
            return ()
        return tuple(a for a in ANSWERS[name] if a[2] != "save_quit" or self.s.unsaved)

    def unsaved_count(self) -> int:
        """The takes of this session in no pass on disk (the one on screen and any drawn over since)."""
        return len([r for r in self.s.takes.records if not (r.safe and self.s._on_root(r))])

    def a_quit(self) -> None:
        """Quit — but first ask while a take is in no pass on disk (S saves, K keeps them for the next view, D
        discards, Esc stays)."""
        if (self.s.unsaved or self.unsaved_count()) and not self.v.asking_quit:
            self.v.asking_quit = True
            return
        self.v.quit = True

    def a_discard_quit(self) -> None:
        self.v.quit = True
        self.v.discard = True
        self.v.asking_quit = False

    def a_keep_quit(self) -> None:
        """Quit keeping the unsaved takes in the recovery journal: the next view of the shot offers them."""
        self.v.quit = True
        self.v.asking_quit = False

    def a_save_quit(self) -> None:
        """S to the quit question: save and quit; a doubtful timing opens its confirm instead (the quit waits)."""
        self.a_save()
        self.v.asking_quit = False
        self.v.quit = self.v.asking_doubt is None

    # -- pointer
    def click(self, p: tuple[float, float], *, shift: bool = False, pick_only: bool = False) -> None:
        """A plain click (not a take): remove a marker, shift: add a feature, else pick the target."""
        self.v.pointer = p
        if not pick_only:
            if shift:
                self.do("add_feature")
                return
            if self.marker_at(p) is not None:
                self.do("remove_feature")
                return
        # a joint of a Skeleton target, the path of the current target, or geometry
        j = self.joint_at(p)
        if j is not None:
            if j != self.s.selection.joint:
                self.edit("joint", self._pick_joint, j)
            return
        if self.s.path is not None:
            path_px = self.project(self.s.path.positions)
            if np.min(np.hypot(*(path_px - np.asarray(p)).T)) <= PICK_RADIUS:
                return  # already the target
        hit = self.pick_mesh(p)
        if hit is not None:
            self.edit("target", self._pick, hit)

    def handles_px(self) -> np.ndarray:
        """(n, 2) window pixels (y up) of what a press picks instead of starting a take: markers and joints."""
        r = self.s.match.result
        pts: list[Any] = [(x, y) for _, x, y in self.joints_px()]
        if r is not None:
            path_px, sk_px = self.curves_px()
            for feats, px in ((r.path_features, path_px), (r.sketch_features, sk_px)):
                if px is not None and len(px):
                    pts += [tuple(px[min(f.index, len(px) - 1)]) for f in feats]
        return np.array(pts, dtype=np.float64).reshape(-1, 2)

    def joints_px(self) -> list[tuple[str, float, float]]:
        """A Skeleton target's joints at the shown time, in window pixels (y up); empty for other targets."""
        b = self.s.bones(self.s.playback.stage_time())
        if b is None:
            return []
        px = self.project(b[1])
        return [(n, float(x), float(y)) for n, (x, y) in zip(b[0], px)]

    def joint_at(self, p: tuple[float, float]) -> str | None:
        """The joint drawn nearest ``p`` within the pick radius (a joint lies on its bones' ends: 1.5 × the radius)."""
        js = self.joints_px()
        if not js:
            return None
        d = [float(np.hypot(x - p[0], y - p[1])) for _, x, y in js]
        i = int(np.argmin(d))
        return js[i][0] if d[i] <= PICK_RADIUS * 1.5 else None

    def _pick_joint(self, name: str) -> None:
        """A click near joint ``name``: it becomes the joint acted out; a take is kept (matched to its path)."""
        self.s.set_joint(name)
        kept = f"; the take is kept: {self.s.message}" if self.s.sketch is not None else ""
        self.s.message = f"joint: {name} of {self.s.selection.target}{kept}"

    def _pick(self, hit: str) -> None:
        """Geometry ``hit`` was clicked: its keyed ancestor becomes the target; a take is kept (matched to it)."""
        t = target_for(self.s.shot.stage, hit)
        if t is None or t == self.s.selection.target:
            return
        self.s.set_target(t)
        kept = f"; the take is kept: {self.s.message}" if self.s.sketch is not None else ""
        self.s.message = f"target: {t} (group {', '.join(self.s.selection.group)}){kept}"
        self.frame_cb()


def room_above(session: Any, camera: Camera) -> np.ndarray | None:
    """World points of the target's path lifted above itself by 1.3 × its height on screen."""
    if session.path is None:
        return None
    up = camera.basis()[1]
    pos = session.path.positions
    h = float(np.ptp(pos @ up)) or 1.0
    return pos + up * (h * 1.3)


def sketch_pixels(session: Any, box: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray | None:
    """The take's samples in window pixels: a take made in the window is pixels / its recorded scale;
    a sketch loaded from a file is fitted into ``box`` (lo, hi pixels)."""
    from usdretime.viewer.picture import place_sketch

    sk = session.sketch
    if sk is None:
        return None
    info = sk.info or {}
    if info.get("device") != "viewer" and box is not None:
        return place_sketch(sk.xy, *box)
    return sk.xy * float(info.get("scale", 1.0))
