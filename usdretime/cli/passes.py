"""Subcommands ``passes`` (list, mute, unmute, remove) and ``bake`` over a root's pass stack."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from usdretime.errors import UsageError

ACTIONS = ("list", "mute", "unmute", "remove")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``passes`` and ``bake``."""
    p = sub.add_parser(
        "passes",
        help="list, mute, unmute or remove the timing passes of a root",
        description="With ROOT alone, list each pass (numbered 1, 2, 3... oldest first) with what made it "
        "and which earlier passes it shadows. 'mute N' takes pass N out of the root's sublayers (any USD "
        "tool then ignores it) and 'unmute N' puts it back in its place; 'remove N' takes it out of the "
        "root for good, keeping its file unless --delete. Only the root is rewritten.",
    )
    p.add_argument("root", metavar="ROOT", help="a root layer made by usdretime retime")
    p.add_argument("action", nargs="?", default="list", choices=ACTIONS, help="what to do (default: list)")
    p.add_argument("number", nargs="?", type=int, metavar="N", help="the pass number (for mute, unmute, remove)")
    p.add_argument("--delete", action="store_true", help="with remove: also delete the pass's file")
    p.add_argument("--json", action="store_true", help="list as JSON")
    p.set_defaults(handler=cmd_passes)

    p = sub.add_parser(
        "bake",
        help="write a root's resulting timing as one layer for hand-off",
        description="Write one layer holding the stack's resulting timing: OUT over the shot gives the "
        "same values at the same times as ROOT. With --flatten, write the whole flattened stage instead.",
    )
    p.add_argument("root", metavar="ROOT", help="a root layer made by usdretime retime")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the layer to write")
    p.add_argument("--flatten", action="store_true", help="write the whole flattened stage (shot included)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=cmd_bake)


def _rng(r: Any) -> str:
    return f"{r[0]:g}..{r[1]:g}" if r else "?"


def print_list(root: str, infos: Any, st: Any) -> None:
    """The human listing: one block per pass, strongest last, with shadows."""
    live = [i.number for i in infos if not i.muted]
    print(f"{root}: {len(infos)} pass(es) over {', '.join(st.user_layers)}; live, strongest first: {', '.join(map(str, reversed(live))) or 'none'}")
    for i in infos:
        state = "muted" if i.muted else "live"
        if not i.exists:
            print(f"  {i.number:>3}  {state:<5}  MISSING {i.path} — restore it, or 'passes {root} remove {i.number}'")
            continue
        print(
            f"  {i.number:>3}  {state:<5}  target {i.target}  group {', '.join(i.group)}  view {_view(i.view)}  "
            f"method {i.method}  {i.moved}/{i.keys} key(s) moved  range {_rng(i.old_range)} -> {_rng(i.new_range)}  made {i.created}"
        )
        print(f"        file {i.file}")
        if i.problem:
            print(f"        damaged: {i.problem}")
        for s in i.shadows:
            print(f"        shadows pass {s.number} on {', '.join(s.groups)} ({s.attributes} attribute(s))")
        if i.shadowed_by:
            print(f"        shadowed by pass {', '.join(map(str, i.shadowed_by))}")


def _view(v: Any) -> str:
    return v if isinstance(v, str) else "matrix"


def cmd_passes(args: argparse.Namespace) -> int:
    """``passes ROOT [list|mute|unmute|remove N]``: list the root's passes or change one of them."""
    from usdretime.passes import stack  # deferred: it loads pxr, which --help must not

    if args.action == "list":
        if args.number is not None:
            raise UsageError(f"a pass number ({args.number}) only goes with mute, unmute or remove")
        st = stack.load(args.root)
        infos = stack.describe(st)
        if args.json:
            print(json.dumps({"root": args.root, "shot": list(st.user_layers), "passes": [i.to_dict() for i in infos]}, indent=2))
        else:
            print_list(args.root, infos, st)
        return 0
    if args.number is None:
        raise UsageError(f"passes ROOT {args.action} needs the pass number N (see 'usdretime passes {args.root}')")
    if args.delete and args.action != "remove":
        raise UsageError("--delete only goes with remove")
    if args.action == "remove":
        e = stack.remove(args.root, args.number, delete=args.delete)
        kept = "deleted" if args.delete else "kept"
        print(f"removed pass {e.number} from {args.root}; its file {e.path} was {kept}")
        return 0
    fn = stack.mute if args.action == "mute" else stack.unmute
    e, changed = fn(args.root, args.number)
    word = "muted" if e.muted else "unmuted"
    print(f"{word} pass {e.number} in {args.root}" if changed else f"pass {e.number} was already {word}; nothing changed")
    return 0


def cmd_bake(args: argparse.Namespace) -> int:
    """``bake ROOT -o OUT [--flatten]``: the root's resulting timing as one layer."""
    from usdretime.passes.bake import bake  # deferred: it loads pxr, which --help must not
    from usdretime.cli.progress import progress_bar

    res = bake(args.root, args.output, flatten=args.flatten, force=args.force, progress=progress_bar("bake", quiet=args.quiet))
    if res.flattened:
        print(f"flattened {args.root} (live passes {', '.join(map(str, res.passes)) or 'none'}) into {res.path}")
    else:
        print(
            f"baked live passes {', '.join(map(str, res.passes))} of {args.root} into {res.path}: "
            f"{res.attributes} attribute(s), {res.samples} sample(s); layer it over the shot to hand off"
        )
    sys.stdout.flush()
    return 0
