"""Bouncing ball, the paper's first example: keyed where it goes, timed arbitrarily, acted out physically.

``/World/Ball`` (an Xform with one translate op; a Sphere ``/World/Ball/Geom`` under it) drops from
rest at an apex and bounces four times along +X over a ground slab, each bounce lower (coefficient of
restitution 0.75: apex heights 1.6, 0.9, 0.51, 0.28 m). Its keys sit at the apexes, the contacts and
two points on each falling or rising half (at 70 % and 25 % of that half's height), **evenly spaced
every 6 frames** from frame 1 — the "where, not when" blocking of a novice. The built-in sketch acts
out the ballistic timing (g = 9.81 m/s²): slow at the apexes, quick through the contacts, each bounce
shorter than the one before. View ``front``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from usdretime.shots._info import ShotInfo

NAME = "ball"
TARGET = "/World/Ball"
VIEW = "front"
FIRST, STEP = 1.0, 6.0
RADIUS = 0.25
GRAVITY = 9.81
DROP = 1.6  # apex height of the first drop (ball bottom above the ground), metres
RESTITUTION = 0.75  # speed ratio at each contact; heights shrink by its square
BOUNCES = 4  # contacts
SPEED_X = 1.5  # horizontal speed, m/s (constant: no drag)
HALF_FRACTIONS = (0.7, 0.25)  # heights (fraction of the half's apex) of the keys between apex and contact

# how the shipped sketch was performed (usdretime.synth.perform keyword arguments)
PERFORMANCE = dict(scale=0.92, offset=(0.25, 2.3), tilt_deg=2.5, wobble=0.004, jitter=0.0015, seed=11)


def keys() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(old key times, key positions (k,3), physical key times in seconds from the first key)."""
    heights = DROP * RESTITUTION ** (2 * np.arange(BOUNCES))  # apex of the drop, then after each contact
    t_phys, height = [0.0], [float(heights[0])]
    clock = 0.0
    for b in range(BOUNCES):
        h = float(heights[b])
        half = np.sqrt(2.0 * h / GRAVITY)  # seconds from contact to apex (and back)
        if b > 0:  # rise from the contact at `clock`: height fraction f at half·(1 − √(1 − f))
            for f in (*reversed(HALF_FRACTIONS), 1.0):
                t_phys.append(clock + half * (1.0 - np.sqrt(1.0 - f)))
                height.append(h * f)
            clock += half
        for f in (*HALF_FRACTIONS, 0.0):  # fall from the apex: height fraction f at half·√(1 − f)
            t_phys.append(clock + half * np.sqrt(1.0 - f))
            height.append(h * f)
        clock += half
    t = np.array(t_phys)
    positions = np.column_stack([SPEED_X * t, RADIUS + np.array(height), np.zeros(len(t))])
    old = FIRST + STEP * np.arange(len(t))
    return old, positions, t


def intended() -> tuple[np.ndarray, np.ndarray]:
    """Old key times and the physically timed new ones (first key keeps its frame)."""
    old, _, t = keys()
    return old, FIRST + 24.0 * t


def build(stage_path: str | Path) -> ShotInfo:
    """Write the bouncing-ball shot to ``stage_path`` (usda) and describe it."""
    from pxr import UsdGeom  # deferred with _usd below: the shots registry (names, infos, sketch paths) loads no pxr

    from usdretime.shots import _usd  # deferred: pxr, loaded only to build (the shots registry loads none)

    old, positions, _ = keys()
    stage = _usd.new_stage(__doc__.strip(), default_prim="/World", start=old[0], end=old[-1])
    ball = UsdGeom.Xform.Define(stage, TARGET)
    _usd.keyed_translate(ball, old, positions)
    _usd.sphere(stage, TARGET + "/Geom", radius=RADIUS, color=(0.85, 0.25, 0.2))
    span = positions[-1, 0] - positions[0, 0]
    _usd.cube(stage, "/World/Ground", size=(span + 2.0, 0.1, 1.5), at=(0.5 * span, -0.05, 0.0), color=(0.35, 0.5, 0.35))
    path = _usd.save(stage, stage_path)
    o, n = intended()
    return ShotInfo.of(sys.modules[__name__], path, o, n, group=(TARGET,))
