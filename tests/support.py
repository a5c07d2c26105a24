"""Helpers shared by the test suites (on pytest's ``pythonpath``)."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def need(condition: bool, reason: str) -> None:
    """Skip when ``condition`` is false — except in CI, where a missing display or EGL is a failure."""
    if condition:
        return
    if in_ci():
        pytest.fail(f"CI must have this: {reason}")
    pytest.skip(reason)


@dataclass(frozen=True)
class Run:
    code: int
    out: str
    err: str


def run_cli(*args: str, cwd: str | os.PathLike[str] | None = None, timeout: float = 120, env: dict | None = None) -> Run:
    """Run ``usdretime ARGS`` in a subprocess, the way a user would, and capture what it printed."""
    e = dict(os.environ)
    e.update(env or {})
    p = subprocess.run(
        [sys.executable, "-m", "usdretime.cli", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=e,
    )
    return Run(p.returncode, p.stdout, p.stderr)


def assert_one_line_error(run: Run, code: int, *needles: str) -> None:
    """A failure is one clear line on stderr (no traceback) with the given exit status."""
    assert run.code == code, (run.code, run.out, run.err)
    lines = [l for l in run.err.splitlines() if l.strip()]
    assert len(lines) == 1, run.err
    assert "Traceback" not in run.err
    for n in needles:
        assert n.lower() in lines[0].lower(), (n, lines[0])
