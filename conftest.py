"""Session-wide test set-up: a virtual X display when none is given, and no silent skips in CI."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import pytest

# README.md's ```python and ```sh blocks collected as tests (Sybil; tests/readme_examples.py)
from readme_examples import pytest_collect_file  # noqa: E402,F401

_xvfb: subprocess.Popen | None = None


def _start_xvfb() -> None:
    """Start Xvfb on a free display (so the GLFW and xdotool tests have a real X server)."""
    global _xvfb
    if os.environ.get("DISPLAY") or not shutil.which("Xvfb"):
        return
    for n in range(90, 140):
        if os.path.exists(f"/tmp/.X11-unix/X{n}") or os.path.exists(f"/tmp/.X{n}-lock"):
            continue
        # -noreset: by default an X server resets when its last client disconnects, and a window test that
        # connects while it does fails "X11: Failed to open display" (one run in five with two CPU-bound
        # processes beside it, right after a test that called glfw.terminate)
        proc = subprocess.Popen(
            ["Xvfb", f":{n}", "-screen", "0", "1600x1000x24", "-nolisten", "tcp", "+extension", "GLX", "-noreset"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(100):
            if os.path.exists(f"/tmp/.X11-unix/X{n}"):
                break
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        if proc.poll() is None:
            _xvfb = proc
            os.environ["DISPLAY"] = f":{n}"
            return


def pytest_configure(config: pytest.Config) -> None:
    _start_xvfb()


def pytest_unconfigure(config: pytest.Config) -> None:
    if _xvfb is not None:
        _xvfb.terminate()
        try:
            _xvfb.wait(5)
        except subprocess.TimeoutExpired:
            _xvfb.kill()


@pytest.fixture
def display() -> str:
    """The X display for window tests (Xvfb started above); a failure in CI when there is none."""
    from support import need

    need(bool(os.environ.get("DISPLAY")), "no X display (install xvfb)")
    return os.environ["DISPLAY"]


@pytest.fixture(scope="module")
def _egl_context():
    """One offscreen EGL context per test module, left current on no thread when the module is done.

    moderngl makes a standalone context current and its release() does not undo that (EGL keeps a current
    context alive until it is no longer current), and a GLFW window's GLX context made current later in the
    same process then fails (X BadAccess on GLXMakeCurrent, and Xlib exits the process with status 1, no
    summary printed: test_render_pixels.py before test_pacing.py did so every time)."""
    from support import need

    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as e:  # any failure to get EGL means: no offscreen GL on this machine
        need(False, f"no EGL OpenGL context ({e})")
    yield ctx
    ctx.release()
    _egl_release_current()


def _egl_release_current() -> None:
    """eglMakeCurrent(display, no surface, no surface, no context) on this thread (moderngl has no call for it)."""
    import ctypes

    egl = ctypes.CDLL("libEGL.so.1")
    egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    egl.eglMakeCurrent.restype = ctypes.c_uint
    display = egl.eglGetCurrentDisplay()
    if display:
        assert egl.eglMakeCurrent(display, None, None, None), "eglMakeCurrent could not release the test's EGL context"


@pytest.fixture
def gl_ctx(_egl_context):
    """One offscreen EGL context for the session, with its error flag checked before and after each test."""
    ctx = _egl_context
    assert ctx.error == "GL_NO_ERROR"
    yield ctx
    assert ctx.error == "GL_NO_ERROR"
