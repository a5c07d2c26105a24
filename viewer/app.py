"""The window loop: GLFW window, moderngl context, imgui panels — it only wires the models, renderers and actions.

One GLFW in the process: ``imgui_bundle`` is imported first, which points the ``glfw`` package at
imgui-bundle's own libglfw (the one its native module links), so both use one library and one
GLFW state. ImGui is drawn through moderngl (``viewer/imgui_gl.py``), not through imgui-bundle's
own backend, whose PyOpenGL import alone took 0.3–0.7 s of the viewer's start.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from usdretime.timing import DoubtfulResult
from usdretime.viewer.camera import from_pixels
from usdretime.viewer.models.capture import stroke_to_sketch
from usdretime.viewer.models.match import warm_up
from usdretime.viewer.session_open import is_builtin, open_session
from usdretime.viewer.window import load_glfw, open_window, write_screen

JOURNAL_EVERY = 1.0  # seconds: how often a long take in progress is journalled (pen-up always is)
STROKE_FRAME = 1 / 60  # frame period while a stroke is drawn; between frames the loop only polls
POLL_SLEEP = 0.0008  # seconds slept between polls during a stroke (≈ 1 kHz; the single-thread loop)
SWITCH_INTERVAL = 0.0002  # seconds: how long the drawing thread may keep the GIL from the polling one
ARMED_WAIT = 0.001  # seconds: the main thread's longest wait for events while a pen-down may come (1 kHz)
IDLE_WAIT = 0.05  # seconds: the same while the pointer is outside the window
IDLE_REDRAW = 0.5  # seconds: the longest an unchanged picture goes undrawn (imgui's own timers, hover delays)


def render_thread_wanted(glfw: Any) -> bool:
    """Whether to draw on a thread of its own: on X11 (GLFW calls XInitThreads), unless USDRETIME_VIEWER_THREAD=0.

    The main thread then only waits on window events, so a pen sample is stamped when its event
    arrives, not when the frame being drawn ends. GLFW documents event processing as main-thread
    only and context/swap calls as any-thread; the queries imgui's backend makes from the drawing
    thread (window size, cursor position, focus) are plain Xlib calls, safe once XInitThreads ran.
    Other platforms (Wayland, macOS, Windows) keep the single-thread loop.
    """
    if os.environ.get("USDRETIME_VIEWER_THREAD", "1") == "0":
        return False
    get_platform = getattr(glfw, "get_platform", None)
    return get_platform is not None and get_platform() == getattr(glfw, "PLATFORM_X11", -1)


def loaded_glfw_libraries() -> list[str]:
    """Paths of the libglfw shared objects mapped into this process (Linux)."""
    try:
        with open("/proc/self/maps") as f:
            return sorted({line.split()[-1] for line in f if "libglfw" in line and ".so" in line})
    except OSError:
        return []


class EventLog:
    """``--log``: one JSON object a line, flushed, so a test can read it while the viewer runs."""

    def __init__(self, path: str | None) -> None:
        self.f = open(path, "w") if path else None
        self._lock = threading.Lock()  # both the drawing and the polling thread log

    def __call__(self, event: dict) -> None:
        if self.f is not None:
            event.setdefault("t", time.monotonic())
            line = json.dumps(event) + "\n"
            with self._lock:
                self.f.write(line)
                self.f.flush()

    def close(self) -> None:
        if self.f is not None:
            self.f.close()


class App:
    """The window and everything drawn in it for one Session."""

    def __init__(self, session: Any, args: argparse.Namespace, window: Any = None, log: EventLog | None = None) -> None:
        """Open the window (or take ``window``, already open: the chooser's) and everything drawn in it; ``log``:
        the --log already open (the chooser's events stay in it)."""
        import moderngl
        from imgui_bundle import imgui

        from usdretime.viewer.actions import Controller, ViewState
        from usdretime.viewer.camera import named_camera, prim_camera
        from usdretime.viewer.frame import Picture
        from usdretime.viewer.imgui_gl import ImguiGlfw
        from usdretime.viewer.input import open_input
        from usdretime.viewer.pacing import BackBufferProbe, StrokeFrames

        glfw = self.glfw = load_glfw()
        self.imgui = imgui
        shot = session.shot.file.name if session.shot.file else "shot"
        if window is None:
            self.win = open_window(glfw, args, f"usdretime — {shot}")
        else:  # the chooser's window, handed on: the shot opens where it was picked
            self.win = window
            glfw.set_window_title(self.win, f"usdretime — {shot}")
        glfw.make_context_current(self.win)
        glfw.swap_interval(0)
        self.ctx = moderngl.create_context()
        imgui.create_context()
        imgui.get_io().set_ini_filename(None)  # no imgui.ini written beside the user's files
        self.gui = ImguiGlfw(self.win, self.ctx, glfw, imgui)
        self.session = session
        self.args = args
        self.log = log if log is not None else EventLog(args.log)
        fb = glfw.get_framebuffer_size(self.win)
        self.size = (int(fb[0]), int(fb[1]))
        spec = session.view_spec
        cam = named_camera(spec if spec in ("front", "side", "top") else "front", session.shot.up_axis)
        if isinstance(spec, str) and spec.startswith("/"):
            cam = prim_camera(session.shot.stage, spec, cam)
        self.state = ViewState(cam, self.size, chart=bool(getattr(args, "chart", False)))
        self.state.regions = self.layout().regions()
        self.picture = Picture(self.ctx, session.shot.stage)
        self.ctrl = Controller(session, self.state, project=self.project, pick_mesh=self.pick_mesh, frame=self.frame_target)
        self.ctrl.log = self.log
        self.ctrl.logging = bool(args.log)
        self._backdrop_key: Any = None
        self._live_rev = -1
        self._stage_id = id(session.shot.stage)
        self._drag: tuple[str, float, float] | None = None
        self._xy = (0.0, 0.0)  # the pointer in window pixels, y up (picking, drags)
        self._main_xy = (0.0, 0.0)  # the same as the main thread last saw it (before queued handlers ran)
        self._taking = False  # the left button went down as a pen-down: its release ends the take
        self._lost_said = False  # the input device's loss was said
        self._journal_at = time.perf_counter()  # when the recovery journal was last written
        self.signalled: int | None = None  # the signal (SIGTERM, SIGHUP) that asked the viewer to stop
        self._inside = True  # the pointer is over the window (a pen-down may come): the main thread waits in 1 ms slices
        self.threaded = False  # set by run() when a drawing thread is used
        self._events: collections.deque = collections.deque()  # (handler, args, kwargs) queued by the main thread
        self._wake = threading.Event()
        self._gl_released = False
        self._ui_event = False  # a handler other than the pointer's ran since the last frame
        self._any_event = True  # any handler ran since the last frame (imgui may show it)
        self._drawn_capture = -1  # the capture revision the last frame showed
        self._last_draw = 0.0
        self._frames_drawn = 0
        self.strokes = StrokeFrames()
        self._probe = BackBufferProbe()  # whether the back buffer survives a swap, found on the first frames
        self.frame_target()
        if args.arm:
            self.ctrl.do("arm")
        self._install_callbacks()
        self.pen = open_input(args.device, self.win, self.size, self._pen_gate)  # after: it chains our callbacks
        self.log({"event": "ready", "size": list(self.size), "renderer": self.ctx.info["GL_RENDERER"],
                  "glfw": loaded_glfw_libraries(), "window_pos": list(glfw.get_window_pos(self.win)), **self.ctrl.state_log()})

    def _log_labels(self, backdrop: np.ndarray) -> None:
        """Log the feature labels' rectangles and the backdrop's when they change (the label placement test reads them)."""
        from usdretime.viewer.frame import label_rects

        rects = label_rects(self.session, self.state.camera, self.layout(), self.ctrl.sketch_px(), backdrop)
        got = (np.round(rects, 1).tolist(), np.round(backdrop, 1).tolist())
        if got != getattr(self, "_labels_logged", None):
            self._labels_logged = got
            self.log({"event": "labels", "rects": got[0], "backdrop": got[1]})

    # -- geometry helpers for the controller
    def take_world(self, sketch: Any) -> np.ndarray | None:
        """World points under the take's samples, on the plane through the path's middle facing the camera.

        A take is drawn in the window's pixels; kept as world points it is drawn in the view's space,
        so an orbit, a scroll or the chart strip move it with the path.
        """
        if self.session.path is None:
            return None
        lay = self.layout()
        x, y, w, h = lay.viewport
        m = self.state.camera.world_to_clip(lay.aspect)
        mid = self.session.path.positions.mean(axis=0, keepdims=True)
        hc = np.append(mid[0], 1.0) @ m
        depth = float(hc[2] / hc[3]) if abs(hc[3]) > 1e-12 else 0.0
        px = sketch.xy * float((sketch.info or {}).get("scale", 1.0)) - np.array([x, y], dtype=np.float64)
        return from_pixels(m, px, (w, h), depth)

    def layout(self) -> Any:
        from usdretime.viewer.frame import Layout

        from usdretime.viewer.frame import PANEL_WIDTH

        return Layout(self.size, chart=self.state.chart, timeline=True, panel=PANEL_WIDTH)

    def project(self, points: np.ndarray) -> np.ndarray:
        from usdretime.viewer.frame import project

        return project(self.state.camera, self.layout(), points)

    def pick_mesh(self, p: tuple[float, float]) -> str | None:
        from usdretime.viewer.geometry import pick_mesh

        lay = self.layout()
        x, y, w, h = lay.viewport
        t = self.session.playback.stage_time()
        return pick_mesh(self.picture.meshes, self.picture.matrices(t), self.state.camera.world_to_clip(lay.aspect), (p[0] - x, p[1] - y), (w, h))

    def frame_target(self) -> None:
        from usdretime.viewer.frame import framed_camera

        from usdretime.viewer.actions import room_above

        sk = self.session.sketch
        extra = room_above(self.session, self.state.camera) if sk is not None and (sk.info or {}).get("device") != "viewer" else None
        self.state.camera = framed_camera(self.session, self.state.camera, self.layout(), self.picture,
                                          self.session.playback.stage_time(), extra)
        self.ctrl.sync_free_view() if hasattr(self, "ctrl") else None

    # -- callbacks: imgui first, then the viewer unless imgui wants the input
    def _install_callbacks(self) -> None:
        glfw = self.glfw
        d = self._deferred
        glfw.set_key_callback(self.win, d(self._on_key))
        glfw.set_char_callback(self.win, d(self.gui.char_callback))
        on_cursor = d(self._on_cursor)

        def cursor(win: Any, x: float, y: float) -> None:
            self._main_xy = (float(x), float(self.size[1] - y))  # at once: a press's gate reads where it lands
            on_cursor(win, x, y)

        glfw.set_cursor_pos_callback(self.win, cursor)
        glfw.set_mouse_button_callback(self.win, self._button_deferred)
        glfw.set_scroll_callback(self.win, d(self._on_scroll))
        glfw.set_framebuffer_size_callback(self.win, d(self._on_resize))
        glfw.set_window_close_callback(self.win, d(self._on_close))
        glfw.set_window_refresh_callback(self.win, d(self._on_refresh))  # uncovered: the window lost its picture
        glfw.set_cursor_enter_callback(self.win, self._on_enter)

    # With a drawing thread, GLFW's callbacks (main thread, inside wait_events) only queue the
    # viewer's handlers; the drawing thread runs them at the start of its next frame, so the app's
    # state, imgui's and GL are touched by one thread only. The pointer source's own callbacks,
    # which stamp the samples, run at once on the main thread before these.
    def _deferred(self, fn: Any) -> Any:
        def queue(*a: Any) -> None:
            if self.threaded:
                self._events.append((fn, a, {}))
                self._wake.set()
            else:
                self._run(fn, a, {})

        return queue

    def _run(self, fn: Any, a: tuple, kw: dict) -> None:
        """Run one handler; any but the pointer's may change what the panels show (the next frame is whole)."""
        if fn != self._on_cursor and fn != self._on_button:
            self._ui_event = True
        self._any_event = True
        fn(*a, **kw)

    def _button_deferred(self, win: Any, button: int, action: int, mods: int) -> None:
        # whether the source took this press as a pen-down is read now, not when it is replayed
        took = getattr(self.pen, "in_stroke", False)
        if self.threaded:
            self._events.append((self._on_button, (win, button, action, mods), {"took": took}))
            self._wake.set()
        else:
            self._run(self._on_button, (win, button, action, mods), {"took": took})

    def _replay(self) -> None:
        """Run the handlers the main thread queued, in order (the drawing thread, at a frame's start).

        Of a run of cursor moves only the last is run: imgui and the pointer want the latest
        position, and a drag moves by the difference from the last one run, so the sum is kept.
        """
        ev, items = self._events, []
        while ev:
            items.append(ev.popleft())
        for i, (fn, a, kw) in enumerate(items):
            if fn == self._on_cursor and i + 1 < len(items) and items[i + 1][0] == self._on_cursor:
                continue
            self._run(fn, a, kw)

    def _pen_gate(self, mods: int) -> bool:
        """Whether a left press is a pen-down (the start of a take): every press in the view is, unless it has a
        modifier (Alt orbits, Shift adds a feature), lands on a panel, or lands on a marker or joint (it picks)."""
        from usdretime.viewer.actions import PICK_RADIUS

        glfw = self.glfw
        if mods & (glfw.MOD_ALT | glfw.MOD_SHIFT | glfw.MOD_CONTROL):
            return False
        p = self._main_xy
        if self.imgui.get_io().want_capture_mouse or self.ctrl.on_panel(p) or self._on_panel_region(p):
            return False
        x, y, w, h = self.layout().viewport
        if not (x <= p[0] < x + w and y <= p[1] < y + h):
            return False  # the chart or the time slider
        hs = self.state.handles
        return hs is None or not len(hs) or float(np.min(np.hypot(hs[:, 0] - p[0], hs[:, 1] - p[1]))) > PICK_RADIUS * 1.5

    def _on_panel_region(self, p: tuple[float, float]) -> bool:
        """Whether window point ``p`` (y up) is in the side panel's region (or the transport's)."""
        lay = self.layout()
        return any(r.x <= p[0] < r.x + r.w and r.y <= p[1] < r.y + r.h for r in (lay.panel_rect(), lay.transport_rect()))

    def _on_enter(self, win: Any, entered: int) -> None:
        """The pointer entered or left the window (main thread, at once): while it is out no pen-down can come."""
        self._inside = bool(entered)

    def _on_refresh(self, win: Any) -> None:
        """The window was uncovered and lost its picture: running a handler is enough, the next frame is whole."""

    def _on_close(self, win: Any) -> None:
        self.glfw.set_window_should_close(win, False)
        self.ctrl.do("quit")

    def _on_resize(self, win: Any, w: int, h: int) -> None:
        old_h = self.layout().viewport[3]
        self.size = (max(1, w), max(1, h))
        self.state.size = self.size
        # the view's top edge and scale stay: what was on screen stays where it was, the view only shows more or less
        self.state.camera = self.state.camera.keep_top(old_h, self.layout().viewport[3])
        self.ctrl.sync_free_view()
        self.state.regions = self.layout().regions()
        self.log({"event": "resize", "size": list(self.size), "regions": self.state.regions})
        if hasattr(self.pen, "size"):  # a tablet or digitizer mapped onto the window
            self.pen.size = self.size
        self.ctrl.dirty()

    def _question_keys(self) -> dict[int, str] | None:
        """The open question's keys and the action each answers with (None when no question is open): the same
        table its buttons are drawn from (``Controller.answers``)."""
        if self.ctrl.question() is None:
            return None
        return {getattr(self.glfw, f"KEY_{k}"): action for _, keys, action in self.ctrl.answers() for k in keys}

    def _on_key(self, win: Any, key: int, scancode: int, action: int, mods: int) -> None:
        from usdretime.viewer.actions import SHORTCUTS

        glfw = self.glfw
        self.gui.keyboard_callback(win, key, scancode, action, mods)
        if action == glfw.RELEASE or self.imgui.get_io().want_text_input:
            return
        self.state.shift = bool(mods & glfw.MOD_SHIFT)
        answers = self._question_keys()
        if answers is not None:  # a question is open: only its answers' keys count
            if key in answers:
                self.ctrl.do(answers[key])
            return
        if mods & glfw.MOD_CONTROL and glfw.KEY_1 <= key <= glfw.KEY_9:
            self.ctrl.toggle_mute(key - glfw.KEY_0)
            return
        for name, mod, act, _ in SHORTCUTS:
            if key != getattr(glfw, f"KEY_{name}"):
                continue
            want = {"": 0, "SHIFT": glfw.MOD_SHIFT, "CTRL": glfw.MOD_CONTROL, "CTRL+SHIFT": glfw.MOD_CONTROL | glfw.MOD_SHIFT}[mod]
            if mod and (mods & want) != want:
                continue
            if not mod and mods & glfw.MOD_CONTROL:
                continue
            if name == "SLASH" and not (mods & glfw.MOD_SHIFT):
                continue
            self.ctrl.do(act)
            return

    def _on_cursor(self, win: Any, x: float, y: float) -> None:
        self.gui.mouse_callback(win, x, y)
        (px, py), self._xy = self._xy, (float(x), float(self.size[1] - y))
        self.state.pointer = self._xy
        self._chart_hover()
        if self._drag is not None and self._drag[0] == "scrub":
            self._scrub(self._xy[0])
        elif self._drag is not None:
            kind = self._drag[0]
            dx, dy = self._xy[0] - px, self._xy[1] - py
            cam = self.state.camera
            self.state.camera = cam.orbit(-dx * 0.4, dy * 0.4) if kind == "orbit" else cam.pan(dx, dy, self.layout().viewport[2:])
            self.ctrl.sync_free_view()
            self.ctrl.dirty()

    def _chart_hover(self) -> None:
        """The chart key under the pointer (read out as old → new frame); a change is drawn and logged."""
        from usdretime.viewer.picture import chart_key_at

        s, lay = self.session, self.layout()
        i = chart_key_at(lay.chart_rect(), s.path, s.timing, self._xy) if (lay.chart and s.path is not None) else None
        if i != self.state.chart_hover:
            self.state.chart_hover = i
            self.ctrl.dirty()
            self.log({"event": "hover", "key": i, "text": self.ctrl.hover_text()})

    def _on_button(self, win: Any, button: int, action: int, mods: int, took: bool | None = None) -> None:
        glfw = self.glfw
        self.gui.mouse_button_callback(win, button, action, mods)
        pressed = action == glfw.PRESS
        if pressed and (self.imgui.get_io().want_capture_mouse or self.ctrl.on_panel(self._xy) or self._on_panel_region(self._xy)):
            # a press on a panel is the panel's, even when the pointer arrived with it (imgui had not seen it hover)
            self.log({"event": "panel_press", "at": list(self._xy)})
            return
        if button == glfw.MOUSE_BUTTON_LEFT and not (mods & glfw.MOD_ALT):
            if pressed and (getattr(self.pen, "in_stroke", False) if took is None else took):
                self._taking = True  # the pointer source took it as pen-down: the take, not a click
                return
            if self._taking:  # the take's release: the pen source ends it (a press that did not drag is a click there)
                self._taking = pressed
                return
            if pressed:
                p = self._xy
                if p[1] < self.layout().timeline_rect().h:
                    if p[0] < self.layout().timeline_track().w:
                        self._drag = ("scrub", 0, 0)  # a drag along the time slider scrubs, as in Maya or Blender
                        self._scrub(p[0])
                else:
                    self.ctrl.click(p, shift=bool(mods & glfw.MOD_SHIFT))
            elif self._drag is not None and self._drag[0] == "scrub":
                self._drag = None
                self.log({"event": "scrub", "time": self.session.playback.time, **self.ctrl.state_log()})
            return
        if not pressed:
            if self._drag is not None:
                self.log({"event": "camera", "how": self._drag[0], **self.ctrl.state_log()})
            self._drag = None
            return
        if button == glfw.MOUSE_BUTTON_MIDDLE or (button == glfw.MOUSE_BUTTON_RIGHT and mods & glfw.MOD_SHIFT):
            self._drag = ("pan", 0, 0)
        elif button in (glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_LEFT):
            self._drag = ("orbit", 0, 0)

    def _on_scroll(self, win: Any, dx: float, dy: float) -> None:
        self.gui.scroll_callback(win, dx, dy)
        if not (self.imgui.get_io().want_capture_mouse or self.ctrl.on_panel(self._xy)):
            self.state.camera = self.state.camera.zoom(0.9 ** dy)
            self.ctrl.sync_free_view()
            self.ctrl.dirty()
            self.log({"event": "camera", "how": "scroll", **self.ctrl.state_log()})

    def _scrub(self, x: float) -> None:
        """Move the playhead to the frame under pixel ``x`` of the time slider (playing stops, as in Maya)."""
        from usdretime.viewer.frame import timeline_span
        from usdretime.viewer.picture import TIMELINE_PAD

        pb = self.session.playback
        if self.session.path is None:
            return
        t0, t1 = timeline_span(self.session)
        pb.playing = False
        pb.scrub(self.layout().timeline_track().t_at(x, t0, t1, TIMELINE_PAD))
        self.ctrl.dirty()

    # -- one frame
    def _pen(self) -> None:
        """Drain the pen and feed the take; a finished stroke is matched at once (pen-up → preview)."""
        samples = self.pen.drain()
        if not samples:
            return
        s = self.session
        stroke = s.capture.feed(samples)
        if stroke is None:
            click = s.capture.take_click()
            if click is not None:  # a press and release without a drag: it picks, as a click does
                self.ctrl.click(click)
            return
        t_up = samples[-1].t
        view = s.view_spec if isinstance(s.view_spec, str) else {"matrix": [float(x) for x in s.view().matrix.reshape(-1)]}
        try:
            sketch = stroke_to_sketch(stroke, self.size, view)
        except Exception as e:  # too short a stroke: say so, stay armed
            s.message = str(e)
            s.capture.arm()
            return
        rep = self.ctrl.take(sketch, self.take_world(sketch))
        if rep is None:
            return
        self.log({"event": "take", "ok": rep.result.ok, "error": rep.result.error, "samples": len(stroke),
                  "pen_up": t_up, "match_seconds": rep.seconds,
                  "stroke": [[q.t, q.x, q.y] for q in stroke],
                  "new_key_times": rep.result.timing.new_key_times.tolist() if rep.result.ok else None})
        self._pending_preview = t_up

    def _signature(self) -> tuple:
        """Everything a whole frame is drawn from, apart from the stroke in progress and the panels' hover state."""
        s, v = self.session, self.state
        return (v.revision, id(v.camera), v.chart, v.help, v.asking_quit, v.asking_undo_save is not None, v.asking_doubt, self.size,
                s.playback.time, s.playback.ghost, s.playback.onion, s.playback.onion_frames, s.playback.playing, id(s.shot.stage), s.message, s.capture.armed)

    def _draw_tail(self) -> None:
        """Draw the stroke's samples since the last frame over the back buffer, which still holds that frame."""
        from usdretime.viewer import picture as pic

        k = self.strokes.tail_start()
        px, pr = self.session.capture.points(k)
        if k + len(px) > self.strokes.drawn and len(px) >= 2:
            self.picture.live.update(pic.stroke_rows(px, pr))
            self._live_rev = -1  # the live buffer holds a tail now: a whole frame uploads the stroke again
            self.ctx.screen.use()
            self.picture.live.draw(self.size)
        self.strokes.drew_tail(k + len(px))

    def _draw(self) -> None:
        from usdretime.viewer import picture as pic
        from usdretime.viewer.frame import backdrop_rects, group_meshes, static_overlays
        from usdretime.viewer.render import BACKGROUND

        s, ctx = self.session, self.ctx
        if id(s.shot.stage) != self._stage_id:  # a save or undo showed another stage
            self.picture.release()
            from usdretime.viewer.frame import Picture

            self.picture = Picture(ctx, s.shot.stage)
            self._stage_id = id(s.shot.stage)
        lay = self.layout()
        self.state.regions = lay.regions()
        key = (self.state.revision, s.playback.time, self.size, self.state.chart, s.playback.ghost)
        if key != self._backdrop_key:
            # the overlay rows are rebuilt only when something changed; meshes stay uploaded
            backdrop = backdrop_rects(self.picture, s, self.state.camera, lay, s.playback.stage_time()) if s.match.result is not None else None
            self.picture.static.update(static_overlays(s, self.state.camera, lay, self.ctrl.sketch_px(), spacing=self.state.spacing,
                                                     chart_hover=self.state.chart_hover, controls=True, backdrop=backdrop))
            self._backdrop_key = key
            if self.ctrl.logging and backdrop is not None:
                self._log_labels(backdrop)
            self.state.handles = self.ctrl.handles_px()  # what a press picks instead of taking, where it is drawn
        # drawing the few gprims again measured cheaper on llvmpipe than blitting a cached 1280×720 frame
        # (2 ms against 5–16 ms), so each frame draws scene + overlays straight into the window
        ctx.screen.use()
        ctx.screen.clear(*BACKGROUND, depth=1.0)
        pb = s.playback
        ghost = pb.time if (s.timing is not None and pb.ghost) else None
        only = group_meshes(self.picture, s.selection.group) if ghost is not None else None
        self.picture.draw_scene(self.state.camera, lay, pb.stage_time(), ghost, only=only)
        onion = pb.onion_times()
        if onion:
            self.picture.draw_onion(self.state.camera, lay, onion, group_meshes(self.picture, s.selection.group))
        self.picture.static.draw(self.size)
        if s.capture.in_stroke:
            if s.capture.revision != self._live_rev:
                px, pr = s.capture.points()
                self.picture.live.update(pic.stroke_rows(px, pr))
                self._live_rev = s.capture.revision
            self.picture.live.draw(self.size)

    def frame_wanted(self) -> bool:
        """Whether this turn of the loop draws: something changed since the last frame, or the idle redraw is due.

        An unchanged picture is not drawn again: with a heavy shot a whole frame keeps a core busy,
        and while capture is armed the thread that stamps pen events wants that core.
        """
        s = self.session
        if self.args.frames or self.state.quit or self._any_event or s.playback.playing or self._pending_preview is not None:
            return True
        if self._probe.pending:
            return True
        if s.capture.revision != self._drawn_capture or self._signature() != self.strokes.shown:
            return True
        return time.perf_counter() - self._last_draw >= IDLE_REDRAW

    def frame(self, screenshot: bool = False) -> bool:
        """Draw one frame into the back buffer: only the stroke's new samples when it may (True), else whole."""
        s = self.session
        sig, in_stroke = self._signature(), s.capture.in_stroke
        tail = not screenshot and self.strokes.can_add(sig, in_stroke, self._ui_event)
        if tail:
            self._draw_tail()
        else:
            self._draw()
            self._gui()
            self.strokes.drew_full(sig, len(s.capture.recorder.current) if in_stroke else 0, in_stroke)
            if screenshot:
                self.screenshot(self.args.screenshot)
        self._ui_event = self._any_event = False
        self._drawn_capture = s.capture.revision
        self._last_draw = time.perf_counter()
        self._frames_drawn += 1
        if self._frames_drawn == 2:  # the first frame is on screen: pay now what the first take would
            warm_up()
        return tail

    def _gui(self) -> None:
        from usdretime.viewer import ui

        imgui = self.imgui
        self.gui.process_inputs()
        imgui.new_frame()
        ui.draw(imgui, self.ctrl)
        imgui.render()
        self.gui.render(imgui.get_draw_data())

    def run(self) -> int:
        """Run until quit: on X11 the frames are drawn on a thread of their own (see ``render_thread_wanted``)."""
        if not render_thread_wanted(self.glfw):
            return self._loop()
        return self._run_threaded()

    def _run_threaded(self) -> int:
        glfw = self.glfw
        result: dict[str, Any] = {}

        def draw_thread() -> None:
            glfw.make_context_current(self.win)
            try:
                result["status"] = self._loop()
            except BaseException as e:  # re-raised on the main thread
                result["error"] = e
            finally:
                self._release_gl()
                glfw.make_context_current(None)
                self.state.quit = True
                glfw.post_empty_event()  # wake the main thread's wait

        self.threaded = True
        old_switch = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL)  # the polling thread gets the GIL back within ~0.2 ms
        glfw.make_context_current(None)
        t = threading.Thread(target=draw_thread, name="usdretime-draw", daemon=True)
        t.start()
        # no real-time priority here (unlike `usdretime record`): while the socket holds a reply the
        # drawing thread awaits, GLFW's wait finds it readable and spins, and a real-time spinner
        # starved the X server (stamps 84–118 ms late at p99 in a trial)
        pointer = self.args.device == "mouse"
        try:
            while t.is_alive():
                # returns as soon as an event arrives on the socket, and the pointer source stamps it
                # then; but an event another thread's X round trip read into Xlib's queue wakes
                # nothing, so while a pen-down may come the wait is cut into 1 ms slices
                armed = pointer and (self._inside or self.pen.in_stroke)
                glfw.wait_events_timeout(ARMED_WAIT if armed else IDLE_WAIT)
                self.pen.keep_held()  # here, where the pointer's callbacks run: its samples stay in order
        finally:
            self.state.quit = True
            self._wake.set()
            t.join(10)
            sys.setswitchinterval(old_switch)
            self.threaded = False
            if not t.is_alive():
                glfw.make_context_current(self.win)
        if "error" in result:
            raise result["error"]
        return result.get("status", 0)

    def _wait_frame(self, t_frame: float) -> None:
        """The drawing thread's pause between frames: it wakes early for window events and for pen-up."""
        s = self.session
        if s.capture.in_stroke:
            deadline = t_frame + STROKE_FRAME
            while not self.state.quit:
                left = deadline - time.perf_counter()
                if left <= 0 or not getattr(self.pen, "in_stroke", True):
                    return
                self._wake.wait(min(left, 0.002))
                self._wake.clear()
        elif not (s.playback.playing or self._pending_preview is not None or self.args.frames or self._events):
            self._wake.wait(1 / 30)
            self._wake.clear()

    def _loop(self) -> int:
        glfw, s = self.glfw, self.session
        frames = 0
        last = time.perf_counter()
        frame_log: list[float] = []
        whole_log: collections.deque = collections.deque(maxlen=30)  # whole frames before the stroke (the log's comparison)
        self._pending_preview = None
        status = 0
        probe = self._probe
        self.strokes.kept = bool(probe.kept)  # False until the probe has seen two frames: strokes are drawn in whole frames
        while not self.state.quit:
            t_frame = time.perf_counter()
            if self.threaded:
                self._wait_frame(t_frame)
                self._replay()
                if self.state.quit and not self.args.screenshot:  # with --screenshot the quitting frame is drawn and kept
                    break
            elif s.capture.in_stroke:
                # keep polling the pointer at ~1 kHz until the next frame is due: stamps stay exact
                deadline = t_frame + STROKE_FRAME
                while True:
                    glfw.poll_events()
                    self.pen.keep_held()
                    if time.perf_counter() >= deadline or not s.capture.in_stroke:
                        break
                    self._pen()
                    time.sleep(POLL_SLEEP)
            elif s.playback.playing or self._pending_preview is not None or self.args.frames:
                glfw.poll_events()
            else:
                glfw.wait_events_timeout(1 / 30)
            self.pen.keep_held()
            if self.pen.status == "lost" and not self._lost_said:
                self._lost_said = True
                s.message = f"input device lost: {self.pen.error}"
                s.capture.disarm()
            self._pen()
            now = time.perf_counter()
            s.playback.advance(now - last)
            last = now
            if not self.frame_wanted():
                continue
            t0 = time.perf_counter()
            last_frame = bool(self.args.frames and frames + 1 >= self.args.frames)
            in_stroke = s.capture.in_stroke
            if probe.before_frame(self.ctx) is not None:
                self.strokes.kept = bool(probe.kept)
                self.log({"event": "back_buffer", "kept": self.strokes.kept})
            tail = self.frame(screenshot=bool(self.args.screenshot and (last_frame or self.state.quit)))
            probe.after_frame(self.ctx)
            glfw.swap_buffers(self.win)
            if self.threaded:
                # the swap's and the frame's X round trips may have read window events off the
                # socket into Xlib's queue, where the main thread's wait does not see them: wake it
                glfw.post_empty_event()
            dt = time.perf_counter() - t0
            frames += 1
            if in_stroke:
                frame_log.append(dt)
            elif not tail and not frame_log:
                whole_log.append(dt)
            if self._pending_preview is not None:
                self.log({"event": "preview", "latency": time.monotonic() - self._pending_preview, "ok": s.timing is not None})
                self._pending_preview = None
                self.journal()  # after the preview is on screen: the write never delays it
                if self.args.record_to is not None:  # `record --shot`: the take is the sketch
                    from usdretime.viewer.record_window import write_recording

                    status = write_recording(self.args, s)
                    self.state.quit = True
                elif self.args.save_on_pen_up:
                    if s.timing is None:
                        print(f"usdretime view: the take does not match: {s.match.result.error}", file=sys.stderr)
                        status = 1
                    else:
                        try:
                            p = s.save(Path(self.args.save_on_pen_up))
                            print(f"saved {p} on {s.passes.root}")
                        except DoubtfulResult as e:  # refused as retime refuses it: one line, nothing written
                            print(f"usdretime view: {e}", file=sys.stderr)
                            status = 1
                    self.state.quit = True
            elif s.capture.in_stroke and time.perf_counter() - self._journal_at >= JOURNAL_EVERY:
                self.journal(in_progress=True)  # a long take is kept every second while it is drawn
            elif not s.capture.in_stroke and s.check_doubt():  # after the preview's frame: a doubt is drawn at once
                self.ctrl.dirty()
                r = s.match.result
                self.log({"event": "checked", "doubtful": r.doubtful, "doubt": r.doubt, **self.ctrl.state_log()})
            if self.args.frames and frames >= self.args.frames:
                break
        if frame_log:
            self.log({"event": "stroke_frames", "seconds": frame_log, "whole_before": list(whole_log), **self.strokes.stroke_ended()})
        return status

    def in_progress(self) -> Any:
        """The stroke being drawn as a Sketch (None when there is none or it is too short to be one)."""
        cur = self.session.capture.recorder.current
        if len(cur) < 2:
            return None
        try:
            return stroke_to_sketch(cur, self.size, self.session.view_spec if isinstance(self.session.view_spec, str) else None)
        except Exception:  # a stroke that is no sketch yet (too short): nothing to keep
            return None

    def journal(self, in_progress: bool = False) -> None:
        """Write the recovery journal: every take not in a pass on disk, and with ``in_progress`` the stroke being drawn."""
        self._journal_at = time.perf_counter()
        self.session.write_journal(self.in_progress() if in_progress else None)
        if self.session.journal is not None:
            self.log({"event": "journal", "path": str(self.session.journal.path), "takes": self.session.journal.written})

    def stop_on_signal(self, signum: int, frame: Any) -> None:
        """SIGTERM or SIGHUP: stop the loop; ``run`` journals every unsaved take (and a stroke in progress) on the way out."""
        self.signalled = signum
        self.state.quit = True
        self._wake.set()

    def screenshot(self, path: str) -> None:
        """Write the window's back buffer (this frame, panels included) as a PNG."""
        write_screen(self.ctx, self.size, path)

    def _release_gl(self) -> None:
        """Free the GL objects (on the thread whose context is current), once."""
        if not self._gl_released:
            self._gl_released = True
            self.picture.release()
            self.gui.shutdown()

    def close(self) -> None:
        self.pen.stop()
        self.log.close()
        self._release_gl()
        self.glfw.destroy_window(self.win)
        self.glfw.terminate()


def run(args: argparse.Namespace) -> int:
    """``usdretime view``: open the window (with no SHOT, first the chooser of the built-in shots) and run until quit."""
    out = Path(args.out) if args.out else None
    window, log = None, None
    if args.shot is None and args.record_to is None:  # no SHOT: the chooser of the built-in shots, in the viewer's window
        from usdretime.viewer.chooser import ChooserWindow

        log = EventLog(args.log)
        try:
            chooser = ChooserWindow(args, log)
        except BaseException:
            log.close()
            raise
        picked = chooser.run()
        if picked is None:
            chooser.close()
            log.close()
            return 0
        args.shot, window = picked.name, chooser.hand_over()
    try:
        builtin = is_builtin(args.shot)  # before it is built: then a file of that name exists
        # a built-in shot is built where the user can see it: --out, else the current folder
        session, sketch = open_session(args, out, build_dir=out or Path.cwd())
        recording = args.record_to is not None
        if builtin:
            print(f"the built-in shot {args.shot or 'ball'} is {session.shot.file}"
                  + ("" if recording else f"; passes go to {session.passes.root}"))
        if not recording:
            offer_recovered(session, sketch is None)
        if sketch is not None:
            session.take(sketch)
        app = App(session, args, window, log)
    except BaseException:
        if window is not None:  # the chooser's window, not yet the viewer's: closed with the one line said
            app_glfw = load_glfw()
            app_glfw.destroy_window(window)
            app_glfw.terminate()
        if log is not None:
            log.close()
        raise
    old = {sig: signal.signal(sig, app.stop_on_signal) for sig in (signal.SIGTERM, signal.SIGHUP)}
    status = 1
    try:
        status = app.run()
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        if session.journal is not None:
            if app.state.discard:
                session.journal.write([])
            else:
                session.write_journal(app.in_progress() if app.signalled is not None else None)
        app.close()
        for p in sorted(session.passes.written):  # where the work went, said on quit
            print(f"saved {p} (root {session.passes.root})")
        j = session.journal
        if j is not None and j.written:
            print(f"{j.written} take(s) in no pass are kept in {j.path}; the next 'usdretime view' of this shot offers them")
    if app.signalled is not None:
        print(f"usdretime view: stopped by {signal.Signals(app.signalled).name}", file=sys.stderr)
        return 128 + app.signalled
    return status


def offer_recovered(session: Any, show: bool) -> None:
    """Open the shot's recovery journal: the takes a stopped viewer kept come back (the newest on screen when ``show``)."""
    from usdretime.viewer.models.recovery import Journal

    session.journal = Journal(session.passes.root)
    found = session.journal.read()
    if not found:
        return
    for r in found:
        session.takes.add(r.sketch, r.view, r.target, r.joint)
    newest = found[-1]
    if show:
        if newest.target and newest.target != session.selection.target and session.shot.stage.GetPrimAtPath(newest.target):
            session.set_target(newest.target)
        if newest.joint and session.rig is not None:
            session.set_joint(newest.joint)
        if isinstance(newest.view, (str, dict)) and newest.view:
            session.view_spec = newest.view
        session.take(newest.sketch)
    session.write_journal()
    where = "the newest is on screen (S saves it)" if show else "shown after --sketch: they stay in the journal"
    session.message = f"recovered {len(found)} take(s) in no pass from {session.journal.path.name}; {where}; " + session.message
