"""What a built shot is (pxr-free, so the registry imports without USD)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from usdretime.frozen import frozen_dataclass
from usdretime.synth import timing_from_keys


@frozen_dataclass
class ShotInfo:
    """What a built shot is: its file, target, view, group, and the timing its sketch performs.

    ``old_times``/``new_times`` are the target's key times (the motion path's: the union over the
    target and its animated ancestors) and the stage times the built-in sketch means them to take.
    ``group`` is what DESIGN.md's default-group rule picks for the target.
    """

    name: str
    file: Path
    target: str
    view: str
    group: tuple[str, ...]
    description: str
    old_times: tuple[float, ...]
    new_times: tuple[float, ...]

    def timing(self) -> Any:
        """The intended timing as a callable old → new stage time (a ``usdretime.timing._warp.TimeWarp``)."""
        return timing_from_keys(self.old_times, self.new_times)

    @classmethod
    def of(cls, module: Any, file: Path, old: Any, new: Any, group: tuple[str, ...]) -> "ShotInfo":
        """The info of a shot module (its NAME, TARGET, VIEW and docstring) once built into ``file``."""
        return cls(
            name=module.NAME,
            file=Path(file),
            target=module.TARGET,
            view=module.VIEW,
            group=tuple(group),
            description=(module.__doc__ or "").strip().splitlines()[0],
            old_times=tuple(float(t) for t in old),
            new_times=tuple(float(t) for t in new),
        )
