"""The recovery journal: every take of a session not in a pass on disk, written at pen-up (and every second of a
long take) so that a SIGTERM, a SIGHUP or a crash loses none; the next ``view`` of the shot offers them back.

The file lives beside the root (``<root stem>.recovery.json``), or in the user's state folder
(``$XDG_STATE_HOME/usdretime``, default ``~/.local/state/usdretime``) when the root's folder cannot be written.
It is written whole or not at all through ``usdretime.io.atomic`` and removed once no take needs it.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Sequence

from usdretime.errors import UsdRetimeError
from usdretime.frozen import frozen_dataclass
from usdretime.io.atomic import write_text
from usdretime.sketch import dumps_sketch, sketch_from_dict

FORMAT = "usdretime.recovery"
VERSION = 1


def state_folder() -> Path:
    """``$XDG_STATE_HOME/usdretime`` (the XDG base directory spec's default: ``~/.local/state``)."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "usdretime"


def recovery_path(root: Path) -> Path:
    """Where the journal of takes made over ``root`` goes: beside it, else in the state folder (named by the root)."""
    root = Path(root).absolute()
    if os.access(root.parent, os.W_OK):
        return root.parent / f"{root.stem}.recovery.json"
    key = hashlib.sha256(str(root).encode("utf-8", "surrogateescape")).hexdigest()[:12]
    return state_folder() / f"{root.stem}-{key}.recovery.json"


@frozen_dataclass
class RecoveredTake:
    """A take read back from a journal: the Sketch and what it was acted for."""

    sketch: Any
    view: Any
    target: str | None
    joint: str | None
    note: str  # "not saved", "its pass was removed", "in progress when the viewer stopped"


class Journal:
    """The recovery file of one root: ``write`` the takes that need it (none: the file goes), ``read`` them back."""

    def __init__(self, root: Path, path: Path | None = None) -> None:
        self.root = Path(root).absolute()
        self.path = Path(path) if path is not None else recovery_path(self.root)
        self.written = 0  # how many takes the file holds now
        self.error: str | None = None  # why the last write failed (said once in the status line)

    def write(self, takes: Sequence[Any], in_progress: Any = None) -> bool:
        """Journal ``takes`` (TakeRecords) and the stroke ``in_progress`` (a Sketch, or None); True when it is on disk."""
        rows = [self._row(r.sketch, r.view, r.target, r.joint, r.said()) for r in takes]
        if in_progress is not None:
            rows.append(self._row(in_progress, None, None, None, "in progress when the viewer stopped"))
        try:
            if not rows:
                self.path.unlink(missing_ok=True)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                doc = {"format": FORMAT, "version": VERSION, "root": str(self.root), "takes": rows}
                write_text(self.path, json.dumps(doc) + "\n", force=True)
        except (OSError, UsdRetimeError) as e:
            self.error = f"the recovery journal {self.path} could not be written ({e}); save the take with S"
            return False
        self.written, self.error = len(rows), None
        return True

    @staticmethod
    def _row(sketch: Any, view: Any, target: str | None, joint: str | None, note: str) -> dict:
        return {"target": target, "joint": joint, "view": view if view is None or isinstance(view, (str, dict)) else None,
                "note": note, "sketch": json.loads(dumps_sketch(sketch))}

    def read(self) -> list[RecoveredTake]:
        """The takes the journal holds (none when there is no file); a damaged journal raises one clear line."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return []
        except OSError as e:
            raise UsdRetimeError(f"{self.path}: cannot read the recovery journal ({e.strerror}); move it away to go on") from None
        try:
            doc = json.loads(text)
            if doc.get("format") != FORMAT:
                raise ValueError("not a usdretime recovery journal")
            return [RecoveredTake(sketch_from_dict(t["sketch"], source=str(self.path)), t.get("view"), t.get("target"),
                                  t.get("joint"), str(t.get("note", ""))) for t in doc["takes"]]
        except (ValueError, KeyError, TypeError, AttributeError, UsdRetimeError) as e:
            raise UsdRetimeError(f"{self.path}: the recovery journal is damaged ({e}); move it away to go on") from None
