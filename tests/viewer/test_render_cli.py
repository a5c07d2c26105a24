"""``usdretime render`` as a user runs it: a PNG of the built-in shots, and one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from support import assert_one_line_error, need, run_cli
from usdretime import shots
from usdretime.viewer.picture import KEY
from usdretime.viewer.png import read_png

pytestmark = pytest.mark.gl


def _egl_ok() -> bool:
    try:
        import moderngl

        moderngl.create_standalone_context(backend="egl").release()
        return True
    except Exception:
        return False


def test_render_writes_the_ball_with_its_key_dots(tmp_path):
    need(_egl_ok(), "no EGL")
    out = tmp_path / "ball.png"
    r = run_cli("render", "ball", "--size", "320x200", "-o", out)
    assert r.code == 0, r.err
    img = read_png(out)
    assert img.shape == (200, 320, 3)
    # key-dot yellow is on the picture (22 keys), and the ball's red
    yellow = np.all(np.abs(img.astype(int) - np.array(KEY[:3]) * 255) < 40, axis=2)
    assert yellow.sum() > 22
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    assert red.sum() > 50


def test_render_with_sketch_chart_and_time_makes_a_taller_story(tmp_path):
    need(_egl_ok(), "no EGL")
    out = tmp_path / "ball.png"
    r = run_cli("render", "ball", "--sketch", shots.sketch_path("ball"), "--chart", "--time", "30", "--size", "400x400", "-o", out)
    assert r.code == 0, r.err
    img = read_png(out)
    # the chart strip at the bottom is the dark panel colour, with orange new-key ticks in it
    strip = img[-190:]
    orange = (strip[..., 0] > 200) & (strip[..., 1] > 120) & (strip[..., 1] < 190) & (strip[..., 2] < 90)
    assert orange.sum() > 20


@pytest.mark.slow
def test_render_errors_are_one_line(tmp_path):
    r = run_cli("render", str(tmp_path / "missing.usda"), "--target", "/World/Ball", "-o", tmp_path / "x.png")
    assert_one_line_error(r, 1, "no such usd file")
    r = run_cli("render", "ball", "--target", "/World/Nope", "-o", tmp_path / "x.png")
    assert_one_line_error(r, 1, "/World/Nope")
    r = run_cli("render", "ball", "--size", "12", "-o", tmp_path / "x.png")
    assert_one_line_error(r, 2, "widthxheight")
