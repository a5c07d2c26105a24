"""Baking a root's live stack into one layer for hand-off, or flattening the whole stage.

``bake`` writes, for every attribute any live pass covers, its composed samples (or spline) as
they are in the root now: that one layer over the user's shot gives the same values at the same
times as the root. ``flatten`` writes ``Usd.Stage.Flatten()`` of the root instead: everything.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

from usdretime.frozen import frozen_dataclass
from usdretime.errors import InputError, UsageError
from usdretime.passes import stack
from usdretime.timing import TimeWarp
from usdretime.usd.export import write_layer
from usdretime.usd.layers import check_writable, new_pass_layer, stage_files, write_warped
from usdretime.usd.record import USD_SUFFIXES, set_record
from usdretime.usd.stage import open_stage, shot_metadata

RECORD_VERSION = 1  # the layout of the bake's and the flatten's own records


@frozen_dataclass
class BakeResult:
    """What a bake wrote: the file, the passes it carries, how much."""

    path: Path
    passes: tuple[int, ...]
    attributes: int
    samples: int
    flattened: bool


def bake(
    root: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    flatten: bool = False,
    force: bool = False,
    progress: Callable[[int], Any] | None = None,
) -> BakeResult:
    """Write the root's resulting timing to ``out`` (one layer over the shot, or a flattened stage).

    ``progress(total)`` is called with the number of samples to write and returns a ``(n) -> None``
    to call as they are written (or None)."""
    r, o = Path(root), Path(out)
    if o.suffix.lower() not in USD_SUFFIXES:
        raise UsageError(f"{o}: the bake must end in .usda, .usdc or .usd")
    st = stack.load(r)
    check_writable(o, force, files=[st.root, *(p.path for p in st.passes)])  # before the stack is read: a bad -o fails fast
    live = st.live()
    stage = open_stage(r)
    # every file the root's stage is made of, from the stage just opened (opening it a second time to ask
    # read every pass twice: a 960,000-sample .usda pass takes ~0.7 s to read)
    check_writable(o, force, files=stage_files(stage))
    numbers = tuple(p.number for p in live)
    if flatten:
        layer = stage.Flatten()
        set_record(layer, {"kind": "flatten", "version": RECORD_VERSION, "root": str(r), "passes": list(numbers)})
        write_layer(layer, o)
        return BakeResult(o, numbers, 0, 0, True)
    if not live:
        raise InputError(f"{r}: no live passes to bake (all are muted or removed); the shot alone is its own timing")
    paths = sorted(set().union(*(stack.pass_attributes(p.path) for p in live)))
    attrs = [stage.GetAttributeAtPath(p) for p in paths]
    attrs = [a for a in attrs if a and a.IsValid()]
    splined = [a for a in attrs if a.HasSpline()]
    sampled = [a for a in attrs if not a.HasSpline() and a.GetNumTimeSamples() > 0]
    record = {
        "kind": "bake",
        "version": RECORD_VERSION,
        "root": str(r),
        "passes": list(numbers),
        "shot": list(st.user_layers),
        "range": {"new": [stage.GetStartTimeCode(), stage.GetEndTimeCode()]},
    }
    layer = new_pass_layer(shot_metadata(stage), record)
    layer.startTimeCode = stage.GetStartTimeCode()
    layer.endTimeCode = stage.GetEndTimeCode()
    total = sum(a.GetNumTimeSamples() for a in sampled)
    tick = progress(total) if progress is not None else None
    n_attrs, n_samples = write_warped(layer, sampled, splined, TimeWarp.identity(), progress=tick)
    write_layer(layer, o)
    return BakeResult(o, numbers, n_attrs, n_samples, False)
