"""ShotModel: the stage on screen (the shot, or its root once a pass is saved) and its time facts."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

# pxr at the top: these models exist only for a stage (the CLI never loads them for --help)
from pxr import UsdGeom

from usdretime.usd.motion import is_animated
from usdretime.usd.stage import open_stage


class ShotModel:
    """The stage on screen and its time facts; ``file`` is the user's shot (never written)."""

    def __init__(self, stage: Any, file: str | os.PathLike[str] | None = None) -> None:
        self.stage = stage
        self.file = Path(file) if file else None
        self.tcps = float(stage.GetTimeCodesPerSecond())
        self.start = float(stage.GetStartTimeCode())
        self.end = float(stage.GetEndTimeCode())
        self.up_axis = str(UsdGeom.GetStageUpAxis(stage))

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> ShotModel:
        return cls(open_stage(path), path)

    def animated_prims(self) -> list[str]:
        """Prims whose own transform is keyed: the candidates for a target."""
        return [str(p.GetPath()) for p in self.stage.Traverse() if is_animated(p)]

    def reload(self, stage: Any) -> None:
        """Show another stage (the root after a save) with the same user shot behind it."""
        self.__init__(stage, self.file)
