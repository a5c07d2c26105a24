"""The devices package loads no USD: proved in a fresh interpreter, so other tests' imports cannot hide a leak."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import usdretime.devices

MODULES = sorted(
    f"usdretime.devices.{p.stem}" for p in Path(usdretime.devices.__file__).parent.glob("*.py") if p.stem != "__init__"
)


def test_every_devices_module_loads_without_pxr() -> None:
    assert "usdretime.devices.isdv4" in MODULES and "usdretime.devices.cli" in MODULES
    code = (
        "import sys, importlib\n"
        "import usdretime.devices\n"
        f"for m in {MODULES!r}: importlib.import_module(m)\n"
        "bad = sorted(m for m in sys.modules if m == 'pxr' or m.startswith('pxr.'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ""


def test_importing_the_cli_plugin_loads_no_serial_or_glfw() -> None:
    code = (
        "import sys\n"
        "import usdretime.devices.cli\n"
        "print(','.join(sorted(m for m in ('serial', 'glfw', 'pxr') if m in sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ""
