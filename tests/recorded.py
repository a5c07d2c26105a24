"""Takes recorded by people (tests/core/data/recorded/, see its README) used as performances of a shot keyed along them.

Each take is one pen stroke with millisecond time stamps. The shot is keyed along the take's own path:
``KEYS`` keys at even arclength, one every ``KEY_STEP`` frames, moving in straight lines between them (so
the shot's path is the take's, through those points). The take is then the performance of that shot, and
the truth is when the pen passed each key: the time its arclength reached the key's, interpolated from
its own samples (the first key when the pen left it, the last when it arrived), measured from the first.
That is timing under a real hand: its rests, eases, jitter and whole-pixel, whole-millisecond samples.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "core" / "data" / "recorded"
KEYS = 9
KEY_STEP = 6.0  # frames between the shot's keys
FPS = 24.0
PIXEL = 0.01  # scene units per screen pixel
MEAN_BOUND, WORST_BOUND = 0.5, 2.0  # frames: the aim for takes by people


@dataclass(frozen=True)
class Take:
    """One recorded stroke: seconds from its first sample, and its position in pixels (y up)."""

    name: str
    t: np.ndarray
    xy: np.ndarray


def takes() -> list[str]:
    return sorted(p.stem for p in DATA.glob("*.xml"))


def read_take(name: str) -> Take:
    """A $1 gesture log (``<Point X= Y= T=>``, T in ms, screen y down) as a Take."""
    root = ET.parse(DATA / f"{name}.xml").getroot()
    pts = np.array([[float(p.get("X")), float(p.get("Y")), float(p.get("T"))] for p in root.iter("Point")])
    return Take(name, (pts[:, 2] - pts[0, 2]) / 1000.0, np.column_stack([pts[:, 0], -pts[:, 1]]))


def arclength(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def keyed_along(take: Take) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The shot's key times (frames), key positions (pixels) and the true new key times (frames) of ``take``."""
    s = arclength(take.xy)
    at = np.linspace(0.0, s[-1], KEYS)
    # where the pen's arclength stays (a rest, or a repeated sample), it passed each point when it left it
    last = np.concatenate([s[1:] > s[:-1], [True]])
    passed = np.interp(at, s[last], take.t[last])
    passed[-1] = take.t[int(np.argmax(s >= s[-1]))]  # the last key: when it arrived
    positions = np.column_stack([np.interp(at, s[last], take.xy[last, 0]), np.interp(at, s[last], take.xy[last, 1])])
    old = np.arange(KEYS) * KEY_STEP
    return old, positions, old[0] + (passed - passed[0]) * FPS


@dataclass(frozen=True)
class Result:
    """A recorded take retimed: |new − true| per key (frames), the matcher auto used, and the warnings given."""

    errors: np.ndarray
    method: str
    warnings: tuple[str, ...]


def retime_take(name: str, match: str = "auto") -> Result:
    """Key a shot along the take, act it out with the take, and compare the retimed keys with when the pen passed them."""
    from support import keyed_prim, new_stage

    from usdretime.passes.retime import retime
    from usdretime.sketch import make_sketch

    take = read_take(name)
    old, positions, truth = keyed_along(take)
    stage = new_stage(FPS, "Y", old[0], old[-1])
    keyed_prim(stage, "/Take/Pen", old, [(x * PIXEL, y * PIXEL, 0.0) for x, y in positions])
    sketch = make_sketch(take.t, take.xy[:, 0], take.xy[:, 1], source=name)
    tp = retime(stage, "/Take/Pen", sketch, view="front", match=match)
    return Result(np.abs(np.asarray(tp.new_key_times) - truth), str(tp.timing.method), tuple(tp.warnings))
