"""The core stays free of GL, GLFW and serial; the sketch format stays free of pxr."""

from __future__ import annotations

import subprocess
import sys

import pytest


def loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return {m.split(".")[0] for m in out.split()}


@pytest.mark.parametrize(
    "statement",
    [
        "import usdretime",
        "import usdretime.passes.retime, usdretime.cli.commands, usdretime.usd.layers, usdretime.usd.splines",
        "import usdretime.cli; usdretime.cli.build_parser()",
    ],
)
def test_core_loads_no_gl_glfw_or_serial(statement: str) -> None:
    mods = loaded_after(statement)
    assert not mods & {"moderngl", "glfw", "serial", "imgui_bundle", "OpenGL"}


@pytest.mark.parametrize("module", ["usdretime", "usdretime.sketch", "usdretime.errors", "usdretime.synth", "usdretime.timing._warp"])
def test_pxr_free_modules_load_no_pxr(module: str) -> None:
    assert "pxr" not in loaded_after(f"import {module}")


def test_public_api_is_exported_lazily() -> None:
    code = (
        "import sys, usdretime; "
        "print(usdretime.TimeWarp.__module__, usdretime.Sketch.__module__, 'pxr' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["usdretime.timing._warp", "usdretime.sketch.model", "False"]


def test_viewer_and_devices_are_not_top_level_imports() -> None:
    code = "import importlib.util as u; print(u.find_spec('viewer') is None, u.find_spec('devices') is None)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/").stdout
    assert out.split() == ["True", "True"]
