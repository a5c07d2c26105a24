"""What to do with a timing after the match (``usdretime.timing._shaping`` does it): a range, ripple, blend, snap and
ease. The value sits apart from the shaping so that the engine's ``Timing`` can say which options shaped it
without importing the shaping above it."""

from __future__ import annotations

from typing import Any

from usdretime.frozen import frozen_dataclass
from usdretime.errors import UsageError


@frozen_dataclass
class TimingOptions:
    """What to do with a timing after the match (all off by default: the whole shot, as matched)."""

    key_range: tuple[float, float] | None = None  # stage times START, END
    ripple: bool = True  # keys after the range shift by its change in duration (else: squeeze into it)
    blend: float = 0.0  # frames inside each end of the range over which the slope meets 1
    snap: float | None = None  # round new key times to multiples of this many frames
    ease: bool = False  # in-betweens that follow the sketch's speed between keys

    def active(self) -> bool:
        return self.key_range is not None or self.blend != 0 or self.snap is not None or self.ease or not self.ripple

    def check(self) -> None:
        """Refuse option combinations that mean nothing (one line each, usage errors)."""
        if self.key_range is None and not self.ripple:
            raise UsageError("--no-ripple needs --range (to keep the whole shot's first and last key, use --fit)")
        if self.key_range is None and self.blend:
            raise UsageError("--blend needs --range: it blends a partial retime into the timing on either side")
        if self.snap is not None:
            from usdretime.timing._snap import check_step  # deferred, as in shaped_timing

            check_step(self.snap)

    def to_record(self) -> dict[str, Any]:
        rec: dict[str, Any] = {"ripple": self.ripple, "ease": self.ease}
        if self.key_range is not None:
            rec["key_range"] = [float(self.key_range[0]), float(self.key_range[1])]
        if self.blend:
            rec["blend"] = float(self.blend)
        if self.snap is not None:
            rec["snap"] = float(self.snap)
        return rec
