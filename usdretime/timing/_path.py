"""A motion path projected into a view, prepared once for timing: dense positions and times, the keys,
arclength, holds (where the dense path stays put between keys), and features per threshold (found on demand, once each)."""

from __future__ import annotations

import dataclasses
from dataclasses import field

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import PrimError
from usdretime.timing._curve import arclength, diagonal, normalized, path_holds
from usdretime.timing._features import Feature, features_of

STILL_EXTENT = 1e-9
"""A path whose projected extent is below this fraction of its 3D extent (at least 1) does not move in the view."""

STILL_3D = 1e-12
"""A path whose 3D extent is below this does not move at all."""

VIEWS = ("front", "side", "top")
"""The named axis views a refusal can suggest instead."""


@frozen_dataclass(eq=False)
class ProjectedPath:
    """The target's dense path in the view: ``positions`` (n, 2) or (n, 3) at ``times`` (stage time codes,
    ``tcps`` per second), projected from the ``world`` positions (n, 3); key ``i`` is sample ``key_index[i]``
    at ``key_times[i]``. ``extent`` is the world path's bounding-box diagonal, ``view`` the view's name."""

    prim: str
    view: str
    positions: np.ndarray
    times: np.ndarray
    key_index: np.ndarray
    key_times: np.ndarray
    tcps: float
    world: np.ndarray
    extent: float = field(init=False)
    arclength: np.ndarray = field(init=False)
    normalized: np.ndarray = field(init=False)
    holds: tuple[tuple[int, int], ...] = field(init=False)
    _features: dict[float, list[Feature]] = field(init=False, default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        xy = np.asarray(self.positions, dtype=np.float64)
        s = arclength(xy)
        object.__setattr__(self, "positions", xy)
        object.__setattr__(self, "extent", float(np.linalg.norm(self.world.max(axis=0) - self.world.min(axis=0))))
        object.__setattr__(self, "key_index", np.asarray(self.key_index, dtype=np.int64))
        object.__setattr__(self, "arclength", s)
        object.__setattr__(self, "normalized", normalized(s))
        object.__setattr__(self, "holds", tuple(path_holds(xy, self.key_index)))

    def features(self, threshold: float) -> list[Feature]:
        """The path's features (``features.find_features``) at ``threshold``, found once per threshold."""
        if threshold not in self._features:
            self._features[threshold] = features_of(self.positions, self.normalized, threshold)
        return list(self._features[threshold])

    def between(self, first: int, last: int) -> "ProjectedPath":
        """The part of the path from key ``first`` to key ``last`` (inclusive, dense samples included)."""
        i0, i1 = int(self.key_index[first]), int(self.key_index[last])
        return dataclasses.replace(
            self,
            positions=self.positions[i0 : i1 + 1].copy(),
            world=self.world[i0 : i1 + 1].copy(),
            times=self.times[i0 : i1 + 1].copy(),
            key_index=self.key_index[first : last + 1] - i0,
            key_times=self.key_times[first : last + 1].copy(),
        )

    def keyed_densely(self) -> "ProjectedPath":
        """The same path with a key at every dense sample (to time the motion between keys)."""
        return dataclasses.replace(self, key_times=self.times, key_index=np.arange(len(self.times)))


def check_moves(path: ProjectedPath) -> None:
    """Refuse a target whose path has no extent in the view (nothing to trace)."""
    if diagonal(path.positions) <= STILL_EXTENT * max(path.extent, 1.0):
        others = [v for v in VIEWS if v != path.view]
        hint = f"; try --view {others[0]} or {others[1]}" if len(others) == 2 else ""
        what = "does not move at all" if path.extent <= STILL_3D else f"does not move in the {path.view} view"
        if path.extent <= STILL_3D:  # no view shows a motion it does not have: it turns or scales in place, if anything
            hint = "" if "." in path.prim.rsplit("/", 1)[-1] else (
                "; it stays in one place (a prim that only turns or scales): act a vertex of it with --point N, "
                "or name the attribute to act its value (PRIM.ATTR)")
        raise PrimError(f"target {path.prim}: {what}{hint}")
