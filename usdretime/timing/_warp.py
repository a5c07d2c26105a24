"""The time warp: a monotone piecewise-linear map from old stage time to new stage time.

It passes through the target's (old, new) key pairs; before the first key and after the last it
shifts with slope 1. Every time sample in the group is moved by the same warp, so keys of other
attributes at other times keep their place relative to the target's.

    old  0 -----6-----12----18          keys of the target
          \\     \\      \\    \\
    new  0 --4 -----13---19           W(6)=4, W(12)=13, W(18)=19; after 18: t + 1
"""

from __future__ import annotations


import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import UsageError


@frozen_dataclass(eq=False)
class TimeWarp:
    """Monotone piecewise-linear old→new time map through ``(old[i], new[i])``; slope 1 outside."""

    old: np.ndarray
    new: np.ndarray

    def __post_init__(self) -> None:
        old = np.ascontiguousarray(self.old, dtype=np.float64).reshape(-1)
        new = np.ascontiguousarray(self.new, dtype=np.float64).reshape(-1)
        if old.shape != new.shape or old.shape[0] < 1:
            raise UsageError("a time warp needs matching, non-empty lists of old and new times")
        if not (np.all(np.isfinite(old)) and np.all(np.isfinite(new))):
            raise UsageError("a time warp's knots must be finite")
        if np.any(np.diff(old) <= 0) or np.any(np.diff(new) <= 0):
            raise UsageError("a time warp's knots must strictly increase in both old and new time")
        old.setflags(write=False)
        new.setflags(write=False)
        object.__setattr__(self, "old", old)
        object.__setattr__(self, "new", new)

    @classmethod
    def identity(cls) -> "TimeWarp":
        return cls(np.array([0.0]), np.array([0.0]))

    def __call__(self, t: float | np.ndarray) -> np.ndarray | float:
        """Map old times to new times."""
        return apply_knots(self.old, self.new, t)

    def inverse(self) -> "TimeWarp":
        """The warp from new time back to old time (exact: the same knots, swapped)."""
        return TimeWarp(self.new, self.old)

    def slopes(self) -> np.ndarray:
        """Slope of each linear piece, with the outer slope-1 pieces: len(knots) + 1 values."""
        inner = np.diff(self.new) / np.diff(self.old)
        return np.concatenate([[1.0], inner, [1.0]])

    def slope_at(self, t: float, side: str = "right") -> float:
        """The warp's slope just after (``right``) or just before (``left``) old time ``t``."""
        if side == "right":
            i = int(np.searchsorted(self.old, t, side="right"))
        else:
            i = int(np.searchsorted(self.old, t, side="left"))
        return float(self.slopes()[i])

    def compose(self, first: "TimeWarp") -> "TimeWarp":
        """``self ∘ first``: apply ``first``, then this warp (how stacked passes combine)."""
        knots = np.union1d(first.old, first.inverse()(self.old))
        return TimeWarp(knots, np.asarray(self(first(knots)), dtype=np.float64))

    def to_dict(self) -> dict[str, list[float]]:
        return {"old": self.old.tolist(), "new": self.new.tolist()}

    def is_identity(self, tol: float = 1e-9) -> bool:
        return bool(np.all(np.abs(self.new - self.old) <= tol))


def apply_knots(old: np.ndarray, new: np.ndarray, t: float | np.ndarray) -> np.ndarray | float:
    """The warp through knots (``old``, ``new``) at ``t``: one ``np.interp`` inside the knots, a shift by the
    nearest end's offset (slope 1) outside them. ``TimeWarp.__call__``; the layer writer calls it straight
    for each attribute's sample times."""
    scalar = np.ndim(t) == 0
    tt = np.asarray(t, dtype=np.float64)
    out = np.interp(tt, old, new)
    if tt.size and (tt.min() < old[0] or tt.max() > old[-1]):
        out = np.where(tt < old[0], tt + (new[0] - old[0]), out)
        out = np.where(tt > old[-1], tt + (new[-1] - old[-1]), out)
    return float(out) if scalar else out
