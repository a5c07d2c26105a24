"""``usdretime --help`` and a usage error load none of the heavy libraries.

Building the parser used to import scipy.signal (~2 s), numpy, dtaidistance and the whole timing
engine; every command, the viewer's start and each CLI test paid for it. This checks which modules
the real entry point has loaded when it exits, not how long it took (bench/startup.py times it).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = {"numpy", "scipy", "pxr", "dtaidistance", "imgui_bundle", "glfw", "moderngl", "OpenGL", "serial", "evdev"}

PROBE = """
import atexit, sys
atexit.register(lambda: print("MODULES " + " ".join(sorted(sys.modules)), file=sys.__stdout__, flush=True))
from usdretime.cli import main
sys.exit(main(sys.argv[1:]))
"""


def all_modules_at_exit(*argv: str) -> tuple[int, set[str], str]:
    """Run the CLI's ``main`` in a fresh interpreter; its exit status, every module loaded by then, stderr."""
    p = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=120)
    line = next(x for x in p.stdout.splitlines() if x.startswith("MODULES "))
    return p.returncode, set(line.split()[1:]), p.stderr


def modules_at_exit(*argv: str) -> tuple[int, set[str], str]:
    """Like all_modules_at_exit, but only the top-level packages."""
    code, mods, err = all_modules_at_exit(*argv)
    return code, {m.split(".")[0] for m in mods}, err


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


# What a plain retime (a shot file, no skeleton, no --range/--snap/--path-peaks) has no use for: each is
# loaded only when asked for, and together they were ~30 ms of every retime's start.
UNUSED_BY_A_PLAIN_RETIME = {
    "pxr.UsdSkel",  # only for a prim that can be part of a character (usdretime.usd.skel_types)
    "usdretime.usd.skel",
    "usdretime.shots",  # only when SHOT is a built-in shot's name, not a file
    "usdretime.timing._partial",  # --range, --blend
    "usdretime.timing._snap",  # --snap
    "usdretime.timing._editing",  # --path-peaks, --sketch-peaks
    "usdretime.usd.instances",  # a group with instances in it
    "usdretime.timing._dtw",  # the numpy warping, where dtaidistance's C code is not installed
    "usdretime.cli.passes",  # the other commands' parsers
    "usdretime.devices.cli",
    "usdretime.viewer.cli",
}


def test_a_plain_retime_of_a_shot_file_loads_no_skeleton_shot_registry_range_snap_or_edit_code(tmp_path: Path) -> None:
    from usdretime import shots

    info, sketch = shots.build("ball", tmp_path)
    out = tmp_path / "ball.pass.usda"
    code, mods, err = all_modules_at_exit(
        "retime", str(info.file), "--target", info.target, "--sketch", str(sketch), "-o", str(out), "--quiet"
    )
    assert code == 0, err
    assert out.is_file()
    assert "pxr.UsdGeom" in mods and "usdretime.timing._engine" in mods  # the probe sees the retime's own modules
    assert mods & UNUSED_BY_A_PLAIN_RETIME == set()


def test_a_retime_with_a_range_and_a_snap_loads_their_code_and_a_character_its_skeleton(tmp_path: Path) -> None:
    from usdretime import shots

    info, sketch = shots.build("ball", tmp_path)
    code, mods, err = all_modules_at_exit(
        "retime", str(info.file), "--target", info.target, "--sketch", str(sketch), "-o", str(tmp_path / "p.usda"),
        "--range", "1:61", "--snap", "1", "--quiet",
    )
    assert code == 0, err
    assert {"usdretime.timing._partial", "usdretime.timing._snap"} <= mods
    info, sketch = shots.build("skinned", tmp_path)
    code, mods, err = all_modules_at_exit(
        "retime", str(info.file), "--target", info.target, "--sketch", str(sketch), "-o", str(tmp_path / "s.usda"), "--quiet"
    )
    assert code == 0, err
    assert {"pxr.UsdSkel", "usdretime.usd.skel"} <= mods


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _named(defaults: dict[str, object]) -> dict[str, object]:
    """Defaults with functions by qualified name (a handler may be a closure made per parser)."""
    return {k: getattr(v, "__qualname__", v) for k, v in defaults.items()}


def test_the_parser_built_for_one_command_is_that_command_of_the_whole_parser() -> None:
    """``main`` builds only the plugins that add to the named command; each command's help, defaults and
    options are then the whole parser's, so no plugin's command list in ``PLUGINS`` can be short."""
    from usdretime.cli.dispatch import build_parser

    whole = _subcommands(build_parser())
    assert {"retime", "peaks", "demo", "passes", "bake", "shots", "record", "devices", "view", "render"} <= set(whole)
    for name, full in whole.items():
        one = _subcommands(build_parser([name, "--help"]))
        assert name in one
        assert one[name].format_help() == full.format_help(), name
        assert _named(one[name]._defaults) == _named(full._defaults), name  # the handler, and what another plugin sets
    assert set(_subcommands(build_parser(["retime"]))) == {"retime", "peaks", "demo"}
    assert set(_subcommands(build_parser(["frobnicate"]))) == set(whole)  # the error lists every command
    assert set(_subcommands(build_parser(["--help"]))) == set(whole)
