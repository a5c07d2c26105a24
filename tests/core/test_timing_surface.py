"""usdretime.timing's public surface: every name it lists resolves to its private home, type checkers see the same
names, and importing it (for the CLI's METHODS, say) loads no numpy."""

from __future__ import annotations

import ast
import subprocess
import sys

from support import REPO

import usdretime.timing as timing


def test_every_public_name_resolves_to_the_private_module_that_defines_it() -> None:
    assert len(timing.__all__) > 40
    for name in timing.__all__:
        value = getattr(timing, name)
        home = timing._HOME[name]
        assert home.startswith("_") and getattr(sys.modules[f"usdretime.timing.{home}"], name) is value


def test_type_checkers_see_the_same_names_from_the_same_modules() -> None:
    tree = ast.parse((REPO / "usdretime" / "timing" / "__init__.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    seen = {a.name: node.module.rsplit(".", 1)[1] for node in block.body if isinstance(node, ast.ImportFrom) for a in node.names}
    assert seen == timing._HOME


def test_the_surface_loads_no_numpy_until_a_numeric_name_is_asked_for() -> None:
    code = ("import sys; from usdretime.timing import METHODS, DEFAULT_THRESHOLD; assert 'numpy' not in sys.modules, 'numpy'; "
            "from usdretime.timing import Stroke; assert 'numpy' in sys.modules; print(METHODS)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.strip() == "('auto', 'peaks', 'dp')", run.stderr


def test_an_unknown_name_is_an_attribute_error() -> None:
    try:
        timing.stroke  # the private module is not on the surface
    except AttributeError as e:
        assert "no attribute 'stroke'" in str(e)
    else:
        raise AssertionError("usdretime.timing.stroke resolved")
