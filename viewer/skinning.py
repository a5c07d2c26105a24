"""Skinned meshes drawn as UsdSkel deforms them: linear blend skinning of each bound mesh's points by UsdSkel's own
``UsdSkelSkinningQuery.ComputeSkinnedPoints``, at the time shown, uploaded over the mesh's vertex buffer.

UsdSkel's computation rather than a vertex shader: it is the reference (joint influences and their order, the
geomBindTransform, constant or vertex weights), it runs in C++ in well under a millisecond for the characters the
viewer shows (the built-in skinned walk: 44 points), and the GL side keeps one plain shader for every gprim. The
skinned points are in the skeleton's space, so the mesh is drawn with the skeleton's local-to-world (UsdSkel's
rule: a skinned gprim's own transform does not apply). Blend shapes are not applied.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from usdretime.viewer import geometry as g


def _in_skel_root(stage: Any, path: str) -> bool:
    prim = stage.GetPrimAtPath(path)
    while prim and not prim.IsPseudoRoot():
        if prim.GetTypeName() == "SkelRoot":
            return True
        prim = prim.GetParent()
    return False


class Skinning:
    """The scene's skinned meshes (by their index in ``meshes``) and how to deform each at a time."""

    def __init__(self, stage: Any, meshes: Sequence[Any]) -> None:
        self.items: list[tuple[int, Any, Any, Any, np.ndarray]] = []  # (mesh index, skinning query, skel query, mesh, soup)
        self._at: tuple[float, list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]] | None = None
        candidates = [i for i, m in enumerate(meshes) if _in_skel_root(stage, m.path)]
        if not candidates:
            return  # no UsdSkel import for a shot without characters
        from pxr import Usd, UsdGeom, UsdSkel

        cache = UsdSkel.Cache()
        for prim in stage.Traverse():
            if prim.GetTypeName() == "SkelRoot":
                cache.Populate(UsdSkel.Root(prim), Usd.PrimDefaultPredicate)
        for i in candidates:
            prim = stage.GetPrimAtPath(meshes[i].path)
            if prim.GetTypeName() != "Mesh":
                continue
            sq = cache.GetSkinningQuery(prim)
            skel = UsdSkel.BindingAPI(prim).GetInheritedSkeleton()
            if not sq or not sq.HasJointInfluences() or not skel:
                continue
            mesh = UsdGeom.Mesh(prim)
            pts = mesh.GetPointsAttr().Get()
            soup = g.triangle_points(list(mesh.GetFaceVertexCountsAttr().Get()), list(mesh.GetFaceVertexIndicesAttr().Get()), len(pts))
            if len(soup) != len(meshes[i].positions):
                continue  # not the tessellation drawn: leave it as it is
            self.items.append((i, sq, cache.GetSkelQuery(skel), mesh, soup))

    def at(self, time: float) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """(mesh index, triangle positions, flat normals, skeleton's local-to-world) of every skinned mesh at ``time``."""
        if self._at is not None and self._at[0] == time:
            return self._at[1]
        from pxr import UsdGeom

        out = []
        for i, sq, skq, mesh, soup in self.items:
            xforms = skq.ComputeSkinningTransforms(time)
            pts = mesh.GetPointsAttr().Get(time)
            if xforms is None or pts is None or not sq.ComputeSkinnedPoints(xforms, pts, time):
                continue
            tri = np.asarray(pts, dtype=np.float64)[soup]
            world = np.array(UsdGeom.Xformable(skq.GetPrim()).ComputeLocalToWorldTransform(time), dtype=np.float64)
            out.append((i, tri.astype(np.float32), g.flat_normals(tri).astype(np.float32), world))
        self._at = (time, out)
        return out
