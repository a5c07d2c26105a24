"""History: undo/redo over the session's edits (takes, marker edits, threshold, method, target, group, range, the
reading of an uncertain start or end), as plain data.

An ``Edit`` is everything the user changed in this session that a file does not hold; ``History`` keeps
the states before each change. Undo never touches a file: removing a pass is its own confirmed action.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from usdretime.frozen import frozen_dataclass

UNDO_LIMIT = 200  # states kept: a session's worth of edits, each a few references


@frozen_dataclass(eq=False)
class Edit:
    """The session's edit state: the take and where it lives, the selection, the match options and feature edits."""

    sketch: Any  # the take's Sketch, or None
    take_view: Any  # the view the take was matched in (it stays when the camera moves)
    take_world: Any  # (n, 3) world points the take's samples lie on (drawn in the view's space), or None
    target: str | None
    group: tuple[str, ...]
    group_is_default: bool
    method: str
    threshold: float
    path_edit: tuple[Any, ...] | None
    sketch_edit: tuple[Any, ...] | None
    options: Any  # usdretime.timing._shaping.TimingOptions: range, blend, snap, ease (the CLI's)
    joint: str | None = None  # the joint of a Skeleton target (as the skeleton names it), else None
    other_reading: bool = False  # an uncertain start or end read the other way (models.readings)

    def same(self, other: Edit) -> bool:
        """Equal field by field; a take, its points and feature lists by identity (a new take is a new object)."""
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name in ("sketch", "take_world", "take_view"):
                if a is not b and not (isinstance(a, str) and a == b):
                    return False
            elif f.name in ("path_edit", "sketch_edit"):
                if (a is None) != (b is None) or (a is not None and (len(a) != len(b) or any(x is not y for x, y in zip(a, b)))):
                    return False
            elif a != b:
                return False
        return True


class History:
    """The states before each session edit (undo) and the ones undone (redo); a new edit clears redo."""

    def __init__(self) -> None:
        self.undo_stack: list[tuple[str, Edit]] = []
        self.redo_stack: list[tuple[str, Edit]] = []
        self._merge_label: str | None = None

    def record(self, label: str, before: Edit, after: Edit, *, merge: bool = False) -> bool:
        """Note that ``label`` changed ``before`` into ``after``; with ``merge``, a run of the same label is one step
        (a slider dragged over many frames). Returns whether anything changed."""
        if before.same(after):
            return False
        if not (merge and self._merge_label == label and self.undo_stack):
            self.undo_stack.append((label, before))
            del self.undo_stack[:-UNDO_LIMIT]
        self._merge_label = label if merge else None
        self.redo_stack.clear()
        return True

    def undo(self, current: Edit) -> tuple[str, Edit] | None:
        """The state to go back to (and its label); ``current`` becomes redoable."""
        if not self.undo_stack:
            return None
        label, state = self.undo_stack.pop()
        self.redo_stack.append((label, current))
        self._merge_label = None
        return label, state

    def redo(self, current: Edit) -> tuple[str, Edit] | None:
        if not self.redo_stack:
            return None
        label, state = self.redo_stack.pop()
        self.undo_stack.append((label, current))
        self._merge_label = None
        return label, state

    def clear(self) -> None:
        """Forget every state (after a save or a pass removal: the stage under them changed)."""
        self.undo_stack.clear()
        self.redo_stack.clear()
        self._merge_label = None
