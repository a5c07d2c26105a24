"""``usdretime --help`` and a usage error load none of the heavy libraries (issue 15, item 1).

Building the parser used to import scipy.signal (~2 s), numpy, dtaidistance and the whole timing
engine; every command, the viewer's start and each CLI test paid for it. This checks which modules
the real entry point has loaded when it exits, not how long it took (bench/startup.py times it).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = {"numpy", "scipy", "pxr", "dtaidistance", "imgui_bundle", "glfw", "moderngl", "OpenGL", "serial", "evdev"}

PROBE = """
import atexit, sys
atexit.register(lambda: print("MODULES " + " ".join(sorted(sys.modules)), file=sys.__stdout__, flush=True))
from usdretime.cli import main
sys.exit(main(sys.argv[1:]))
"""


def modules_at_exit(*argv: str) -> tuple[int, set[str], str]:
    """Run the CLI's ``main`` in a fresh interpreter; its exit status, the top-level packages loaded by then, stderr."""
    p = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=120)
    line = next(x for x in p.stdout.splitlines() if x.startswith("MODULES "))
    return p.returncode, {m.split(".")[0] for m in line.split()[1:]}, p.stderr


@pytest.mark.parametrize(
    "argv",
    [
        ("--help",),
        ("retime", "--help"),
        ("view", "--help"),
        ("record", "--help"),
    ],
    ids=["help", "retime-help", "view-help", "record-help"],
)
def test_help_loads_no_numpy_scipy_pxr_or_gl(argv: tuple[str, ...]) -> None:
    code, mods, _ = modules_at_exit(*argv)
    assert code == 0
    assert mods & HEAVY == set()


@pytest.mark.parametrize(
    "argv",
    [
        ("retime", "--bogus"),
        ("retime", "--target", "/Ball"),
        ("frobnicate",),
        ("retime", "--target", "/Ball", "--sketch", "s.json", "--match", "nope"),
    ],
    ids=["unknown-option", "missing-sketch", "unknown-command", "bad-choice"],
)
def test_usage_error_loads_no_numpy_scipy_pxr_or_gl(argv: tuple[str, ...]) -> None:
    code, mods, err = modules_at_exit(*argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1  # still the one-line usage error
    assert mods & HEAVY == set()


def test_retime_loads_no_scipy() -> None:
    """A real retime of the built-in ball needs pxr and numpy but not scipy (its peaks and smoothing are numpy)."""
    code = (
        "import sys, tempfile, pathlib\n"
        "from usdretime.cli import main\n"
        "d = pathlib.Path(tempfile.mkdtemp())\n"
        "rc = main(['demo', str(d / 'demo')])\n"
        "print('RC', rc, 'scipy' in sys.modules, 'pxr' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True).stdout
    assert out.split()[-4:] == ["RC", "0", "False", "True"]
