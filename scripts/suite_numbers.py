#!/usr/bin/env python
"""Compute the accuracy and matching suites' numbers and check them against the recorded ones (or rewrite those).

    python scripts/suite_numbers.py                       # check: prints every difference from the recorded JSON, exit 1 if any
    python scripts/suite_numbers.py --write               # rewrites tests/core/data/suite_numbers.json and short_cells.json (refused when CI is set)
    python scripts/suite_numbers.py --write --out /tmp/after.json  # somewhere else (e.g. to diff by hand)

Every case of tests/core/test_core_accuracy.py and the matching suites, timed by auto, peaks and dp
(tests/suite_numbers.py), printed as two tables. tests/core/test_suite_numbers_unchanged.py runs the
check; rewrite only when a change of the numbers is meant, and say why in the commit. --write also
measures every cell with a ceiling on the tuning and held-out seeds (tests/ceilings.py) and writes the
ones short of their bound, with their numbers, to short_cells.json beside it.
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

import ceilings  # noqa: E402
import suite_numbers  # noqa: E402
from support import in_ci  # noqa: E402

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
    p.add_argument("--write", action="store_true", help="rewrite the recorded JSON (refused when CI is set)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="where --write writes the JSON (default %(default)s)")
    args = p.parse_args(argv)
    if args.write and in_ci():
        print("suite_numbers: refusing to rewrite the recorded numbers with CI set (in CI they are only checked); "
              "run the check (no --write) to see the differences", file=sys.stderr)
        return 1
    start = time.perf_counter()
    data = suite_numbers.compute()
    seconds = time.perf_counter() - start
    import usdretime

    for title, table in suite_numbers.rows(data).items():
        print(suite_numbers.format_table(title, table))
        print()
    print(f"computed in {seconds:.1f} s from {Path(usdretime.__file__).parent} at commit {_commit()}")
    if not args.write:
        diffs = suite_numbers.differences(json.loads(DEFAULT_OUT.read_text())["suites"], data)
        if diffs:
            print(f"{len(diffs)} difference(s) from {DEFAULT_OUT.name} (before = recorded, after = this run):")
            print(suite_numbers.table(diffs))
            return 1
        print(f"no difference from {DEFAULT_OUT.name} (numbers within {suite_numbers.TOL:g} frames)")
        return 0
    doc = {"commit": _commit(), "suites": data}
    text = dumps(doc)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    print(f"wrote {args.out}")
    short = ceilings.compute(progress=print)
    cells = args.out.with_name(ceilings.PATH.name)
    cells.write_text(dumps(ceilings.document(short)))
    print(f"wrote {cells}: " + ", ".join(f"{s} [{k}] {sum(not c['within'] for c in v.values())} short" for s, sets in short.items() for k, v in sets.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
