"""One frame of the viewer's picture, shared by the window and ``usdretime render``.

``Picture`` holds the GL objects for one stage (scene meshes, overlay buffers); ``overlays`` builds
the pixel-space overlay rows from a Session and a Camera (numpy only); ``render_offscreen`` draws
the whole picture into an EGL framebuffer and returns the pixels.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.usd.paths import roots_containing
from usdretime.viewer import geometry as g
from usdretime.viewer import picture as pic
from usdretime.viewer.camera import Camera, to_pixels

CHART_HEIGHT = 190
TIMELINE_HEIGHT = 58
TIMELINE_CONTROLS = 300  # pixels at the timeline's right end: play/step buttons and the start/end fields
PANEL_WIDTH = 330  # the window's side panel, right of the view and the chart, above the time slider
MIN_WINDOW = (1000, 640)  # the smallest window every region is laid out for


@frozen_dataclass(eq=False)
class Layout:
    """Where things go in a window or image of ``size`` pixels (y up): fixed regions that never overlap.

    The time slider runs along the bottom, its transport (play, step, range) at its right end; the side panel
    (``panel`` pixels wide; 0 for a picture without one) fills the right above it; the chart, when shown,
    sits above the time slider left of the panel; the view takes what is left.
    """

    size: tuple[int, int]
    chart: bool = False
    timeline: bool = False
    panel: int = 0

    @property
    def strip(self) -> int:
        return (CHART_HEIGHT if self.chart else 0) + (TIMELINE_HEIGHT if self.timeline else 0)

    @property
    def viewport(self) -> tuple[int, int, int, int]:
        """(x, y, w, h) of the scene, above the strips, left of the panel."""
        return (0, self.strip, max(1, self.size[0] - self.panel), max(1, self.size[1] - self.strip))

    def panel_rect(self) -> pic.Rect:
        """The side panel: the window's right, above the time slider."""
        below = TIMELINE_HEIGHT if self.timeline else 0
        return pic.Rect(self.size[0] - self.panel, below, self.panel, self.size[1] - below)

    def transport_rect(self) -> pic.Rect:
        """The time slider's controls at its right end (to start, step, play, step, to end; the range)."""
        return pic.Rect(self.size[0] - TIMELINE_CONTROLS, 0, TIMELINE_CONTROLS, TIMELINE_HEIGHT)

    def regions(self) -> dict[str, tuple[float, float, float, float]]:
        """Every region shown, as (x, y from the top-left, w, h): what the window logs and the panels are placed by."""
        H = self.size[1]

        def top_left(r: Any) -> tuple[float, float, float, float]:
            return (float(r[0]), float(H - r[1] - r[3]), float(r[2]), float(r[3]))

        out = {"view": top_left(self.viewport)}
        if self.panel:
            p = self.panel_rect()
            out["panel"] = top_left((p.x, p.y, p.w, p.h))
        if self.chart:
            c = self.chart_rect()
            out["chart"] = top_left((c.x, c.y, c.w, c.h))
        if self.timeline:
            t, c = self.timeline_track(), self.transport_rect()
            out["timeline"] = top_left((t.x, t.y, t.w, t.h))
            out["transport"] = top_left((c.x, c.y, c.w, c.h))
        return out

    @property
    def aspect(self) -> float:
        v = self.viewport
        return v[2] / v[3]

    def chart_rect(self) -> pic.Rect:
        return pic.Rect(0, TIMELINE_HEIGHT if self.timeline else 0, max(1, self.size[0] - self.panel), CHART_HEIGHT)

    def timeline_rect(self) -> pic.Rect:
        """The whole time slider strip (the controls included)."""
        return pic.Rect(0, 0, self.size[0], TIMELINE_HEIGHT)

    def timeline_track(self) -> pic.Rect:
        """The part of the strip that is the time axis: left of the controls (a press there scrubs)."""
        return pic.Rect(0, 0, max(120, self.size[0] - TIMELINE_CONTROLS), TIMELINE_HEIGHT)


def timeline_span(session: Any) -> tuple[float, float]:
    """The frames the time slider spans: the playback range and the old keys (so every key tick is on it)."""
    pb, path = session.playback, session.path
    if path is None:
        return pb.start, pb.end
    return min(pb.start, float(path.key_times[0])), max(pb.end, float(path.key_times[-1]))


def other_reading(session: Any) -> tuple[np.ndarray, str, str] | None:
    """The keys' new times under the reading not in use of an uncertain start or end, the words of the reading in
    use and of the other; None when the take has one reading (or its other cannot be timed)."""
    rd = session.readings
    if rd is None or rd.unchosen is None:
        return None
    in_use, other = rd.words()
    return np.asarray(rd.unchosen.new_key_times, dtype=np.float64), in_use, other


def project(camera: Camera, layout: Layout, points: np.ndarray) -> np.ndarray:
    """World points → window pixels (y up) inside the layout's scene viewport."""
    x, y, w, h = layout.viewport
    px, _ = to_pixels(camera.world_to_clip(layout.aspect), points, (w, h))
    return px + np.array([x, y], dtype=np.float64)


def frame_positions(path: Any, old_times: np.ndarray) -> np.ndarray:
    """World positions on ``path`` at old (stage) times, interpolated along its dense samples (display only)."""
    t = np.clip(np.asarray(old_times, dtype=np.float64), path.times[0], path.times[-1])
    return np.column_stack([np.interp(t, path.times, path.positions[:, k]) for k in range(path.positions.shape[1])])


def spacing_times(path: Any, timing: Any | None) -> tuple[np.ndarray, np.ndarray | None]:
    """The old stage times of each whole frame: of the shot's timing, and of the new one (frame n of the new timing
    shows the stage at warp⁻¹(n)). Their spacing along the path is how an animator reads an ease."""
    k0, k1 = float(path.key_times[0]), float(path.key_times[-1])
    old = np.arange(np.ceil(k0 - 1e-9), np.floor(k1 + 1e-9) + 1.0)
    if timing is None:
        return old, None
    n0, n1 = float(timing.warp(k0)), float(timing.warp(k1))
    new_frames = np.arange(np.ceil(n0 - 1e-9), np.floor(n1 + 1e-9) + 1.0)
    return old, np.asarray(timing.warp.inverse()(new_frames), dtype=np.float64)


def spacing_px(session: Any, camera: Camera, layout: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Per-frame spacing ticks in window pixels: (old points, old tangents, new points, new tangents)."""
    path = session.path
    old_t, new_t = spacing_times(path, session.timing)

    def at(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = project(camera, layout, frame_positions(path, times))
        d = project(camera, layout, frame_positions(path, times + 0.25)) - project(camera, layout, frame_positions(path, times - 0.25))
        return p, d

    po, do = at(old_t)
    if new_t is None:
        return po, do, None, None
    pn, dn = at(new_t)
    return po, do, pn, dn


def static_overlays(session: Any, camera: Camera, layout: Layout, sketch_px: np.ndarray | None,
                    path_ghost: bool = False, spacing: bool = True, chart_hover: int | None = None,
                    controls: bool = False, backdrop: np.ndarray | None = None) -> np.ndarray:
    """Path, key dots, per-frame spacing ticks, matched features and (when shown) the timeline and chart —
    everything but the live stroke. ``controls``: the window draws the time slider's controls itself (imgui), so
    the frame and range written in their place for a picture without them (render) are left out. ``backdrop``: the
    scene's rectangles in pixels (``backdrop_rects``) the feature labels keep clear of."""
    parts = []
    path = session.path
    bones = bones_px(session, camera, layout)
    if bones is not None:
        names, px, parents = bones
        j = session.selection.joint
        parts.append(pic.bone_rows(px, parents, names.index(j) if j in names else None))
    if path is not None:
        path_px = project(camera, layout, path.positions)
        key_px = path_px[path.key_index]
        parts.append(pic.path_rows(path_px, key_px, ghost=path_ghost))
        if spacing:
            po, do, pn, dn = spacing_px(session, camera, layout)
            parts.append(pic.spacing_rows(po, do, +1, pic.OLD))
            if pn is not None:
                parts.append(pic.spacing_rows(pn, dn, -1, pic.NEW))
        r = session.match.result
        if r is not None and sketch_px is not None:
            if not session.capture.in_stroke:
                parts.append(pic.stroke_rows(sketch_px, session_pressure(session, len(sketch_px))))
            x, y, w, h = layout.viewport
            parts.append(pic.match_rows(path_px, r.path_features, sketch_px, r.sketch_features, r.ok, r.doubtful,
                                        backdrop, (x, y, x + w, y + h)))
        elif sketch_px is not None and not session.capture.in_stroke:
            parts.append(pic.stroke_rows(sketch_px, session_pressure(session, len(sketch_px))))
    if layout.chart and path is not None:
        parts.append(pic.chart_rows(layout.chart_rect(), path, session.timing, session.shot.tcps, chart_hover,
                                    other_reading(session)))
    if layout.timeline and path is not None:
        pb = session.playback
        t = session.timing
        t0, t1 = timeline_span(session)
        full = layout.timeline_rect()
        parts.append(g.rects(np.array([[full.x, full.y]]), np.array([[full.x + full.w, full.y + full.h]]), pic.PANEL))
        other = other_reading(session)
        parts.append(pic.timeline_rows(layout.timeline_track(), path.key_times, t.new_key_times if t is not None else None,
                                       pb.time, t0, t1, (pb.start, pb.end), None if other is None else other[0]))
    if layout.timeline and path is not None and not controls:
        # what the window's controls show there, for a picture without them (render): the frame and the range
        full, pb = layout.timeline_rect(), session.playback
        cx = full.x + full.w - TIMELINE_CONTROLS + 12
        parts.append(g.text(f"frame {pb.time:.0f}", (cx, full.y + full.h * 0.68), 9.0, pic.NOW, anchor="left"))
        parts.append(g.text(f"range {pb.start:.0f} - {pb.end:.0f}", (cx, full.y + full.h * 0.28), 8.0, pic.OLD, anchor="left"))
    return g.concat(parts)


def label_rects(session: Any, camera: Camera, layout: Layout, sketch_px: np.ndarray | None,
                backdrop: np.ndarray | None = None) -> np.ndarray:
    """The feature labels' rectangles (x0, y0, x1, y1, y up) as ``static_overlays`` draws them (the --log shows them)."""
    r = session.match.result
    if session.path is None or r is None or sketch_px is None:
        return np.zeros((0, 4))
    path_px = project(camera, layout, session.path.positions)
    pf, sf = pic.feature_spots(path_px, r.path_features, sketch_px, r.sketch_features)
    x, y, w, h = layout.viewport
    return pic.label_centers(path_px, pf, sketch_px, sf, backdrop, (x, y, x + w, y + h))[1]


def bones_px(session: Any, camera: Camera, layout: Layout) -> tuple[tuple[str, ...], np.ndarray, np.ndarray] | None:
    """A Skeleton target's joints at the shown time in window pixels (names, (J, 2), parents); None for other targets."""
    b = session.bones(session.playback.stage_time())
    if b is None:
        return None
    names, pos, parents = b
    return names, project(camera, layout, pos), parents


def session_pressure(session: Any, n: int) -> np.ndarray | None:
    sk = session.sketch
    if sk is not None and sk.pressure is not None and len(sk.pressure) == n:
        return np.asarray(sk.pressure)
    return None


class Picture:
    """GL side of the picture for one stage: scene meshes uploaded once, overlay buffers refilled on change."""

    def __init__(self, ctx: Any, stage: Any) -> None:
        from pxr import UsdGeom

        from usdretime.viewer.render import OverlayBuffer, SceneRenderer

        self.ctx = ctx
        self.stage = stage
        self.meshes = g.scene_meshes(stage)
        self.scene = SceneRenderer(ctx, self.meshes)
        from usdretime.viewer.skinning import Skinning

        self.skinning = Skinning(stage, self.meshes)  # skinned meshes deform with the time shown
        self.static = OverlayBuffer(ctx)
        self.live = OverlayBuffer(ctx, 1024)
        self._cache = UsdGeom.XformCache()
        self._mats: tuple[float, np.ndarray] | None = None

    def matrices(self, time: float) -> np.ndarray:
        """World matrices at ``time``, kept for the last time asked (a stroke redraws one time many frames)."""
        if self._mats is None or self._mats[0] != time:
            self._mats = (time, g.world_matrices(self.stage, [m.path for m in self.meshes], time, self._cache))
        return self._mats[1]

    def draw_onion(self, camera: Camera, layout: Layout, frames: list[tuple[float, float]], only: set[str] | None) -> None:
        """The group (``only``) drawn faintly at each (stage time, opacity) of the onion skin, after the scene: depth-tested
        against it but writing no depth, so a faint copy never hides the frame shown."""
        x, y, w, h = layout.viewport
        self.ctx.viewport = (x, y, w, h)
        mvp, eye = camera.world_to_clip(layout.aspect), camera.basis()[2]
        fbo = self.ctx.fbo
        fbo.depth_mask = False
        try:
            for t, alpha in frames:
                self.scene.draw(mvp, self._posed(t), alpha=alpha, eye=eye, only=only)
        finally:
            fbo.depth_mask = True
        self.ctx.viewport = (0, 0, layout.size[0], layout.size[1])

    def _posed(self, time: float) -> np.ndarray:
        """The world matrices at ``time``, with every skinned mesh deformed to ``time`` (drawn in its skeleton's space)."""
        mats = self.matrices(time)
        skinned = self.skinning.at(time) if self.skinning.items else []
        if skinned:
            mats = mats.copy()
            for i, pos, nrm, world in skinned:
                self.scene.update(i, pos, nrm)
                mats[i] = world
        return mats

    def bounds(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        return g.scene_bounds(self.meshes, self.matrices(time))

    def draw_scene(self, camera: Camera, layout: Layout, time: float, ghost_time: float | None = None,
                   highlight: str | None = None, only: set[str] | None = None) -> None:
        """The gprims at stage ``time``; with ``ghost_time``, the group's original timing as a translucent ghost."""
        x, y, w, h = layout.viewport
        self.ctx.viewport = (x, y, w, h)
        mvp = camera.world_to_clip(layout.aspect)
        eye = camera.basis()[2]
        self.scene.draw(mvp, self._posed(time), eye=eye, highlight=highlight)
        if ghost_time is not None and only:
            self.scene.draw(mvp, self._posed(ghost_time), alpha=0.3, eye=eye, only=only)
        self.ctx.viewport = (0, 0, layout.size[0], layout.size[1])

    def release(self) -> None:
        self.scene.release()
        self.static.release()
        self.live.release()


BACKDROP_MOST = 0.25  # of the view's area: a mesh covering more (a floor, a wall) is not one a label can go around


def backdrop_rects(picture: Picture, session: Any, camera: Camera, layout: Layout, time: float) -> np.ndarray:
    """The screen rectangles (x0, y0, x1, y1, y up) of the scene's meshes outside the group at stage ``time``: the
    projected corners of each one's box. A mesh in front of the camera only, and none larger than BACKDROP_MOST."""
    from usdretime.viewer.camera import to_pixels

    moving = group_meshes(picture, session.selection.group)
    x, y, w, h = layout.viewport
    mvp = camera.world_to_clip(layout.aspect)
    out = []
    for m, mat in zip(picture.meshes, picture.matrices(time)):
        if m.path in moving or not len(m.positions):
            continue
        lo, hi = m.positions.min(axis=0).astype(np.float64), m.positions.max(axis=0).astype(np.float64)
        corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        px, front = to_pixels(mvp, corners @ mat[:3, :3] + mat[3, :3], (w, h))
        if not front.all():
            continue
        r = np.concatenate([px.min(axis=0) + (x, y), px.max(axis=0) + (x, y)])
        if (r[2] - r[0]) * (r[3] - r[1]) <= BACKDROP_MOST * w * h:
            out.append(r)
    return np.array(out).reshape(-1, 4)


def group_meshes(picture: Picture, roots: tuple[str, ...]) -> set[str]:
    """The mesh paths under the group roots (the ghost shows only what the timing moves)."""
    out = set()
    for m in picture.meshes:
        if roots_containing(m.path, roots):
            out.add(m.path)
    return out


def framed_camera(session: Any, camera: Camera, layout: Layout, picture: Picture, time: float,
                  extra: np.ndarray | None = None, beside: float = 0.0) -> Camera:
    """Frame the target's path (and ``extra`` world points); the whole scene when there is no target.

    ``beside``: pixels at the viewport's right that a panel covers; the scene is framed in the space left of it.
    """
    x, y, w, h = layout.viewport
    beside = float(min(max(beside, 0.0), w * 0.6))
    if beside > 0:
        aspect = (w - beside) / h
        cam = _framed(session, camera, aspect, picture, time, extra)
        return cam.pan(-beside / 2, 0.0, (w, h))
    return _framed(session, camera, layout.aspect, picture, time, extra)


def _framed(session: Any, camera: Camera, aspect: float, picture: Picture, time: float, extra: np.ndarray | None) -> Camera:
    if session.path is not None:
        pts = session.path.positions
        b = session.bones(time)
        if b is not None:  # the whole skeleton stays in view, not only the joint's path
            pts = np.concatenate([pts, b[1]])
        if extra is not None:
            pts = np.concatenate([pts, extra])
        return camera.frame(pts.min(axis=0), pts.max(axis=0), aspect, margin=1.18)
    lo, hi = picture.bounds(time)
    return camera.frame(lo, hi, aspect)


def render_offscreen(ctx: Any, session: Any, camera: Camera, size: tuple[int, int], *, time: float | None = None,
                     chart: bool = False, timeline: bool = False, sketch_px: np.ndarray | None = None,
                     samples: int = 4) -> np.ndarray:
    """Draw the picture into an offscreen framebuffer (multisampled) and return (h, w, 3) uint8 pixels."""
    from usdretime.viewer.render import BACKGROUND, Target, resolve

    layout = Layout(size, chart=chart, timeline=timeline)
    picture = Picture(ctx, session.shot.stage)
    ms = Target(ctx, size, samples=samples) if samples else None
    out = Target(ctx, size)
    try:
        dst = ms or out
        dst.use()
        dst.clear(BACKGROUND)
        t = session.playback.stage_time() if time is None else float(session.playback.stage_time(time))
        ghost = None
        only = None
        if session.timing is not None and time is not None:
            ghost, only = float(time), group_meshes(picture, session.selection.group)
        picture.draw_scene(camera, layout, t, ghost, only=only)
        backdrop = backdrop_rects(picture, session, camera, layout, t) if session.match.result is not None else None
        picture.static.update(static_overlays(session, camera, layout, sketch_px, backdrop=backdrop))
        picture.static.draw(size)
        if ms is not None:
            resolve(ctx, ms, out.fbo)
        return out.read()
    finally:
        picture.release()
        out.release()
        if ms is not None:
            ms.release()
