"""How the window spends a frame while a stroke is drawn: only the stroke's new segments, when it can.

A pen sample is stamped when its event is dispatched, so while the pen is down each frame's work
must stay small (issue 5, item 2). When the window keeps its back buffer between swaps — Mesa's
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
    """Whether the window's back buffer still holds the last frame after a swap (probed on one pixel).

    Two frames clear the bottom-left pixel to two colours; a back buffer that is copied out (age 1)
    then still holds the second, a flipped pair holds the first, a deeper chain neither.
    """
    ctx.screen.use()
    for c in (PROBE_A, PROBE_B):
        ctx.screen.clear(c[0] / 255, c[1] / 255, c[2] / 255, 1.0, viewport=(0, 0, 1, 1))
        swap()
    got = tuple(ctx.screen.read(viewport=(0, 0, 1, 1), components=3, alignment=1))
    _ = ctx.error  # moderngl's read of the window's framebuffer leaves GL_INVALID_OPERATION set (Mesa): the probe leaves no flag behind
    return got == PROBE_B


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
