"""Vertex builders: numpy in, numpy out, no GL (vispy's way) — the renderers only upload what these make.

Two kinds of geometry:

* **Scene meshes**: UsdGeom gprims (Mesh, Sphere, Cube, Cylinder, Cone, Capsule) tessellated once in
  their local space (``MeshData``), drawn with a per-frame world matrix from ``world_matrices``.
* **Overlays** in window pixels (origin bottom-left, y up): the motion path, key dots, feature markers
  with numbers, the stroke (width from pressure), pair lines and the timing chart. Every builder
  returns float32 rows ``(x, y, r, g, b, a)``, three rows a triangle, so one program draws them all.
"""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass

Color = tuple[float, float, float, float]
OVERLAY_STRIDE = 6  # floats per overlay vertex: x, y, r, g, b, a
EMPTY = np.zeros((0, OVERLAY_STRIDE), dtype=np.float32)

GPRIMS = ("Mesh", "Sphere", "Cube", "Cylinder", "Cone", "Capsule")


# --------------------------------------------------------------------------- scene meshes
@frozen_dataclass(eq=False)
class MeshData:
    """One gprim's triangles in its local space: positions and flat normals (n, 3) float32, and its colour."""

    path: str
    positions: np.ndarray
    normals: np.ndarray
    color: tuple[float, float, float]


def flat_normals(tri: np.ndarray) -> np.ndarray:
    a, b, c = tri[0::3], tri[1::3], tri[2::3]
    n = np.cross(b - a, c - a)
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = n / np.where(ln < 1e-20, 1.0, ln)
    return np.repeat(n, 3, axis=0)


def _grid_triangles(verts: np.ndarray) -> np.ndarray:
    """Triangles of a (rows, cols, 3) grid of vertices, two per cell."""
    a = verts[:-1, :-1].reshape(-1, 3)
    b = verts[1:, :-1].reshape(-1, 3)
    c = verts[1:, 1:].reshape(-1, 3)
    d = verts[:-1, 1:].reshape(-1, 3)
    return np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 3)


def _axis_frame(axis: str) -> np.ndarray:
    """Rows mapping (x, y, z) with the shape's axis along local z onto the USD axis ``axis``."""
    return {"Z": np.eye(3), "X": np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]], float), "Y": np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float)}[axis]


def sphere_triangles(radius: float, rings: int = 16, segments: int = 24) -> np.ndarray:
    th = np.linspace(0, np.pi, rings + 1)[:, None]
    ph = np.linspace(0, 2 * np.pi, segments + 1)[None, :]
    v = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th) * np.ones_like(ph)], axis=-1) * radius
    return _grid_triangles(v)


def cube_triangles(size: float) -> np.ndarray:
    h = size / 2
    out = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, w = [(a) for a in range(3) if a != axis]
            quad = np.zeros((4, 3))
            quad[:, axis] = sign * h
            quad[:, u] = [-h, h, h, -h]
            quad[:, w] = [-h, -h, h, h]
            if sign < 0:
                quad = quad[::-1]
            out.append(quad[[0, 1, 2, 0, 2, 3]])
    return np.concatenate(out)


def revolve_triangles(profile: np.ndarray, segments: int = 24) -> np.ndarray:
    """Triangles of a surface of revolution about z from a (m, 2) profile of (radius, z)."""
    ph = np.linspace(0, 2 * np.pi, segments + 1)[None, :]
    r, z = profile[:, 0:1], profile[:, 1:2]
    v = np.stack([r * np.cos(ph), r * np.sin(ph), z * np.ones_like(ph)], axis=-1)
    return _grid_triangles(v)


def cylinder_profile(radius: float, height: float) -> np.ndarray:
    h = height / 2
    return np.array([[0, -h], [radius, -h], [radius, h], [0, h]], dtype=np.float64)


def cone_profile(radius: float, height: float) -> np.ndarray:
    h = height / 2
    return np.array([[0, -h], [radius, -h], [0, h]], dtype=np.float64)


def capsule_profile(radius: float, height: float, steps: int = 8) -> np.ndarray:
    h = height / 2
    a = np.linspace(-np.pi / 2, 0, steps + 1)
    bottom = np.column_stack([radius * np.cos(a), -h + radius * np.sin(a)])
    top = np.column_stack([radius * np.cos(a[::-1]), h - radius * np.sin(a[::-1])])
    return np.concatenate([bottom, top])


def mesh_triangles(points: np.ndarray, counts: Sequence[int], indices: Sequence[int]) -> np.ndarray:
    """Fan-triangulate a polygon mesh (faceVertexCounts / faceVertexIndices) into (n, 3) positions."""
    counts = np.asarray(counts, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    if counts.size == 0 or counts.sum() != indices.size:
        return np.zeros((0, 3))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    tris = []
    for k in range(3, int(counts.max()) + 1):
        sel = starts[counts >= k]
        if sel.size:
            tris.append(np.stack([indices[sel], indices[sel + k - 2], indices[sel + k - 1]], axis=1))
    if not tris:
        return np.zeros((0, 3))
    return np.asarray(points, dtype=np.float64)[np.concatenate(tris).reshape(-1)]


def triangle_points(counts: Sequence[int], indices: Sequence[int], n_points: int) -> np.ndarray:
    """The point index under each vertex of ``mesh_triangles``' triangles (so deformed points can be laid out the same)."""
    ids = np.repeat(np.arange(n_points, dtype=np.float64)[:, None], 3, axis=1)
    return mesh_triangles(ids, counts, indices)[:, 0].astype(np.int64)


def _color_of(gprim: Any) -> tuple[float, float, float]:
    try:
        c = gprim.GetDisplayColorAttr().Get()
        if c is not None and len(c):
            return (float(c[0][0]), float(c[0][1]), float(c[0][2]))
    except Exception:  # a malformed displayColor only loses its colour
        pass
    return (0.6, 0.6, 0.62)


def tessellate(prim: Any, time: float | None = None) -> MeshData | None:
    """Local-space triangles of one gprim (None for types the viewer does not draw)."""
    from pxr import Usd, UsdGeom

    tc = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    t = prim.GetTypeName()
    if t == "Mesh":
        m = UsdGeom.Mesh(prim)
        pts, cnt, idx = m.GetPointsAttr().Get(tc), m.GetFaceVertexCountsAttr().Get(tc), m.GetFaceVertexIndicesAttr().Get(tc)
        if pts is None or cnt is None or idx is None:
            return None
        tri = mesh_triangles(np.array(pts, dtype=np.float64), list(cnt), list(idx))
        gp = m
    elif t == "Sphere":
        gp = UsdGeom.Sphere(prim)
        tri = sphere_triangles(float(gp.GetRadiusAttr().Get(tc)))
    elif t == "Cube":
        gp = UsdGeom.Cube(prim)
        tri = cube_triangles(float(gp.GetSizeAttr().Get(tc)))
    elif t in ("Cylinder", "Cone", "Capsule"):
        gp = {"Cylinder": UsdGeom.Cylinder, "Cone": UsdGeom.Cone, "Capsule": UsdGeom.Capsule}[t](prim)
        r, h = float(gp.GetRadiusAttr().Get(tc)), float(gp.GetHeightAttr().Get(tc))
        prof = {"Cylinder": cylinder_profile, "Cone": cone_profile, "Capsule": capsule_profile}[t](r, h)
        tri = revolve_triangles(prof) @ _axis_frame(str(gp.GetAxisAttr().Get(tc)))
    else:
        return None
    if len(tri) == 0:
        return None
    pos = np.ascontiguousarray(tri, dtype=np.float32)
    return MeshData(str(prim.GetPath()), pos, flat_normals(pos.astype(np.float64)).astype(np.float32), _color_of(gp))


def scene_meshes(stage: Any) -> list[MeshData]:
    """Every drawable gprim on the stage (visible at the start, not a guide or proxy)."""
    from pxr import Usd, UsdGeom

    out = []
    for prim in stage.Traverse(Usd.TraverseInstanceProxies()):
        if prim.GetTypeName() not in GPRIMS:
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility() == UsdGeom.Tokens.invisible:
            continue
        if img.ComputePurpose() in (UsdGeom.Tokens.guide, UsdGeom.Tokens.proxy):
            continue
        md = tessellate(prim)
        if md is not None:
            out.append(md)
    return out


def world_matrices(stage: Any, paths: Iterable[str], time: float, cache: Any = None) -> np.ndarray:
    """Local-to-world matrices (n, 4, 4), row vectors, of the prims at ``time`` (one XformCache)."""
    from pxr import UsdGeom

    cache = cache or UsdGeom.XformCache()
    cache.SetTime(float(time))
    mats = [np.array(cache.GetLocalToWorldTransform(stage.GetPrimAtPath(p)), dtype=np.float64) for p in paths]
    return np.array(mats).reshape(-1, 4, 4)


def scene_bounds(meshes: Sequence[MeshData], matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World bounding box of the meshes under ``matrices``."""
    if not meshes:
        return np.zeros(3), np.ones(3)
    pts = [m.positions.astype(np.float64) @ w[:3, :3] + w[3, :3] for m, w in zip(meshes, matrices)]
    allp = np.concatenate(pts)
    return allp.min(axis=0), allp.max(axis=0)


def pick_mesh(meshes: Sequence[MeshData], matrices: np.ndarray, mvp: np.ndarray, px: Sequence[float], size: tuple[int, int]) -> str | None:
    """The path of the nearest mesh under pixel ``px`` (y up), or None: a numpy ray test in screen space."""
    from usdretime.viewer.camera import to_pixels

    best, best_z = None, np.inf
    q = np.asarray(px, dtype=np.float64)
    for m, w in zip(meshes, matrices):
        world = m.positions.astype(np.float64) @ w[:3, :3] + w[3, :3]
        scr, front = to_pixels(mvp, world, size)
        h = world @ mvp[:3, :] + mvp[3, :]
        z = h[:, 2] / np.where(np.abs(h[:, 3]) < 1e-12, 1e-12, h[:, 3])
        a, b, c = scr[0::3], scr[1::3], scr[2::3]
        ok = front[0::3] & front[1::3] & front[2::3]
        v0, v1, v2 = c - a, b - a, q - a
        d00 = (v0 * v0).sum(1)
        d01 = (v0 * v1).sum(1)
        d11 = (v1 * v1).sum(1)
        d20 = (v2 * v0).sum(1)
        d21 = (v2 * v1).sum(1)
        den = d00 * d11 - d01 * d01
        with np.errstate(divide="ignore", invalid="ignore"):  # a triangle seen edge-on has den 0: u, v NaN, no hit
            u = (d11 * d20 - d01 * d21) / den
            v = (d00 * d21 - d01 * d20) / den
            hit = ok & (np.abs(den) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1)
            depth = z[0::3] * (1 - u - v) + z[2::3] * u + z[1::3] * v
        if hit.any():
            zz = depth[hit].min()
            if zz < best_z:
                best, best_z = m.path, zz
    return best


# --------------------------------------------------------------------------- overlays (pixels)
def _rows(tri_xy: np.ndarray, rgba: Color | np.ndarray) -> np.ndarray:
    out = np.empty((len(tri_xy), OVERLAY_STRIDE), dtype=np.float32)
    out[:, :2] = tri_xy
    out[:, 2:] = rgba
    return out


def polyline(px: np.ndarray, width: float, rgba: Color) -> np.ndarray:
    """A polyline (n, 2) as one quad per segment, ``width`` pixels wide, with round-ish joins."""
    return varying_polyline(px, np.full(len(px), float(width)), rgba)


def varying_polyline(px: np.ndarray, widths: np.ndarray, rgba: Color) -> np.ndarray:
    """A polyline whose width (pixels) varies per point — the stroke, with pressure as width."""
    p = np.asarray(px, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return EMPTY
    d = np.diff(p, axis=0)
    ln = np.linalg.norm(d, axis=1, keepdims=True)
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.where(ln < 1e-9, 1.0, ln)
    w = np.asarray(widths, dtype=np.float64).reshape(-1)
    h0, h1 = n * (w[:-1, None] / 2), n * (w[1:, None] / 2)
    a0, a1, b0, b1 = p[:-1] + h0, p[:-1] - h0, p[1:] + h1, p[1:] - h1
    rows = _rows(np.stack([a0, a1, b1, a0, b1, b0], axis=1).reshape(-1, 2), rgba)
    if w.max() >= 3 and len(p) > 2:  # discs at the joins so thick lines do not crack at corners
        rows = np.concatenate([rows, discs(p[1:-1], w[1:-1] / 2, rgba, segments=6)])
    return rows


def discs(centers: np.ndarray, radius: float | np.ndarray, rgba: Color | np.ndarray, segments: int = 16) -> np.ndarray:
    """Filled circles at ``centers`` (n, 2); ``radius`` one value or one per centre."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    if len(c) == 0:
        return EMPTY
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(c),))
    a = np.linspace(0, 2 * np.pi, segments + 1)
    ring = np.column_stack([np.cos(a), np.sin(a)])
    p0 = ring[:-1][None] * r[:, None, None] + c[:, None]
    p1 = ring[1:][None] * r[:, None, None] + c[:, None]
    cc = np.repeat(c[:, None], segments, axis=1)
    tri = np.stack([cc, p0, p1], axis=2).reshape(-1, 2)
    col = np.asarray(rgba, dtype=np.float32)
    if col.ndim == 2:
        col = np.repeat(col, segments * 3, axis=0)
    return _rows(tri, col)


def rings(centers: np.ndarray, r_in: float, r_out: float, rgba: Color, segments: int = 20) -> np.ndarray:
    """Circle outlines (annuli) at ``centers``: the feature markers."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    if len(c) == 0:
        return EMPTY
    a = np.linspace(0, 2 * np.pi, segments + 1)
    u = np.column_stack([np.cos(a), np.sin(a)])
    i0, i1 = u[:-1] * r_in, u[1:] * r_in
    o0, o1 = u[:-1] * r_out, u[1:] * r_out
    quad = np.stack([i0, o0, o1, i0, o1, i1], axis=1).reshape(-1, 2)
    tri = (quad[None] + c[:, None]).reshape(-1, 2)
    return _rows(tri, rgba)


def rects(lo: np.ndarray, hi: np.ndarray, rgba: Color) -> np.ndarray:
    """Axis-aligned filled rectangles from corners ``lo``/``hi`` (n, 2)."""
    lo, hi = np.asarray(lo, dtype=np.float64).reshape(-1, 2), np.asarray(hi, dtype=np.float64).reshape(-1, 2)
    a, c = lo, hi
    b, d = np.column_stack([hi[:, 0], lo[:, 1]]), np.column_stack([lo[:, 0], hi[:, 1]])
    tri = np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 2)
    return _rows(tri, rgba)


def segments(p0: np.ndarray, p1: np.ndarray, width: float, rgba: Color) -> np.ndarray:
    """Separate line segments p0[i]→p1[i] (the lines joining matched features)."""
    p0, p1 = np.asarray(p0, dtype=np.float64).reshape(-1, 2), np.asarray(p1, dtype=np.float64).reshape(-1, 2)
    if len(p0) == 0:
        return EMPTY
    # one quad a segment, all at once (a polyline per segment cost ~0.6 ms each: 128 spacing ticks took 78 ms)
    d = p1 - p0
    n = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.where(n > 1e-12, d / np.where(n > 1e-12, n, 1.0), np.array([[1.0, 0.0]]))
    off = np.column_stack([-d[:, 1], d[:, 0]]) * (float(width) / 2)
    a, b, c, e = p0 + off, p0 - off, p1 - off, p1 + off
    tri = np.stack([a, b, c, a, c, e], axis=1).reshape(-1, 2)
    return _rows(tri, rgba)


# 3×5 bitmap glyphs (rows top to bottom): digits for feature numbers and frame labels, capitals and a few
# signs for the timeline's and chart's labels. Hand-drawn rather than a font library: the overlays are one
# batch of flat rectangles drawn the same by the window and by EGL offscreen, with no texture or font file.
_FONT = {
    "0": ("111", "101", "101", "101", "111"),
    "1": ("010", "110", "010", "010", "111"),
    "2": ("111", "001", "111", "100", "111"),
    "3": ("111", "001", "111", "001", "111"),
    "4": ("101", "101", "111", "001", "001"),
    "5": ("111", "100", "111", "001", "111"),
    "6": ("111", "100", "111", "101", "111"),
    "7": ("111", "001", "010", "010", "010"),
    "8": ("111", "101", "111", "101", "111"),
    "9": ("111", "101", "111", "001", "111"),
    "-": ("000", "000", "111", "000", "000"),
    ".": ("000", "000", "000", "000", "010"),
    "A": ("010", "101", "111", "101", "101"), "B": ("110", "101", "110", "101", "110"),
    "C": ("011", "100", "100", "100", "011"), "D": ("110", "101", "101", "101", "110"),
    "E": ("111", "100", "110", "100", "111"), "F": ("111", "100", "110", "100", "100"),
    "G": ("011", "100", "101", "101", "011"), "H": ("101", "101", "111", "101", "101"),
    "I": ("111", "010", "010", "010", "111"), "J": ("001", "001", "001", "101", "010"),
    "K": ("101", "101", "110", "101", "101"), "L": ("100", "100", "100", "100", "111"),
    "M": ("101", "111", "111", "101", "101"), "N": ("110", "101", "101", "101", "101"),
    "O": ("010", "101", "101", "101", "010"), "P": ("110", "101", "110", "100", "100"),
    "Q": ("010", "101", "101", "110", "011"), "R": ("110", "101", "110", "101", "101"),
    "S": ("011", "100", "010", "001", "110"), "T": ("111", "010", "010", "010", "010"),
    "U": ("101", "101", "101", "101", "111"), "V": ("101", "101", "101", "101", "010"),
    "W": ("101", "101", "111", "111", "101"), "X": ("101", "101", "010", "101", "101"),
    "Y": ("101", "101", "010", "010", "010"), "Z": ("111", "001", "010", "100", "111"),
    "/": ("001", "001", "010", "100", "100"), "(": ("010", "100", "100", "100", "010"),
    ")": ("010", "001", "001", "001", "010"), ">": ("100", "010", "001", "010", "100"),
    ":": ("000", "010", "000", "010", "000"), "+": ("000", "010", "111", "010", "000"),
    "=": ("000", "111", "000", "111", "000"), "_": ("000", "000", "000", "000", "111"),
}


_CELLS: dict[str, np.ndarray] = {}  # a glyph's lit cells as (column, row) pairs, worked out once


def _cells(ch: str) -> np.ndarray:
    got = _CELLS.get(ch)
    if got is None:
        glyph = _FONT.get(ch, ())
        got = np.array([(c, r) for r, row in enumerate(glyph) for c, bit in enumerate(row) if bit == "1"], dtype=np.float64).reshape(-1, 2)
        _CELLS[ch] = got
    return got


def text(s: str, at: Sequence[float], height: float, rgba: Color, anchor: str = "center") -> np.ndarray:
    """Digits, capitals (lower case is drawn as capitals) and a few signs as pixel blocks, ``height`` pixels tall;
    ``anchor`` center | left | right of ``at``."""
    s = s.upper()
    cell = height / 5.0
    width = len(s) * 4 * cell - cell
    x0 = {"center": at[0] - width / 2, "left": at[0], "right": at[0] - width}[anchor]
    y_top = at[1] + height / 2
    cells = [_cells(ch) + np.array([4.0 * k, 0.0]) for k, ch in enumerate(s)]
    cr = np.concatenate(cells) if cells else np.zeros((0, 2))
    if len(cr) == 0:
        return EMPTY
    lo = np.column_stack([x0 + cr[:, 0] * cell, y_top - (cr[:, 1] + 1) * cell])
    return rects(lo, lo + cell, rgba)


def text_size(s: str, height: float) -> tuple[float, float]:
    """The (width, height) in pixels that ``text`` draws ``s`` at ``height``."""
    cell = height / 5.0
    return max(0.0, len(s) * 4 * cell - cell), float(height)


LABEL_HEIGHT = 11.0  # pixels: a feature number's height


def marker_groups(centers: np.ndarray, radius: float, numbers: Sequence[int] | None = None) -> tuple[np.ndarray, list[str]]:
    """The labelled spots of ``numbered_markers``: each group's centre (G, 2) and its label ("3", "2-4", "2,5")."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    nums = list(numbers) if numbers is not None else list(range(1, len(c) + 1))
    groups = coincident(c, radius * 0.5)
    return c[[gr[0] for gr in groups]].reshape(-1, 2), [_label([nums[i] for i in gr]) for gr in groups]


def numbered_markers(
    centers: np.ndarray,
    rgba: Color,
    radius: float = 9.0,
    label_offset: Sequence[float] = (0.0, 18.0),
    numbers: Sequence[int] | None = None,
    label_at: np.ndarray | None = None,
) -> np.ndarray:
    """Feature markers: a ring at each centre and its number beside it (1-based order along the curve).

    Markers on one spot (a hold) are drawn once, labelled with their range ("2-4") or list ("2,5"). The labels'
    centres are ``label_at`` (one a group of ``marker_groups``), else each spot plus ``label_offset``.
    """
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    spots, labels = marker_groups(c, radius, numbers)
    at = np.asarray(label_at, dtype=np.float64).reshape(-1, 2) if label_at is not None else spots + np.asarray(label_offset, dtype=np.float64)
    parts = [rings(c, radius - 2.5, radius, rgba)]
    parts += [text(s, at[k], LABEL_HEIGHT, rgba) for k, s in enumerate(labels)]
    return np.concatenate(parts) if parts else EMPTY


def coincident(centers: np.ndarray, tol: float) -> list[list[int]]:
    """Indices of ``centers`` grouped where consecutive ones lie within ``tol`` pixels of the group's first."""
    groups: list[list[int]] = []
    for i, p in enumerate(np.asarray(centers, dtype=np.float64).reshape(-1, 2)):
        if groups and float(np.hypot(*(p - centers[groups[-1][0]]))) <= tol:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def _label(nums: list[int]) -> str:
    if len(nums) == 1:
        return str(nums[0])
    if nums == list(range(nums[0], nums[0] + len(nums))):
        return f"{nums[0]}-{nums[-1]}"
    return ",".join(str(n) for n in nums)


def concat(parts: Iterable[np.ndarray]) -> np.ndarray:
    """Join overlay pieces into one vertex array (drawn in order: later on top)."""
    ps = [p for p in parts if p is not None and len(p)]
    return np.concatenate(ps).astype(np.float32, copy=False) if ps else EMPTY
