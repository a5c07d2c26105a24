"""Characters built with UsdSkel: a joint's world path, a skinned vertex's path, and the character's group.

A UsdSkel character moves through its bound ``SkelAnimation`` (``translations``, ``rotations``, ``scales``,
``blendShapeWeights``), not through xformOps, so a Skeleton target is acted out at one of its joints:

- a joint's world path is UsdSkel's skel-space joint transform (``SkeletonQuery.ComputeJointSkelTransforms``)
  times the skeleton's local-to-world (animated ancestors included); its key times are the bound
  animation's joint-transform samples plus the xformOp keys of the skeleton and its ancestors;
- a vertex of a skinned mesh (``--point N``) is skinned the way UsdSkel does it: blend shapes first
  (``BlendShapeQuery.ComputeDeformedPoints``), then ``SkinningQuery.ComputeSkinnedPoints`` with the
  skeleton's skinning transforms, then the skeleton's local-to-world;
- the default group is the whole character: its SkelRoot (or the highest animated ancestor of it), the
  bound animation wherever it lives (often a sibling ``Animations`` scope), resolved through inheritance, and
  the SkelRoot of every other skeleton that animation drives.

pxr is imported at the top: usdretime.usd.targets and usdretime.usd.group import this module only when a
target or group touches a skeleton.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from pxr import Usd, UsdGeom, UsdSkel, Vt

from usdretime.frozen import frozen_dataclass
from usdretime.errors import PrimError, UsageError
from usdretime.usd.motion import MotionPath, dense_times, key_times_of, xform_attributes
from usdretime.usd.paths import roots_containing
from usdretime.usd.stage import get_prim
from dataclasses import replace

JOINTS_LISTED = 200  # a refusal lists at most this many joints (a one-line message stays readable)


@frozen_dataclass(eq=False)
class Rig:
    """A skeleton as UsdSkel resolves it: its query (joints, bound animation) and the prims around it."""

    skeleton: Any  # Usd.Prim of the Skeleton
    query: Any  # UsdSkel.SkeletonQuery
    joints: tuple[str, ...]  # the skeleton's joint paths, in its order
    animation: Any  # Usd.Prim of the bound SkelAnimation, or None
    skel_root: Any  # Usd.Prim of the nearest SkelRoot ancestor, or None
    cache: Any  # the UsdSkel.Cache the query came from (skinning queries share it)

    @property
    def path(self) -> str:
        """The skeleton's prim path."""
        return str(self.skeleton.GetPath())


def is_skeleton(prim: Any) -> bool:
    """Whether ``prim`` is a UsdSkel Skeleton."""
    return bool(prim) and prim.IsA(UsdSkel.Skeleton)


def skel_root_of(prim: Any) -> Any:
    """The nearest SkelRoot at or above ``prim`` (None when there is none)."""
    p = prim
    while p and not p.IsPseudoRoot():
        if p.IsA(UsdSkel.Root):
            return p
        p = p.GetParent()
    return None


def _cache_for(prim: Any) -> Any:
    """A UsdSkel.Cache populated for the SkelRoot above ``prim`` (a skeleton outside any SkelRoot needs none)."""
    cache = UsdSkel.Cache()
    root = skel_root_of(prim)
    if root is not None:
        cache.Populate(UsdSkel.Root(root), Usd.TraverseInstanceProxies())
    return cache


def _join(names: Sequence[str]) -> str:
    shown = ", ".join(names[:JOINTS_LISTED])
    return shown + (f", ... ({len(names) - JOINTS_LISTED} more)" if len(names) > JOINTS_LISTED else "")


def rig(stage: Any, skel_path: str) -> Rig:
    """The Skeleton at ``skel_path`` resolved by UsdSkel (its animation through ``skel:animationSource``, inherited)."""
    prim = get_prim(stage, skel_path, "target")
    if not is_skeleton(prim):
        raise UsageError(
            f"--joint goes with a Skeleton target; {skel_path} is a {prim.GetTypeName() or 'typeless prim'}"
        )
    cache = _cache_for(prim)
    query = cache.GetSkelQuery(UsdSkel.Skeleton(prim))
    if not query:
        raise PrimError(f"target {skel_path}: UsdSkel cannot read this skeleton (check its joints and restTransforms)")
    joints = tuple(str(j) for j in query.GetJointOrder())
    anim_q = query.GetAnimQuery()
    anim = anim_q.GetPrim() if anim_q else None
    return Rig(prim, query, joints, anim, skel_root_of(prim), cache)


def resolve_joint(r: Rig, name: str) -> int:
    """The index of joint ``name``: its path as in the skeleton's ``joints``, or its last element where unique."""
    if name in r.joints:
        return r.joints.index(name)
    tail = [i for i, j in enumerate(r.joints) if j.rsplit("/", 1)[-1] == name]
    if len(tail) == 1:
        return tail[0]
    if len(tail) > 1:
        raise UsageError(
            f"--joint {name}: {len(tail)} joints of {r.path} end in {name!r} ({_join([r.joints[i] for i in tail])}); "
            "write the joint's whole path"
        )
    raise UsageError(f"--joint {name}: {r.path} has no such joint; its joints are {_join(list(r.joints))}")


def joint_key_times(r: Rig) -> np.ndarray:
    """The bound animation's joint-transform samples plus the xformOp keys of the skeleton and its ancestors."""
    keys = set(key_times_of(xform_attributes(r.skeleton)).tolist())
    anim_q = r.query.GetAnimQuery()
    if anim_q:
        keys.update(float(t) for t in anim_q.GetJointTransformTimeSamples())
    return np.array(sorted(keys), dtype=np.float64)


def _check_keys(r: Rig, keys: np.ndarray, what: str) -> None:
    if len(keys) >= 2:
        return
    if r.animation is None:
        why = "has no SkelAnimation bound (skel:animationSource on it or an ancestor) and no animated transform"
    else:
        why = f"its animation {r.animation.GetPath()} and its transform have {len(keys)} key(s)"
    raise PrimError(f"target {what}: the skeleton {why}; nothing to retime. Its joints are {_join(list(r.joints))}")


def local_to_world(prim: Any, times: np.ndarray) -> np.ndarray:
    """``prim``'s local-to-world matrix at each time (n, 4, 4); evaluated once when nothing above it moves."""
    cache = UsdGeom.XformCache()
    if len(key_times_of(xform_attributes(prim))) == 0:
        cache.SetTime(float(times[0]))
        m = np.array(cache.GetLocalToWorldTransform(prim), dtype=np.float64).reshape(4, 4)
        return np.broadcast_to(m, (len(times), 4, 4))
    out = np.empty((len(times), 4, 4), dtype=np.float64)
    for i, t in enumerate(times.tolist()):
        cache.SetTime(t)
        out[i] = np.array(cache.GetLocalToWorldTransform(prim), dtype=np.float64).reshape(4, 4)
    return out


def joint_world_positions(r: Rig, times: np.ndarray, joints: Sequence[int] | None = None) -> np.ndarray:
    """World positions (n, J, 3) of ``joints`` (default all) at ``times``: one SkeletonQuery, a loop over
    times of ``ComputeJointSkelTransforms``, and numpy for skel space to world (USD's row vectors)."""
    sel = np.arange(len(r.joints)) if joints is None else np.asarray(joints, dtype=np.intp)
    origins = np.empty((len(times), len(sel), 4), dtype=np.float64)
    compute = r.query.ComputeJointSkelTransforms
    for i, t in enumerate(times.tolist()):
        origins[i] = np.asarray(compute(Usd.TimeCode(t)))[sel, 3, :]  # each joint's origin: row 3
    world = np.matmul(origins, local_to_world(r.skeleton, times))
    return world[..., :3] / world[..., 3:4]


def _finite(pos: np.ndarray, times: np.ndarray, what: str) -> None:
    bad = ~np.all(np.isfinite(pos.reshape(len(times), -1)), axis=1)
    if bad.any():
        raise PrimError(f"target {what}: its world position at time {times[bad][0]:g} is not finite")


def joint_path(stage: Any, skel_path: str, joint: str, *, subdivisions: int = 8) -> MotionPath:
    """The world path of ``joint`` of the Skeleton at ``skel_path`` (see the module doc)."""
    r = rig(stage, skel_path)
    j = resolve_joint(r, joint)
    what = f"{r.path} --joint {r.joints[j]}"
    keys = joint_key_times(r)
    _check_keys(r, keys, what)
    times, key_index = dense_times(keys, subdivisions)
    pos = joint_world_positions(r, times, [j])[:, 0, :]
    _finite(pos, times, what)
    return MotionPath(r.path, keys, pos[key_index].copy(), times, pos, key_index)


def joint_travel(stage: Any, skel_path: str, view: Any, *, subdivisions: int = 8) -> list[tuple[str, float]]:
    """Every joint with the length of its world path in ``view`` (view units), in the skeleton's order."""
    r = rig(stage, skel_path)
    keys = joint_key_times(r)
    _check_keys(r, keys, r.path)
    times, _ = dense_times(keys, subdivisions)
    pos = joint_world_positions(r, times)
    _finite(pos, times, r.path)
    out = []
    for j, name in enumerate(r.joints):
        xy = view.project(pos[:, j, :])
        out.append((name, float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))))
    return out


def farthest_joint(stage: Any, skel_path: str, view: Any) -> tuple[str, float]:
    """The joint that travels farthest in ``view`` (the first such in the skeleton's order) and how far."""
    travel = joint_travel(stage, skel_path, view)
    best = max(range(len(travel)), key=lambda i: (travel[i][1], -i))
    return travel[best]


# --- skinned meshes ---------------------------------------------------------------------------------


@frozen_dataclass(eq=False)
class Skin:
    """A skinned prim with the skeleton that deforms it (UsdSkel's skinning query, blend shapes)."""

    prim: Any
    rig: Rig
    skinning: Any  # UsdSkel.SkinningQuery
    blend: Any  # UsdSkel.BlendShapeQuery, or None when it has no blend shapes


def skin_of(stage: Any, prim_path: str) -> Skin | None:
    """The skin of the prim at ``prim_path`` when a Skeleton deforms it (through an inherited ``skel:skeleton``)."""
    prim = get_prim(stage, prim_path, "target")
    root = skel_root_of(prim)
    if root is None or not prim.IsA(UsdGeom.PointBased):
        return None
    cache = _cache_for(prim)
    for binding in cache.ComputeSkelBindings(UsdSkel.Root(root), Usd.TraverseInstanceProxies()):
        for sq in binding.GetSkinningTargets():
            if sq.GetPrim().GetPath() == prim.GetPath() and sq.HasJointInfluences():
                skel = binding.GetSkeleton().GetPrim()
                query = cache.GetSkelQuery(binding.GetSkeleton())
                anim_q = query.GetAnimQuery()
                r = Rig(skel, query, tuple(str(j) for j in query.GetJointOrder()), anim_q.GetPrim() if anim_q else None, root, cache)
                blend = UsdSkel.BlendShapeQuery(UsdSkel.BindingAPI(prim)) if sq.HasBlendShapes() else None
                return Skin(prim, r, sq, blend)
    return None


def skin_key_times(s: Skin) -> np.ndarray:
    """Keys of a skinned prim: the skeleton's (animation and transform), its blend-shape weights', its points'."""
    keys = set(joint_key_times(s.rig).tolist())
    anim_q = s.rig.query.GetAnimQuery()
    if s.blend is not None and anim_q:
        keys.update(float(t) for t in anim_q.GetBlendShapeWeightTimeSamples())
    keys.update(float(t) for t in s.skinning.GetTimeSamples())
    keys.update(float(t) for t in UsdGeom.PointBased(s.prim).GetPointsAttr().GetTimeSamples())
    return np.array(sorted(keys), dtype=np.float64)


def skinned_points(s: Skin, times: np.ndarray) -> np.ndarray:
    """World positions (n, P, 3) of the skinned prim's points: blend shapes, then skinning (as UsdSkel
    orders them, e.g. in ``UsdSkelBakeSkinning``), then the skeleton's local-to-world."""

    pts_attr = UsdGeom.PointBased(s.prim).GetPointsAttr()
    anim_q = s.rig.query.GetAnimQuery()
    mapper = s.skinning.GetBlendShapeMapper()
    offsets = indices = None
    if s.blend is not None:
        indices, offsets = s.blend.ComputeBlendShapePointIndices(), s.blend.ComputeSubShapePointOffsets()
    frames = []
    for t in times.tolist():
        tc = Usd.TimeCode(t)
        pts = Vt.Vec3fArray(pts_attr.Get(tc))
        if s.blend is not None and anim_q:
            weights = anim_q.ComputeBlendShapeWeights(tc)
            if mapper and not mapper.IsIdentity():  # the animation's blend-shape order to the mesh's (unbound: 0)
                weights = mapper.Remap(weights)
            sub_w, bs_i, sub_i = s.blend.ComputeSubShapeWeights(weights)
            s.blend.ComputeDeformedPoints(sub_w, bs_i, sub_i, indices, offsets, pts)
        xforms = s.rig.query.ComputeSkinningTransforms(tc)
        if s.skinning.IsRigidlyDeformed():
            m = np.array(s.skinning.ComputeSkinnedTransform(xforms, tc), dtype=np.float64).reshape(4, 4)
            p = np.c_[np.asarray(pts, dtype=np.float64), np.ones(len(pts))] @ m
        else:
            if not s.skinning.ComputeSkinnedPoints(xforms, pts, tc):
                raise PrimError(f"target {s.prim.GetPath()}: UsdSkel cannot skin it at time {t:g} (check its jointIndices and jointWeights)")
            p = np.c_[np.asarray(pts, dtype=np.float64), np.ones(len(pts))]
        frames.append(p)
    homog = np.stack(frames)  # (n, P, 4) in skel space
    world = np.matmul(homog, local_to_world(s.rig.skeleton, times))
    return world[..., :3] / world[..., 3:4]


def skinned_point_path(stage: Any, s: Skin, index: int, *, subdivisions: int = 8) -> MotionPath:
    """The world path of vertex ``index`` of a skinned prim (blend shapes applied before skinning)."""
    path = str(s.prim.GetPath())
    what = f"{path} --point {index}"
    n = len(UsdGeom.PointBased(s.prim).GetPointsAttr().Get() or [])
    if index >= n:
        raise PrimError(f"target {what}: out of range; the prim has {n} points (0..{n - 1})")
    keys = skin_key_times(s)
    _check_keys(s.rig, keys, what)
    times, key_index = dense_times(keys, subdivisions)
    pos = skinned_points(s, times)[:, index, :]
    _finite(pos, times, what)
    return MotionPath(path, keys, pos[key_index].copy(), times, pos, key_index)


# --- the character as a group -----------------------------------------------------------------------


def character_of(stage: Any, prim_path: str) -> Rig | None:
    """The rig a target belongs to: the Skeleton itself, or the skeleton that skins a prim (None otherwise)."""
    prim = get_prim(stage, prim_path, "target")
    if is_skeleton(prim):
        return rig(stage, prim_path)
    s = skin_of(stage, prim_path)
    return s.rig if s is not None else None


def character_group(stage: Any, prim_path: str, highest: Any) -> list[str] | None:
    """The default group of a skeleton or skinned target: the character (None when it is no character).

    Its SkelRoot (or ``highest(skel_root)``, the highest animated ancestor, when something above it moves),
    plus the bound SkelAnimation wherever it lives; usdretime.usd.group.normalize_roots drops nested roots."""
    r = character_of(stage, prim_path)
    if r is None:
        return None
    top = r.skel_root if r.skel_root is not None else r.skeleton
    roots = [str(highest(top).GetPath())]
    if r.animation is not None:
        roots.append(str(r.animation.GetPath()))
        roots += [str(highest(p).GetPath()) for p in driven_roots(stage, r)]
    return list(dict.fromkeys(roots))


def driven_roots(stage: Any, r: Rig) -> list[Any]:
    """The SkelRoot (or, outside any, the Skeleton) of every other skeleton that ``r``'s SkelAnimation drives: a second
    SkelRoot bound to the same clip (a glTF converter's prop beside the body) moves with it, and its skinned prims'
    own animation belongs to the same performance."""
    if r.animation is None:
        return []
    out = []
    for path in animation_users(stage).get(str(r.animation.GetPath()), []):
        skel = stage.GetPrimAtPath(path)
        if skel.GetPath() == r.skeleton.GetPath():
            continue
        root = skel_root_of(skel)
        out.append(root if root is not None else skel)
    return out


def left_behind(stage: Any, prim_path: str, roots: Sequence[str]) -> str | None:
    """One warning naming what a character target's animation drives outside ``roots`` (None when nothing is): the
    SkelAnimation itself, and the SkelRoots of the other skeletons it drives that hold animation of their own."""
    r = character_of(stage, prim_path)
    if r is None or r.animation is None:
        return None
    anim = str(r.animation.GetPath())
    behind = [] if roots_containing(anim, roots) else [f"{anim} (its SkelAnimation)"]
    for root in driven_roots(stage, r):
        path = str(root.GetPath())
        if roots_containing(path, roots) or not _holds_animation(root):
            continue
        behind.append(f"{path} (driven by {anim} too)")
    if not behind:
        return None
    return (f"the group leaves out {', '.join(behind)}: what the character's animation drives there keeps the old "
            "timing while the rest changes; add it with --group, or leave --group out for the whole character")


def _holds_animation(prim: Any) -> bool:
    """Whether any attribute at or under ``prim`` has time samples or a spline."""
    for p in Usd.PrimRange(prim, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)):
        if any(a.HasSpline() or a.GetNumTimeSamples() for a in p.GetAttributes()):
            return True
    return False


def animation_users(stage: Any) -> dict[str, list[str]]:
    """Every SkelAnimation bound on the stage -> the skeletons it drives (resolved through inheritance)."""
    users: dict[str, list[str]] = {}
    caches: dict[str, Any] = {}
    for prim in stage.Traverse(Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if not is_skeleton(prim):
            continue
        root = skel_root_of(prim)
        key = str(root.GetPath()) if root is not None else ""
        if key not in caches:
            caches[key] = _cache_for(prim)
        q = caches[key].GetSkelQuery(UsdSkel.Skeleton(prim))
        anim_q = q.GetAnimQuery() if q else None
        if anim_q:
            users.setdefault(str(anim_q.GetPrim().GetPath()), []).append(str(prim.GetPath()))
    return users


def shared_animation_notes(stage: Any, attributes: Sequence[Any]) -> tuple[str, ...]:
    """A warning for each retimed SkelAnimation that several skeletons share, naming every one that changes."""
    anims = sorted({str(a.GetPrim().GetPath()) for a in attributes if a.GetPrim().IsA(UsdSkel.Animation)})
    if not anims:
        return ()
    users = animation_users(stage)
    out = []
    for a in anims:
        skels = sorted(users.get(a, []))
        if len(skels) > 1:
            out.append(
                f"the SkelAnimation {a} is shared by {len(skels)} skeletons; it is retimed once, which changes "
                f"every one of them: {', '.join(skels)}"
            )
    return tuple(out)


# --- the target hook --------------------------------------------------------------------------------


def skel_motion(stage: Any, spec: Any, view: Any) -> tuple[MotionPath, Any, tuple[str, ...]] | None:
    """The path of a Skeleton target (``spec.joint``, else the joint that travels farthest in ``view``) or of a
    skinned vertex (``spec.point`` on a skinned prim), the target with its joint filled in, and what to tell the
    user; None when the target is neither (usdretime.usd.targets.target_motion goes on as before)."""

    prim = get_prim(stage, spec.prim, "target")
    if spec.joint is not None or is_skeleton(prim):
        said: tuple[str, ...] = ()
        if spec.joint is None:
            joint, far = farthest_joint(stage, spec.prim, view)
            said = (
                f"target {spec.prim}: no --joint given; acting out {joint}, the joint that travels farthest in the "
                f"{view.name} view ({far:.3g}); choose another with --joint (usdretime peaks --target {spec.prim} lists them)",
            )
        else:
            r = rig(stage, spec.prim)
            joint = r.joints[resolve_joint(r, spec.joint)]  # as the skeleton names it: the pass records that
        spec = replace(spec, joint=joint)
        return joint_path(stage, spec.prim, joint), spec, said
    if spec.point is not None:
        s = skin_of(stage, spec.prim)
        if s is not None:
            return skinned_point_path(stage, s, spec.point), spec, ()
    return None
