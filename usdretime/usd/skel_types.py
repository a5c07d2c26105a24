"""Which prims can belong to a UsdSkel character, asked through the schemas' Tf types by name.

``pxr.UsdSkel`` costs ~10 ms to import (with usdretime.usd.skel, ~14 ms), at every retime of a shot that
has no skeleton at all; the plugin registry knows the schema types without that module, so the group and
target code ask here first and load usdretime.usd.skel only for a prim that can be part of a character.
Should a type be unknown (a usd-core without UsdSkel), every prim is answered "maybe", so
usdretime.usd.skel itself decides as before and nothing is silently left out.
"""

from __future__ import annotations

from functools import cache
from typing import Any

from pxr import Tf


@cache
def _type(name: str) -> Any:
    t = Tf.Type.FindByName(name)
    return None if t.isUnknown else t


def _is_a(prim: Any, name: str) -> bool:
    t = _type(name)
    return t is None or bool(prim.IsA(t))


def may_be_skeleton(prim: Any) -> bool:
    """Whether ``prim`` can be a Skeleton (usdretime.usd.skel.is_skeleton says for sure)."""
    return bool(prim) and _is_a(prim, "UsdSkelSkeleton")


def is_skeleton(prim: Any) -> bool:
    """usdretime.usd.skel.is_skeleton, with pxr.UsdSkel loaded only for a prim that can be a Skeleton."""
    if not may_be_skeleton(prim):
        return False
    from usdretime.usd import skel  # deferred: see the module's docstring

    return skel.is_skeleton(prim)


def may_be_character(prim: Any) -> bool:
    """Whether ``prim`` is a Skeleton or sits under a SkelRoot: only those can be (part of) a character
    (usdretime.usd.skel.character_of, skin_of)."""
    if not prim:
        return False
    if may_be_skeleton(prim):
        return True
    p = prim
    while p and not p.IsPseudoRoot():
        if _is_a(p, "UsdSkelRoot"):
            return True
        p = p.GetParent()
    return False


def may_be_animation(prim: Any) -> bool:
    """Whether ``prim`` is a SkelAnimation (usdretime.usd.skel.shared_animation_notes)."""
    return bool(prim) and _is_a(prim, "UsdSkelAnimation")
