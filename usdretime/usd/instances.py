"""``--instances prototype``: retime what an instance's prototype is made from, at its source.

An instance proxy cannot take an over, but the prim its instance references (or inherits, or
specializes) can — when that prim is in the composed root's own layer stack (an internal
reference such as ``</Prototypes/Tree>``): an over at the source path in the pass retimes every
instance made from it. The source's time is not the stage's: the arc's layer offset O maps
source time to stage time, so a sample at stage time t goes to source time O⁻¹(W(t)).

What cannot be done this way is refused, one line per prototype source, and skipped:

- the source is in another layer stack (a referenced asset file, one of the user's layers);
- instances of one source sit at different layer offsets (one over cannot give each of them W);
- the arc is not a reference, payload, inherit or specialize (a variant, say), or instances nest;
- a spline under a source with a non-identity offset (its knots would need an offset remap).
"""

from __future__ import annotations

from typing import Any, Sequence

from usdretime.frozen import frozen_dataclass
from usdretime.usd.choices import INSTANCE_CHOICES as INSTANCE_CHOICES  # its home is import-free, for the CLI's parser
from usdretime.usd.skipped import Skipped



@frozen_dataclass(eq=False)
class Redirect:
    """One source attribute to write: read ``attr`` (an instance proxy's, stage time), write the
    warped samples at ``path`` in the pass at source time ``offset⁻¹(W(t))``."""

    attr: Any  # Usd.Attribute on an instance proxy (what is read)
    path: Any  # Sdf.Path of the source attribute (where the over goes)
    offset: Any  # Sdf.LayerOffset: source time -> stage time
    spline: bool
    samples: int


@frozen_dataclass
class Plan:
    redirects: tuple[Redirect, ...]
    skipped: tuple[Skipped, ...]
    warnings: tuple[str, ...]


def _instance_of(prim: Any) -> tuple[Any, int]:
    """The nearest instance at or above ``prim`` and how many instances enclose it."""
    inst, depth, p = None, 0, prim
    while p and not p.IsPseudoRoot():
        if p.IsInstance():
            depth += 1
            inst = inst or p
        p = p.GetParent()
    return inst, depth


def _arc_node(attr: Any) -> Any:
    """The node directly under the root of the prim index the attribute's value resolves in."""
    node = attr.GetResolveInfo().GetNode()
    if not node:
        return None
    while node.parent and node.parent.parent:
        node = node.parent
    return node if node.parent else None


def _same_stack(a: Any, b: Any) -> bool:
    return a.identifier == b.identifier


def _fmt_offset(off: Any) -> str:
    return "no offset" if off.IsIdentity() else f"offset {off.offset:g}, scale {off.scale:g}"


def _layer_name(node: Any) -> str:
    lyr = node.layerStack.identifier.rootLayer
    return lyr.realPath or lyr.identifier


def _instances_of_sources(stage: Any, root_stack: Any) -> dict[str, list[tuple[str, Any]]]:
    """Every instance on the stage whose prim has a direct arc to a prim in the root layer stack:
    source prim path -> [(instance path, layer offset)]."""
    out: dict[str, list[tuple[str, Any]]] = {}
    for proto in stage.GetPrototypes():
        for inst in proto.GetInstances():
            for child in inst.GetPrimIndex().rootNode.children:
                if _same_stack(child.layerStack, root_stack):
                    out.setdefault(str(child.path), []).append((str(inst.GetPath()), child.mapToRoot.timeOffset))
    return out


def _by_source(proxies: Sequence[tuple[Any, bool, int]], arcs: tuple[Any, ...]) -> dict[tuple[str, str], dict[str, Any]]:
    """``proxies`` grouped by source prim (the prim the instance's arc, one of ``arcs``, targets), one entry per
    prototype source: why it cannot be retimed there (None when it may be), its attributes, instances and arc node."""
    by_source: dict[tuple[str, str], dict[str, Any]] = {}
    for attr, spline, n in proxies:
        prim = attr.GetPrim()
        inst, depth = _instance_of(prim)
        node = _arc_node(attr)
        why = None
        if inst is None or node is None:
            why = "its value does not come through the instance's arc"
        elif depth > 1:
            why = "it is inside nested instances"
        elif node.arcType not in arcs or node.path.ContainsPrimVariantSelection():
            arc = node.arcType.displayName if hasattr(node.arcType, "displayName") else node.arcType
            why = f"its value comes through a {arc} arc, not a reference, payload, inherit or specialize"
        if why is not None:
            key = (str(inst.GetPath()) if inst else str(prim.GetPath()), "")
            e = by_source.setdefault(key, {"why": why, "attrs": [], "instances": set(), "node": node})
            e["attrs"].append((attr, spline, n, None))
            if inst:
                e["instances"].add(str(inst.GetPath()))
            continue
        inst_path = inst.GetPath()
        # the node is in the prim index of the prototype's source instance (maybe another instance):
        # the source root is the node's path less the proxy's depth below its instance
        src_root = node.path
        for _ in range(prim.GetPath().pathElementCount - inst_path.pathElementCount):
            src_root = src_root.GetParentPath()
        key = (str(src_root), _layer_name(node))
        e = by_source.setdefault(key, {"why": None, "attrs": [], "instances": set(), "node": node})
        e["attrs"].append((attr, spline, n, node))
        e["instances"].add(str(inst_path))
    return by_source


def plan(stage: Any, proxies: Sequence[tuple[Any, bool, int]]) -> Plan:
    """What to write for ``proxies`` (``(attr, is_spline, samples)`` on instance proxies)."""
    from pxr import Pcp  # deferred: --help imports this module for INSTANCE_CHOICES and must load no pxr

    arcs = (Pcp.ArcTypeReference, Pcp.ArcTypePayload, Pcp.ArcTypeInherit, Pcp.ArcTypeSpecialize)
    by_source = _by_source(proxies, arcs)

    redirects: list[Redirect] = []
    skipped: list[Skipped] = []
    warnings: list[str] = []
    users: dict[str, list[tuple[str, Any]]] | None = None
    for (src, layer_name), e in by_source.items():
        attrs = e["attrs"]
        insts = sorted(e["instances"])
        node = e["node"]
        why = e["why"]
        if why is None:
            root_node = node.parent
            if not _same_stack(node.layerStack, root_node.layerStack):
                why = (
                    f"it is in {layer_name}, a layer of yours outside the root's own layer stack, "
                    "and usdretime never writes your layers; set instanceable = false on the instance(s) to retime "
                    "them on their own, or retime that asset itself"
                )
            else:
                if users is None:
                    users = _instances_of_sources(stage, root_node.layerStack)
                sharing = users.get(src, [(p, node.mapToRoot.timeOffset) for p in insts])
                offsets = {(o.offset, o.scale) for _, o in sharing}
                if len(offsets) > 1:
                    listed = ", ".join(f"{p} ({_fmt_offset(o)})" for p, o in sorted(sharing, key=lambda x: x[0]))
                    why = (
                        f"it is shared by instances at different layer offsets ({listed}): one over "
                        "cannot give each of them the new timing; set instanceable = false on them to retime them on their own"
                    )
                else:
                    off = node.mapToRoot.timeOffset
                    if off.scale <= 0:
                        why = f"it is referenced with a non-positive time scale ({off.scale:g})"
                    elif not off.IsIdentity() and any(s for _, s, _, _ in attrs):
                        why = (
                            f"it holds splines and is referenced with {_fmt_offset(off)}; "
                            "splines through a layer offset are not retimed at the source yet — set instanceable = false"
                        )
                    else:
                        everyone = sorted({p for p, _ in sharing} | set(insts))
                        seen: set[str] = set()
                        n_attrs = 0
                        for attr, spline, n, nd in attrs:
                            path = nd.path.AppendProperty(attr.GetName())
                            if str(path) in seen:  # another instance of the same source: written once
                                continue
                            seen.add(str(path))
                            redirects.append(Redirect(attr, path, nd.mapToRoot.timeOffset, spline, n))
                            n_attrs += 1
                        outside = [p for p in everyone if p not in insts]
                        extra = f" (also outside the group: {', '.join(outside)})" if outside else ""
                        warnings.append(
                            f"retimed the prototype source {src} ({n_attrs} attribute(s), {_fmt_offset(off)}), so every "
                            f"instance of it takes the new timing: {', '.join(everyone)}{extra}"
                        )
                        continue
        skipped.append(Skipped(
            src,
            f"prototype source of {', '.join(insts) or src} ({len(attrs)} animated attribute(s)), left as it is: {why}",
        ))
    return Plan(tuple(redirects), tuple(skipped), tuple(warnings))
