"""Budgets and result records for the reliability suites.

The CI budget is the default; ``scripts/reliability.py`` raises it through the environment and
collects what each test records (``record(name, **numbers)``) into ``docs/RELIABILITY.md``:

    USDRETIME_KILLS            random SIGKILLs of a forked writer (default 200)
    USDRETIME_RACES            rounds of two concurrent ``retime --onto`` (default 50)
    USDRETIME_FUZZ_EXAMPLES    hypothesis examples per fuzz test (default 60)
    USDRETIME_RELIABILITY_OUT  a folder: each test writes ``<name>.json`` there
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest



@pytest.fixture
def record():
    """``record(name, **data)``: keep a test's numbers for the reliability report."""
    out = os.environ.get("USDRETIME_RELIABILITY_OUT")

    def write(name: str, **data) -> None:
        if out:
            Path(out).mkdir(parents=True, exist_ok=True)
            (Path(out) / f"{name}.json").write_text(json.dumps(data, indent=1, default=str))

    return write
