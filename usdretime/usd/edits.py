"""The CLI's peak edits (``--path-peaks`` / ``--sketch-peaks``) applied to a stage's target and a sketch.

The edits themselves are pure (usdretime.timing.editing); this resolves the target's path and view on
the stage and the sketch's stroke in that view, then edits each curve's features.
"""

from __future__ import annotations

from typing import Any

from usdretime.sketch import Sketch
from usdretime.timing.features import Correspondence, find_features
from usdretime.timing.stroke import smooth
from usdretime.usd.targets import sketch_points, target_motion


def edit_on_stage(
    stage: Any,
    target: str,
    sketch: Sketch,
    *,
    view: Any = None,
    threshold: float,
    path_edits: str | None = None,
    sketch_edits: str | None = None,
    point: int | None = None,
    joint: str | None = None,
) -> Correspondence | None:
    """The CLI's edited correspondence: each curve's peaks with its edits applied (None when there are none)."""
    if not path_edits and not sketch_edits:
        return None
    from usdretime.timing.editing import apply_edits, edited_correspondence, parse_edits  # deferred: only for edits

    tm = target_motion(stage, target, view=view, sketch_view=sketch.view, point=point, joint=joint)
    v, path = tm.view, tm.path
    pxy = v.project(path.positions)
    sxy = smooth(sketch.t, sketch_points(sketch, v))  # the stroke's track, as the engine smooths it
    pf = apply_edits(pxy, path.times, find_features(pxy, threshold), parse_edits(path_edits or "", "--path-peaks"), "--path-peaks on the motion path")
    sf = apply_edits(sxy, sketch.t, find_features(sxy, threshold), parse_edits(sketch_edits or "", "--sketch-peaks"), "--sketch-peaks on the sketch")
    return edited_correspondence(pf, sf)
