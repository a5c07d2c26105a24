"""Writing timing passes: overs with warped time samples, and the root layer that stacks them.

The records they carry are :mod:`usdretime.usd.record`'s; saving a layer to disk is
:func:`usdretime.usd.export.write_layer`.

The pass is built in memory (an anonymous ``Sdf.Layer`` holding crate data, see
:func:`new_pass_layer`) with one ``Sdf.ChangeBlock`` around all the writes, after one read of each
attribute's samples. It copies the shot's layer metadata;
without ``timeCodesPerSecond`` USD would silently rescale its samples under the shot.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from pxr import Sdf, Usd

from usdretime.errors import WriteError
from usdretime.usd.record import set_record
from usdretime.usd.splines import warp_spline
from usdretime.usd.stage import apply_metadata
from usdretime.timing import TimeWarp, apply_knots
from usdretime.io.atomic import check_output

def composed_samples(attr: Any) -> tuple[list[float], list[Any]]:
    """An attribute's composed time samples and values through ``attr.Get`` (value clips need this)."""

    times = attr.GetTimeSamples()
    values = []
    for t in times:
        v = attr.Get(t)
        values.append(Sdf.ValueBlock() if v is None else v)
    return list(times), values


def sample_source(attr: Any) -> tuple[Any, Any] | None:
    """The one spec whose ``timeSamples`` the attribute's value resolves to, and its layer offset to
    the stage; None when the samples do not come from one spec (value clips) or no samples win."""

    if attr.GetResolveInfo().GetSource() != Usd.ResolveInfoSourceTimeSamples:
        return None
    # Value resolution takes the strongest spec holding time samples once the source is known to be
    # samples (a stronger default or block would have made the source Default/None).
    for spec, offset in attr.GetPropertyStackWithLayerOffsets():
        if spec.HasInfo("timeSamples"):
            return spec, offset
    return None


def read_samples(attr: Any) -> tuple[list[float], list[Any]]:
    """An attribute's composed time samples (stage time) and values, read fast where possible.

    Where the samples come from one spec they are read with one ``GetInfo('timeSamples')`` and the
    spec's layer offset (references, payloads, sublayer offsets and timeCodesPerSecond scaling) is
    applied here, as composition would; value clips fall back to composed ``attr.Get`` reads.
    """
    src = sample_source(attr)
    if src is None:
        return composed_samples(attr)
    spec, offset = src
    samples = spec.GetInfo("timeSamples")  # an SdfTimeSampleMap (std::map): keys come sorted
    times = list(samples)
    values = list(samples.values())
    if not offset.IsIdentity():
        scale, shift = offset.scale, offset.offset
        times = [t * scale + shift for t in times]
    return times, values


def _attr_spec(layer: Any, attr: Any, path: Any = None) -> Any:
    """The attribute's spec in ``layer`` (at ``path``, default the attribute's own), made if missing."""

    path = attr.GetPath() if path is None else path
    spec = layer.GetAttributeAtPath(path)
    if spec:
        return spec
    prim_spec = Sdf.CreatePrimInLayer(layer, path.GetPrimPath())
    return Sdf.AttributeSpec(prim_spec, attr.GetName(), attr.GetTypeName(), attr.GetVariability())


Progress = Callable[[int], None]


def write_warped(
    layer: Any,
    sampled: Iterable[Any],
    splined: Iterable[Any],
    warp: TimeWarp,
    *,
    progress: Progress | None = None,
    redirects: Iterable[Any] = (),
) -> tuple[int, int]:
    """Write every attribute's samples (and splines) at warped times into ``layer``; (attrs, samples).

    One ``Sdf.ChangeBlock`` around all writes, one read per attribute, then a bare
    ``Sdf.Layer.SetTimeSample`` loop (``attrSpec.SetInfo('timeSamples', …)`` does not work from
    Python). Attributes are streamed one at a time so only one attribute's values are held.
    ``progress(n)`` is called with the number of samples written since the last call.

    ``redirects`` (usdretime.usd.instances.Redirect) are instance-proxy attributes written at their
    prototype's source path instead, at source time ``offset⁻¹(W(t))``.
    """

    old, new = warp.old, warp.new
    splines = [(attr, warp_spline(attr.GetSpline(), warp, str(attr.GetPath()))) for attr in splined]
    count = n_attrs = 0
    set_sample = layer.SetTimeSample
    warped: dict[tuple[float, ...], list[float]] = {}  # a group's attributes mostly share their sample times
    with Sdf.ChangeBlock():
        for attr in sampled:
            times, values = read_samples(attr)
            _attr_spec(layer, attr)
            path = attr.GetPath()
            key = tuple(times)
            new_times = warped.get(key)
            if new_times is None:
                new_times = warped[key] = np.asarray(apply_knots(old, new, times)).tolist()
                if len(warped) > 64:  # many distinct timings: stop remembering them
                    warped.clear()
            for t, v in zip(new_times, values):
                set_sample(path, t, v)
            count += len(times)
            n_attrs += 1
            if progress is not None:
                progress(len(times))
        for attr, spline in splines:
            _attr_spec(layer, attr).SetSpline(spline)
            count += len(spline.GetKnots().keys())
            n_attrs += 1
        for r in redirects:
            if r.spline:  # only under an identity offset (usdretime.usd.instances): stage time is source time
                spline = warp_spline(r.attr.GetSpline(), warp, str(r.attr.GetPath()))
                _attr_spec(layer, r.attr, r.path).SetSpline(spline)
                count += len(spline.GetKnots().keys())
                n_attrs += 1
                continue
            times, values = read_samples(r.attr)
            _attr_spec(layer, r.attr, r.path)
            new_times = np.asarray(apply_knots(old, new, times), dtype=np.float64)
            inv = r.offset.GetInverse()
            if not inv.IsIdentity():
                new_times = new_times * inv.scale + inv.offset
            for t, v in zip(new_times.tolist(), values):
                set_sample(r.path, t, v)
            count += len(times)
            n_attrs += 1
            if progress is not None:
                progress(len(times))
    return n_attrs, count


def new_pass_layer(meta: Mapping[str, Any], record: Mapping[str, Any]) -> Any:
    """An anonymous layer with the shot's metadata and the pass's record in ``customLayerData``.

    Its data is USD's binary (crate) kind, whatever the file it is saved to: a crate layer holds its
    samples in less memory than a text one (55 vs 89 MiB for 960,000 samples) and its export to a
    .usdc needs no conversion, which took a second copy at the peak (bench/passes.py, 348 -> 290 MiB);
    the bytes written, .usda or .usdc, are the same either way.
    """

    layer = Sdf.Layer.CreateAnonymous("usdretime-pass.usdc")
    apply_metadata(layer, dict(meta))
    set_record(layer, record)
    return layer


def composed_of(path: str | os.PathLike[str]) -> list[Path]:
    """Every file the shot at ``path`` is made of or names, by real path, whether it composes, exists or
    parses: its layer stack, references and payloads in every variant, value clips, packages, missing
    sublayers (an output there would become part of the shot) and layers USD cannot read
    (:func:`usdretime.usd.named.named_files`)."""
    from usdretime.usd.named import named_files

    return [Path(p) for p in named_files(path)]


def stage_files(stage: Any) -> list[Path]:
    """The files an open stage is made of, by real path (composed_of's answer for a stage already open)."""
    return layer_files(stage.GetUsedLayers(includeClipLayers=True))


def layer_files(layers: Any) -> list[Path]:
    """The real paths of ``layers`` that are files (a stage's ``GetUsedLayers``), anonymous ones left out."""
    return [Path(layer.realPath) for layer in layers if layer.realPath and not layer.anonymous]


def check_writable(path: Path, force: bool, protected: Iterable[Path] = (), *, files: Iterable[Path] = ()) -> None:
    """Refuse to write ``path`` unless the one output rule allows it (usdretime.io.atomic.check_output):
    never a file any ``protected`` USD file's stage is made of, nor one of ``files`` (protected as
    themselves), a symlink out of the folder, or a non-USD name; an existing file only with ``force``.

    ``files`` is for the passes usdretime writes itself: what an old file at a pass's path is made of does
    not matter, since the pass replaces it with a layer that composes nothing; opening it to find out would
    read a large old pass (a 960,000-sample .usda: seconds and ~135 MiB) on every ``retime --force`` over it."""

    made_of: list[Path] = [Path(f) for f in files]
    for p in protected:
        made_of.extend(composed_of(p) if Path(p).suffix.lower() in (".usda", ".usdc", ".usd", ".usdz") else [Path(p)])
    check_output(Path(path), "usd", force=force, protected=made_of)
    if not path.parent.exists():
        raise WriteError(f"{path.parent}: no such folder for the output")
    if not os.access(path.parent, os.W_OK):
        if os.statvfs(path.parent).f_flag & os.ST_RDONLY:
            raise WriteError(f"{path.parent}: read-only file system; nothing was written")
        raise WriteError(f"{path.parent}: folder is not writable")


def new_root_layer(meta: Mapping[str, Any], sublayers: list[str], start: float, end: float) -> Any:
    """An anonymous root layer stacking ``sublayers`` (strongest first) with the retimed range."""

    root = Sdf.Layer.CreateAnonymous("usdretime-root.usda")
    apply_metadata(root, dict(meta))
    root.subLayerPaths = list(sublayers)
    root.startTimeCode = float(start)
    root.endTimeCode = float(end)
    return root
