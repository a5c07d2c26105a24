"""``usdretime.retime`` is the function the README calls, whatever imported the module that defines it.

A package attribute and a submodule of the same name clash: importing the submodule makes Python set
the package attribute to the module. Each case runs in a fresh interpreter, so the import order is the
one written here and not whatever the rest of the suite happened to import first.
"""

from __future__ import annotations

import inspect
import subprocess
import sys
import types

import pytest

import usdretime

# the module that defines retime (usdretime.retime now; the name is read from the package's own map
# so the test follows a move of the module)
DEFINING = usdretime._LAZY["retime"]

CHECK = (
    "import inspect, sys, types, usdretime\n"
    "f = usdretime.retime\n"
    "assert inspect.isfunction(f), repr(f)\n"
    "assert f is getattr(sys.modules[f.__module__], 'retime'), (f, f.__module__)\n"
    "from usdretime import retime\n"
    "assert retime is f\n"
    "assert inspect.isfunction(usdretime.time_keys) and usdretime.time_keys.__name__ == 'time_keys'\n"
    "assert inspect.isclass(usdretime.TimingPass) and usdretime.TimingPass.__name__ == 'TimingPass'\n"
    "assert inspect.isfunction(usdretime.read_sketch)\n"
    "assert isinstance(usdretime.errors, types.ModuleType)\n"
    "print('ok')\n"
)


def run_fresh(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "first",
    [
        "",  # nothing imported before the package attribute is read
        f"import {DEFINING}",
        f"from {DEFINING} import time_keys",
        f"import importlib; importlib.import_module({DEFINING!r})",
        f"import {DEFINING} as m; import {DEFINING}",
    ],
    ids=["nothing-first", "import-submodule", "from-submodule", "import_module", "import-as"],
)
def test_retime_is_the_function_whatever_was_imported_first(first: str) -> None:
    p = run_fresh(f"{first}\n{CHECK}")
    assert p.returncode == 0 and p.stdout.split() == ["ok"], p.stderr


def test_retime_stays_the_function_when_the_submodule_is_imported_after_it() -> None:
    code = f"import usdretime\nf = usdretime.retime\nimport {DEFINING}\nassert usdretime.retime is f\n{CHECK}"
    p = run_fresh(code)
    assert p.returncode == 0 and p.stdout.split() == ["ok"], p.stderr


def test_retime_is_the_function_in_this_process_after_the_suite_imported_the_submodule() -> None:
    import importlib

    importlib.import_module(DEFINING)
    assert inspect.isfunction(usdretime.retime)
    assert usdretime.retime is getattr(sys.modules[DEFINING], "retime")
    assert isinstance(sys.modules[DEFINING], types.ModuleType)  # the module itself stays importable


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'nonesuch'"):
        usdretime.nonesuch  # noqa: B018
