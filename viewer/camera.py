"""Camera and projection math for the viewer: named orthographic views, a free orbit camera, camera prims.

Matrices follow the core's convention (``usdretime.usd.views``): 4×4, row vectors, ``[p, 1] · M`` then a
division by w, world → clip. Named views take their orientation from the core's ``named_view`` so the
viewer shows exactly the plane the match is made in; pan and zoom only move and scale that plane,
which the match does not depend on. No GL here.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from usdretime.frozen import frozen_dataclass

KEYS_TO_VIEWS = {"1": "front", "2": "side", "3": "top", "4": "persp", "5": "camera"}


@frozen_dataclass
class Camera:
    """What the viewer looks through: a ``mode`` (a named view, ``persp`` or a camera prim path) and its framing.

    ``center`` is the point looked at, ``half_height`` the world half-height of an orthographic view
    (or of the perspective view at ``center``), ``yaw``/``pitch`` the orbit angles in degrees.
    ``right``/``up`` are the named view's world directions (from the core).
    """

    mode: str = "front"
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    half_height: float = 1.0
    yaw: float = 30.0
    pitch: float = 20.0
    right: tuple[float, float, float] = (1.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    world_up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    depth: float = 100.0  # half-depth of the orthographic clip box (world units)
    fov_y: float = 35.0  # perspective vertical field of view, degrees
    prim_matrix: tuple[float, ...] | None = None  # a camera prim's world→clip (16 numbers)

    @property
    def orthographic(self) -> bool:
        return self.mode not in ("persp",) and self.prim_matrix is None

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) unit world directions of the screen; back points towards the viewer."""
        if self.mode == "persp":
            wu = np.asarray(self.world_up, dtype=np.float64)
            # orbit about the stage's up axis: yaw around it, pitch above the horizon
            if abs(wu[2]) > 0.5:  # Z-up: horizontal plane is XY, front looks along +Y
                fwd0, right0 = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
            else:
                fwd0, right0 = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
            y, p = math.radians(self.yaw), math.radians(self.pitch)
            right = math.cos(y) * right0 - math.sin(y) * fwd0
            fwd_h = math.cos(y) * fwd0 + math.sin(y) * right0
            fwd = math.cos(p) * fwd_h - math.sin(p) * wu
            back = -fwd
            up = np.cross(back, right)
            return right, up / np.linalg.norm(up), back / np.linalg.norm(back)
        r = np.asarray(self.right, dtype=np.float64)
        u = np.asarray(self.up, dtype=np.float64)
        return r, u, np.cross(r, u)

    def world_to_clip(self, aspect: float) -> np.ndarray:
        """The 4×4 world→clip matrix (row vectors) for a viewport of width/height ``aspect``."""
        if self.prim_matrix is not None:
            m = np.array(self.prim_matrix, dtype=np.float64).reshape(4, 4).copy()
            m[:, 0] /= aspect  # the core scales clip x by the camera's aspect; undo it for this viewport
            return m
        r, u, b = self.basis()
        c = np.asarray(self.center, dtype=np.float64)
        view = np.eye(4)
        view[:3, 0], view[:3, 1], view[:3, 2] = r, u, b
        if self.orthographic:
            view[3, :3] = -c @ view[:3, :3]
            proj = np.diag([1.0 / (self.half_height * aspect), 1.0 / self.half_height, -1.0 / self.depth, 1.0])
            # view z is towards the viewer: nearer points (larger z) get smaller clip z (GL: less is nearer)
            return view @ proj
        dist = self.half_height / math.tan(math.radians(self.fov_y) / 2)
        eye = c + b * dist
        view[3, :3] = -eye @ view[:3, :3]
        f = 1.0 / math.tan(math.radians(self.fov_y) / 2)
        near, far = max(dist * 0.01, 1e-3), dist + self.depth * 4
        proj = np.zeros((4, 4))
        proj[0, 0] = f / aspect
        proj[1, 1] = f
        proj[2, 2] = (far + near) / (near - far)
        proj[2, 3] = -1.0
        proj[3, 2] = 2 * far * near / (near - far)
        return view @ proj

    # -- interaction: every change is a new Camera -------------------------------------------------
    def orbit(self, dx_deg: float, dy_deg: float) -> "Camera":
        """Turn around ``center``; an orthographic view becomes the free perspective camera first."""
        cam = self if self.mode == "persp" else replace(self, mode="persp", prim_matrix=None)
        pitch = max(-89.0, min(89.0, cam.pitch + dy_deg))
        return replace(cam, yaw=cam.yaw + dx_deg, pitch=pitch)

    def pan(self, dx_px: float, dy_px: float, viewport: tuple[int, int]) -> "Camera":
        """Move the looked-at point by a drag of (dx, dy) pixels (y up), so the scene follows the pointer."""
        if self.prim_matrix is not None:
            return self
        r, u, _ = self.basis()
        scale = 2.0 * self.half_height / max(1, viewport[1])
        c = np.asarray(self.center) - r * dx_px * scale - u * dy_px * scale
        return replace(self, center=tuple(float(v) for v in c))

    def keep_top(self, old_h: float, new_h: float) -> Camera:
        """The same picture in a view whose height changed from ``old_h`` to ``new_h`` pixels at its bottom (the
        chart opening or closing): world units per pixel and the view's top edge stay, so nothing on screen moves."""
        if self.prim_matrix is not None or old_h <= 0 or new_h <= 0:
            return self
        up = self.basis()[1]
        shift = up * self.half_height * (old_h - new_h) / old_h
        c = np.asarray(self.center, dtype=np.float64) + shift
        return replace(self, center=tuple(float(v) for v in c), half_height=self.half_height * new_h / old_h)

    def zoom(self, factor: float) -> "Camera":
        """Scale the framed height by ``factor`` (< 1 zooms in)."""
        return replace(self, half_height=max(1e-6, self.half_height * factor))

    def frame(self, lo: np.ndarray, hi: np.ndarray, aspect: float, margin: float = 1.15) -> "Camera":
        """Centre on the box ``lo``..``hi`` and fit it in a viewport of ``aspect``, with ``margin``."""
        if self.prim_matrix is not None:
            return self
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        c = (lo + hi) / 2
        r, u, _ = self.basis()
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - c
        w = np.abs(corners @ r).max()
        h = np.abs(corners @ u).max()
        half = max(h, w / aspect, 1e-3) * margin
        depth = max(float(np.linalg.norm(hi - lo)) * 2, 1.0)
        return replace(self, center=tuple(float(v) for v in c), half_height=half, depth=depth)


def named_camera(name: str, up_axis: str = "Y") -> Camera:
    """A Camera looking through the core's named view ``name`` (front, side, top)."""
    from usdretime.usd.views import named_view

    v = named_view(name, up_axis)
    wu = (0.0, 0.0, 1.0) if up_axis.upper() == "Z" else (0.0, 1.0, 0.0)
    return Camera(mode=name, right=tuple(v.right.tolist()), up=tuple(v.up.tolist()), world_up=wu)


def prim_camera(stage: Any, path: str, base: Camera) -> Camera:
    """A Camera looking through the camera prim at ``path`` (its frustum at the stage's start)."""
    from usdretime.usd.views import camera_view

    v = camera_view(stage, path)
    return replace(base, mode=path, prim_matrix=tuple(float(x) for x in v.matrix.reshape(-1)))


def to_pixels(m: np.ndarray, points: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """World points (n, 3) → pixel positions (n, 2), origin bottom-left, y up; and whether each is in front."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    h = p @ m[:3, :] + m[3, :]
    w = h[:, 3]
    front = w > 1e-9
    ndc = h[:, :2] / np.where(front, w, 1.0)[:, None]
    px = (ndc + 1.0) * 0.5 * np.array([size[0], size[1]], dtype=np.float64)
    return px, front


def from_pixels(m: np.ndarray, px: np.ndarray, size: tuple[int, int], depth_ndc: float = 0.0) -> np.ndarray:
    """Pixels (n, 2, y up) → world points on the clip plane ``depth_ndc`` (the inverse of ``to_pixels``)."""
    px = np.asarray(px, dtype=np.float64).reshape(-1, 2)
    ndc = px / np.array(size, dtype=np.float64) * 2.0 - 1.0
    h = np.column_stack([ndc, np.full(len(ndc), depth_ndc), np.ones(len(ndc))])
    w = h @ np.linalg.inv(m)
    return w[:, :3] / w[:, 3:4]
