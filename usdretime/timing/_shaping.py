"""Shaping a matched timing: partial range (ripple, squeeze, blend), snapping and easing.

Each acts on the ``TimeWarp`` (and so on every key time), so passes, records and the viewer's
preview take it as they take any warp. Order: match the range → blend its ends → snap the keys →
ease between them (easing moves nothing at a key, so it comes last). Shaping runs above the engine
(``usdretime.timing._engine``): it calls :func:`~usdretime.timing._engine.time_path`, never the other way.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from usdretime.errors import UsageError
from usdretime.timing._ease import reparam
from usdretime.timing._engine import MatchOptions, Timing, time_path
from usdretime.timing._matchers import matcher
from usdretime.timing._shapes import TimingOptions as TimingOptions  # the shaping's options, where the engine reads them
from usdretime.timing._path import ProjectedPath
from usdretime.timing._stroke import Stroke


RANGE_WITH_EDITS = "--path-peaks/--sketch-peaks edit the whole path's features; they cannot be combined with --range yet"
"""The refusal of a range retime with edited features (the CLI gives it before it resolves the edits)."""


def shaped_timing(path: ProjectedPath, stroke: Stroke, match: MatchOptions, options: TimingOptions) -> Timing:
    """:func:`~usdretime.timing._engine.time_path` with ``options`` applied; the keys outside a range get warped times too."""
    # deferred: a range's and a snap's code (~5 ms of imports) load only when a timing is shaped (options.active())
    from usdretime.timing._partial import blend, check_blend, keys_in_range, shift_path_features, sub_path
    from usdretime.timing._snap import snap_warp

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
    if options.ease and not matcher(base.method).motion:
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
        shaping=options,
        messages=tuple(messages),
        inbetweens=inbetweens,
    )
