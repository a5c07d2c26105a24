"""Writing timing passes: overs with warped time samples, and the root layer that stacks them.

The pass is built in memory (an anonymous ``Sdf.Layer``) with one ``Sdf.ChangeBlock`` around all
the writes, after one read of each attribute's samples. It copies the shot's layer metadata;
without ``timeCodesPerSecond`` USD would silently rescale its samples under the shot.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from usdretime.errors import WriteError
from usdretime.splines import warp_spline
from usdretime.stage import apply_metadata
from usdretime.warp import TimeWarp

RECORD_KEY = "usdretime"


def read_samples(attr: Any) -> tuple[list[float], list[Any]]:
    """An attribute's composed time samples and their values (value blocks as ``Sdf.ValueBlock``)."""
    from pxr import Sdf

    times = attr.GetTimeSamples()
    values = []
    for t in times:
        v = attr.Get(t)
        values.append(Sdf.ValueBlock() if v is None else v)
    return list(times), values


def _attr_spec(layer: Any, attr: Any) -> Any:
    from pxr import Sdf

    path = attr.GetPath()
    spec = layer.GetAttributeAtPath(path)
    if spec:
        return spec
    prim_spec = Sdf.CreatePrimInLayer(layer, path.GetPrimPath())
    return Sdf.AttributeSpec(prim_spec, attr.GetName(), attr.GetTypeName(), attr.GetVariability())


def write_warped(layer: Any, sampled: Iterable[Any], splined: Iterable[Any], warp: TimeWarp) -> tuple[int, int]:
    """Write every attribute's samples (and splines) at warped times into ``layer``; (attrs, samples)."""
    from pxr import Sdf

    reads = [(attr, *read_samples(attr)) for attr in sampled]
    splines = [(attr, warp_spline(attr.GetSpline(), warp, str(attr.GetPath()))) for attr in splined]
    count = 0
    with Sdf.ChangeBlock():
        for attr, times, values in reads:
            _attr_spec(layer, attr)
            path = attr.GetPath()
            new_times = np.asarray(warp(np.asarray(times, dtype=np.float64))).tolist()
            for t, v in zip(new_times, values):
                layer.SetTimeSample(path, t, v)
            count += len(times)
        for attr, spline in splines:
            _attr_spec(layer, attr).SetSpline(spline)
            count += len(spline.GetKnots().keys())
    return len(reads) + len(splines), count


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
        raise WriteError(f"{path.parent}: folder is not writable")


def export_layer(layer: Any, path: Path) -> None:
    """Save an in-memory layer to ``path`` (USD writes a temporary file and renames it)."""
    from pxr import Tf

    try:
        ok = layer.Export(str(path))
    except Tf.ErrorException as e:
        raise WriteError(f"{path}: cannot write the layer ({str(e).strip().splitlines()[-1][:200]})") from None
    if not ok:
        raise WriteError(f"{path}: cannot write the layer")


def new_root_layer(meta: Mapping[str, Any], sublayers: list[str], start: float, end: float) -> Any:
    """An anonymous root layer stacking ``sublayers`` (strongest first) with the retimed range."""
    from pxr import Sdf

    root = Sdf.Layer.CreateAnonymous("usdretime-root.usda")
    apply_metadata(root, dict(meta))
    root.subLayerPaths = list(sublayers)
    root.startTimeCode = float(start)
    root.endTimeCode = float(end)
    return root
