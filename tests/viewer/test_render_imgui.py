"""ImGui's draw data drawn by the viewer's moderngl renderer (viewer/imgui_gl.py), checked pixel by pixel offscreen.

The window tests show the panels; these pin what a window under Xvfb cannot show: a framebuffer
scale other than 1 (a hi-dpi screen), the clip rectangles' flip to GL's bottom-up scissor, and the
font atlas coming and growing through imgui's texture requests. The places are worked out by hand
from the points each test draws at: a point (x, y) of a display of W × H points covers framebuffer
pixels from (x·s, y·s), rows counted down from the top. The session's EGL context is checked for
GL errors before and after each test (``gl_ctx``).

The module sorts after test_pacing.py on purpose: once a process holds an EGL context, Mesa's GLX
refuses the next GLFW window's make-current (BadAccess) and Xlib ends the process, so the one window
test that runs in pytest's own process must come before the first EGL one (as test_render_pixels.py does).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest

from usdretime.viewer.render import Target

pytestmark = pytest.mark.gl

W, H = 160, 100  # the display in points
RED = (255, 0, 0)


@pytest.fixture
def gui(gl_ctx):
    """(imgui, renderer) on a fresh imgui context, the renderer shut down and the context destroyed after."""
    from imgui_bundle import imgui

    from usdretime.viewer.imgui_gl import ImguiRenderer

    ictx = imgui.create_context()
    imgui.get_io().set_ini_filename(None)
    renderer = ImguiRenderer(gl_ctx, imgui)
    yield imgui, renderer
    renderer.shutdown()
    imgui.destroy_context(ictx)


def draw(gl_ctx: Any, imgui: Any, renderer: Any, scale: int, build: Callable[[Any], None]) -> np.ndarray:
    """One imgui frame of ``build`` drawn at framebuffer ``scale`` over black: the picture, rows from the top."""
    io = imgui.get_io()
    io.display_size = imgui.ImVec2(W, H)
    io.display_framebuffer_scale = imgui.ImVec2(scale, scale)
    io.delta_time = 1 / 60
    target = Target(gl_ctx, (W * scale, H * scale))  # releases without leaving a deleted framebuffer bound
    try:
        target.use()
        target.clear((0.0, 0.0, 0.0, 1.0))
        imgui.new_frame()
        build(imgui)
        imgui.render()
        renderer.render(imgui.get_draw_data())
        return target.read()
    finally:
        target.release()


def red_box(img: np.ndarray) -> tuple[int, int, int, int] | None:
    """(top row, left column, bottom row, right column) of the pure red pixels, inclusive; None without any."""
    rows, cols = np.nonzero(np.all(img == RED, axis=2))
    if not len(rows):
        return None
    return int(rows.min()), int(cols.min()), int(rows.max()), int(cols.max())


@pytest.mark.parametrize("scale", [1, 2])
def test_a_rectangle_in_points_covers_the_framebuffer_pixels_its_scale_gives(gl_ctx, gui, scale: int) -> None:
    imgui, renderer = gui
    img = draw(gl_ctx, imgui, renderer, scale,
               lambda im: im.get_foreground_draw_list().add_rect_filled(im.ImVec2(20, 10), im.ImVec2(60, 30), im.IM_COL32(255, 0, 0, 255)))
    # points 20..60 across, 10..30 down: pixels 20s..60s-1 and 10s..30s-1
    assert red_box(img) == (10 * scale, 20 * scale, 30 * scale - 1, 60 * scale - 1)
    assert np.all(img[80 * scale - 1, :] == 0)  # nothing else drawn: the row near the bottom is the clear colour


@pytest.mark.parametrize("scale", [1, 2])
def test_a_clip_rectangle_cuts_what_is_drawn_outside_it_top_and_bottom_alike(gl_ctx, gui, scale: int) -> None:
    imgui, renderer = gui

    def build(im: Any) -> None:
        dl = im.get_foreground_draw_list()
        dl.push_clip_rect(im.ImVec2(30, 20), im.ImVec2(50, 70))  # nearer the top than the bottom: a missed flip shows
        dl.add_rect_filled(im.ImVec2(0, 0), im.ImVec2(W, H), im.IM_COL32(255, 0, 0, 255))
        dl.pop_clip_rect()

    img = draw(gl_ctx, imgui, renderer, scale, build)
    assert red_box(img) == (20 * scale, 30 * scale, 70 * scale - 1, 50 * scale - 1)


def test_text_is_drawn_from_the_atlas_imgui_asks_for_and_a_new_size_adds_its_glyphs(gl_ctx, gui) -> None:
    imgui, renderer = gui

    def text(size: float) -> Callable[[Any], None]:
        def build(im: Any) -> None:
            im.push_font(None, size)
            im.get_foreground_draw_list().add_text(im.ImVec2(4, 4), im.IM_COL32(255, 255, 255, 255), "Wg")
            im.pop_font()

        return build

    small = draw(gl_ctx, imgui, renderer, 1, text(13.0))
    atlases = [t for t in imgui.get_platform_io().textures if t.status == imgui.ImTextureStatus.ok]
    assert atlases and all(t.tex_id in renderer.textures for t in atlases)  # created and named for the draw commands
    lit = small.max(axis=2) > 128
    rows, cols = np.nonzero(lit)
    assert len(rows) > 20  # the glyphs' strokes, not a blank (an atlas never uploaded samples as black)
    assert rows.min() >= 4 and cols.min() >= 4 and rows.max() < 4 + 20 and cols.max() < 4 + 30  # where the text was put
    # glyphs at a size not baked yet reach the atlas as an update (or a larger atlas): drawn, not blank
    large = draw(gl_ctx, imgui, renderer, 1, text(40.0))
    rows, cols = np.nonzero(large.max(axis=2) > 128)
    assert rows.max() - rows.min() > 2 * (int(np.nonzero(lit)[0].max()) - int(np.nonzero(lit)[0].min()))
    assert all(t.status == imgui.ImTextureStatus.ok for t in imgui.get_platform_io().textures if t.status != imgui.ImTextureStatus.destroyed)


def test_the_quit_question_with_no_take_on_screen_puts_its_answers_on_their_own_row_below_its_text(gl_ctx, gui, make_peak_stage) -> None:
    # a take in no pass, none on screen (as after its pass was removed): the question has no "save and quit", and
    # its first answer starts a row of its own under the text instead of sitting beside it
    from usdretime.sketch import make_sketch
    from usdretime.viewer.actions import Controller, ViewState
    from usdretime.viewer.camera import named_camera
    from usdretime.viewer.models import Session, ShotModel
    from usdretime.viewer.ui import _quit

    imgui, renderer = gui
    s = Session(ShotModel(make_peak_stage()), target="/World/Dot")
    x = np.linspace(0, 2, 61)
    s.take(make_sketch(np.linspace(0, 1.5, 61), x, 2 - np.abs(x - 1) * 2))
    s.sketch = None
    c = Controller(s, ViewState(named_camera("front"), (W, H), asking_quit=True, controls={}), project=lambda p: p[:, :2])
    assert not s.unsaved and c.unsaved_count() == 1
    rects: list = []
    draw(gl_ctx, imgui, renderer, 1, lambda im: _quit(im, c, rects))
    (wx, wy, _, _), pad = rects[0], imgui.get_style().window_padding
    keep = c.v.controls["keep for the next view [K]"]
    assert keep[0] == wx + pad.x  # the row's start, not after the text
    assert keep[1] > wy + pad.y + 2 * imgui.get_text_line_height()  # below the title bar and the text's line
    assert "save and quit [S]" not in c.v.controls
    assert list(c.v.controls) == ["keep for the next view [K]", "discard [D]", "stay [Esc]"]
