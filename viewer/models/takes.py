"""Takes: every take of a session and where it is — drawn (on screen only), saved as pass N, or its pass removed.

The one model undo, redo, quitting and the recovery journal read: a take is safe only while it is saved as a
pass that is still on the root, and every other take is journalled (``recovery``). Plain data, no files.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from usdretime.frozen import frozen_dataclass

DRAWN, SAVED, REMOVED = "drawn", "saved", "removed"


@frozen_dataclass(eq=False)
class TakeRecord:
    """One take: its Sketch, what it was acted for, and its state (``DRAWN``, ``SAVED`` as a pass, ``REMOVED``)."""

    sketch: Any
    view: Any  # the view it was drawn in: a name, a camera path or {"matrix": [16 numbers]}
    target: str | None
    joint: str | None
    state: str = DRAWN
    pass_number: int | None = None
    pass_path: str | None = None
    doubtful_accepted: bool = False  # its save wrote a timing the self-check doubted, as the person asked

    @property
    def safe(self) -> bool:
        """Whether the take is in a pass (its pass may still be removed; see ``Takes.removed_pass``)."""
        return self.state == SAVED

    def said(self) -> str:
        """The state in words, for the panel and the log."""
        if self.state == SAVED:
            return f"saved as pass {self.pass_number} ({Path(self.pass_path or '').name})"
        if self.state == REMOVED:
            return f"not saved: its pass {self.pass_number} was removed"
        return "not saved"


class Takes:
    """Every take of the session, oldest first, found by its Sketch (a take is a new Sketch object)."""

    def __init__(self) -> None:
        self.records: list[TakeRecord] = []

    def _index(self, sketch: Any) -> int | None:
        for i, r in enumerate(self.records):
            if r.sketch is sketch:
                return i
        return None

    def add(self, sketch: Any, view: Any, target: str | None, joint: str | None) -> TakeRecord:
        """A new take (a take already known keeps its record)."""
        i = self._index(sketch)
        if i is not None:
            return self.records[i]
        rec = TakeRecord(sketch, view, target, joint)
        self.records.append(rec)
        return rec

    def find(self, sketch: Any) -> TakeRecord | None:
        i = self._index(sketch)
        return None if i is None else self.records[i]

    def saved(self, sketch: Any, number: int, path: Path, *, doubtful_accepted: bool = False) -> None:
        """``sketch`` is now pass ``number`` at ``path``."""
        i = self._index(sketch)
        if i is not None:
            self.records[i] = replace(self.records[i], state=SAVED, pass_number=number, pass_path=str(path),
                                      doubtful_accepted=doubtful_accepted)

    def removed_pass(self, path: Path) -> list[TakeRecord]:
        """The pass at ``path`` left the root: the takes saved as it are not saved any more. Those takes."""
        out = []
        key = str(Path(path).resolve())
        for i, r in enumerate(self.records):
            if r.state == SAVED and r.pass_path is not None and str(Path(r.pass_path).resolve()) == key:
                self.records[i] = replace(r, state=REMOVED)
                out.append(self.records[i])
        return out

    def unsaved(self) -> list[TakeRecord]:
        """The takes that are in no pass on disk: the ones the recovery journal keeps."""
        return [r for r in self.records if not r.safe]
