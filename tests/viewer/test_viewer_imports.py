"""The viewer draws its panels without PyOpenGL.

imgui-bundle's own backend draws through PyOpenGL, whose import alone was 0.3–0.7 s of the viewer's
start; the viewer draws ImGui through moderngl instead (viewer/imgui_gl.py). This checks which
modules a real ``usdretime view`` has loaded when it exits after showing a frame, not how long it
took (bench/startup.py times it), in the style of tests/core/test_cli_startup_imports.py.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.display

PROBE = """
import atexit, sys
atexit.register(lambda: print("MODULES " + " ".join(sorted(sys.modules)), file=sys.__stdout__, flush=True))
from usdretime.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_the_viewer_shows_the_ball_with_its_panels_and_never_imports_pyopengl(display: str, tmp_path: Path) -> None:
    png = tmp_path / "first.png"
    p = subprocess.run([sys.executable, "-c", PROBE, "view", "ball", "--frames", "1", "--size", "640x400", "--screenshot", str(png)],
                       cwd=tmp_path, env=dict(os.environ, DISPLAY=display), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    line = next(x for x in p.stdout.splitlines() if x.startswith("MODULES "))
    mods = set(line.split()[1:])
    assert {"imgui_bundle", "moderngl", "usdretime.viewer.imgui_gl"} <= mods  # the frame was drawn with imgui, through moderngl
    assert not {m for m in mods if m == "OpenGL" or m.startswith(("OpenGL.", "imgui_bundle.python_backends"))}
    assert png.exists()
    # a shot without skeletons, acted with the mouse: no UsdSkel and no serial or tablet code (~20 ms of the start)
    assert "usdretime.devices.pointer" in mods and "usdretime.viewer.models.session" in mods
    assert not mods & {"pxr.UsdSkel", "usdretime.usd.skel", "usdretime.devices.serialport", "usdretime.devices.evdev", "serial"}
