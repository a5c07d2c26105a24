"""The group a timing applies to, and the animated attributes in it.

By default the group is the subtree of the target's highest animated ancestor (the target itself
when no ancestor moves), so everything that moves with the target keeps in step with it.
"""

from __future__ import annotations

from typing import Any, NoReturn, Sequence

from pxr import Usd

from usdretime.frozen import frozen_dataclass
from usdretime.errors import InputError, UsageError
from usdretime.usd.choices import INSTANCE_CHOICES as INSTANCE_CHOICES  # import-free there, for the CLI's parser
from usdretime.usd.motion import is_animated
from usdretime.usd.paths import roots_containing
from usdretime.usd.skipped import Skipped
from usdretime.usd.stage import get_prim
from usdretime.usd.skel_types import may_be_animation, may_be_character


@frozen_dataclass(eq=False)
class GroupAttributes:
    """The time-varying attributes under the group roots, and what had to be left out."""

    roots: tuple[str, ...]
    sampled: tuple[Any, ...]  # Usd.Attribute with time samples
    splined: tuple[Any, ...]  # Usd.Attribute holding a Ts spline
    skipped: tuple[Skipped, ...]
    samples: int = 0  # time samples to write (knots not counted)
    redirected: tuple[Any, ...] = ()  # usdretime.usd.instances.Redirect: written at the prototype's source
    notes: tuple[str, ...] = ()  # warnings about what the redirects change (every instance named)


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
    """The subtree of the target's highest animated ancestor, or the target itself; for a Skeleton or a
    skinned prim, the character and every SkelRoot its animation drives (usdretime.usd.skel.character_group)."""
    target = get_prim(stage, target_path, "target")

    character = None
    if may_be_character(target):
        from usdretime.usd.skel import character_group  # deferred: pxr.UsdSkel only for a prim that can be a character

        character = character_group(stage, target_path, lambda p: (animated_ancestors(p) or [p])[-1])
    if character is not None:  # a Skeleton or a skinned prim: the whole character and its bound animation
        return character
    ancestors = animated_ancestors(target)
    return [str((ancestors[-1] if ancestors else target).GetPath())]


def group_warnings(stage: Any, target_path: str, roots: Sequence[str]) -> list[str]:
    """Warn when the group leaves out an animated ancestor of the target (its world path would change), or, for a
    character, what its animation drives (usdretime.usd.skel.left_behind)."""
    target = get_prim(stage, target_path, "target")
    out = []
    if may_be_character(target):
        from usdretime.usd.skel import left_behind  # deferred: pxr.UsdSkel only for a prim that can be a character

        behind = left_behind(stage, target_path, roots)
        if behind is not None:
            out.append(behind)
    for anc in animated_ancestors(target):
        a = str(anc.GetPath())
        if not roots_containing(a, roots):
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
        if not roots_containing(p, kept):
            kept.append(p)
    return tuple(kept)


def _blocked_samples(attr: Any) -> bool:
    """Whether a value block in a stronger layer hides time samples authored below it."""
    info = attr.GetResolveInfo()
    return info.ValueIsBlocked() and any(spec.HasInfo("timeSamples") for spec in attr.GetPropertyStack())


def collect(stage: Any, roots: Sequence[str], *, instances: str = "skip") -> GroupAttributes:
    """Every attribute with time samples or a spline under ``roots``; what cannot take an over
    (inside instances, connected, blocked) is reported in ``skipped``, never dropped silently.

    ``instances="prototype"``: attributes inside instances are retimed at their prototype's source
    when it is in the root's own layer stack (``redirected``, with ``notes`` naming every instance
    that changes); otherwise refused, one ``skipped`` entry per source (usdretime.usd.instances).
    """

    if instances not in INSTANCE_CHOICES:
        raise UsageError(f"--instances {instances!r}: choose one of {', '.join(INSTANCE_CHOICES)}")
    roots_t = normalize_roots(stage, roots)
    sampled: list[Any] = []
    splined: list[Any] = []
    skipped: list[Skipped] = []
    proxies: list[tuple[Any, bool, int]] = []
    total = 0
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    for r in roots_t:
        for prim in Usd.PrimRange(stage.GetPrimAtPath(r), predicate):
            proxy = prim.IsInstanceProxy()
            for attr in prim.GetAttributes():
                n = 0
                if attr.HasSpline():
                    target = splined
                else:
                    n = attr.GetNumTimeSamples()
                    if n == 0:
                        if _blocked_samples(attr):
                            skipped.append(Skipped(str(attr.GetPath()), "blocked: a stronger layer blocks its value, so its time samples do not show"))
                        continue
                    target = sampled
                if proxy and instances == "prototype":
                    proxies.append((attr, target is splined, n))
                    continue
                if proxy:
                    skipped.append(Skipped(str(attr.GetPath()), _proxy_reason(prim)))
                    continue
                if attr.HasAuthoredConnections():
                    srcs = ", ".join(str(p) for p in attr.GetConnections()) or "a source"
                    skipped.append(Skipped(str(attr.GetPath()), f"connected to {srcs}: its value comes from there; retime the source"))
                    continue
                target.append(attr)
                total += n
    redirected, notes = _redirect_proxies(stage, proxies, skipped)
    total += sum(r.samples for r in redirected)
    if not sampled and not splined and not redirected:
        _refuse_empty(roots_t, skipped)

    notes += _shared_animation_notes(stage, sampled)
    return GroupAttributes(roots_t, tuple(sampled), tuple(splined), tuple(skipped), total, redirected, notes)


def _redirect_proxies(stage: Any, proxies: Sequence[tuple[Any, bool, int]], skipped: list[Skipped]) -> tuple[tuple[Any, ...], tuple[str, ...]]:
    """The prototype sources to retime for the attributes on instance proxies, and the notes naming every
    instance that changes; what cannot be redirected is added to ``skipped``."""
    if not proxies:
        return (), ()
    from usdretime.usd.instances import plan  # deferred: only a group with instances in it needs it

    pl = plan(stage, proxies)
    skipped.extend(pl.skipped)
    return pl.redirects, pl.warnings


def _shared_animation_notes(stage: Any, sampled: Sequence[Any]) -> tuple[str, ...]:
    """A note for each SkelAnimation in ``sampled`` that several skeletons share, naming every one (none
    when no attribute is a SkelAnimation's)."""
    if not any(may_be_animation(a.GetPrim()) for a in sampled):
        return ()
    from usdretime.usd.skel import shared_animation_notes  # deferred: pxr.UsdSkel only for a SkelAnimation

    return shared_animation_notes(stage, sampled)


def _refuse_empty(roots: Sequence[str], skipped: Sequence[Skipped]) -> NoReturn:
    """Refuse a group with nothing in it that can be retimed, naming the first animated attribute that cannot take an over."""
    why = f" ({len(skipped)} animated attribute(s) cannot take an over: {skipped[0].path} — {skipped[0].reason})" if skipped else ""
    raise InputError(
        f"group {', '.join(roots)}: nothing in it can be retimed (no time samples or splines){why}; "
        "choose a --group that holds the animation"
    )


def _proxy_reason(prim: Any) -> str:
    """Why an instance proxy is skipped, naming its instance and prototype."""
    inst = prim
    while inst and not inst.IsInstance():
        inst = inst.GetParent()
    where = f" of {inst.GetPath()}" if inst else ""
    return (
        f"inside instance{where} (instance proxies cannot take an over); its prototype is shared by every "
        "instance — make the instance editable (instanceable = false) to retime it on its own"
    )
