"""Every viewer action, its keyboard shortcut and its help line, over the Session and the camera — no GL.

The window maps keys and clicks to ``Controller.do(name)``; the panels call the same names, so
every button has a shortcut and the help overlay (``?``) is generated from ``SHORTCUTS``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np

from usdretime.errors import UsdRetimeError
from usdretime.viewer.camera import Camera, named_camera, prim_camera
from usdretime.viewer.models.match import available_methods

# (key as GLFW names it, modifiers, action, help)
SHORTCUTS: tuple[tuple[str, str, str, str], ...] = (
    ("R", "", "arm", "arm capture: the next pen-down..pen-up is a take"),
    ("ESCAPE", "", "disarm", "disarm capture / close the help or the quit question"),
    ("SPACE", "", "play", "play or pause the preview"),
    ("L", "", "loop", "loop the preview"),
    ("G", "", "ghost", "ghost the original timing"),
    ("LEFT", "", "step_back", "one frame back"),
    ("RIGHT", "", "step_fwd", "one frame on"),
    ("HOME", "", "rewind", "to the start of the new timing"),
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
    ("Z", "CTRL", "undo_pass", "remove the newest pass"),
    ("C", "", "chart", "show the timing chart"),
    ("SLASH", "SHIFT", "help", "this help (?)"),
    ("H", "", "help", "this help"),
    ("Q", "", "quit", "quit (asks first when the timing is not saved)"),
)
MOUSE_HELP = (
    ("left drag", "perform (when armed) / orbit with Alt"),
    ("right drag", "orbit"),
    ("middle drag", "pan (or shift + right drag)"),
    ("wheel", "zoom"),
    ("click marker", "remove that feature"),
    ("shift-click curve", "add a feature there"),
    ("click geometry/path", "pick the target"),
    ("ctrl+N", "mute / unmute pass N"),
)
PICK_RADIUS = 8.0  # pixels


@dataclass
class ViewState:
    """What the window shows apart from the session: camera, strips, overlays, the quit question."""

    camera: Camera
    size: tuple[int, int]
    chart: bool = False
    help: bool = False
    asking_quit: bool = False
    quit: bool = False
    pointer: tuple[float, float] = (0.0, 0.0)  # window pixels, y up
    shift: bool = False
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

    def dirty(self) -> None:
        self.v.revision += 1

    def do(self, name: str) -> None:
        """Run action ``name``; a problem becomes the status message, never an exception in the loop."""
        fn = getattr(self, f"a_{name}", None)
        if fn is None:
            raise KeyError(f"no viewer action {name!r}")
        try:
            fn()
        except UsdRetimeError as e:
            self.s.message = str(e)
        self.dirty()

    # -- capture and preview
    def a_arm(self) -> None:
        self.s.capture.arm()
        self.s.playback.playing = False
        self.s.message = "armed: press and draw the motion at the speed you imagine"

    def a_disarm(self) -> None:
        if self.v.help or self.v.asking_quit:
            self.v.help = self.v.asking_quit = False
            return
        self.s.capture.disarm()

    def a_play(self) -> None:
        self.s.playback.toggle()

    def a_loop(self) -> None:
        self.s.playback.loop = not self.s.playback.loop

    def a_ghost(self) -> None:
        self.s.playback.ghost = not self.s.playback.ghost

    def a_step_back(self) -> None:
        self.s.playback.playing = False
        self.s.playback.step(-1)

    def a_step_fwd(self) -> None:
        self.s.playback.playing = False
        self.s.playback.step(1)

    def a_rewind(self) -> None:
        self.s.playback.scrub(self.s.playback.start)

    # -- views
    def _set_camera(self, cam: Camera, spec: Any) -> None:
        self.v.camera = cam
        if spec != self.s.view_spec:
            self.s.view_spec = spec
            self.s.forget_take()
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
        view = matrix_view(m.reshape(-1))
        if self.s.sketch is not None:
            self.s.forget_take()
        self.s.view_spec = view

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
        """The prim tree's checkbox for ``path``."""
        self.s.message = self.s.selection.toggle_root(self.s.shot.stage, path)
        self.dirty()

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
        return path_px, sketch_pixels(self.s, self.sketch_box())

    def sketch_box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Where a sketch loaded from a file is drawn: the path's own box lifted above it (the paper's Figure 2)."""
        above = room_above(self.s, self.v.camera)
        if above is None:
            return None
        px = self.project(above)
        return px.min(axis=0), px.max(axis=0)

    def marker_at(self, p: tuple[float, float]) -> tuple[str, int] | None:
        r = self.s.match.result
        if r is None:
            return None
        path_px, sk_px = self.curves_px()
        best, best_d = None, PICK_RADIUS * 1.5
        for curve, feats, px in (("path", r.path_features, path_px), ("sketch", r.sketch_features, sk_px)):
            if px is None:
                continue
            for i, f in enumerate(feats):
                d = float(np.hypot(*(px[min(f.index, len(px) - 1)] - p)))
                if d < best_d:
                    best, best_d = (curve, i), d
        return best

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
        p = self.s.save()
        self.log({"event": "save", "pass": str(p)})
        self.v.asking_quit = False

    def a_undo_pass(self) -> None:
        self.s.undo_last_pass()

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
        self.v.chart = not self.v.chart
        self.frame_cb()

    def a_help(self) -> None:
        self.v.help = not self.v.help

    def a_quit(self) -> None:
        """Quit — but first ask when a timing has not been saved (S saves, D discards, Esc stays)."""
        if self.s.unsaved and not self.v.asking_quit:
            self.v.asking_quit = True
            return
        self.v.quit = True

    def a_discard_quit(self) -> None:
        self.v.quit = True

    def a_save_quit(self) -> None:
        self.a_save()
        self.v.quit = True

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
        # the path of the current target, or geometry
        if self.s.path is not None:
            path_px = self.project(self.s.path.positions)
            if np.min(np.hypot(*(path_px - np.asarray(p)).T)) <= PICK_RADIUS:
                return  # already the target
        hit = self.pick_mesh(p)
        if hit is not None and self.s.selection.pick(self.s.shot.stage, hit):
            self.s.set_target(self.s.selection.target)
            self.s.message = f"target: {self.s.selection.target} (group {', '.join(self.s.selection.group)})"
            self.frame_cb()
        self.dirty()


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
