"""Readings: both readings of a take whose start or end the pen's noise leaves uncertain, and which one is in use.

Where the pen stays within its noise, a rest and the slow edge of an ease look the same; the core times one
(``auto``) and names the other (``Timing.other_ends``, what ``retime --start``/``--end`` takes to time it). The
window shows both, and one key (E) puts the take under the other reading: the preview, the key times, the
self-check and what S saves follow it. Plain data, no GL.
"""

from __future__ import annotations

from typing import Any

from usdretime.frozen import frozen_dataclass
from usdretime.timing import AUTO, Reading


def given(value: str) -> Reading:
    """A ``Timing.other_ends`` value as ``retime(start=, end=)`` takes it: ``first``/``last``, or sketch seconds."""
    return value if value in ("first", "last") else float(value)


def edge_words(end: str, edge: Any, first: float, last: float) -> str:
    """How one end of a take is read, in the viewer's words: "start: rest until 0.42 s", "start: from the first
    sample", "end: rest from 1.80 s", "end: to the last sample"; ``first``/``last``: the sketch's sample times."""
    if end == "start":
        if edge.rested:
            return f"start: rest until {edge.time:.2f} s"
        return "start: from the first sample" if edge.time <= first + 1e-9 else f"start: easing in from {edge.time:.2f} s"
    if edge.rested:
        return f"end: rest from {edge.time:.2f} s"
    return "end: to the last sample" if edge.time >= last - 1e-9 else f"end: easing out until {edge.time:.2f} s"


def value_words(end: str, value: str) -> str:
    """The words of a reading given as ``retime --start``/``--end`` takes it: ``first``/``last``, or seconds the pen
    rests until (from)."""
    if value == "first":
        return "start: from the first sample"
    if value == "last":
        return "end: to the last sample"
    return f"start: rest until {float(value):.2f} s" if end == "start" else f"end: rest from {float(value):.2f} s"


def stroke_words(stroke: Any, ends: tuple[str, ...]) -> str:
    """The reading of ``ends`` ("start", "end") of a stroke's motion, joined: what a timeline label says."""
    m = stroke.motion
    first, last = float(stroke.t[0]), float(stroke.t[-1])
    return "; ".join(edge_words(end, m.onset if end == "start" else m.offset, first, last) for end in ends)


@frozen_dataclass(eq=False)
class Readings:
    """A take's two readings: ``timed`` (the core's ``auto``) and ``other`` (its ``other_ends`` given), each a Timing
    (``other`` None where it cannot be timed, ``refused`` saying why), their words, and which one is in use."""

    ends: tuple[tuple[str, str], ...]  # (end, value) of each uncertain end's untimed reading, as Timing.other_ends
    timed: Any  # the Timing as timed (start and end auto)
    other: Any  # the Timing under the other reading, or None
    timed_words: str
    other_words: str
    using_other: bool = False
    refused: str | None = None
    pending: bool = False  # the other reading is not timed yet (it is, once the preview is up)

    @property
    def other_in_use(self) -> bool:
        """Whether the take is under the other reading: chosen, and it could be timed."""
        return self.using_other and self.other is not None

    def sides(self) -> tuple[tuple[Any, str], tuple[Any, str]]:
        """(Timing, words) of the reading in use, then of the one not in use (its Timing None where it cannot be timed)."""
        timed, other = (self.timed, self.timed_words), (self.other, self.other_words)
        return (other, timed) if self.other_in_use else (timed, other)

    @property
    def chosen(self) -> Any:
        """The Timing in use."""
        return self.sides()[0][0]

    @property
    def unchosen(self) -> Any:
        """The Timing not in use, drawn beside it (None when the other reading cannot be timed)."""
        return self.sides()[1][0]

    def words(self) -> tuple[str, str]:
        """The words of the reading in use and of the one not in use."""
        (_, a), (_, b) = self.sides()
        return a, b

    def said(self) -> str:
        """The panel's and status line's sentence: which reading is in use and that E switches it."""
        if self.pending:
            return f"{self.timed_words} (as timed); the other reading ({self.other_words}) is being timed"
        if self.other is None:
            return f"{self.timed_words} (as timed); the other reading cannot be timed: {self.refused}"
        if self.using_other:
            return f"{self.other_words} (the other reading, chosen); E goes back to the timed one: {self.timed_words}"
        return f"{self.timed_words} (as timed); E switches to the other reading: {self.other_words}"


def reading_of(using_other: bool, ends: tuple[tuple[str, str], ...]) -> dict[str, Reading]:
    """``retime``'s ``start``/``end`` for the reading in use: the other one's values, or auto for both."""
    out: dict[str, Reading] = {"start": AUTO, "end": AUTO}
    if using_other:
        out.update({end: given(value) for end, value in ends})
    return out
