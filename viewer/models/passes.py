"""PassesModel: the passes of the root this session writes: save, undo the last, mute (through ``usdretime.passes.stack``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

# pxr at the top: these models exist only for a stage (the CLI never loads them for --help)
from pxr import Sdf, Usd

from usdretime.errors import UsdRetimeError
from usdretime.passes import stack


def _stat(path: Path) -> tuple[int, int, int] | None:
    """What says a file changed, without reading it: (mtime ns, size, inode), or None when it is not there."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size, st.st_ino


class PassesModel:
    """The passes of the root this session writes, through the passes work's ``usdretime.passes.stack``.

    The root is ``<shot>.retimed.usda`` beside the shot (or in ``out_dir``), made on the first save;
    a shot that is itself a root is stacked onto directly.
    """

    def __init__(self, shot_file: Path | None, out_dir: Path | None = None) -> None:
        self.shot_file = shot_file
        if shot_file is not None and stack.is_root(shot_file):
            self.root = Path(shot_file)
        else:
            base = out_dir or (shot_file.parent if shot_file else Path.cwd())
            self.root = Path(base) / f"{shot_file.stem if shot_file else 'shot'}.retimed.usda"
        self.revision = 0  # bumps on every change, so a panel knows to re-read
        self.written: set[Path] = set()  # the pass files this session wrote: the only ones it may delete
        self._entries: tuple[Any, ...] = ()
        self._entries_stamp: Any = None

    @property
    def exists(self) -> bool:
        return self.root.exists()

    def entries(self) -> tuple[Any, ...]:
        """``stack.PassInfo`` for each pass, oldest first (empty before the first save).

        The panel asks every frame it draws; reading the root and each pass's record costs about 10 ms for two
        passes, so the listing is kept until this model changes it or the root or a listed pass file changes
        on disk (a ``usdretime`` command run beside the viewer shows at the next frame).
        """
        if self._stamp() != self._entries_stamp:
            self._entries = stack.describe(stack.load(self.root)) if self.exists else ()
            self._entries_stamp = self._stamp()
        return self._entries

    def _stamp(self) -> tuple[Any, ...]:
        """What the kept listing was read from: this model's edits, the root's and each listed pass file's stat."""
        return self.revision, _stat(self.root), tuple(_stat(e.path) for e in self._entries)

    def save(self, tp: Any, path: Path | None = None) -> Path:
        """Write the timing pass and stack it as the root's strongest (the root is made on the first save)."""
        if not self.exists:
            if self.shot_file is None:
                raise UsdRetimeError("the shot has no file to build a root on; open the shot from a file")
            p = Path(path) if path else self.root.parent / f"{self.root.stem}.pass-001.usda"
            entry = stack.start(self.root, self.shot_file, tp, p, force=path is not None)
        else:
            entry = stack.add(self.root, tp, path, force=path is not None)
        self.revision += 1
        self.written.add(Path(entry.path).resolve())
        return Path(entry.path)

    def set_muted(self, number: int, muted: bool) -> None:
        (stack.mute if muted else stack.unmute)(self.root, number)
        self.revision += 1

    def newest(self) -> Any:
        """The newest pass's ``PassEntry`` (what Ctrl+Delete would remove), or None."""
        if not self.exists:
            return None
        passes = stack.load(self.root).passes
        return passes[-1] if passes else None

    def remove(self, number: int) -> tuple[Any, bool]:
        """Take pass ``number`` out of the root; delete its file only if this session wrote it. (entry, deleted)."""
        e = stack.load(self.root).get(number)
        mine = Path(e.path).resolve() in self.written
        stack.remove(self.root, number, delete=mine)
        self.written.discard(Path(e.path).resolve())
        self.revision += 1
        return e, mine

    def remove_newest(self) -> tuple[Any, bool]:
        """Take the newest pass out of the root; delete its file only if this session wrote it. (entry, deleted)."""
        e = self.newest()
        if e is None:
            return None, False
        mine = Path(e.path).resolve() in self.written
        stack.remove(self.root, e.number, delete=mine)
        self.written.discard(Path(e.path).resolve())
        self.revision += 1
        return e, mine

    def open_root(self) -> Any:
        """The composed root (live passes over the shot), freshly read."""
        layer = Sdf.Layer.FindOrOpen(str(self.root))
        layer.Reload()
        for sub in layer.subLayerPaths:  # passes written since the last read
            found = Sdf.Layer.Find(layer.ComputeAbsolutePath(sub))
            if found is not None:
                found.Reload()
        return Usd.Stage.Open(layer)
