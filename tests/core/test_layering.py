"""The import layering holds (import-linter's contracts in pyproject.toml), on the distribution's layout.

The contracts are run by scripts/lint_imports.py, which lays usdretime out as installed (viewer and
devices inside it) and calls the venv's lint-imports; these tests run it under plain pytest too, prove
that the layout really puts viewer and devices under the contracts (a probe import in a copy breaks
them), and look for import cycles between single modules, which import-linter's package-level
acyclic_siblings contract cannot see (a package's __init__ and the modules under it).
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "lint_imports.py"


def _lint_imports_module():
    spec = importlib.util.spec_from_file_location("lint_imports", SCRIPT)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


lint = _lint_imports_module()


def test_lint_imports_is_installed_beside_the_interpreter() -> None:
    assert lint.LINT_IMPORTS.exists(), f"{lint.LINT_IMPORTS}: install the test extra (pip install -e '.[test]')"


def test_every_import_contract_is_kept() -> None:
    result = lint.run([])
    assert result.returncode == 0, result.stdout + result.stderr
    assert ", 0 broken." in result.stdout


def test_the_staged_layout_holds_viewer_and_devices_inside_usdretime(tmp_path: Path) -> None:
    stage = lint.stage_distribution(tmp_path)
    assert (stage / "usdretime" / "viewer" / "app.py").resolve() == REPO / "viewer" / "app.py"
    assert (stage / "usdretime" / "devices" / "source.py").resolve() == REPO / "devices" / "source.py"
    assert (stage / "usdretime" / "usd" / "retime.py").resolve() == REPO / "usdretime" / "usd" / "retime.py"


def _stage_with_probe(tmp_path: Path, package: str, files: dict[str, str]) -> Path:
    """The distribution staged with ``package`` (viewer or devices) replaced by a copy holding ``files``."""
    copy = tmp_path / "src" / package
    shutil.copytree(REPO / package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    for name, text in files.items():
        (copy / name).write_text(textwrap.dedent(text))
    mapping = lint.package_dirs()
    mapping[f"usdretime.{package}"] = copy
    return lint.stage_distribution(tmp_path / "stage", mapping)


def test_a_device_importing_pxr_or_usd_breaks_its_contracts(tmp_path: Path) -> None:
    stage = _stage_with_probe(tmp_path, "devices", {"probe.py": "import pxr\nimport usdretime.usd.stage\n"})
    result = lint.run(["--contract", "devices-no-pxr", "--contract", "devices-use-sketch"], stage=stage)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "usdretime.devices.probe -> pxr" in result.stdout
    assert "usdretime.devices.probe -> usdretime.usd.stage" in result.stdout
    assert "Contracts: 0 kept, 2 broken." in result.stdout


def test_a_cycle_in_the_viewer_breaks_the_acyclic_contract(tmp_path: Path) -> None:
    probes = {"probe_a.py": "from usdretime.viewer import probe_b\n", "probe_b.py": "from usdretime.viewer import probe_a\n"}
    stage = _stage_with_probe(tmp_path, "viewer", probes)
    result = lint.run(["--contract", "acyclic"], stage=stage)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "No cycles are allowed in usdretime.viewer." in result.stdout


CYCLES = """
import sys
import grimp

graph = grimp.build_graph("usdretime", cache_dir=None)
assert "usdretime.viewer.app" in graph.modules and "usdretime.devices.source" in graph.modules
edges = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in graph.modules}
index, low, stack, on_stack, cycles = {}, {}, [], set(), []


def connect(v):  # Tarjan's strongly connected components; the graph has ~100 modules
    index[v] = low[v] = len(index)
    stack.append(v)
    on_stack.add(v)
    for w in edges[v]:
        if w not in index:
            connect(w)
            low[v] = min(low[v], low[w])
        elif w in on_stack:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        component = []
        while True:
            w = stack.pop()
            on_stack.discard(w)
            component.append(w)
            if w == v:
                break
        if len(component) > 1:
            cycles.append(sorted(component))


for m in sorted(edges):
    if m not in index:
        connect(m)
for c in cycles:
    print(" <-> ".join(c))
"""


def test_no_two_modules_of_the_distribution_import_each_other(tmp_path: Path) -> None:
    # grimp ships no cycle search between single modules, so a strongly-connected-components pass over its graph;
    # run in the staged folder (a fresh interpreter) so grimp reads viewer and devices too
    stage = lint.stage_distribution(tmp_path)
    result = subprocess.run([sys.executable, "-c", CYCLES], cwd=stage, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "", "import cycles:\n" + result.stdout
