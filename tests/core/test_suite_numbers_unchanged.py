"""The accuracy and matching suites give the numbers recorded in tests/core/data/suite_numbers.json.

A fresh run of tests/suite_numbers.py must match it: every case and matcher, the same new key times and
warp within 1e-9 frames, the same matcher reported, the same refusals. The suite runs the check mode of
scripts/suite_numbers.py (its default); only `scripts/suite_numbers.py --write` rewrites the file, and it
refuses with CI set.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from support import REPO

from suite_numbers import TOL, differences

BEFORE = Path(__file__).parent / "data" / "suite_numbers.json"
SCRIPT = REPO / "scripts" / "suite_numbers.py"


def _script():
    spec = importlib.util.spec_from_file_location("suite_numbers_script", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow  # every suite case: 12-17 s; the full run has it, the inner loop does not
def test_the_accuracy_and_matching_suites_give_the_numbers_recorded(capsys) -> None:
    code = _script().main([])  # the check mode: computes, prints every difference, writes nothing
    out = capsys.readouterr().out
    assert code == 0, out[-6000:]
    assert f"no difference from {BEFORE.name}" in out


def test_rewriting_the_suite_numbers_with_ci_set_exits_1_and_changes_no_file() -> None:
    data = BEFORE.parent
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in data.glob("*.json")}
    p = subprocess.run([sys.executable, str(SCRIPT), "--write"], capture_output=True, text=True, env=dict(os.environ, CI="true"), timeout=60)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "refusing" in p.stderr and "CI" in p.stderr
    assert {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in data.glob("*.json")} == before


def test_a_moved_key_a_changed_matcher_and_a_new_refusal_are_each_reported() -> None:
    # the comparison itself: it names each kind of change (the data above gives it nothing to find)
    before = json.loads(BEFORE.read_text())["suites"]
    after = json.loads(json.dumps(before))
    case = after["accuracy"]["bouncing seed=1"]["methods"]
    case["auto"]["key_times"][3] += 2 * TOL
    case["peaks"]["method"] = "dp"
    case["dp"] = {"refused": "MatchError"}
    del after["matching"]["taps"]["taps spread 0"]
    found = {(c, m, k) for c, m, k, _, _ in differences(before, after)}
    assert ("accuracy: bouncing seed=1", "auto", "key_times[3]") in found
    assert ("accuracy: bouncing seed=1", "peaks", "method") in found
    assert ("accuracy: bouncing seed=1", "dp", "refused") in found
    assert ("taps: taps spread 0", "-", "case") in found
    assert len(differences(before, before)) == 0
