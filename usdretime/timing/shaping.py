"""Shaping a matched timing: partial range (ripple, squeeze, blend), snapping and easing.

Each acts on the ``TimeWarp`` (and so on every key time), so passes, records and the viewer's
preview take it as they take any warp. Order: match the range → blend its ends → snap the keys →
ease between them (easing moves nothing at a key, so it comes last). Shaping runs above the engine
(``usdretime.timing.engine``): it calls :func:`~usdretime.timing.engine.time_path`, never the other way.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.errors import UsageError
from usdretime.timing.ease import reparam
from usdretime.timing.engine import MatchOptions, Timing, time_path
from usdretime.timing.path import ProjectedPath
from usdretime.timing.stroke import Stroke


@frozen_dataclass
class TimingOptions:
    """What to do with a timing after the match (all off by default: the whole shot, as matched)."""

    key_range: tuple[float, float] | None = None  # stage times START, END
    ripple: bool = True  # keys after the range shift by its change in duration (else: squeeze into it)
    blend: float = 0.0  # frames inside each end of the range over which the slope meets 1
    snap: float | None = None  # round new key times to multiples of this many frames
    ease: bool = False  # in-betweens that follow the sketch's speed between keys

    def active(self) -> bool:
        return self.key_range is not None or self.blend != 0 or self.snap is not None or self.ease or not self.ripple

    def check(self) -> None:
        """Refuse option combinations that mean nothing (one line each, usage errors)."""
        if self.key_range is None and not self.ripple:
            raise UsageError("--no-ripple needs --range (to keep the whole shot's first and last key, use --fit)")
        if self.key_range is None and self.blend:
            raise UsageError("--blend needs --range: it blends a partial retime into the timing on either side")
        if self.snap is not None:
            from usdretime.timing.snap import check_step  # deferred, as in shaped_timing

            check_step(self.snap)

    def to_record(self) -> dict[str, Any]:
        rec: dict[str, Any] = {"ripple": self.ripple, "ease": self.ease}
        if self.key_range is not None:
            rec["key_range"] = [float(self.key_range[0]), float(self.key_range[1])]
        if self.blend:
            rec["blend"] = float(self.blend)
        if self.snap is not None:
            rec["snap"] = float(self.snap)
        return rec


RANGE_WITH_EDITS = "--path-peaks/--sketch-peaks edit the whole path's features; they cannot be combined with --range yet"
"""The refusal of a range retime with edited features (the CLI gives it before it resolves the edits)."""


def shaped_timing(path: ProjectedPath, stroke: Stroke, match: MatchOptions, options: TimingOptions) -> Timing:
    """:func:`~usdretime.timing.engine.time_path` with ``options`` applied; the keys outside a range get warped times too."""
    # deferred: a range's and a snap's code (~5 ms of imports) load only when a timing is shaped (options.active())
    from usdretime.timing.partial import blend, check_blend, keys_in_range, shift_path_features, sub_path
    from usdretime.timing.snap import snap_warp

    options.check()
    r, part = None, path
    if options.key_range is not None:
        if match.correspondence is not None:
            raise UsageError(RANGE_WITH_EDITS)
        r = keys_in_range(path.key_times, *options.key_range, path.prim)
        if options.blend:
            check_blend(options.blend, r, path.key_times)
        part = sub_path(path, r)
        match = dataclasses.replace(match, fit=match.fit or not options.ripple)
    base = time_path(part, stroke, match)
    if options.ease and base.method == "taps":
        raise UsageError("--ease follows the pen's speed between keys, and taps have none; leave out --ease or draw the motion")
    warp = base.warp
    if options.blend:
        warp = blend(warp, options.blend)
    messages: list[str] = []
    if options.snap is not None:
        snapped = snap_warp(warp, part.key_times, options.snap, first=r.first if r else 0)
        warp = snapped.warp
        messages.extend(m.message() for m in snapped.moved)
    inbetweens = None
    if options.ease:
        pen = time_path(part.keyed_densely(), stroke, MatchOptions(threshold=match.threshold, fit=match.fit, correspondence=base.correspondence))
        warp = warp.compose(reparam(part.times, pen.new_key_times, part.key_times))
        inbetweens = part.times  # each attribute gets the ones where it has no sample of its own
    first = r.first if r else 0
    new = np.asarray(warp(path.key_times), dtype=np.float64)
    seconds = base.key_seconds[0] + (new - new[first]) / path.tcps
    seconds[first : first + len(base.key_seconds)] = base.key_seconds
    corr = shift_path_features(base.correspondence, int(path.key_index[r.first])) if r else base.correspondence
    return dataclasses.replace(
        base,
        correspondence=corr,
        old_key_times=path.key_times,
        new_key_times=new,
        key_seconds=seconds,
        warp=warp,
        holds=tuple((i + first, j + first) for i, j in base.holds),
        options=options.to_record(),
        messages=tuple(messages),
        inbetweens=inbetweens,
    )
