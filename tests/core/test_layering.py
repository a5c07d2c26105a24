"""The import layering holds (import-linter's contracts in pyproject.toml), on the folder tools read.

usdretime/viewer and usdretime/devices are links to the top-level viewer/ and devices/ folders, so the
usdretime/ folder is laid out as the installed distribution and lint-imports (grimp) reads it as it
is. These tests run the contracts under plain pytest, prove that the links really put viewer and
devices under the contracts (a probe import in a copy breaks them), and look for import cycles
between single modules, which import-linter's package-level acyclic_siblings contract cannot see (a
package's __init__ and the modules under it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def lint_imports(args: list[str], cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    """lint-imports with the repository's contracts, reading the usdretime/ folder under ``cwd``."""
    cmd = [str(LINT_IMPORTS), "--no-cache", "--no-logo", "--config", str(REPO / "pyproject.toml"), *args]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run(cmd, cwd=cwd, env=env, text=True, capture_output=True, check=False)


def test_lint_imports_is_installed_beside_the_interpreter() -> None:
    assert LINT_IMPORTS.exists(), f"{LINT_IMPORTS}: install the test extra (pip install -e '.[test]')"


def test_every_import_contract_is_kept() -> None:
    result = lint_imports([])
    assert result.returncode == 0, result.stdout + result.stderr
    assert ", 0 broken." in result.stdout


def test_the_usdretime_folder_holds_viewer_and_devices_as_links_to_the_top_level_folders() -> None:
    for package in ("viewer", "devices"):
        link = REPO / "usdretime" / package
        assert link.is_symlink() and link.resolve() == REPO / package
    assert (REPO / "usdretime" / "viewer" / "app.py").resolve() == REPO / "viewer" / "app.py"


def _copy_with_probe(tmp_path: Path, package: str, files: dict[str, str]) -> Path:
    """A copy of the three folders (the links kept, so they point into the copy) with ``files`` added to ``package``."""
    ignore = shutil.ignore_patterns("__pycache__")
    for folder in ("usdretime", "viewer", "devices"):
        shutil.copytree(REPO / folder, tmp_path / folder, symlinks=True, ignore=ignore)
    for name, text in files.items():
        (tmp_path / package / name).write_text(textwrap.dedent(text))
    return tmp_path  # lint-imports puts its working folder first on sys.path, ahead of the editable install


def test_a_device_importing_pxr_or_usd_breaks_its_contracts(tmp_path: Path) -> None:
    copy = _copy_with_probe(tmp_path, "devices", {"probe.py": "import pxr\nimport usdretime.usd.stage\n"})
    result = lint_imports(["--contract", "devices-no-pxr", "--contract", "devices-use-sketch"], cwd=copy)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "usdretime.devices.probe -> pxr" in result.stdout
    assert "usdretime.devices.probe -> usdretime.usd.stage" in result.stdout
    assert "Contracts: 0 kept, 2 broken." in result.stdout


def test_a_cycle_in_the_viewer_breaks_the_acyclic_contract(tmp_path: Path) -> None:
    probes = {"probe_a.py": "from usdretime.viewer import probe_b\n", "probe_b.py": "from usdretime.viewer import probe_a\n"}
    copy = _copy_with_probe(tmp_path, "viewer", probes)
    result = lint_imports(["--contract", "acyclic"], cwd=copy)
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
    # (a fresh interpreter; grimp reads viewer and devices through usdretime/'s links)
    result = subprocess.run([sys.executable, "-c", CYCLES], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "", "import cycles:\n" + result.stdout
