"""Saving a layer to disk whole or not at all: the one way usdretime writes a USD file.

The layer is exported to a temporary beside its destination, flushed and renamed into place
(:func:`usdretime.io.atomic.write_whole`); then any copy of that file a stage in this process holds
is reloaded, so an open stage (the viewer's) sees the new content.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from pxr import Sdf, Tf

from usdretime.errors import WriteError
from usdretime.io.atomic import reason, write_whole


def write_layer(layer: Any, path: str | Path, *, before_replace: Callable[[Path], None] | None = None) -> None:
    """Export the in-memory ``Sdf.Layer`` to ``path`` atomically, then refresh a cached copy of that file
    (``before_replace``: as in :func:`usdretime.io.atomic.write_whole`)."""

    dest = Path(path)

    def export(tmp: Path) -> bool:
        try:
            return bool(layer.Export(str(tmp)))
        except Tf.ErrorException as e:
            raise WriteError(f"{dest}: cannot write the layer ({reason(e)}); nothing was written") from None

    write_whole(dest, export, "the layer", before_replace=before_replace)
    cached = Sdf.Layer.Find(str(dest))
    if cached is not None and cached is not layer:
        cached.Reload(force=True)
