"""Playback: the preview clock on the *new* timeline; the stage is read at the warp's inverse, never written."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class Playback:
    """The preview clock, on the new timeline; ``stage_time`` is where the stage is read (the warp's inverse)."""

    start: float = 0.0
    end: float = 1.0
    tcps: float = 24.0
    time: float = 0.0
    playing: bool = False
    loop: bool = True
    ghost: bool = True
    warp: Any = None  # the TimeWarp being previewed, or None (the shot's own timing)
    onion: bool = False  # onion skin: the group drawn faintly at the frames around the playhead
    onion_frames: int = 3  # how many frames before and after

    def onion_times(self) -> list[tuple[float, float]]:
        """(stage time, opacity) of each onion-skin frame: new frames 1..N before and after the playhead (inside the
        playback range), fainter the farther they are; empty when the onion skin is off."""
        if not self.onion or self.onion_frames < 1:
            return []
        n = int(self.onion_frames)
        out = []
        for k in range(n, 0, -1):  # farthest first: nearer frames are drawn over them
            for t in (self.time - k, self.time + k):
                if self.start <= t <= self.end:
                    out.append((self.stage_time(t), 0.28 * (1.0 - (k - 1) / n)))
        return out

    def set_warp(self, warp: Any, old_start: float, old_end: float) -> None:
        """Preview ``warp``: the timeline becomes the new range; the clock starts at its beginning."""
        self.warp = warp
        if warp is None:
            self.start, self.end = old_start, old_end
        else:
            self.start, self.end = float(warp(old_start)), float(warp(old_end))
        self.time = self.start

    def stage_time(self, t: float | None = None) -> float:
        """The stage time that shows new time ``t``: ``warp⁻¹(t)`` — the stage is read, never written."""
        t = self.time if t is None else t
        return float(self.warp.inverse()(t)) if self.warp is not None else float(t)

    def advance(self, seconds: float) -> None:
        """Move the clock by wall ``seconds`` when playing; loop or stop at the end."""
        if not self.playing:
            return
        self.time += seconds * self.tcps
        if self.time > self.end:
            if self.loop and self.end > self.start:
                self.time = self.start + (self.time - self.start) % (self.end - self.start)
            else:
                self.time, self.playing = self.end, False

    def scrub(self, t: float) -> None:
        self.time = min(max(float(t), self.start), self.end)

    def step(self, frames: float) -> None:
        self.scrub(self.time + frames)

    def toggle(self) -> None:
        if not self.playing and self.time >= self.end:
            self.time = self.start
        self.playing = not self.playing
