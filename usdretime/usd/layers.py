"""Writing timing passes: overs with warped time samples, and the root layer that stacks them.

The pass is built in memory (an anonymous ``Sdf.Layer``) with one ``Sdf.ChangeBlock`` around all
the writes, after one read of each attribute's samples. It copies the shot's layer metadata;
without ``timeCodesPerSecond`` USD would silently rescale its samples under the shot.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from usdretime.errors import WriteError
from usdretime.usd.splines import warp_spline
from usdretime.usd.stage import apply_metadata
from usdretime.timing.warp import TimeWarp

RECORD_KEY = "usdretime"


def composed_samples(attr: Any) -> tuple[list[float], list[Any]]:
    """An attribute's composed time samples and values through ``attr.Get`` (value clips need this)."""
    from pxr import Sdf

    times = attr.GetTimeSamples()
    values = []
    for t in times:
        v = attr.Get(t)
        values.append(Sdf.ValueBlock() if v is None else v)
    return list(times), values


def sample_source(attr: Any) -> tuple[Any, Any] | None:
    """The one spec whose ``timeSamples`` the attribute's value resolves to, and its layer offset to
    the stage; None when the samples do not come from one spec (value clips) or no samples win."""
    from pxr import Usd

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
    from pxr import Sdf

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
    from pxr import Sdf

    old, new = warp.old, warp.new
    splines = [(attr, warp_spline(attr.GetSpline(), warp, str(attr.GetPath()))) for attr in splined]
    count = n_attrs = 0
    set_sample = layer.SetTimeSample
    with Sdf.ChangeBlock():
        for attr in sampled:
            times, values = read_samples(attr)
            _attr_spec(layer, attr)
            path = attr.GetPath()
            new_times = _apply_warp(old, new, times)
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
            new_times = np.asarray(_apply_warp(old, new, times), dtype=np.float64)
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


def _apply_warp(old: np.ndarray, new: np.ndarray, times: list[float]) -> list[float]:
    """``TimeWarp.__call__`` inlined for the hot loop (one np.interp, no wrapper), as plain floats."""
    tt = np.asarray(times, dtype=np.float64)
    out = np.interp(tt, old, new)
    if tt.size and (tt[0] < old[0] or tt[-1] > old[-1]):
        out = np.where(tt < old[0], tt + (new[0] - old[0]), out)
        out = np.where(tt > old[-1], tt + (new[-1] - old[-1]), out)
    return out.tolist()


def to_vt(value: Any) -> Any:
    """Convert plain Python data to what ``customLayerData`` can hold (typed arrays, nested dicts)."""
    from pxr import Vt

    if isinstance(value, Mapping):
        return {str(k): to_vt(v) for k, v in value.items() if v is not None}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, str) for v in value):
            return Vt.StringArray(list(value))
        if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in value):
            return Vt.Int64Array([int(v) for v in value])
        if all(isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) for v in value):
            return Vt.DoubleArray([float(v) for v in value])
        return {str(i): to_vt(v) for i, v in enumerate(value)}
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    return value


def from_vt(value: Any) -> Any:
    """The inverse of :func:`to_vt`, for reading a pass's record back as plain Python."""
    if isinstance(value, Mapping):
        keys = list(value.keys())
        if keys and all(k.isdigit() for k in keys):
            return [from_vt(value[k]) for k in sorted(keys, key=int)]
        return {k: from_vt(v) for k, v in value.items()}
    if hasattr(value, "__len__") and not isinstance(value, (str, bytes)) and type(value).__module__.startswith("pxr"):
        return [from_vt(v) for v in value]
    return value


def layer_record(layer: Any) -> dict[str, Any] | None:
    """The usdretime record a layer carries in its ``customLayerData``, as plain Python (None if none)."""
    data = layer.customLayerData.get(RECORD_KEY)
    return from_vt(data) if data is not None else None


def file_record(path: str | os.PathLike[str], *, fresh: bool = False) -> dict[str, Any] | None:
    """The usdretime record of the layer file at ``path`` (None when it cannot be read or has none).

    ``fresh`` reads the file as it is on disk now, bypassing any copy already open in this process:
    recovery after a killed writer must judge the bytes, not a cached layer.
    """
    from pxr import Sdf, Tf

    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(path)) if fresh else Sdf.Layer.FindOrOpen(str(path))
    except Tf.ErrorException:
        return None
    return layer_record(layer) if layer is not None else None


def new_pass_layer(meta: Mapping[str, Any], record: Mapping[str, Any]) -> Any:
    """An anonymous layer with the shot's metadata and the pass's record in ``customLayerData``."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous("usdretime-pass.usda")
    apply_metadata(layer, dict(meta))
    layer.customLayerData = {RECORD_KEY: to_vt(record)}
    return layer


def relative_asset_path(target: Path, anchor_dir: Path) -> str:
    """An asset path for ``target`` relative to ``anchor_dir`` (``./x.usda`` style), for sublayer lists."""
    rel = os.path.relpath(target.resolve(), anchor_dir.resolve())
    rel = rel.replace(os.sep, "/")
    return rel if rel.startswith(".") else "./" + rel


def check_writable(path: Path, force: bool, protected: Iterable[Path] = ()) -> None:
    """Refuse to write over an existing file without ``force``, or over any of the user's own layers."""
    resolved = path.resolve()
    for p in protected:
        if Path(p).resolve() == resolved:
            raise WriteError(f"{path}: that is one of your own layers; usdretime never writes them — pick another name")
    if path.exists() and not force:
        raise WriteError(f"{path}: already exists; pass --force to overwrite it, or pick another name")
    if not path.parent.exists():
        raise WriteError(f"{path.parent}: no such folder for the output")
    if not os.access(path.parent, os.W_OK):
        if os.statvfs(path.parent).f_flag & os.ST_RDONLY:
            raise WriteError(f"{path.parent}: read-only file system; nothing was written")
        raise WriteError(f"{path.parent}: folder is not writable")


def export_layer(layer: Any, path: Path) -> None:
    """Save an in-memory layer to ``path`` whole or not at all (:func:`usdretime.io.atomic.export_layer`:
    our own temporary, fsync, rename — USD's Export alone leaves a truncated file on a full disk)."""
    from usdretime.io.atomic import export_layer as _export

    _export(layer, Path(path))


def new_root_layer(meta: Mapping[str, Any], sublayers: list[str], start: float, end: float) -> Any:
    """An anonymous root layer stacking ``sublayers`` (strongest first) with the retimed range."""
    from pxr import Sdf

    root = Sdf.Layer.CreateAnonymous("usdretime-root.usda")
    apply_metadata(root, dict(meta))
    root.subLayerPaths = list(sublayers)
    root.startTimeCode = float(start)
    root.endTimeCode = float(end)
    return root


PROGRESS_MIN = 100_000  # samples: smaller passes finish before a bar is worth drawing


def progress_bar(label: str = "writing", *, quiet: bool = False, stream: Any = None, minimum: int = PROGRESS_MIN) -> Callable[[int], Progress | None]:
    """A factory ``(total) -> tick or None`` drawing a bar on stderr for passes over ``minimum``
    samples; None when ``quiet``, the pass is small, or the stream is not a terminal."""
    import sys

    out = stream if stream is not None else sys.stderr

    def start(total: int) -> Progress | None:
        if quiet or total <= minimum or not (hasattr(out, "isatty") and out.isatty()):
            return None
        state = {"done": 0, "shown": -1}

        def tick(n: int) -> None:
            state["done"] += n
            pct = min(100, int(100 * state["done"] / total))
            if pct == state["shown"]:
                return
            state["shown"] = pct
            bar = "#" * (pct // 4) + "." * (25 - pct // 4)
            out.write(f"\r{label} [{bar}] {pct:3d}%  {state['done']:,}/{total:,} samples")
            if state["done"] >= total:
                out.write("\n")
            out.flush()

        return tick

    return start
