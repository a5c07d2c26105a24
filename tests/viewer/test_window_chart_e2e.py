"""End to end under Xvfb: the timing chart read like a graph editor, in the real window.

With the chart open and a matched take, the pointer over a key's tick reads out that key's old → new frame;
N snaps the new key times to whole frames (the CLI's --snap 1) and again unsnaps them, as one undo step
each; the chart's axis titles, scale and legend are in the picture (an offscreen pixel test). The window's
state is read from its --log, never waited for on the clock.
"""

from __future__ import annotations

import shutil
import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

from support import need
from usdretime import shots
from usdretime.viewer.frame import PANEL_WIDTH, Layout
from usdretime.viewer.picture import chart_geometry

pytestmark = [pytest.mark.display, pytest.mark.slow]

WIN = (1000, 640)  # conftest's WINDOW


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def test_hovering_a_chart_key_reads_out_its_old_and_new_frame_and_n_snaps_the_new_keys(display, tmp_path, viewer_window):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, sketch = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--sketch", str(sketch), "--chart"], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "ready", "ready")
    old, new = np.array(e["key_times"]), np.array(e["new_key_times"])
    assert not np.allclose(new, np.round(new))  # the matched timing is not on whole frames
    cg = chart_geometry(Layout(WIN, chart=True, timeline=True, panel=PANEL_WIDTH).chart_rect(), SimpleNamespace(key_times=old),
                        SimpleNamespace(new_key_times=new))
    i = int(np.argmax(np.diff(cg.x_old) > 12)) + 1  # a key whose tick stands clear of its neighbours
    x, y = cg.x_old[i], cg.y_old
    _xdo("mousemove", str(int(round(x))), str(int(round(WIN[1] - y))))
    h = v.wait(lambda e: e["event"] == "hover" and e["key"] is not None, "the hover read-out")
    assert h["key"] == i and h["text"] == f"key {i}: frame {old[i]:g} -> {new[i]:.2f} ({new[i] - old[i]:+.2f})"
    _xdo("mousemove", "300", "150")
    _xdo("key", "n")
    e = v.action("snap")
    snapped = np.array(e["new_key_times"])
    assert e["options"]["snap"] == 1.0 and np.allclose(snapped, np.round(snapped)) and e["matched"]
    assert np.allclose(snapped, np.round(new), atol=1.0)  # each key to a whole frame beside its own
    _xdo("key", "ctrl+z")
    e = v.action("undo")
    assert "snap" not in e["options"] and np.allclose(e["new_key_times"], new)


@pytest.mark.gl
def test_the_chart_draws_its_legend_swatches_in_the_old_and_new_colours_and_its_axis_titles(gl_ctx, make_peak_stage):
    """Offscreen: the legend's swatches beside the speed axis' title are the old and new colours, where
    ``chart_rows`` lays them out (x0 + 150 and + 280, 8 px above the speed axis' top), and the titles are drawn."""
    from dataclasses import replace

    from usdretime.sketch import make_sketch
    from usdretime.viewer import picture as pic
    from usdretime.viewer.camera import named_camera
    from usdretime.viewer.frame import render_offscreen
    from usdretime.viewer.models import Session, ShotModel

    size = (800, 460)
    s = Session(ShotModel(make_peak_stage(with_cube=False)), target="/World/Dot")
    t = np.linspace(0, 1, 60)
    s.take(make_sketch(t, t * 2, 2 * (1 - np.abs(2 * t - 1)), view="front"))
    assert s.timing is not None
    cam = replace(named_camera("front"), center=(1.0, 1.0, 0.0), half_height=1.5, depth=10.0)
    img = render_offscreen(gl_ctx, s, cam, size, chart=True, samples=0)
    rect = Layout(size, chart=True).chart_rect()
    cg = chart_geometry(rect, s.path, s.timing)
    x0 = float(rect.tx(cg.t0, cg.t0, cg.t1, pic.CHART_PAD))
    row = size[1] - 1 - int(round(cg.top + 8))  # image rows count down from the top
    for k, colour in enumerate((pic.OLD, pic.NEW)):
        px = img[row, int(round(x0 + 150 + 130 * k + 9))].astype(float)
        assert np.abs(px - np.array(colour[:3]) * 255).max() <= 40, (k, px)
    title = img[row - 4:row + 5, int(x0) + 6:int(x0) + 140]  # "SPEED (UNITS/S)"
    assert (np.abs(title.astype(float) - np.array(pic.OLD[:3]) * 255).max(axis=2) <= 40).sum() > 60
