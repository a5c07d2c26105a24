"""The group a timing applies to, and the animated attributes in it.

By default the group is the subtree of the target's highest animated ancestor (the target itself
when no ancestor moves), so everything that moves with the target keeps in step with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from usdretime.errors import InputError
from usdretime.motion import is_animated
from usdretime.stage import get_prim


@dataclass(frozen=True)
class Skipped:
    """An attribute or prim in the group that cannot take an over, and why."""

    path: str
    reason: str


@dataclass(frozen=True, eq=False)
class GroupAttributes:
    """The time-varying attributes under the group roots, and what had to be left out."""

    roots: tuple[str, ...]
    sampled: tuple[Any, ...]  # Usd.Attribute with time samples
    splined: tuple[Any, ...]  # Usd.Attribute holding a Ts spline
    skipped: tuple[Skipped, ...]


def animated_ancestors(target: Any) -> list[Any]:
    """The target's ancestors (nearest first) whose own transform varies in time."""
    out = []
    p = target.GetParent()
    while p and not p.IsPseudoRoot():
        if is_animated(p):
            out.append(p)
        p = p.GetParent()
    return out


def default_group(stage: Any, target_path: str) -> list[str]:
    """The subtree of the target's highest animated ancestor, or the target itself."""
    target = get_prim(stage, target_path, "target")
    ancestors = animated_ancestors(target)
    return [str((ancestors[-1] if ancestors else target).GetPath())]


def group_warnings(stage: Any, target_path: str, roots: Sequence[str]) -> list[str]:
    """Warn when the group leaves out an animated ancestor of the target (its world path would change)."""
    target = get_prim(stage, target_path, "target")
    out = []
    for anc in animated_ancestors(target):
        a = str(anc.GetPath())
        if not any(a == r or a.startswith(r.rstrip("/") + "/") for r in roots):
            out.append(
                f"the group leaves out {a}, an animated ancestor of the target: the target's world "
                "path will change; add it with --group"
            )
    return out


def normalize_roots(stage: Any, roots: Sequence[str]) -> tuple[str, ...]:
    """Validate group roots and drop any that lie under another root."""
    paths = sorted({str(get_prim(stage, r, "group").GetPath()) for r in roots})
    kept: list[str] = []
    for p in paths:
        if not any(p == k or p.startswith(k.rstrip("/") + "/") for k in kept):
            kept.append(p)
    return tuple(kept)


def collect(stage: Any, roots: Sequence[str]) -> GroupAttributes:
    """Every attribute with time samples or a spline under ``roots``; instance proxies are reported."""
    from pxr import Usd

    roots_t = normalize_roots(stage, roots)
    sampled: list[Any] = []
    splined: list[Any] = []
    skipped: list[Skipped] = []
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    for r in roots_t:
        for prim in Usd.PrimRange(stage.GetPrimAtPath(r), predicate):
            proxy = prim.IsInstanceProxy()
            for attr in prim.GetAttributes():
                if attr.HasSpline():
                    target = splined
                elif attr.GetNumTimeSamples() > 0:
                    target = sampled
                else:
                    continue
                if proxy:
                    skipped.append(
                        Skipped(str(attr.GetPath()), "inside an instance (instance proxies cannot take an over)")
                    )
                    continue
                target.append(attr)
    if not sampled and not splined:
        raise InputError(
            f"group {', '.join(roots_t)}: nothing in it is animated (no time samples or splines); "
            "choose a --group that holds the animation"
        )
    return GroupAttributes(roots_t, tuple(sampled), tuple(splined), tuple(skipped))
