"""Peak editing (the paper's section 5): add and remove features on either curve, then match them in order.

A small pure API the viewer calls and the CLI's ``--path-peaks`` / ``--sketch-peaks`` parse into
(:class:`PeakEdits`, applied by :func:`edited_features` to the prepared path and stroke, as the viewer edits them):
features are numbered as ``usdretime peaks`` prints them (0 is the start, the last is the end; only
the ones between can be removed); a feature is added at a sample index, at a time (stage time on
the path, sketch seconds on the sketch) or at the sample nearest a view-plane position.

    -3          remove feature 3
    +i120       add a feature at sample 120
    +t12.5      add a feature at time 12.5
    +1.2,0.5    add a feature at the sample nearest (1.2, 0.5)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import MatchError, UsageError
from usdretime.timing._curve import normalized_arclength
from usdretime.timing._features import Correspondence, Feature

if TYPE_CHECKING:
    from usdretime.timing._path import ProjectedPath
    from usdretime.timing._stroke import Stroke

EDITED = "edited"
"""The kind of a feature a person added, and the method of a correspondence built from edited features."""


@frozen_dataclass
class Edit:
    """One edit: ``op`` remove (``feature``) or add (at ``index``, ``time`` or ``position``)."""

    op: str
    feature: int | None = None
    index: int | None = None
    time: float | None = None
    position: tuple[float, float] | None = None


def parse_edits(text: str, option: str) -> list[Edit]:
    """Edits from a CLI value: whitespace-separated tokens ``-N``, ``+iN``, ``+tT``, ``+X,Y``."""
    out = []
    for tok in text.split():
        try:
            if tok.startswith("-") and tok[1:].isdigit():
                out.append(Edit("remove", feature=int(tok[1:])))
            elif tok.startswith("+i"):
                out.append(Edit("add", index=int(tok[2:])))
            elif tok.startswith("+t"):
                out.append(Edit("add", time=_bounded(tok[2:], option, tok)))
            elif tok.startswith("+") and "," in tok:
                x, y = tok[1:].split(",")
                out.append(Edit("add", position=(_bounded(x, option, tok), _bounded(y, option, tok))))
            else:
                raise ValueError
        except ValueError:
            raise UsageError(
                f"{option} {tok!r}: use -N (remove feature N), +iN (add at sample N), +tT (add at time T) or +X,Y (add nearest a point)"
            ) from None
    return out


LARGEST_EDIT = 1e100
"""The largest time or coordinate an edit may name: beyond it a distance to the curve overflows a float."""


def _bounded(text: str, option: str, tok: str) -> float:
    """``text`` as a float no larger than LARGEST_EDIT (a ValueError for what is not a number)."""
    v = float(text)
    if not abs(v) <= LARGEST_EDIT:  # also false for nan
        raise UsageError(f"{option} {tok!r}: {text} is not a time or position on the curve; give a finite number "
                         f"within ±{LARGEST_EDIT:g}")
    return v


def remove_feature(features: Sequence[Feature], number: int, curve: str = "curve") -> list[Feature]:
    """The features without feature ``number``; start and end cannot be removed, a missing one is an error."""
    last = len(features) - 1
    if not 0 < number < last:
        what = "is the start" if number == 0 else "is the end" if number == last else "does not exist"
        raise MatchError(f"{curve}: feature {number} {what}; it has features 0..{last}, and only 1..{last - 1} can be removed")
    return [f for i, f in enumerate(features) if i != number]


def add_feature(xy: np.ndarray, features: Sequence[Feature], index: int, curve: str = "curve") -> list[Feature]:
    """The features with one more at sample ``index`` (kept in order along the curve)."""
    n = len(xy)
    if not 0 < index < n - 1:
        raise MatchError(f"{curve}: sample {index} is not inside the curve (samples 1..{n - 2} can carry a new feature)")
    if any(f.index == index for f in features):
        raise MatchError(f"{curve}: sample {index} is already a feature")
    s = float(normalized_arclength(np.asarray(xy, dtype=np.float64))[index])
    return sorted([*features, Feature(int(index), (EDITED,), s)], key=lambda f: f.index)


def index_at_time(times: np.ndarray, t: float, curve: str = "curve") -> int:
    """The sample nearest to time ``t``; a time outside the curve is an error."""
    times = np.asarray(times, dtype=np.float64)
    if not times[0] <= t <= times[-1]:
        raise MatchError(f"{curve}: time {t:g} is outside it ({times[0]:g}..{times[-1]:g})")
    return int(np.argmin(np.abs(times - t)))


def index_at_position(xy: np.ndarray, point: Sequence[float]) -> int:
    """The sample nearest to a view-plane position."""
    return int(np.argmin(np.linalg.norm(np.asarray(xy, dtype=np.float64) - np.asarray(point, dtype=np.float64), axis=1)))


def apply_edits(
    xy: np.ndarray, times: np.ndarray, features: Sequence[Feature], edits: Sequence[Edit], curve: str = "curve"
) -> list[Feature]:
    """Apply edits in order; removals number the features as they are at that moment."""
    out = list(features)
    for e in edits:
        if e.op == "remove":
            out = remove_feature(out, int(e.feature), curve)
            continue
        if e.index is not None:
            i = e.index
        elif e.time is not None:
            i = index_at_time(times, e.time, curve)
        else:
            i = index_at_position(xy, e.position)
        out = add_feature(xy, out, i, curve)
    return out


def edited_correspondence(path: Sequence[Feature], sketch: Sequence[Feature]) -> Correspondence:
    """Edited features matched in order; the counts must agree (kinds are the user's call)."""
    if len(path) != len(sketch):
        raise MatchError(
            f"edited features: the motion path has {len(path) - 2} between start and end but the sketch has "
            f"{len(sketch) - 2}; add or remove features until they pair up"
        )
    return Correspondence(tuple(path), tuple(sketch), EDITED)


@frozen_dataclass
class PeakEdits:
    """The command line's feature edits, as typed: ``--path-peaks`` and ``--sketch-peaks`` (see the module docstring)."""

    path: str = ""
    sketch: str = ""


def edited_features(path: "ProjectedPath", stroke: "Stroke", threshold: float, edits: PeakEdits) -> tuple[list[Feature], list[Feature]]:
    """Each curve's features at ``threshold`` with its edits applied: the projected path's and the prepared stroke's
    track's (the features ``usdretime peaks`` numbers and the engine matches)."""
    pf = apply_edits(path.positions, path.times, path.features(threshold), parse_edits(edits.path, "--path-peaks"), "--path-peaks on the motion path")
    sf = apply_edits(stroke.track, stroke.t, stroke.features(threshold), parse_edits(edits.sketch, "--sketch-peaks"), "--sketch-peaks on the sketch")
    return pf, sf
