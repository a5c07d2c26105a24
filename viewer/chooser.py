"""The window `usdretime view` opens with no SHOT: the built-in shots listed (imgui), one click opens that shot.

The window is the viewer's own: once a shot is picked, it is handed to the viewer (``App``), which opens the shot in
it as ``usdretime view NAME`` would. Up/Down and Enter pick from the keyboard; Esc, Q or the window's close end it.
"""

from __future__ import annotations

import argparse
from typing import Any

from usdretime.viewer.models.chooser import Chooser, ShotChoice, builtin_choices

TITLE = "usdretime — open a built-in shot"
NAME_WIDTH = 140.0  # pixels: the column of names (the clickable part of each row)
IDLE_WAIT = 0.05  # seconds: the longest wait for a window event between frames


class ChooserWindow:
    """The chooser's window, imgui and event loop; its state is a ``Chooser``."""

    def __init__(self, args: argparse.Namespace, log: Any) -> None:
        import moderngl
        from imgui_bundle import imgui

        from usdretime.viewer.window import load_glfw, open_window
        from usdretime.viewer.imgui_gl import ImguiGlfw

        self.args, self.log = args, log
        self.model = Chooser(builtin_choices())
        glfw = self.glfw = load_glfw()
        self.imgui = imgui
        self.win = open_window(glfw, args, TITLE)
        glfw.swap_interval(0)
        self.ctx = moderngl.create_context()
        imgui.create_context()
        imgui.get_io().set_ini_filename(None)  # no imgui.ini written beside the user's files
        self.gui = ImguiGlfw(self.win, self.ctx, glfw, imgui)
        self.rects: dict[str, tuple[float, float, float, float]] = {}
        self._said = False
        glfw.set_key_callback(self.win, self._on_key)
        glfw.set_char_callback(self.win, self.gui.char_callback)
        glfw.set_cursor_pos_callback(self.win, self.gui.mouse_callback)
        glfw.set_mouse_button_callback(self.win, self.gui.mouse_button_callback)
        glfw.set_scroll_callback(self.win, self.gui.scroll_callback)

    def _on_key(self, win: Any, key: int, scancode: int, action: int, mods: int) -> None:
        glfw = self.glfw
        self.gui.keyboard_callback(win, key, scancode, action, mods)
        if action == glfw.RELEASE:
            return
        if key in (glfw.KEY_UP, glfw.KEY_DOWN):
            self.model.move(-1 if key == glfw.KEY_UP else 1)
        elif key in (glfw.KEY_ENTER, glfw.KEY_KP_ENTER):
            self._picked(self.model.pick())
        elif key in (glfw.KEY_ESCAPE, glfw.KEY_Q):
            self.model.cancel()

    def _picked(self, choice: ShotChoice) -> None:
        self.log({"event": "chosen", "name": choice.name})

    def run(self) -> ShotChoice | None:
        """Draw the list until a shot is picked (returned) or the chooser is closed (None)."""
        glfw = self.glfw
        drawn = 0
        while not self.model.done:
            self.frame()
            drawn += 1
            if self.args.frames and drawn >= self.args.frames:  # --frames: a scripted look at the list, nothing picked
                self.model.cancel()
                break
            glfw.wait_events_timeout(IDLE_WAIT)
            if glfw.window_should_close(self.win):
                glfw.set_window_should_close(self.win, False)
                self.model.cancel()
        if self.model.picked is not None:
            self.frame(f"opening {self.model.picked.name} ...")  # building and reading the shot takes a moment
        elif self.args.screenshot:
            self.frame(screenshot=self.args.screenshot)
        return self.model.picked

    def frame(self, note: str | None = None, screenshot: str | None = None) -> None:
        """One frame of the list (or of ``note`` alone, once a shot is picked)."""
        from usdretime.viewer.window import write_screen
        from usdretime.viewer.render import BACKGROUND

        imgui, glfw = self.imgui, self.glfw
        fw, fh = (int(v) for v in glfw.get_framebuffer_size(self.win))
        self.ctx.viewport = (0, 0, fw, fh)
        self.ctx.screen.use()
        self.ctx.screen.clear(*BACKGROUND)
        self.gui.process_inputs()
        imgui.new_frame()
        w, h = glfw.get_window_size(self.win)
        imgui.set_next_window_pos((0, 0), imgui.Cond_.always)
        imgui.set_next_window_size((w, h), imgui.Cond_.always)
        imgui.begin("open a built-in shot", None, imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_collapse)
        if note is not None:
            imgui.text(note)
        else:
            self._list(imgui)
        imgui.end()
        imgui.render()
        self.gui.render(imgui.get_draw_data())
        if screenshot:
            write_screen(self.ctx, (fw, fh), screenshot)
        glfw.swap_buffers(self.win)
        if note is None and self.rects and not self._said:
            self._said = True
            self.log({"event": "chooser", "names": self.model.names, "rects": self.rects, "size": [fw, fh],
                      "window_pos": list(glfw.get_window_pos(self.win))})

    def _list(self, imgui: Any) -> None:
        imgui.text_wrapped("usdretime view: pick a built-in shot to act out (or give a USD file: usdretime view SHOT.usda).")
        imgui.text_wrapped("Click a name, or Up/Down and Enter. Esc or Q closes.")
        imgui.separator()
        for i, c in enumerate(self.model.choices):
            clicked, _ = imgui.selectable(f"{c.name}##{c.name}", i == self.model.index, 0, (NAME_WIDTH, 0))
            (x0, y0), (x1, y1) = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            self.rects[c.name] = (float(x0), float(y0), float(x1 - x0), float(y1 - y0))
            imgui.same_line()
            target = c.target + (f" --joint {c.joint}" if c.joint else "")
            imgui.text_wrapped(f"{c.about}  [{target}, view {c.view}]")
            if clicked and not self.model.done:
                self._picked(self.model.pick(c.name))

    def hand_over(self) -> Any:
        """Free the chooser's GL and imgui objects and give its window (context current) to the viewer."""
        self.gui.shutdown()
        self.imgui.destroy_context()
        return self.win

    def close(self) -> None:
        """Nothing was picked: free everything and close the window."""
        self.gui.shutdown()
        self.imgui.destroy_context()
        self.glfw.destroy_window(self.win)
        self.glfw.terminate()
