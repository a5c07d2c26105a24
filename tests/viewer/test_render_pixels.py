"""Offscreen pictures checked pixel by pixel against positions worked out by hand (not by the renderer).

The camera is the front view (x right, y up) centred on (1, 1, 0) with a half-height of 1.5 world
units, in a 300×200 image: half-width 1.5 × 300/200 = 2.25. So world (x, y) lands at column
150 + (x − 1)/2.25·150 and row 100 − (y − 1)/1.5·100 (rows count down from the top).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from usdretime.sketch import make_sketch
from usdretime.viewer import picture
from usdretime.viewer.camera import named_camera
from usdretime.viewer.frame import render_offscreen
from usdretime.viewer.models import Session, ShotModel

W, H = 300, 200


def pixel(x: float, y: float) -> tuple[int, int]:
    """(row, column) of world point (x, y, 0) in the test camera, by hand."""
    col = 150 + (x - 1.0) / 2.25 * 150
    row = 100 - (y - 1.0) / 1.5 * 100
    return int(round(row)), int(round(col))


def rgb(c) -> np.ndarray:
    return np.array(c[:3]) * 255


def close(img: np.ndarray, rc: tuple[int, int], color, tol: float = 40) -> bool:
    return bool(np.abs(img[rc].astype(float) - rgb(color)).max() <= tol)


@pytest.fixture
def camera():
    return replace(named_camera("front"), center=(1.0, 1.0, 0.0), half_height=1.5, depth=10.0)


def session_for(stage, **kw) -> Session:
    return Session(ShotModel(stage), target="/World/Dot", **kw)


pytestmark = pytest.mark.gl


def test_path_is_drawn_where_the_front_view_puts_it(gl_ctx, camera, make_peak_stage):
    img = render_offscreen(gl_ctx, session_for(make_peak_stage(with_cube=False)), camera, (W, H), samples=0)
    # halfway along each straight segment (keys interpolate linearly)
    for x, y in ((0.5, 1.0), (1.5, 1.0), (0.25, 0.5)):
        assert close(img, pixel(x, y), picture.PATH), (x, y, img[pixel(x, y)])
    # away from the path: background
    r, c = pixel(1.0, 0.5)
    assert img[r, c].max() < 60


def test_key_dots_sit_on_the_keys(gl_ctx, camera, make_peak_stage):
    img = render_offscreen(gl_ctx, session_for(make_peak_stage(with_cube=False)), camera, (W, H), samples=0)
    for x, y in ((0, 0), (2, 0)):
        assert close(img, pixel(x, y), picture.KEY), (x, y, img[pixel(x, y)])
    # a dot is a few pixels across: 7 px to the side of the first key there is no dot
    r, c = pixel(0, 0)
    assert not close(img, (r, c - 7), picture.KEY)


def test_feature_markers_ring_the_features_on_both_curves(gl_ctx, camera, make_peak_stage):
    s = session_for(make_peak_stage(with_cube=False))
    # a stroke in pixels (y up) with the same one-peak shape, apex at column 240, 150 px above the bottom
    n = 61  # odd: the apex is sample 30, exactly at column 240
    t = np.linspace(0, 1.2, n)
    xs = np.linspace(200, 280, n)
    ys = 150 - np.abs(xs - 240) * 1.5
    report = s.take(make_sketch(t, xs, ys))
    assert report.result.ok, report.result.error
    sketch_px = np.column_stack([xs, ys])
    img = render_offscreen(gl_ctx, s, camera, (W, H), sketch_px=sketch_px, samples=0)
    ring = picture.MARKER_RADIUS - 1.25  # the middle of the ring's width
    # the path's peak: the apex key at (1, 2)
    r, c = pixel(1, 2)
    assert close(img, (r, int(round(c + ring))), picture.PATH_FEATURE), img[r, int(round(c + ring))]
    assert close(img, (r, int(round(c - ring))), picture.PATH_FEATURE)
    # the sketch's peak: pixel (240, 150) with y up is row 200 - 150
    assert close(img, (H - 150, int(round(240 + ring))), picture.SKETCH_FEATURE)
    # the start of the path is a feature too (number 1)
    r0, c0 = pixel(0, 0)
    assert close(img, (r0, int(round(c0 - ring))), picture.PATH_FEATURE)


def test_scene_geometry_is_drawn_at_its_world_place(gl_ctx, camera, make_peak_stage):
    img = render_offscreen(gl_ctx, session_for(make_peak_stage()), camera, (W, H), samples=0)
    r, c = pixel(-0.7, 2.0)
    red, green, blue = img[r, c].astype(int)
    assert red > 120 and green < 60 and blue < 60, img[r, c]
    # the cube is 0.4 wide: 0.3 from its centre is outside it
    r2, c2 = pixel(-0.7 + 0.3, 2.0)
    assert img[r2, c2][0] < 60


def test_preview_reads_the_stage_at_the_warps_inverse(gl_ctx, camera, make_peak_stage):
    s = session_for(make_peak_stage())
    t = np.linspace(0, 2.0, 80)
    xs = np.linspace(0, 2, 80)
    s.take(make_sketch(t, xs, 2 - np.abs(xs - 1) * 2))
    warp = s.timing.warp
    new_apex = float(warp(11.0))
    assert s.playback.stage_time(new_apex) == pytest.approx(11.0)


def test_a_mesh_larger_than_one_draw_call_is_drawn_whole(gl_ctx) -> None:
    # the scene draws big meshes in chunks of DRAW_CHUNK vertices (so no call holds the GIL long):
    # a grid of small triangles over the whole image, 4.5 chunks of them, must leave no pixel out
    from usdretime.viewer.geometry import MeshData
    from usdretime.viewer.render import BACKGROUND, DRAW_CHUNK, SceneRenderer, Target

    n = 150  # quads a side: 2·150² triangles = 135,000 vertices
    assert 6 * n * n > 4 * DRAW_CHUNK
    u = np.linspace(-1.0, 1.0, n + 1)
    x0, y0 = np.meshgrid(u[:-1], u[:-1])
    x1, y1 = x0 + (u[1] - u[0]), y0 + (u[1] - u[0])
    quad = np.stack([np.stack([x0, y0], -1), np.stack([x1, y0], -1), np.stack([x1, y1], -1),
                     np.stack([x0, y0], -1), np.stack([x1, y1], -1), np.stack([x0, y1], -1)], axis=2).reshape(-1, 2)
    pos = np.column_stack([quad, np.zeros(len(quad))]).astype(np.float32)
    mesh = MeshData("/Grid", pos, np.tile(np.float32([0, 0, 1]), (len(pos), 1)), (0.2, 0.8, 0.3))
    scene, target = SceneRenderer(gl_ctx, [mesh]), Target(gl_ctx, (97, 61))
    try:
        target.use()
        target.clear()
        scene.draw(np.eye(4), np.eye(4)[None])
        img = target.read().astype(int)
    finally:
        scene.release()
        target.release()
    assert np.abs(img - img[30, 48]).max() == 0  # one colour everywhere: no chunk missing, no seam
    assert np.abs(img[30, 48] - np.array(BACKGROUND[:3]) * 255).max() > 60
