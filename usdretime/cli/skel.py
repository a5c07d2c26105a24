"""``usdretime peaks --target SKELETON`` without ``--joint``: the joints, and how far each travels in the view."""

from __future__ import annotations

import argparse
import json
from typing import Any


def print_joints(stage: Any, args: argparse.Namespace, sketch_view: Any) -> bool:
    """Print the Skeleton target's joints with their travel in the view (``--json`` as JSON); False when the
    target is no Skeleton (``peaks`` goes on as before)."""
    from usdretime.usd.skel import farthest_joint, is_skeleton, joint_travel, rig  # deferred: loads pxr, which --help must not
    from usdretime.usd.views import VALUE, resolve_view  # deferred: loads pxr, which --help must not

    if not isinstance(args.target, str) or "." in args.target.rsplit("/", 1)[-1]:
        return False
    prim = stage.GetPrimAtPath(args.target) if args.target.startswith("/") else None
    if not prim or not is_skeleton(prim):
        return False
    view = resolve_view(stage, args.view if args.view is not None else (sketch_view if sketch_view not in (None, VALUE) else "front"))
    r = rig(stage, args.target)
    travel = joint_travel(stage, args.target, view)
    best, _ = farthest_joint(stage, args.target, view)
    anim = str(r.animation.GetPath()) if r.animation is not None else None
    if args.json:
        doc = {"target": r.path, "view": view.spec(), "animation": anim, "farthest": best,
               "joints": [{"joint": j, "travel": d} for j, d in travel]}
        print(json.dumps(doc, indent=2))
        return True
    print(f"target {r.path} is a Skeleton with {len(r.joints)} joint(s), animated by {anim or 'no SkelAnimation'}; "
          f"how far each joint travels in view {view.name}:")
    width = max(len(j) for j, _ in travel)
    print(f"  #  {'joint':<{width}}  travel")
    for i, (j, d) in enumerate(travel):
        print(f"{i:>3}  {j:<{width}}  {d:.3f}{'  <- farthest' if j == best else ''}")
    print(f"retime without --joint acts out {best}; peaks --joint JOINT shows a joint's features")
    return True
