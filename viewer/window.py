"""The viewer's window: one GLFW (imgui-bundle's), a window with an OpenGL 3.3 core context, its picture as a PNG.

Shared by the viewer (``app.py``) and the shot chooser (``chooser.py``), which hands its window on to the viewer.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np


def load_glfw() -> Any:
    """Import imgui-bundle, then glfw (bound to imgui-bundle's libglfw): exactly one GLFW in the process."""
    from usdretime.devices.pointer import import_glfw

    return import_glfw()


def open_window(glfw: Any, args: argparse.Namespace, title: str) -> Any:
    """A GLFW window of ``args.size`` at ``args.pos`` with an OpenGL 3.3 core context, made current; one clear line if none."""
    from usdretime.devices.pointer import init_glfw
    from usdretime.errors import UsdRetimeError
    from usdretime.viewer.frame import MIN_WINDOW

    failed = init_glfw(glfw)
    if failed is not None:
        raise UsdRetimeError(f"cannot open a window: {failed} (run it where there is a display, or use 'usdretime render' for a picture)")
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.RESIZABLE, True)
    if args.pos is not None:
        glfw.window_hint(glfw.POSITION_X, args.pos[0]) if hasattr(glfw, "POSITION_X") else None
        glfw.window_hint(glfw.POSITION_Y, args.pos[1]) if hasattr(glfw, "POSITION_Y") else None
    w, h = args.size
    win = glfw.create_window(w, h, title, None, None)
    if not win:
        glfw.terminate()
        raise UsdRetimeError("cannot open a window: no OpenGL 3.3 context on this display")
    if args.pos is not None:
        glfw.set_window_pos(win, *args.pos)
    # every region is laid out for windows down to MIN_WINDOW (a smaller one asked for keeps its size)
    glfw.set_window_size_limits(win, min(w, MIN_WINDOW[0]), min(h, MIN_WINDOW[1]), glfw.DONT_CARE, glfw.DONT_CARE)
    glfw.make_context_current(win)
    return win


def write_screen(ctx: Any, size: tuple[int, int], path: str) -> None:
    """Write the window's back buffer (this frame, panels included) as a PNG."""
    from usdretime.viewer.png import write_png

    raw = ctx.screen.read(viewport=(0, 0, *size), components=3, alignment=1)
    write_png(path, np.frombuffer(raw, dtype=np.uint8).reshape(size[1], size[0], 3)[::-1])
