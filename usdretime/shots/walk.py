"""A walking figure's foot, keyed evenly and timed with a limp (the paper's third example).

``/Walker/Hip`` (an animated Xform with a pelvis and torso) carries two foot handles,
``/Walker/Hip/LeftFoot`` (the target) and ``/Walker/Hip/RightFoot``, whose translate samples put them
where a walking foot goes in world space: the left foot stands, then three times lifts, swings forward
over its apex, reaches and plants one metre further on, and **holds** (two consecutive keys at the
same world position) while the right foot swings. The figure walks along −Z, which reads left to right
in the ``side`` view. Keys of the left foot and the hip are evenly spaced every 4 frames from frame 1
(the hip is keyed at exactly the foot's times so the foot's world holds stay exact after any retime);
the right foot has extra keys at the apex of each of its swings, at other times. The built-in sketch
performs a **limp**: the second swing is slow and the plant after it is held almost twice as long.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from usdretime.shots._info import ShotInfo

NAME = "walk"
ROOT = "/Walker"
HIP = "/Walker/Hip"
TARGET = "/Walker/Hip/LeftFoot"
OTHER = "/Walker/Hip/RightFoot"
VIEW = "side"
FIRST, STEP = 1.0, 4.0
STRIDE = 1.0  # metres a foot travels in one swing
SWING = ((0.1, 0.1), (0.5, 0.28), (0.9, 0.09), (1.0, 0.0))  # (forward, height) of lift, apex, reach, plant
STEPS = 3
FOOT_X = 0.12  # half the distance between the feet
HIP_HEIGHT = 0.95

# frames between consecutive left-foot keys: stand, then per step lift, apex, reach, plant, hold
NORMAL = (3.0, 4.0, 4.0, 2.0, 12.0)
LIMP = (4.0, 7.0, 7.0, 3.0, 22.0)  # the second step: a slow swing, the plant held longer
STAND = 8.0

PERFORMANCE = dict(scale=1.05, offset=(-0.1, 0.55), tilt_deg=1.5, wobble=0.0035, jitter=0.0012, seed=41)


def left_foot() -> tuple[np.ndarray, np.ndarray]:
    """World (forward, height) of every left-foot key, and the indices of the keys that start a hold."""
    pts = [(0.0, 0.0), (0.0, 0.0)]
    holds = [0]
    for s in range(STEPS):
        base = s * STRIDE
        pts += [(base + f * STRIDE, h) for f, h in SWING]
        holds.append(len(pts) - 1)
        pts.append(pts[-1])
    return np.array(pts), np.array(holds)


def intended() -> tuple[np.ndarray, np.ndarray]:
    """Old key times (every 4 frames) and the limping new ones."""
    gaps = [STAND]
    for s in range(STEPS):
        gaps += list(LIMP if s == 1 else NORMAL)
    new = FIRST + np.concatenate([[0.0], np.cumsum(gaps)])
    old = FIRST + STEP * np.arange(len(new))
    return old, new


def _world(forward: np.ndarray, height: np.ndarray, side: float) -> np.ndarray:
    return np.column_stack([np.full(len(forward), side), height, -forward])


def _right_foot(old: np.ndarray, holds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right-foot key times and world positions: it swings during each left hold, with an apex key between."""
    times, pos = [old[0]], [(-0.5 * STRIDE, 0.0)]
    for i, h in enumerate(holds):
        start, end = old[h], old[h + 1]
        plant_from = (i - 0.5) * STRIDE
        times += [start, 0.5 * (start + end), end]
        pos += [(plant_from, 0.0), (plant_from + 0.5 * STRIDE, SWING[1][1]), (plant_from + STRIDE, 0.0)]
    t = np.array(times)
    p = np.array(pos)
    keep = np.concatenate([[True], np.diff(t) > 0])
    return t[keep], p[keep]


def build(stage_path: str | Path) -> ShotInfo:
    """Write the walking shot to ``stage_path`` (usda) and describe it."""
    from pxr import UsdGeom  # deferred with _usd below: the shots registry (names, infos, sketch paths) loads no pxr

    from usdretime.shots import _usd  # deferred: pxr, loaded only to build (the shots registry loads none)

    old, new = intended()
    left, holds = left_foot()
    rt, rp = _right_foot(old, holds)
    right_at_left = np.column_stack([np.interp(old, rt, rp[:, 0]), np.interp(old, rt, rp[:, 1])])
    spread = np.abs(left[:, 0] - right_at_left[:, 0])
    hip = _world(0.5 * (left[:, 0] + right_at_left[:, 0]), HIP_HEIGHT - 0.04 * spread / STRIDE, 0.0)
    left_w = _world(left[:, 0], left[:, 1], FOOT_X)
    right_w = _world(rp[:, 0], rp[:, 1], -FOOT_X)
    hip_at_right = np.column_stack([np.interp(rt, old, hip[:, k]) for k in range(3)])

    stage = _usd.new_stage(__doc__.strip(), default_prim=ROOT, start=old[0], end=old[-1])
    hip_x = UsdGeom.Xform.Define(stage, HIP)
    _usd.keyed_translate(hip_x, old, hip)
    _usd.cube(stage, HIP + "/Pelvis", size=(0.34, 0.16, 0.2), color=(0.3, 0.4, 0.7))
    _usd.cube(stage, HIP + "/Torso", size=(0.36, 0.55, 0.22), at=(0.0, 0.38, 0.0), color=(0.3, 0.4, 0.7))
    for path, times, world, hip_there in ((TARGET, old, left_w, hip), (OTHER, rt, right_w, hip_at_right)):
        foot = UsdGeom.Xform.Define(stage, path)
        _usd.keyed_translate(foot, times, world - hip_there)
        _usd.cube(stage, path + "/Geom", size=(0.1, 0.07, 0.26), at=(0.0, 0.035, -0.06), color=(0.2, 0.2, 0.2))
    out = _usd.save(stage, stage_path)
    return ShotInfo.of(sys.modules[__name__], out, old, new, group=(HIP,))
