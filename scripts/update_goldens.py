#!/usr/bin/env python
"""Remake the golden layers (tests/core/goldens/*.pass.usda) after an intended change, printing every difference.

    python scripts/update_goldens.py          # remakes each golden, prints what changed, writes it
    python scripts/update_goldens.py --check  # prints what would change, writes nothing (exit 1 if anything would)

Refuses (exit 1, nothing written) when CI is set: in CI a golden is only compared. The tests compare
and never write (tests/goldens.py); each golden is also held to the truth it stands for by its own test.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import goldens  # noqa: E402
from support import in_ci  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="print the differences, write nothing")
    args = p.parse_args(argv)
    if not args.check and in_ci():
        print("update_goldens: refusing to rewrite goldens with CI set (a golden is only compared in CI); "
              "run it without CI, or pass --check to see the differences", file=sys.stderr)
        return 1
    changed = 0
    with tempfile.TemporaryDirectory(prefix="goldens-") as d:
        for golden, (make, placeholders) in goldens.REMADE.items():
            sub = Path(d) / golden.stem
            sub.mkdir()
            got = goldens.set_record_fields(goldens.open_layer(make(sub)), placeholders)
            diffs = goldens.layer_differences(got, golden) if golden.exists() else [f"{golden.name}: new"]
            rel = golden.relative_to(REPO)
            if not diffs:
                print(f"{rel}: unchanged")
                continue
            changed += 1
            print(f"{rel}: {len(diffs)} difference(s) (remade != golden)")
            for line in diffs:
                print(f"  {line}")
            if not args.check:
                if not got.Export(str(golden)):
                    print(f"update_goldens: {rel} could not be written", file=sys.stderr)
                    return 1
                print(f"wrote {rel}")
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
