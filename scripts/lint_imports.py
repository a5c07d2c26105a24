"""Run import-linter on usdretime as installed: with usdretime.viewer and usdretime.devices inside it.

The repository keeps viewer/ and devices/ as top-level folders mapped into the distribution by setuptools'
package-dir; grimp (import-linter's graph builder) walks only the usdretime/ folder it finds, so from the
source tree it would never see them (and the contracts that name them fail with "does not exist"). This
script lays the distribution out in a temporary folder of symlinks, read from pyproject.toml's package-dir
so it follows the packaging, and runs lint-imports there (grimp follows symlinks; the folder comes first on
sys.path, ahead of the editable install's finder). Arguments go on to lint-imports.

    python scripts/lint_imports.py [lint-imports options]
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def package_dirs(pyproject: Path = REPO / "pyproject.toml") -> dict[str, Path]:
    """The distribution's packages that have a folder of their own, as package-dir maps them."""
    setuptools = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]
    return {name: (pyproject.parent / folder).resolve() for name, folder in setuptools["package-dir"].items()}


def stage_distribution(dest: Path, mapping: dict[str, Path] | None = None) -> Path:
    """Lay the packages out under ``dest`` as an install would (symlinks to the sources); returns ``dest``.

    A package maps to a folder ``dest/<dotted/path>`` whose entries link to its source folder's entries;
    a sub-package with a folder of its own (usdretime.viewer -> viewer/) is a link in its parent's folder.
    """
    mapping = package_dirs() if mapping is None else mapping
    for name in sorted(mapping, key=lambda n: n.count(".")):
        target = dest.joinpath(*name.split("."))
        source = mapping[name]
        if target.parent != dest and not target.parent.is_dir():
            raise SystemExit(f"lint_imports: package-dir maps {name} but not its parent package")
        if name.count(".") == 0:
            target.mkdir(parents=True)
            nested = {n.split(".")[1] for n in mapping if n.startswith(name + ".") and n.count(".") == 1}
            for entry in sorted(source.iterdir()):
                if entry.name not in nested and entry.name != "__pycache__":
                    (target / entry.name).symlink_to(entry)
        else:
            if target.is_symlink():  # the parent's folder holds one of the same name: the mapping wins
                target.unlink()
            target.symlink_to(source, target_is_directory=True)
    return dest


def run(args: list[str], stage: Path | None = None) -> subprocess.CompletedProcess[str]:
    """lint-imports with the repository's contracts on the staged distribution (a fresh one unless given)."""
    cmd = [str(LINT_IMPORTS), "--no-cache", "--no-logo", str(REPO / "pyproject.toml"), *args]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if stage is not None:
        return subprocess.run(cmd, cwd=stage, env=env, text=True, capture_output=True, check=False)
    with tempfile.TemporaryDirectory(prefix="usdretime-lint-") as tmp:
        stage_distribution(Path(tmp))
        return subprocess.run(cmd, cwd=tmp, env=env, text=True, capture_output=True, check=False)


def main() -> int:
    """Stage, lint, print lint-imports' report, and exit with its status."""
    if not LINT_IMPORTS.exists():
        print(f"lint_imports: {LINT_IMPORTS} is missing: install the test extra (pip install -e '.[test]')", file=sys.stderr)
        return 2
    result = run(sys.argv[1:])
    sys.stdout.write(result.stdout)
    sys.stderr.write(result.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
