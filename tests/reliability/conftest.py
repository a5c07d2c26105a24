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


@pytest.fixture
def victim(tmp_path: Path):
    """A folder beside the test's scratch folder holding files a stray write or delete would reach (a layer,
    a pass-shaped file, a spreadsheet), hashed before the test and after: nothing outside may change."""
    from reliability.common import hashes

    v = tmp_path / "victim"
    v.mkdir()
    (v / "precious.usda").write_text("#usda 1.0\n")
    (v / "budget.xlsx").write_bytes(b"PK\x03\x04 a spreadsheet")
    (v / ".hidden.tmp-2019.txt").write_text("a user's own hidden file")
    before = hashes(v)
    yield v
    assert hashes(v) == before, "a file outside the scratch folder changed"


@pytest.fixture
def work(tmp_path: Path, victim: Path):
    """The scratch folder: the built-in ball shot (``ball.usda``, ``ball.sketch.json``) and nothing else."""
    from usdretime import shots

    w = tmp_path / "work"
    w.mkdir()
    shots.build("ball", w)
    return w
