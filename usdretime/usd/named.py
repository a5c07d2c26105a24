"""Every file a shot names, composed or not: the layers (sublayers, references, payloads in every variant,
package files, expression-variable and search-path assets, as USD's default resolver finds them) and
value clips, reached from a layer without composing a stage.

Two rules rest on it: no layer a shot names is opened when it is not a regular file (a FIFO would block
the open forever), and no file a shot names, even one that is missing or cannot be parsed, is ever a
file the tool writes (a missing sublayer the output would fill would make the pass part of the shot).
A studio's own Ar resolver is its own business: only what the default resolver makes of a name is seen.
"""

from __future__ import annotations

import os
from typing import Any, Iterator, Mapping

from pxr import Ar, Sdf, Tf

from usdretime.errors import ShotError
from usdretime.frozen import frozen_dataclass
from usdretime.io.atomic import is_regular


@frozen_dataclass
class Named:
    """One file a layer names: where it is on disk (a package's own file for a layer inside one), the
    asset path as written, the layer that names it, and whether it is a value clip."""

    path: str
    asset: str
    by: str
    clip: bool = False


def file_of(layer: Any, asset: str, variables: Mapping[str, Any]) -> str:
    """The file on disk an asset path written in ``layer`` names ('' when it names none): an expression is
    evaluated with ``variables``, a search path resolved as the default resolver does, a package-relative
    path (``pkg.usdz[inner.usda]``) is its package's file."""
    if Sdf.VariableExpression.IsExpression(asset):
        result = Sdf.VariableExpression(asset).Evaluate(dict(variables))
        if result.errors or not isinstance(result.value, str):
            return ""
        asset = result.value
    if not asset:
        return ""
    outer = Ar.SplitPackageRelativePathOuter(asset)[0] if Ar.IsPackageRelativePath(asset) else asset
    resolver = Ar.GetResolver()
    try:
        ident = resolver.CreateIdentifier(outer, Ar.ResolvedPath(layer.resolvedPath)) if layer.resolvedPath else outer
        resolved = str(resolver.Resolve(ident))
    except Tf.ErrorException:
        resolved = ""
    if resolved:
        return resolved
    anchored = layer.ComputeAbsolutePath(outer)  # missing: where it would be made
    return anchored if os.path.isabs(anchored) else ""


def _inner(asset: str, path: str) -> str:
    """The layer identifier to open for ``asset`` found at ``path`` (a package keeps its inner part)."""
    if Ar.IsPackageRelativePath(asset):
        return Ar.JoinPackageRelativePath([path, Ar.SplitPackageRelativePathOuter(asset)[1]])
    return path


def named_layers(layer: Any) -> tuple[list[str], list[str]]:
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


def walk(layer: Any, *, check: bool = True, held: list[Any] | None = None) -> Iterator[Named]:
    """Every file ``layer`` names, and those layers name, and so on down (each once). With ``check``, a
    layer or clip that is not a regular file is refused (never opened), and so is a missing clip. The layers
    opened on the way are appended to ``held`` (hold them, and a stage opened next finds them open)."""
    seen: set[tuple[str, str]] = set()
    variables = dict(layer.expressionVariables)
    todo: list[tuple[Any, dict[str, Any]]] = [(layer, variables)]
    opened: set[str] = {layer.identifier}
    while todo:
        current, names = todo.pop()
        arcs, clips = named_layers(current)
        subs = set(current.subLayerPaths)
        for asset, clip in [(a, False) for a in arcs] + [(c, True) for c in clips]:
            path = file_of(current, asset, names)
            if not path or (path, asset) in seen:
                continue
            seen.add((path, asset))
            yield Named(path, asset, current.identifier, clip)
            exists = os.path.lexists(path)
            if check and exists and not is_regular(path):
                shown = asset if path.endswith(asset.lstrip("./")) else f"{asset} (found at {path})"
                raise ShotError(f"{current.identifier}: names {shown}, which is not a regular file (a FIFO, device or folder); "
                                "usdretime does not open it — point the layer or clip at a USD file")
            if check and clip and not exists:
                raise ShotError(f"{current.identifier}: names value clip {asset}, which does not exist; restore it, or fix "
                                "the clip's assetPaths")
            if clip or not exists or not is_regular(path):
                continue  # a clip is opened by USD when its values are read, not here; a missing layer USD names itself
            ident = _inner(asset, path)
            if ident in opened:
                continue
            opened.add(ident)
            try:
                sub = Sdf.Layer.FindOrOpen(ident)
            except (Tf.ErrorException, UnicodeError):
                continue  # composition reports it as USD always does; it is still named (yielded above)
            if sub is not None:
                if held is not None:
                    held.append(sub)
                inner = dict(names) if asset in subs else {**dict(sub.expressionVariables), **names}
                todo.append((sub, inner))


def named_files(path: str | os.PathLike[str]) -> list[str]:
    """The real paths of every file the layer at ``path`` names (itself first), whether it composes, exists or
    parses; a layer that cannot be opened names only itself."""
    own = os.path.realpath(path)
    if not is_regular(path):
        return [own]
    try:
        layer = Sdf.Layer.FindOrOpen(os.fspath(path))
    except (Tf.ErrorException, UnicodeError):
        return [own]
    if layer is None:
        return [own]
    out = [own]
    try:
        for n in walk(layer, check=False):
            out.append(os.path.realpath(n.path))
    except (Tf.ErrorException, ShotError, UnicodeError):
        pass  # what was found so far is protected; the rest is refused when the shot is opened
    return out
