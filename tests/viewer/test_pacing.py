"""Frames while a stroke is drawn: when only the stroke's new segments may be drawn, and the back-buffer probe.

The probe runs on a real GLFW window under Xvfb (Mesa's llvmpipe, which keeps the back buffer),
and against a swap that loses the back buffer, as a flipping driver would.
"""

from __future__ import annotations

import pytest
from support import need

from usdretime.viewer.pacing import BackBufferProbe, StrokeFrames, back_buffer_kept


def test_a_stroke_frame_adds_segments_only_when_nothing_else_changed_since_the_last_whole_frame() -> None:
    f = StrokeFrames(kept=True)
    assert not f.can_add(("a",), in_stroke=True, ui_event=False)  # nothing whole drawn yet
    f.drew_full(("a",), samples=5, in_stroke=True)
    assert f.can_add(("a",), in_stroke=True, ui_event=False)
    assert not f.can_add(("b",), in_stroke=True, ui_event=False)  # the picture changed
    assert not f.can_add(("a",), in_stroke=False, ui_event=False)  # no stroke in progress
    assert not f.can_add(("a",), in_stroke=True, ui_event=True)  # a key or scroll may have changed the panels
    assert not StrokeFrames(kept=False, shown=("a",)).can_add(("a",), in_stroke=True, ui_event=False)


def test_a_stroke_frame_starts_two_samples_back_so_the_join_is_drawn_and_counts_what_it_drew() -> None:
    f = StrokeFrames(kept=True)
    assert f.tail_start() == 0
    f.drew_full(("a",), samples=7, in_stroke=True)
    assert f.tail_start() == 5
    f.drew_tail(12)
    f.drew_tail(15)
    assert (f.drawn, f.tail_start()) == (15, 13)
    assert f.stroke_ended() == {"incremental": 2, "full": 1, "kept": True}
    assert f.stroke_ended() == {"incremental": 0, "full": 0, "kept": True}


@pytest.fixture
def window(display: str):
    from usdretime.viewer.app import load_glfw

    import moderngl

    glfw = load_glfw()
    assert glfw.init()
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    win = glfw.create_window(64, 48, "pacing", None, None)
    assert win
    glfw.make_context_current(win)
    ctx = moderngl.create_context()
    try:
        yield glfw, win, ctx
    finally:
        ctx.release()
        glfw.destroy_window(win)
        glfw.terminate()


def test_the_probe_finds_the_back_buffer_kept_on_llvmpipe_and_lost_when_a_swap_loses_it(window) -> None:
    glfw, win, ctx = window
    kept = back_buffer_kept(ctx, lambda: glfw.swap_buffers(win))

    def losing_swap() -> None:  # what a flip leaves: the back buffer is not the frame just drawn
        glfw.swap_buffers(win)
        ctx.screen.clear(0.0, 0.0, 1.0, 1.0)

    assert back_buffer_kept(ctx, losing_swap) is False
    assert ctx.error == "GL_NO_ERROR"
    renderer = ctx.info["GL_RENDERER"]
    need("llvmpipe" in renderer, f"a swap that keeps the back buffer is Mesa llvmpipe's (CI's renderer); this is {renderer}")
    assert kept is True


def test_the_probe_on_the_first_frames_answers_before_the_third_and_leaves_the_frames_drawn(window) -> None:
    """The viewer's probe rides on its own first two frames (no swaps of its own before the first is shown)."""
    glfw, win, ctx = window

    def frames(swap) -> tuple[list[bool | None], bool | None]:
        probe, answers = BackBufferProbe(), []
        for _ in range(4):
            answers.append(probe.before_frame(ctx))
            ctx.screen.use()
            ctx.screen.clear(0.2, 0.4, 0.6, 1.0)  # the frame
            probe.after_frame(ctx)
            swap()
        return answers, probe.kept

    answers, kept = frames(lambda: glfw.swap_buffers(win))
    assert answers[:2] == [None, None] and answers[2] is not None and answers[3] is None  # read once, before frame 3
    shown = tuple(ctx.screen.read(viewport=(0, 0, 1, 1), components=3, alignment=1))
    _ = ctx.error

    def losing_swap() -> None:
        glfw.swap_buffers(win)
        ctx.screen.clear(0.0, 0.0, 1.0, 1.0)

    assert frames(losing_swap)[1] is False
    assert ctx.error == "GL_NO_ERROR"
    renderer = ctx.info["GL_RENDERER"]
    need("llvmpipe" in renderer, f"a swap that keeps the back buffer is Mesa llvmpipe's (CI's renderer); this is {renderer}")
    assert kept is True
    assert shown == (51, 102, 153)  # frame 4 is the frame as drawn: the marks were drawn over
