"""Opening shots and finding prims, with one clear error for each way it can go wrong."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from pxr import Sdf, Tf, Usd, UsdGeom

from usdretime.errors import PrimError, ShotError, UsageError
from usdretime.io.atomic import is_regular

LAYER_METADATA = ("timeCodesPerSecond", "framesPerSecond", "upAxis", "metersPerUnit", "defaultPrim")


def open_stage(path: str | os.PathLike[str]) -> Any:
    """Open a USD file as a stage for reading; the user's layers are never saved by this tool."""

    p = Path(path)
    if not p.exists():
        raise ShotError(f"{p}: no such USD file")
    if not p.is_file():
        raise ShotError(f"{p}: not a file; give a .usda, .usdc or .usd shot")
    if not os.access(p, os.R_OK):
        raise ShotError(f"{p}: cannot read the file (permission denied)")
    if not Sdf.FileFormat.FindByExtension(p.suffix.lstrip(".")):
        raise ShotError(f"{p}: '{p.suffix}' is not a USD file extension; give a .usda, .usdc or .usd shot")
    try:
        layer = Sdf.Layer.FindOrOpen(str(p))
    except Tf.ErrorException as e:
        raise ShotError(f"{p}: not a readable USD file ({_first_line(e)})") from None
    if layer is None:
        raise ShotError(f"{p}: not a readable USD file")
    held = check_layer_files(layer)  # noqa: F841 - holds the layers open until the stage has them
    try:
        stage = Usd.Stage.Open(layer)
    except Tf.ErrorException as e:
        raise ShotError(f"{p}: cannot compose the stage ({_first_line(e)})") from None
    check_stage(stage, str(p))
    return stage


def check_layer_files(layer: Any) -> list[Any]:
    """Refuse, before USD opens it, any layer this one reaches (sublayers, references, payloads, value clips,
    and so on down) that is not a regular file: a FIFO would block the open forever, a device or folder is
    no layer. Returns the layers opened on the way (hold them: the stage then finds them open)."""
    seen: set[str] = set()
    todo, held = [layer], []
    while todo:
        current = todo.pop()
        arcs, clips = _named_layers(current)
        for asset, opens in [(a, True) for a in arcs] + [(c, False) for c in clips]:
            path = current.ComputeAbsolutePath(asset)
            if not path or path in seen or "[" in path:  # a package's inner layer is read with its package
                continue
            seen.add(path)
            if not os.path.lexists(path):
                continue  # USD names a missing layer itself
            if not is_regular(path):
                raise ShotError(f"{current.identifier}: names {asset}, which is not a regular file (a FIFO, device or folder); "
                                "usdretime does not open it — point the layer or clip at a USD file")
            if not opens:
                continue  # a clip is opened by USD when its values are read, not here
            try:
                sub = Sdf.Layer.FindOrOpen(path)
            except Tf.ErrorException:
                continue  # composition reports it as USD always does
            if sub is not None:
                held.append(sub)
                todo.append(sub)
    return held


def _named_layers(layer: Any) -> tuple[list[str], list[str]]:
    """The asset paths of the layers ``layer`` composes (sublayers, references, payloads) and of its value clips.

    Clips are no composition arc: ``GetCompositionAssetDependencies`` does not list them, and USD opens them
    only when a value is read, where a FIFO hung ``peaks`` and ``retime``; UsdUtils lists them (it reads every
    value, so a text layer whose bytes never say clip is spared it). A binary layer is first walked through
    Python handles: on a damaged crate with an invalid prim spec both of USD's calls dereference it and abort
    the whole process (found by the usdc fuzz at 1,000 cases), where a Python handle to it is only None.
    """
    if layer.anonymous or not layer.realPath:
        return sorted(layer.GetCompositionAssetDependencies()), []
    text = layer.GetFileFormat().formatId == "usda"
    if not text and _has_invalid_prim_spec(layer):
        raise ShotError(f"{layer.identifier}: the file is damaged (a prim spec USD cannot read); "
                        "export it again from the application that wrote it")
    arcs = sorted(layer.GetCompositionAssetDependencies())
    if text and not _text_names_clips(layer.realPath):
        return arcs, []
    from pxr import UsdUtils  # here: 50-95 ms to import, and most shots never need it

    try:
        _subs, assets, _payloads = UsdUtils.ExtractExternalReferences(layer.identifier)
    except Tf.ErrorException:
        return arcs, []  # the layer's own errors are USD's to report
    return arcs, sorted(a for a in set(assets) - set(arcs) if _is_layer_name(a))


def _is_layer_name(asset: str) -> bool:
    """Whether an asset path names a layer (its extension is a USD file format's), not a texture or the like."""
    ext = os.path.splitext(asset)[1][1:]
    return bool(ext) and Sdf.FileFormat.FindByExtension(ext) is not None


def _has_invalid_prim_spec(layer: Any) -> bool:
    """Whether any prim spec of ``layer`` (variants included) is one USD cannot hand out: 0.19 s on 20,000 prims."""
    todo = [layer.pseudoRoot]
    while todo:
        spec = todo.pop()
        if spec is None:
            return True
        for child in spec.nameChildren:
            if child is None:
                return True
            todo.append(child)
            if child.variantSets:
                todo += [v.primSpec for vset in child.variantSets.values() for v in vset.variants.values()]
    return False


def _text_names_clips(path: str) -> bool:
    """Whether a text layer's bytes hold the word clip (``clips``, ``clipSets``): the walk is needed only then."""
    import mmap

    try:
        with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as m:
            return m.find(b"clip") >= 0
    except (OSError, ValueError):  # an empty file cannot be mapped; anything unreadable: check it the long way
        return True


def check_stage(stage: Any, source: str) -> None:
    """Refuse stage metadata that would make retiming meaningless (e.g. ``timeCodesPerSecond`` of 0)."""
    tcps = stage.GetTimeCodesPerSecond()
    if not math.isfinite(tcps) or tcps <= 0:
        raise ShotError(f"{source}: timeCodesPerSecond is {tcps:g}; it must be a positive number")


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    for line in text:
        line = line.strip()
        if line and not line.startswith(("Error in", "Traceback")):
            return line[:200]
    return "unknown error"


def get_prim(stage: Any, path: str, what: str = "prim") -> Any:
    """The prim at ``path``, or a clear error for bad syntax or a path that names nothing."""

    if not isinstance(path, str) or not Sdf.Path.IsValidPathString(path) or not path.startswith("/"):
        raise UsageError(f"{what} {path!r} is not an absolute prim path (like /World/Ball)")
    sdf_path = Sdf.Path(path)
    if not sdf_path.IsPrimPath():
        raise UsageError(f"{what} {path!r} names a property, not a prim")
    prim = stage.GetPrimAtPath(sdf_path)
    if not prim or not prim.IsValid():
        raise PrimError(f"{what} {path}: no such prim in {_stage_name(stage)}")
    return prim


def _stage_name(stage: Any) -> str:
    ident = stage.GetRootLayer().identifier
    return Path(ident).name if ident else "the stage"


def shot_metadata(stage: Any) -> dict[str, Any]:
    """The root layer's metadata that every layer the tool writes must copy (DESIGN.md)."""

    root = stage.GetRootLayer()
    meta: dict[str, Any] = {
        "timeCodesPerSecond": stage.GetTimeCodesPerSecond(),
        "framesPerSecond": stage.GetFramesPerSecond(),
        "upAxis": str(UsdGeom.GetStageUpAxis(stage)),
        "metersPerUnit": UsdGeom.GetStageMetersPerUnit(stage),
    }
    if root.defaultPrim:
        meta["defaultPrim"] = root.defaultPrim
    return meta


def apply_metadata(layer: Any, meta: dict[str, Any]) -> None:
    """Write shot metadata onto a new layer (pseudo-root fields)."""
    layer.timeCodesPerSecond = float(meta["timeCodesPerSecond"])
    layer.framesPerSecond = float(meta["framesPerSecond"])
    if meta.get("defaultPrim"):
        layer.defaultPrim = meta["defaultPrim"]
    layer.pseudoRoot.SetInfo("upAxis", meta["upAxis"])
    layer.pseudoRoot.SetInfo("metersPerUnit", float(meta["metersPerUnit"]))
