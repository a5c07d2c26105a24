"""End to end under Xvfb: per-frame spacing ticks on the path, for the old timing and the new.

In the real window with a matched take, a tick sits on the drawn path at every whole frame of the shot's
timing and at every whole frame of the new one; between two keys there are as many new ticks as the new
timing gives that stretch frames (an ease bunches them up), and T hides them. The state is read from the
viewer's --log, never waited for on the clock.
"""

from __future__ import annotations

import math
import shutil
import subprocess

import numpy as np
import pytest

from support import need
from usdretime import shots

pytestmark = [pytest.mark.display, pytest.mark.slow]


def _xdo(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=5)


def _distance_to_polyline(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    u = np.clip(np.einsum("ijk,jk->ij", p[:, None, :] - a[None], ab) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
    q = a[None] + u[..., None] * ab[None]
    return np.min(np.linalg.norm(p[:, None, :] - q, axis=2), axis=1)


def _whole_frames(a: float, b: float) -> int:
    """Whole frames f with a <= f < b."""
    return max(0, math.ceil(b - 1e-9) - math.ceil(a - 1e-9))


def test_spacing_ticks_mark_every_frame_of_the_old_and_the_new_timing_on_the_drawn_path(display, tmp_path, viewer_window):
    need(shutil.which("xdotool") is not None, "xdotool is not installed")
    info, sketch = shots.build("ball", tmp_path)
    v = viewer_window([str(info.file), "--sketch", str(sketch)], tmp_path / "viewer.jsonl", display)
    e = v.wait(lambda e: e["event"] == "ready", "ready")
    assert e["matched"]
    sp, keys, new_keys = e["spacing"], e["key_times"], e["new_key_times"]
    old_px, new_px, path_px = np.array(sp["old"]), np.array(sp["new"]), np.array(e["path_px"])
    assert len(old_px) == math.floor(keys[-1] + 1e-9) - math.ceil(keys[0] - 1e-9) + 1
    assert len(new_px) == math.floor(new_keys[-1] + 1e-9) - math.ceil(new_keys[0] - 1e-9) + 1
    assert len(new_px) != len(old_px)  # the take changed the timing's length
    assert _distance_to_polyline(old_px, path_px).max() < 1.5 and _distance_to_polyline(new_px, path_px).max() < 1.5
    new_t = np.array(sp["new_times"])  # the old stage time each new frame shows
    for i in range(len(keys) - 1):
        inside = int(np.sum((new_t >= keys[i] - 1e-6) & (new_t < keys[i + 1] - 1e-6)))
        assert inside == _whole_frames(new_keys[i], new_keys[i + 1]), (i, keys[i], new_keys[i])
    _xdo("mousemove", "300", "200")
    _xdo("key", "t")
    assert not v.action("spacing")["spacing"]["shown"]
