"""The DCC install the README promises: a fresh venv with only usd-core and numpy, then
``pip install --no-deps`` of this repository, runs ``usdretime demo`` and the README's Python example.

A DCC's Python brings its own pxr and rarely anything else; the core must then retime with what it has
(dp falls back to its numpy warping without dtaidistance). The venv is real and pip is real: the packages
come from pip's cache or the package registry, as they would for a user.
"""

from __future__ import annotations

import subprocess
import sys
import venv
from pathlib import Path

import pytest
from support import REPO

pytestmark = pytest.mark.slow

API_EXAMPLE = """
import usdretime
from pxr import Usd
from usdretime.timing import _dp as dp
stage = Usd.Stage.Open("demo/ball.usda")
tp = usdretime.retime(stage, target="/World/Ball", sketch=usdretime.read_sketch("demo/ball.sketch.json"))
tp.save("api.pass.usda", root="api.retimed.usda", shot="demo/ball.usda")
import importlib.util
print(dp.WARPING, importlib.util.find_spec("dtaidistance") is None and importlib.util.find_spec("scipy") is None, len(tp.new_key_times))
"""


def _pip(py: Path, *args: str) -> None:
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", *args],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]


def test_a_venv_with_only_usd_core_and_numpy_runs_the_demo_and_the_python_example(tmp_path: Path) -> None:
    env_dir = tmp_path / "dcc"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    numpy_version = subprocess.run([sys.executable, "-c", "import numpy; print(numpy.__version__)"],
                                   capture_output=True, text=True, check=True).stdout.strip()
    _pip(py, "usd-core", f"numpy=={numpy_version}")
    _pip(py, "--no-deps", str(REPO))
    demo = subprocess.run([str(env_dir / "bin" / "usdretime"), "demo", "demo"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert demo.returncode == 0, demo.stderr
    assert "matched 6 feature(s)" in demo.stdout and (tmp_path / "demo" / "ball.retimed.usda").is_file()
    api = subprocess.run([str(py), "-c", API_EXAMPLE], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert api.returncode == 0, api.stderr
    warping, neither, keys = api.stdout.split()
    assert (warping, neither, int(keys)) == ("numpy", "True", 22)  # no dtaidistance, no scipy: the core runs on numpy
    assert (tmp_path / "api.pass.usda").is_file() and (tmp_path / "api.retimed.usda").is_file()
