"""Renderers: take a moderngl context, upload what ``geometry`` built, and draw. No state beyond GL objects.

``SceneRenderer`` draws the tessellated gprims with per-frame world matrices; ``OverlayBuffer`` draws
pixel-space overlay triangles; ``Target`` is an offscreen colour + depth framebuffer (``render``'s
output). Meshes are uploaded once and overlay rows only when they change, so a frame during a stroke
is a few draw calls (pen polling stays fast).
"""

from __future__ import annotations

from importlib import resources
from typing import Any, Sequence

import numpy as np

from usdretime.viewer.geometry import OVERLAY_STRIDE, MeshData

BACKGROUND = (0.115, 0.125, 0.145, 1.0)
DRAW_CHUNK = 30_000
"""Vertices per draw call: a software rasterizer shades a call's vertices inside it, with the GIL held
(moderngl keeps it), so a heavy mesh drawn in one call would hold up the thread that stamps pen events."""


def shader(name: str) -> str:
    """The text of ``viewer/shaders/<name>.glsl`` (package data)."""
    return resources.files("usdretime.viewer").joinpath("shaders", f"{name}.glsl").read_text()


def _f4(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(m, dtype=np.float32).tobytes()


class SceneRenderer:
    """Draws the scene's meshes: one vertex buffer per gprim, uploaded once; world matrices per frame."""

    def __init__(self, ctx: Any, meshes: Sequence[MeshData]) -> None:
        self.ctx = ctx
        self.prog = ctx.program(vertex_shader=shader("scene.vert"), fragment_shader=shader("scene.frag"))
        self.paths = [m.path for m in meshes]
        self.colors = [m.color for m in meshes]
        self._vaos = []
        self._bufs = []
        self._counts = [len(m.positions) for m in meshes]
        for m in meshes:
            data = np.hstack([m.positions, m.normals]).astype(np.float32)
            buf = ctx.buffer(data.tobytes())
            self._bufs.append(buf)
            self._vaos.append(ctx.vertex_array(self.prog, [(buf, "3f 3f", "in_pos", "in_norm")]))

    def update(self, index: int, positions: np.ndarray, normals: np.ndarray) -> None:
        """New triangles for mesh ``index`` (the same count: a skinned mesh deformed), written over its buffer."""
        self._bufs[index].write(np.hstack([positions, normals]).astype(np.float32).tobytes())

    def draw(self, mvp: np.ndarray, matrices: np.ndarray, *, alpha: float = 1.0, eye: Sequence[float] = (0, 0, 1),
             highlight: str | None = None, only: set[str] | None = None) -> None:
        """Draw every mesh (or those in ``only``) with its world matrix; ``alpha`` < 1 is the ghost."""
        import moderngl

        self.prog["u_mvp"].write(_f4(mvp))
        self.prog["u_alpha"].value = float(alpha)
        self.prog["u_key"].value = (0.45, 0.8, 0.55)
        self.prog["u_eye"].value = tuple(float(v) for v in eye)
        self.ctx.enable(moderngl.DEPTH_TEST)
        if alpha < 1.0:
            self.ctx.enable(moderngl.BLEND)
            self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        for path, color, vao, n, m in zip(self.paths, self.colors, self._vaos, self._counts, matrices):
            if only is not None and path not in only:
                continue
            c = np.asarray(color, dtype=np.float64)
            if path == highlight:
                c = np.minimum(1.0, c * 1.25 + 0.12)
            self.prog["u_color"].value = tuple(float(v) for v in c)
            self.prog["u_model"].write(_f4(m))
            for first in range(0, n, DRAW_CHUNK):  # whole triangles: the chunk is a multiple of 3
                vao.render(moderngl.TRIANGLES, vertices=min(DRAW_CHUNK, n - first), first=first)
        self.ctx.disable(moderngl.DEPTH_TEST)
        if alpha < 1.0:
            self.ctx.disable(moderngl.BLEND)

    def release(self) -> None:
        for o in (*self._vaos, *self._bufs, self.prog):
            o.release()


class OverlayBuffer:
    """One growable vertex buffer of pixel-space triangles (rows from ``geometry``), drawn with blending."""

    _prog_cache: dict[int, Any] = {}

    def __init__(self, ctx: Any, reserve: int = 4096) -> None:
        self.ctx = ctx
        key = id(ctx)
        if key not in OverlayBuffer._prog_cache:
            OverlayBuffer._prog_cache[key] = ctx.program(vertex_shader=shader("overlay.vert"), fragment_shader=shader("overlay.frag"))
        self.prog = OverlayBuffer._prog_cache[key]
        self._cap = 0
        self.count = 0
        self.buf = None
        self.vao = None
        self._grow(reserve)

    def _grow(self, rows: int) -> None:
        if self.vao is not None:
            self.vao.release()
            self.buf.release()
        self._cap = max(rows, 2 * self._cap)
        self.buf = self.ctx.buffer(reserve=self._cap * OVERLAY_STRIDE * 4, dynamic=True)
        self.vao = self.ctx.vertex_array(self.prog, [(self.buf, "2f 4f", "in_pos", "in_color")])

    def update(self, rows: np.ndarray) -> None:
        """Replace the triangles (float32 rows of x, y, r, g, b, a)."""
        rows = np.ascontiguousarray(rows, dtype=np.float32)
        if len(rows) > self._cap:
            self._grow(len(rows))
        if len(rows):
            self.buf.write(rows.tobytes())
        self.count = len(rows)

    def draw(self, size: tuple[int, int]) -> None:
        import moderngl

        if not self.count:
            return
        self.prog["u_size"].value = (float(size[0]), float(size[1]))
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self.vao.render(moderngl.TRIANGLES, vertices=self.count)
        self.ctx.disable(moderngl.BLEND)

    def release(self) -> None:
        self.vao.release()
        self.buf.release()


class Target:
    """An offscreen colour + depth framebuffer (``render`` output, and the window's cached backdrop)."""

    def __init__(self, ctx: Any, size: tuple[int, int], samples: int = 0) -> None:
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.color = ctx.renderbuffer(self.size, 4, samples=samples)
        self.depth = ctx.depth_renderbuffer(self.size, samples=samples)
        self.fbo = ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)

    def use(self) -> None:
        self.fbo.use()

    def clear(self, color: Sequence[float] = BACKGROUND) -> None:
        self.fbo.clear(*color, depth=1.0)

    def read(self) -> np.ndarray:
        """The pixels as (height, width, 3) uint8, first row at the top (image order)."""
        raw = self.fbo.read(components=3, alignment=1)
        img = np.frombuffer(raw, dtype=np.uint8).reshape(self.size[1], self.size[0], 3)
        return img[::-1].copy()

    def release(self) -> None:
        # never leave a deleted framebuffer bound: moderngl rebinds "the current one" after creating the
        # next framebuffer, and binding a deleted name is GL_INVALID_OPERATION (EGL has no default one)
        _home(self.ctx).use()
        for o in (self.fbo, self.color, self.depth):
            o.release()


_HOMES: dict[int, Any] = {}


def _home(ctx: Any) -> Any:
    """A framebuffer that stays bound when others are released: the window's, or a 1×1 one kept per EGL context."""
    if ctx.screen is not None:
        return ctx.screen
    if id(ctx) not in _HOMES:
        _HOMES[id(ctx)] = ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1), 4)])
    return _HOMES[id(ctx)]


def resolve(ctx: Any, src: Target, dst: Any) -> None:
    """Copy (and resolve multisampling of) ``src`` into framebuffer ``dst``."""
    ctx.copy_framebuffer(dst, src.fbo)
