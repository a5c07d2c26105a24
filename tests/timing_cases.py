"""Shared cases for the range, snap and ease tests: a keyed bouncing ball and seeded performances of part of it."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from support import keyed_prim, new_stage
from usdretime.usd.motion import motion_path
from usdretime.timing._partial import keys_in_range, sub_path
from usdretime.passes.retime import project_path
from usdretime.sketch import Sketch, write_sketch
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.views import resolve_view

BALL = "/World/Ball"
KEYS = np.arange(0.0, 49.0, 6.0)  # 9 keys, 0..48


def ball_stage(path: Path | None = None) -> Any:
    """A ball bouncing along +x, keyed every 6 frames 0..48 (24 tcps); saved to ``path`` when given."""
    stage = new_stage(end=48)
    keyed_prim(stage, BALL, KEYS, [(t / 6, 3 * abs(np.sin(t / 12 * np.pi)), 0.0) for t in KEYS])
    if path is not None:
        stage.GetRootLayer().Export(str(path))
    return stage


def perform_part(stage: Any, start: float, end: float, timing: Callable[[Any], Any] | np.ndarray, seed: int = 1) -> Sketch:
    """A seeded pen performance of the target's keys inside ``start..end`` (``timing``: new key times or old→new callable)."""
    path = motion_path(stage, BALL)
    tcps = stage.GetTimeCodesPerSecond()
    sp = sub_path(project_path(path, resolve_view(stage, "front"), tcps), keys_in_range(path.key_times, start, end, path.prim))
    if not callable(timing):
        timing = timing_from_keys(sp.key_times, timing)
    return perform(sp.times, sp.positions, timing, tcps=tcps, seed=seed, jitter=0.0005)


def saved(sketch: Sketch, path: Path) -> Path:
    """``sketch`` written to ``path`` (for the CLI)."""
    return write_sketch(path, sketch, force=True)
