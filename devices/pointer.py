"""Mouse and tablet-as-mouse through the window system: GLFW cursor and button callbacks on a window.

GLFW stamps nothing and runs callbacks inside ``poll_events`` / ``wait_events_timeout``, so a
sample's time is when it was dispatched; ``pump`` therefore waits on events in slices of at most
2 ms (>= 500 Hz), and ``wait_events_timeout`` returns as soon as an event arrives, so a stamp is
within a fraction of a millisecond of the event. A viewer that owns the loop must do the same while
``in_stroke``: keep each frame's work small and poll at >= 500 Hz (``pump(remaining_frame_time)``).
Positions are kept as floats (GLFW on X11 reports whole pixels) with y flipped so up is up. GLFW
exposes no pen pressure (its tablet request has been open since 2014): pressure is 1 while down.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from typing import Any, Callable

from usdretime.devices.samples import BUTTON_SIDE, BUTTON_SIDE2, HOLD_AFTER, HOLD_PERIOD, PenSample
from usdretime.devices.source import QueueSource
from usdretime.errors import DeviceError

POLL_SLICE = 0.002  # seconds: the longest wait between event dispatches (500 Hz)


def import_glfw() -> Any:
    """``glfw`` bound to the one libglfw the process uses: imgui-bundle's, when it is installed.

    imgui-bundle ships its own GLFW and, when imported, points pyGLFW at it (``PYGLFW_LIBRARY``);
    pyGLFW loads its library once, at its first import. So imgui-bundle goes first, or a viewer
    opened later in the same process would load a second libglfw with separate state.
    """
    if "glfw" not in sys.modules and importlib.util.find_spec("imgui_bundle") is not None:
        import imgui_bundle  # noqa: F401  (sets PYGLFW_LIBRARY to its own library)
    import glfw

    return glfw


def init_glfw(glfw: Any) -> str | None:
    """``glfw.init()`` without pyGLFW's warning on stderr; None when it started, else GLFW's own reason.

    A failed start is reported by the caller in one line; pyGLFW would also print a Python warning with a
    source path beside it, so its reporting is off for the call and GLFW's description is read back instead.
    """
    before = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        if glfw.init():
            return None
        _code, text = glfw.get_error()
    finally:
        glfw.ERROR_REPORTING = before
    return (text or b"no reason given").decode("utf-8", "replace") if isinstance(text, bytes) else str(text or "no reason given")


def no_window(reason: str) -> DeviceError:
    """The one line for a mouse recording that cannot open its window (GLFW's ``reason``), and what to do instead."""
    return DeviceError(f"mouse: cannot open a window ({reason}); "
                       "run it where there is a display, or record with --device tablet or --device serial:PORT")


TITLE = "usdretime record: press, draw, release"


class PointerSource(QueueSource):
    """Cursor samples from a GLFW window: an existing one (the viewer's) or a small one of its own."""

    TITLE = TITLE

    def __init__(self, window: Any = None, *, size: tuple[int, int] = (800, 600), title: str = TITLE,
                 pos: tuple[int, int] | None = None, gate: Callable[[int], bool] | None = None) -> None:
        """``pos``: where our own window goes; ``gate(mods)``: asked at each left press whether it starts a stroke."""
        super().__init__("mouse")
        self.window = window
        self._own = window is None
        self._size = size
        self._title = title
        self._pos = pos
        self.gate = gate  # the viewer's: only an armed press outside the panels is a pen-down
        self._down = False
        self._buttons = 0
        self._prev: dict[str, Any] = {}
        self._last: tuple[float, float] | None = None  # the last cursor position GLFW reported (window pixels)
        self._last_t = 0.0  # when the last sample was queued
        self._event_t = 0.0  # when GLFW last reported the pointer (a motion or a button)

    @property
    def in_stroke(self) -> bool:
        """True while the left button is held: poll at >= 500 Hz and keep frames light."""
        return self._down

    def start(self) -> None:
        """Open the window when there is none, and install the callbacks (chaining any already set)."""
        glfw = import_glfw()

        if self._own:
            failed = init_glfw(glfw)
            if failed is not None:
                raise no_window(failed)
            glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)  # nothing is drawn: no GL context needed
            glfw.window_hint(glfw.FOCUSED, glfw.TRUE)
            self.window = glfw.create_window(self._size[0], self._size[1], self._title, None, None)
            if not self.window:
                glfw.terminate()
                raise DeviceError("mouse: GLFW could not create a window")
            if self._pos is not None:
                glfw.set_window_pos(self.window, *self._pos)
        win = self.window
        self._glfw = glfw  # the callbacks run at >= 500 Hz: no import statement in them
        self._prev["pos"] = glfw.set_cursor_pos_callback(win, self._on_pos)
        self._prev["button"] = glfw.set_mouse_button_callback(win, self._on_button)
        self._prev["size"] = glfw.set_window_size_callback(win, self._on_size)
        w, h = glfw.get_window_size(win)
        self.extent = (float(w), float(h))
        self.info = {"window": [w, h]}
        self.status = "running"

    def position(self) -> tuple[int, int]:
        """The window's top-left on the screen (where a driver aims its pointer)."""
        return tuple(self._glfw.get_window_pos(self.window))  # type: ignore[return-value]

    def stop(self) -> None:
        """Give the window its old callbacks back (or close our own window)."""
        glfw = import_glfw()

        if self.window is None or self.status == "idle":
            return
        if self._own:
            glfw.destroy_window(self.window)
            glfw.terminate()
            self.window = None
        else:
            glfw.set_cursor_pos_callback(self.window, self._prev.get("pos"))
            glfw.set_mouse_button_callback(self.window, self._prev.get("button"))
            glfw.set_window_size_callback(self.window, self._prev.get("size"))
        self.status = "stopped"

    def pump(self, seconds: float) -> None:
        """Dispatch window events for ``seconds``, never waiting more than 2 ms between dispatches."""
        glfw = import_glfw()

        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            glfw.wait_events_timeout(min(POLL_SLICE, left))
            if self._own and glfw.window_should_close(self.window):
                self._lost("mouse: the window was closed")
                return

    def keep_held(self) -> None:
        """While the button is held and the pointer still (no report for ``HOLD_AFTER``), sample the held position
        every ``HOLD_PERIOD``.

        X sends no motion while the pointer rests, so without this a take would end at the last move,
        not at the release, and a hold acted with the mouse still would be lost. Call it on the thread
        that dispatches the window's events (after ``poll_events`` / ``wait_events_timeout``), so its
        samples and the callbacks' stay in time order.
        """
        if self._down and self._last is not None:
            t = time.monotonic()
            if t - self._event_t >= HOLD_AFTER and t - self._last_t >= HOLD_PERIOD:
                self._sample(t, *self._last)

    def _sample(self, t: float, x: float, y: float) -> None:
        self._last_t = t
        # the size comes from the resize callback: asking the server here (a round trip per sample)
        # would hold up the next event's dispatch whenever another thread is using the display
        h = self.extent[1]
        self._queue.put(
            PenSample(t, float(x), h - float(y), 1.0 if self._down else 0.0, self._down, True, self._buttons, 0.0, 0.0, "mouse")
        )

    def _on_size(self, win: Any, w: int, h: int) -> None:
        self.extent = (float(w), float(h))
        prev = self._prev.get("size")
        if prev is not None:
            prev(win, w, h)

    def _on_pos(self, win: Any, x: float, y: float) -> None:
        t = self._event_t = time.monotonic()
        self._last = (x, y)
        self._sample(t, x, y)
        prev = self._prev.get("pos")
        if prev is not None:
            prev(win, x, y)

    def _on_button(self, win: Any, button: int, action: int, mods: int) -> None:
        t = self._event_t = time.monotonic()
        glfw = self._glfw
        pressed = action == glfw.PRESS
        if button == glfw.MOUSE_BUTTON_LEFT:
            # a press the gate refuses is no pen-down (the viewer: capture not armed, or a click on a panel)
            if not pressed or self.gate is None or self.gate(mods):
                self._down = pressed
        else:
            bit = BUTTON_SIDE if button == glfw.MOUSE_BUTTON_RIGHT else BUTTON_SIDE2
            self._buttons = self._buttons | bit if pressed else self._buttons & ~bit
        # a press is where the last motion left the pointer; asking the server (a round trip) could
        # wait behind another thread's use of the display and return where the pointer has moved on to
        if self._last is None:
            self._last = glfw.get_cursor_pos(win)
        self._sample(t, *self._last)
        prev = self._prev.get("button")
        if prev is not None:
            prev(win, button, action, mods)
