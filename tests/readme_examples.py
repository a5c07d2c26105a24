"""The README's examples are tests: Sybil collects README.md's ```python and ```sh blocks and runs them.

Sybil (https://sybil.readthedocs.io) parses the Markdown, keeps the blocks in document order, honours
``<!-- skip: next "reason" -->`` comments (reported by pytest as skips with that reason) and runs
Python blocks in one namespace. It has no shell runner of its own, so ``run_shell_block`` below is
the evaluator it is given for ``sh`` blocks (Sybil's documented way to add a language).

The whole README runs as a reader following along would: in one fresh folder (made in ``setup``,
removed in ``teardown``), every block in turn, with the venv's ``bin`` (where ``usdretime`` is) first
on PATH. A shell block whose lines start with ``$ `` is a transcript: the ``$`` lines are the
commands and the rest is what they must print (``...`` stands for any text, as in doctest). Any other
shell block is a script: it must exit 0.
"""

from __future__ import annotations

import contextlib
import doctest
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from sybil import Example, Sybil
from sybil.evaluators.python import PythonEvaluator
from sybil.parsers.markdown import CodeBlockParser, SkipParser

REPO = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent  # the suite runs on .venv/bin/python; usdretime sits beside it
WORKDIR = "_readme_workdir"  # namespace key of the folder the README's examples run in
SHELL_TIMEOUT = 300  # seconds; a hung block fails instead of hanging the suite
# doctest's own matcher for expected output: "..." matches any text, newlines included
_CHECKER = doctest.OutputChecker()
_FLAGS = doctest.ELLIPSIS


def setup(namespace: dict[str, Any]) -> None:
    """One fresh folder for the whole README, so later blocks find the files earlier ones wrote."""
    namespace[WORKDIR] = tempfile.mkdtemp(prefix="usdretime-readme-")


def teardown(namespace: dict[str, Any]) -> None:
    shutil.rmtree(namespace.pop(WORKDIR), ignore_errors=True)


def transcript(source: str) -> tuple[str, str] | None:
    """``(commands, expected output)`` of a ``$ ``-prompted block; ``None`` for a plain script."""
    lines = source.splitlines()
    if not any(line.startswith("$ ") for line in lines):
        return None
    commands, expected, continued = [], [], False
    for line in lines:
        if line.startswith("$ ") or continued:
            command = line[2:] if line.startswith("$ ") and not continued else line
            commands.append(command)
            continued = command.endswith("\\")
        else:
            expected.append(line)
    return "\n".join(commands) + "\n", "\n".join(expected).strip("\n") + "\n"


def run_shell_block(example: Example) -> str | None:
    """Run one ``sh`` block under bash in the README's folder; a string back is Sybil's failure."""
    source = str(example.parsed)
    parsed = transcript(source)
    script = parsed[0] if parsed else source
    env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    try:
        p = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", script],
            cwd=example.namespace[WORKDIR],
            env=env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=SHELL_TIMEOUT,
        )
    except subprocess.TimeoutExpired as e:
        return f"README block did not finish in {SHELL_TIMEOUT} s:\n{script}\nstdout so far:\n{e.stdout}"
    if p.returncode != 0:
        return f"README block exited {p.returncode}:\n{script}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    if parsed and not _CHECKER.check_output(parsed[1], p.stdout, _FLAGS):
        diff = _CHECKER.output_difference(doctest.Example(script, parsed[1]), p.stdout, _FLAGS)
        return f"README block printed something else than the README shows:\n{script}\n{diff}"
    return None


_python = PythonEvaluator()


def run_python_block(example: Example) -> None:
    """Run a ``python`` block as Sybil does, but inside the README's folder (its paths are relative)."""
    with contextlib.chdir(example.namespace[WORKDIR]):
        _python(example)


readme = Sybil(
    parsers=[
        SkipParser(),
        CodeBlockParser(language="python", evaluator=run_python_block),
        CodeBlockParser(language="sh", evaluator=run_shell_block),
    ],
    path=str(REPO),
    patterns=["README.md"],
    setup=setup,
    teardown=teardown,
)

pytest_collect_file = readme.pytest()
