"""How the window spends a frame while a stroke is drawn: only the stroke's new segments, when it can.

A pen sample is stamped when its event is dispatched, so while the pen is down each frame's work
must stay small. When the window keeps its back buffer between swaps — Mesa's
software rasterizers copy the back buffer out and keep it; GPUs usually flip — and nothing but the
stroke changed since the last full frame, a frame draws only the samples that arrived since,
over the picture already there: no clear, no scene, no panels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Hashable

PROBE_A = (255, 0, 0)
PROBE_B = (0, 255, 0)


def back_buffer_kept(ctx: Any, swap: Callable[[], None]) -> bool:
    """Whether the window's back buffer still holds the last frame after a swap (probed on one pixel),
    by frames of its own: :class:`BackBufferProbe` with nothing drawn but its marks."""
    probe = BackBufferProbe()
    while probe.before_frame(ctx) is None:
        probe.after_frame(ctx)
        swap()
    return bool(probe.kept)


@dataclass
class BackBufferProbe:
    """The back-buffer probe run on the window's own first frames, so the first is shown without waiting for it.

    Frame 1 ends with the bottom-left pixel cleared to one colour and frame 2 to another; before frame 3
    draws, that pixel of the back buffer is read. A back buffer that is copied out (age 1) then still
    holds the second colour, a flipped pair the first, a deeper chain neither. Run on frames of its own
    instead (two swaps before the first frame), it would delay the first frame by ~17 ms.
    """

    marks: int = 0
    kept: bool | None = None  # None until frame 3 is about to be drawn

    @property
    def pending(self) -> bool:
        """Still probing: the frames it needs should follow each other, not wait for the idle redraw."""
        return self.kept is None

    def before_frame(self, ctx: Any) -> bool | None:
        """Once two frames are marked, the answer (read now, before this frame draws over the pixel); else None."""
        if self.kept is None and self.marks == 2:
            ctx.screen.use()
            got = tuple(ctx.screen.read(viewport=(0, 0, 1, 1), components=3, alignment=1))
            _ = ctx.error  # moderngl's read of the window's framebuffer leaves GL_INVALID_OPERATION set (Mesa): no flag is left behind
            self.kept = got == PROBE_B
            return self.kept
        return None

    def after_frame(self, ctx: Any) -> None:
        """Mark the frame just drawn (before its swap): the first frame's colour, then the second's."""
        if self.kept is None and self.marks < 2:
            c = (PROBE_A, PROBE_B)[self.marks]
            ctx.screen.use()
            ctx.screen.clear(c[0] / 255, c[1] / 255, c[2] / 255, 1.0, viewport=(0, 0, 1, 1))
            self.marks += 1


@dataclass
class StrokeFrames:
    """What the back buffer holds: the signature of the last full frame and how many stroke samples are on it."""

    kept: bool = False  # the back buffer survives a swap (back_buffer_kept)
    shown: Hashable = None  # what the last full frame was drawn from
    drawn: int = 0  # samples of the stroke in progress already on the back buffer
    incremental: int = 0  # frames of the current stroke that drew only new segments
    full: int = 0  # frames of the current stroke drawn whole

    def can_add(self, signature: Hashable, in_stroke: bool, ui_event: bool) -> bool:
        """Whether this frame may draw only the stroke's new samples over the last one."""
        return self.kept and in_stroke and not ui_event and self.shown is not None and signature == self.shown

    def drew_full(self, signature: Hashable, samples: int, in_stroke: bool) -> None:
        """A whole frame was drawn from ``signature``, with ``samples`` of the stroke in progress on it."""
        self.shown, self.drawn = signature, samples
        self.full += in_stroke

    def drew_tail(self, samples: int) -> None:
        """The stroke's samples up to ``samples`` are now on the back buffer too."""
        self.drawn = samples
        self.incremental += 1

    def stroke_ended(self) -> dict:
        """The counts for the stroke just drawn (for the log), reset for the next one."""
        out = {"incremental": self.incremental, "full": self.full, "kept": self.kept}
        self.incremental = self.full = 0
        return out

    def tail_start(self) -> int:
        """First sample to draw: two back, so the join before the new segments is drawn too."""
        return max(0, self.drawn - 2)
