"""A karaoke cursor bouncing over a lyric line, timed to the tune (the paper's second example).

The line is the opening of "Jingle Bells" (J. Pierpont, 1857; public domain): *Dashing through the
snow, in a one-horse open sleigh*. Each word is a flat Cube marker under ``/Lyrics/Words`` carrying
its text in a custom ``lyrics:word`` attribute (``/Lyrics`` holds the whole line in ``lyrics:line`` and
the words in the string array ``lyrics:words``). The target ``/Lyrics/Cursor`` (an Xform with a small
Sphere) hops from word to word: keys at each landing and each hop's apex, evenly spaced every 4 frames,
and a last key that holds on "sleigh". The built-in sketch sings it at 120 BPM in 4/4: Dash-ing
(quarter, quarter) through (quarter) the (quarter) snow (dotted half), in a (two eighths), one-horse
(two quarters), o-pen (two quarters), sleigh (whole) — so the hops into "in" and "a" are quick, the
one after "snow" long, and the cursor sits on "sleigh" for four beats. View ``front``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from usdretime.shots._info import ShotInfo

NAME = "lyrics"
TARGET = "/Lyrics/Cursor"
VIEW = "front"
LINE = "Dashing through the snow, in a one-horse open sleigh"
BEATS = (0.0, 2.0, 3.0, 4.0, 7.0, 7.5, 8.0, 10.0, 12.0)  # onset of each word, in quarter notes
END_BEAT = 16.0  # "sleigh" is a whole note
BPM = 120.0
FIRST, STEP = 1.0, 4.0
CHAR_WIDTH = 0.25
MARKER_HEIGHT = 0.3
CURSOR_RADIUS = 0.12
HOP = (0.8, 0.08)  # apex height above the landing: base + per unit of horizontal distance

PERFORMANCE = dict(scale=1.0, offset=(0.1, 1.6), tilt_deg=-2.0, wobble=0.003, jitter=0.001, seed=23)


def words() -> tuple[list[str], np.ndarray]:
    """The line's words and the x of each word's centre (monospaced layout from x = 0)."""
    out, centres, at = [], [], 0
    for w in LINE.split(" "):
        start = LINE.index(w, at)
        out.append(w)
        centres.append((start + 0.5 * len(w)) * CHAR_WIDTH)
        at = start + len(w)
    return out, np.array(centres)


def keys() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(old key times, cursor positions (k,3), intended new key times)."""
    _, cx = words()
    land_y = MARKER_HEIGHT + CURSOR_RADIUS
    frame = 24.0 * 60.0 / BPM  # frames per beat
    beats = np.array(BEATS)
    pos, new = [], []
    for i in range(len(cx)):
        if i > 0:
            dx = cx[i] - cx[i - 1]
            pos.append((0.5 * (cx[i - 1] + cx[i]), land_y + HOP[0] + HOP[1] * dx, 0.0))
            new.append(FIRST + frame * 0.5 * (beats[i - 1] + beats[i]))
        pos.append((cx[i], land_y, 0.0))
        new.append(FIRST + frame * beats[i])
    pos.append(pos[-1])  # hold on the last word
    new.append(FIRST + frame * END_BEAT)
    old = FIRST + STEP * np.arange(len(pos))
    return old, np.array(pos), np.array(new)


def intended() -> tuple[np.ndarray, np.ndarray]:
    old, _, new = keys()
    return old, new


def build(stage_path: str | Path) -> ShotInfo:
    """Write the lyrics shot to ``stage_path`` (usda) and describe it."""
    from pxr import Sdf, UsdGeom, Vt  # deferred with _usd below: the shots registry (names, infos, sketch paths) loads no pxr

    from usdretime.shots import _usd  # deferred: pxr, loaded only to build (the shots registry loads none)

    old, positions, new = keys()
    stage = _usd.new_stage(__doc__.strip(), default_prim="/Lyrics", start=old[0], end=old[-1])
    root = stage.GetPrimAtPath("/Lyrics")
    ws, cx = words()
    _usd.custom_attr(root, "lyrics:line", Sdf.ValueTypeNames.String).Set(LINE)
    _usd.custom_attr(root, "lyrics:words", Sdf.ValueTypeNames.StringArray).Set(Vt.StringArray(ws))
    _usd.custom_attr(root, "lyrics:beats", Sdf.ValueTypeNames.FloatArray).Set(Vt.FloatArray(list(BEATS)))
    _usd.custom_attr(root, "lyrics:bpm", Sdf.ValueTypeNames.Float).Set(BPM)
    UsdGeom.Xform.Define(stage, "/Lyrics/Words")
    for i, (w, x) in enumerate(zip(ws, cx)):
        name = "W%02d_%s" % (i, "".join(c for c in w if c.isalnum()))
        marker = _usd.cube(
            stage,
            f"/Lyrics/Words/{name}",
            size=(0.9 * len(w) * CHAR_WIDTH, MARKER_HEIGHT, 0.05),
            at=(x, 0.5 * MARKER_HEIGHT, 0.0),
            color=(0.9, 0.9, 0.85),
        )
        _usd.custom_attr(marker.GetPrim(), "lyrics:word", Sdf.ValueTypeNames.String).Set(w)
        _usd.custom_attr(marker.GetPrim(), "lyrics:beat", Sdf.ValueTypeNames.Float).Set(BEATS[i])
    cursor = UsdGeom.Xform.Define(stage, TARGET)
    _usd.keyed_translate(cursor, old, positions)
    _usd.sphere(stage, TARGET + "/Geom", radius=CURSOR_RADIUS, color=(0.95, 0.8, 0.1))
    path = _usd.save(stage, stage_path)
    return ShotInfo.of(sys.modules[__name__], path, old, new, group=(TARGET,))
