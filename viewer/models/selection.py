"""Selection: the target and group, picked from geometry, typed or checked in the prim tree; and the tree's rows.

The group defaults as in the CLI (``usdretime.usd.group.default_group``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from usdretime.frozen import frozen_dataclass
from usdretime.usd.group import default_group, group_warnings, normalize_roots
from usdretime.usd.motion import is_animated, motion_path
from usdretime.usd.paths import is_within


def target_for(stage: Any, prim_path: str) -> str | None:
    """The target a click on ``prim_path`` means: the nearest ancestor-or-self whose transform is keyed."""
    p = stage.GetPrimAtPath(prim_path)
    while p and p.IsValid() and not p.IsPseudoRoot():
        if is_animated(p):
            return str(p.GetPath())
        p = p.GetParent()
    return None


@dataclass
class Selection:
    """The target whose motion is acted out and the group the timing applies to (default as in the CLI)."""

    target: str | None = None
    group: tuple[str, ...] = ()
    group_is_default: bool = True
    joint: str | None = None  # the joint acted out when the target is a Skeleton (None: the farthest-travelling one)

    def set_target(self, stage: Any, path: str) -> None:
        """Choose ``path`` as the target (it must have a motion path); the default group follows it."""
        from usdretime.usd.skel_types import is_skeleton

        prim = stage.GetPrimAtPath(path)
        if not is_skeleton(prim):
            motion_path(stage, path)  # raises PrimError with the reason when it cannot be a target
        new = str(prim.GetPath())
        if new != self.target:
            self.joint = None  # a joint belongs to its skeleton
        self.target = new
        if self.group_is_default or not self.group:
            self.group = tuple(default_group(stage, self.target))
            self.group_is_default = True

    def pick(self, stage: Any, prim_path: str | None) -> bool:
        """A click on geometry: take its nearest keyed ancestor as the target; False when nothing moves there."""
        if prim_path is None:
            return False
        t = target_for(stage, prim_path)
        if t is None:
            return False
        self.set_target(stage, t)
        return True

    def set_group(self, roots: Sequence[str]) -> None:
        self.group = tuple(roots)
        self.group_is_default = False

    def reset_group(self, stage: Any) -> None:
        """The CLI's default group for the target again."""
        if self.target:
            self.group = tuple(default_group(stage, self.target))
            self.group_is_default = True

    def toggle_root(self, stage: Any, path: str) -> str:
        """The prim tree's checkbox: make ``path`` a group root, or stop it being one; says what changed.

        A root added over existing ones takes them in (they lie under it); a prim already inside a root
        cannot be left out on its own (the group is whole subtrees); emptying the group restores the default.
        """
        if path in self.group:
            rest = [r for r in self.group if r != path]
            if rest:
                self.set_group(rest)
            else:
                self.reset_group(stage)
            return f"group: {', '.join(self.group)}{' (the default)' if self.group_is_default else ''}"
        outer = next((r for r in self.group if is_within(path, r)), None)
        if outer is not None:
            return f"{path} is inside the group root {outer}: uncheck {outer} to retime less"
        self.set_group(normalize_roots(stage, [*self.group, path]))
        return f"group: {', '.join(self.group)}"

    def state_of(self, path: str) -> str:
        """"root" for a group root, "inside" for a prim under one, "" for a prim the timing leaves alone."""
        if path in self.group:
            return "root"
        return "inside" if any(is_within(path, r) for r in self.group) else ""

    def warnings(self, stage: Any) -> list[str]:
        """What the group leaves out that the target's world path depends on (the CLI's warnings)."""
        return group_warnings(stage, self.target, list(self.group)) if self.target else []


@frozen_dataclass
class TreeRow:
    """One prim of the group panel's tree."""

    path: str
    name: str
    depth: int  # 0 for a child of the pseudo-root
    state: str  # Selection.state_of
    keyed: bool  # its own transform is keyed (a possible target)
    target: bool


def group_tree(stage: Any, selection: Selection) -> tuple[TreeRow, ...]:
    """The prim hierarchy depth-first, each prim with its place in the group: what the panel lists."""
    rows = []
    for p in stage.Traverse():
        path = str(p.GetPath())
        rows.append(TreeRow(path, p.GetName(), p.GetPath().pathElementCount - 1, selection.state_of(path),
                            bool(is_animated(p)), path == selection.target))
    return tuple(rows)
