#!/usr/bin/env python
"""Compute the accuracy and matching suites' numbers and write them as the data a refactor is checked against.

    python scripts/suite_numbers.py                       # writes tests/core/data/suite_numbers.json
    python scripts/suite_numbers.py --out /tmp/after.json # somewhere else (e.g. to diff by hand)
    python scripts/suite_numbers.py --print-only          # the two tables, nothing written

Every case of tests/core/test_core_accuracy.py and the matching suites, timed by auto, peaks and dp
(tests/suite_numbers.py). tests/core/test_suite_numbers_unchanged.py compares a fresh run against the
written file; rewrite it only when a change of the numbers is meant.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # tests/suite_numbers.py and the suites' own helpers

import suite_numbers  # noqa: E402

DEFAULT_OUT = REPO / "tests" / "core" / "data" / "suite_numbers.json"


def _commit() -> str:
    r = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else "unknown"


def dumps(doc: dict) -> str:
    """JSON with sorted keys, floats by repr (they read back bit for bit), each list of numbers on one line."""
    text = json.dumps(doc, sort_keys=True, indent=1, allow_nan=False)
    return re.sub(r"\[\s*([-+0-9.eE,\s]+?)\s*\]", lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="where to write the JSON (default %(default)s)")
    p.add_argument("--print-only", action="store_true", help="print the tables, write nothing")
    args = p.parse_args(argv)
    start = time.perf_counter()
    data = suite_numbers.compute()
    seconds = time.perf_counter() - start
    import usdretime

    for title, table in suite_numbers.rows(data).items():
        print(suite_numbers.format_table(title, table))
        print()
    print(f"computed in {seconds:.1f} s from {Path(usdretime.__file__).parent} at commit {_commit()}")
    if not args.print_only:
        doc = {"commit": _commit(), "suites": data}
        text = dumps(doc)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.out.with_name(args.out.name + ".tmp")
        tmp.write_text(text)
        tmp.replace(args.out)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
