"""``usdretime shots``: the built-in shots by name; and the SHOT argument of ``peaks``/``retime`` taking those names.

A built-in shot's name (no suffix, no file of that name) is built where the user can see it, as ``view`` does:
into the current folder (a ``<name>.usda`` already there is used again, so passes made over it stay valid).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from usdretime.errors import ShotError


def is_builtin_name(shot: str) -> bool:
    """Whether SHOT names a built-in shot rather than a file (no suffix, no such file, a known name)."""
    p = Path(shot)
    if p.suffix or p.exists():  # a file: the registry (~10 ms of shot modules at every retime) is not loaded
        return False
    from usdretime import shots  # deferred: the registry loads numpy, which --help must not

    return shot in shots.all_names()


def resolve_shot_arg(shot: str, directory: Path | None = None) -> Path:
    """The shot file SHOT means: itself, or a built-in shot built into ``directory`` (default the current folder),
    said on stderr so the user knows which file was read."""
    if not is_builtin_name(shot):
        p = Path(shot)
        if not (p.suffix or p.exists()):
            from usdretime import shots  # deferred: only to name the built-in shots in the error

            raise ShotError(f"{shot}: no such USD file, nor a built-in shot (those are {', '.join(shots.all_names())}; "
                            "usdretime shots lists them)")
        return p

    from usdretime import shots  # deferred: the registry loads numpy, which --help must not

    d = directory or Path.cwd()
    built = d / f"{shot}.usda"
    if built.exists():
        print(f"the built-in shot {shot}: using {built} (already built here)", file=sys.stderr)
        return built
    info, sketch = shots.build(shot, d)
    print(f"the built-in shot {shot}: built {info.file} (its sketch {sketch})", file=sys.stderr)
    return Path(info.file)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``shots``."""
    p = sub.add_parser("shots", help="list the built-in shots (their names work wherever a SHOT is asked for)",
                       description="List the built-in shots: name, target, view and what each shows. A name works as the "
                       "SHOT of view, render, peaks and retime; it is built into the current folder.")
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    p.set_defaults(handler=cmd_shots)


def cmd_shots(args: argparse.Namespace) -> int:

    from usdretime import shots  # deferred: the registry loads numpy, which --help must not

    rows = []
    for name in shots.all_names():
        m = shots.SHOTS.get(name) or shots.CHARACTERS[name]
        rows.append({"name": name, "target": m.TARGET, "joint": getattr(m, "JOINT", None), "view": m.VIEW,
                     "description": (m.__doc__ or "").strip().splitlines()[0]})
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        target = r["target"] + (f" --joint {r['joint']}" if r["joint"] else "")
        print(f"{r['name']:<{width}}  {target}  (view {r['view']})  {r['description']}")
    return 0
