"""Paths, as strings: whether a prim or property path lies under a prim, and asset paths relative to a layer.

Plain string work (no pxr), so the core, the passes and the viewer all answer these the same way.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable


def is_within(path: str, root: str) -> bool:
    """Whether the prim (or property) ``path`` is ``root`` itself or lies under it (``/A/B`` is within ``/A``,
    ``/AB`` is not; a property ``/A/B.x`` is within ``/A/B``)."""
    prim = path.split(".", 1)[0]
    return prim == root or prim.startswith(root.rstrip("/") + "/")


def roots_containing(path: str, roots: Iterable[str]) -> list[str]:
    """The ``roots`` that ``path`` is within, in their order."""
    return [r for r in roots if is_within(path, r)]


def resolve_asset(layer_file: Path, asset: str) -> Path:
    """The file an asset path written in ``layer_file`` names: relative paths anchor at the layer's folder."""
    return Path(asset) if os.path.isabs(asset) else (layer_file.parent / asset).resolve()


def relative_asset_path(target: Path, anchor_dir: Path) -> str:
    """An asset path for ``target`` relative to ``anchor_dir`` (``./x.usda`` style), for sublayer lists."""
    rel = os.path.relpath(target.resolve(), anchor_dir.resolve())
    rel = rel.replace(os.sep, "/")
    return rel if rel.startswith(".") else "./" + rel
