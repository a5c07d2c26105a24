"""The accuracy and matching suites give the numbers they gave before the timing-engine refactor (issue 12, item 6).

tests/core/data/suite_numbers.json was computed on main before the refactor (scripts/suite_numbers.py);
a fresh run of tests/suite_numbers.py must match it: every case and matcher, the same new key times and
warp within 1e-9 frames, the same matcher reported, the same refusals.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from suite_numbers import compute

BEFORE = Path(__file__).parent / "data" / "suite_numbers.json"
TOL = 1e-9  # frames


def _cases(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    out = {f"accuracy: {n}": c for n, c in data["accuracy"].items()}
    out.update({f"{s}: {n}": c for s, cases in data["matching"].items() for n, c in cases.items()})
    return out


def differences(before: dict[str, Any], after: dict[str, Any]) -> list[tuple[str, str, str, Any, Any]]:
    """(case, method, what, before, after) for everything that is not the same (numbers: beyond TOL)."""
    out: list[tuple[str, str, str, Any, Any]] = []
    b, a = _cases(before), _cases(after)
    for name in sorted(b.keys() | a.keys()):
        if name not in a or name not in b:
            out.append((name, "-", "case", "present" if name in b else "missing", "present" if name in a else "missing"))
            continue
        for field in ("keys", "times"):
            _numbers(out, name, "known", field, b[name]["known"][field], a[name]["known"][field])
        for method in sorted(b[name]["methods"].keys() | a[name]["methods"].keys()):
            rb, ra = b[name]["methods"].get(method, {}), a[name]["methods"].get(method, {})
            if "refused" in rb or "refused" in ra:
                if rb.get("refused") != ra.get("refused"):
                    out.append((name, method, "refused", rb.get("refused"), ra.get("refused")))
                continue
            if rb.get("method") != ra.get("method"):
                out.append((name, method, "method", rb.get("method"), ra.get("method")))
            for field in ("key_times", "warp"):
                _numbers(out, name, method, field, rb.get(field, []), ra.get(field, []))
            for field in ("mean_error", "worst_error", "worst_key"):
                _numbers(out, name, method, field, [rb.get(field)], [ra.get(field)])
    return out


def _numbers(out: list, case: str, method: str, field: str, before: list, after: list) -> None:
    if len(before) != len(after):
        out.append((case, method, f"{field} count", len(before), len(after)))
        return
    for i, (x, y) in enumerate(zip(before, after)):
        if x is None or y is None or not math.isclose(x, y, rel_tol=0.0, abs_tol=TOL):
            out.append((case, method, f"{field}[{i}]" if len(before) > 1 else field, x, y))


def table(rows: list[tuple[str, str, str, Any, Any]], limit: int = 80) -> str:
    head = ("case", "method", "key", "before", "after")
    shown = [tuple(map(str, r)) for r in rows[:limit]]
    widths = [max(len(r[i]) for r in [head, *shown]) for i in range(5)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in [head, *shown]]
    if len(rows) > limit:
        lines.append(f"... and {len(rows) - limit} more")
    return "\n".join(lines)


@pytest.mark.slow  # every suite case: 12-17 s; the full run has it, the inner loop does not
def test_the_accuracy_and_matching_suites_give_the_numbers_they_gave_before_the_refactor() -> None:
    before = json.loads(BEFORE.read_text())["suites"]
    diffs = differences(before, compute())
    assert not diffs, f"{len(diffs)} difference(s) from {BEFORE.name}:\n" + table(diffs)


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
