"""The core's subcommands: ``retime``, ``peaks`` and ``demo`` (a thin layer over the Python API)."""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path
from typing import Any, Sequence

from usdretime.errors import UsageError, UsdRetimeError, WriteError
from usdretime.io.atomic import check_output, is_usd_error, reason
from usdretime.usd.choices import INSTANCE_CHOICES

THRESHOLD_HELP = (
    "noise threshold for peaks, as a fraction of each curve's own bounding-box diagonal "
    "(default %(default)s, chosen on the built-in shots; raise it when a wobble reads as a peak, "
    "lower it when a small bounce is missed)"
)


def threshold_arg(text: str) -> float:
    """argparse type for --threshold: a number strictly between 0 and 1 (also the viewer's)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (0 < v < 1):
        raise argparse.ArgumentTypeError(f"{v:g} must lie between 0 and 1")
    return v


def view_arg(text: str) -> Any:
    t = text.strip()
    if t.startswith("{"):
        try:
            return json.loads(t)
        except ValueError:
            raise argparse.ArgumentTypeError("a view given as JSON must be {\"matrix\": [16 numbers]}") from None
        except RecursionError:
            raise argparse.ArgumentTypeError("the view's JSON is nested too deeply to read; give {\"matrix\": [16 numbers]}") from None
    return t


def _vertex_index(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a vertex index (a whole number)") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{v} is negative; vertices are numbered from 0")
    return v


def _reading(end: str) -> Any:
    """The parser of ``--start`` (``--end``): auto, first (last), or a time in the sketch in seconds."""
    word = "first" if end == "start" else "last"

    def parse(text: str) -> str | float:
        if text in ("auto", word):
            return text
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r}: use auto, {word}, or a time in the sketch in seconds")
        return value

    return parse


TARGET_HELP = "the prim whose motion was acted out, or PRIM.ATTR / PRIM.ATTR[i] for a scalar attribute (or one channel) acted out as a value graph"


def add_match_options(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that matches a sketch to a path."""
    from usdretime.timing import DEFAULT_THRESHOLD, METHODS  # no numpy: the parser is built for --help too

    p.add_argument(
        "--view",
        type=view_arg,
        metavar="V",
        help="front, side, top, a camera prim path, {\"matrix\": [16 numbers]}, or 3d (a sketch with a z column matched "
        "against the world path, no projection) (default: the sketch's own view, else front)",
    )
    p.add_argument(
        "--point",
        type=_vertex_index,
        metavar="N",
        help="act out vertex N of the target (a Mesh or other PointBased prim): its world path, so a spinning or "
        "scaling object with no translation can be timed",
    )
    p.add_argument(
        "--joint",
        metavar="JOINT",
        help="act out joint JOINT of a Skeleton target (its path as in the skeleton's joints, or its last element "
        "where unique); without it, peaks lists the joints and how far each travels, retime uses the farthest",
    )
    p.add_argument(
        "--taps",
        action="store_true",
        help="read the sketch as taps: one pen-down at the start, at each feature (as `usdretime peaks` lists them) and "
        "at the end; keys between are spaced by arclength (default: taps when the pen is mostly up with short pen-downs)",
    )
    p.add_argument(
        "--match",
        choices=METHODS,
        default=METHODS[0],
        help="how the sketch is matched to the path: peaks (same features in the same order), dp (by shape: "
        "survives tilt, an early start, an overshoot), auto (peaks when the features agree and sit where the "
        "shapes match, else dp; the output says which and why) (default %(default)s)",
    )
    p.add_argument("--threshold", type=threshold_arg, default=DEFAULT_THRESHOLD, help=THRESHOLD_HELP)
    for end, word, what, moves in (("start", "first", "leaves its rest", "from"), ("end", "last", "reaches its rest", "until")):
        p.add_argument(
            f"--{end}",
            type=_reading(end),
            default="auto",
            metavar=f"auto|{word}|SECONDS",
            help=f"where the motion {end}s in the sketch: auto (fitted: a rest or none, a start or stop at once or an "
            f"ease), {word} (no rest: it moves {moves} the {word} sample), or the second the pen {what} (default "
            f"%(default)s; an uncertain {end}'s warning names the value that gives its other reading)",
        )
    for curve in ("path", "sketch"):
        p.add_argument(
            f"--{curve}-peaks",
            metavar="EDITS",
            help=f"edit the {curve}'s features (numbered as `usdretime peaks` prints them), then match them in order: "
            "'-N' removes feature N, '+iN' adds one at sample N, '+tT' at time T, '+X,Y' nearest a point; "
            f"several separated by spaces; write --{curve}-peaks=-3 for a removal",
        )


def add_timing_options(p: argparse.ArgumentParser) -> None:
    """Options that shape a matched timing: a partial range, blend, snapping, easing (usdretime.timing._shaping)."""
    p.add_argument(
        "--range",
        dest="key_range",
        metavar="START:END",
        help="retime only the target's keys inside START..END (frames) from a sketch of that part; keys after END "
        "ripple by the change in duration",
    )
    p.add_argument(
        "--no-ripple",
        dest="ripple",
        action="store_false",
        help="with --range: squeeze the new timing into the range's old duration instead of rippling later keys",
    )
    p.add_argument(
        "--blend",
        type=float,
        default=0.0,
        metavar="FRAMES",
        help="with --range: bend the timing over FRAMES inside each end of the range so its speed meets the "
        "neighbouring timing's without a jump (two partial passes then meet smoothly)",
    )
    p.add_argument(
        "--snap",
        type=float,
        nargs="?",
        const=1.0,
        metavar="STEP",
        help="round the new key times to whole frames (or multiples of STEP), keeping their order; a key that "
        "collides moves to the next free frame and is reported",
    )
    p.add_argument(
        "--ease",
        action="store_true",
        help="add in-between samples so the motion between keys follows the sketch's speed (ease in, ease out); "
        "every added value lies on the original path",
    )


def match_options(args: argparse.Namespace) -> Any:
    """The ``MatchOptions`` the command line asks for: matcher, threshold, fit, taps and the feature edits."""
    from usdretime.timing import MatchOptions  # deferred: loads numpy, which --help must not

    edits = None
    if args.path_peaks or args.sketch_peaks:
        from usdretime.timing import PeakEdits  # deferred: only for edits

        edits = PeakEdits(args.path_peaks or "", args.sketch_peaks or "")
    return MatchOptions(method=args.match, threshold=args.threshold, fit=args.fit, taps=True if args.taps else None, edits=edits)


def timing_options(args: argparse.Namespace) -> Any:
    """The ``TimingOptions`` the command line asks for (range parsed and checked here)."""
    from usdretime.timing import TimingOptions  # deferred: loads numpy, which --help must not

    key_range = None
    if args.key_range is not None:
        from usdretime.timing import parse_range  # deferred: a partial retime's code, only for --range

        key_range = parse_range(args.key_range)
    opts = TimingOptions(
        key_range=key_range,
        ripple=args.ripple,
        blend=args.blend,
        snap=args.snap,
        ease=args.ease,
    )
    opts.check()
    return opts


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``retime``, ``peaks`` and ``demo``."""
    p = sub.add_parser(
        "retime",
        help="retime a shot from a sketch into a new timing-pass layer",
        description="Match a timing sketch to the target's motion path and write the new timing of "
        "every animated attribute in the group into a new pass layer, plus a root layer "
        "[PASS, SHOT] that composes it. The shot itself is never written.",
    )
    p.add_argument("shot", metavar="SHOT", help="the USD shot (.usda/.usdc/.usd); with --onto, a root layer")
    p.add_argument("--target", required=True, metavar="PRIM", help=TARGET_HELP)
    p.add_argument("--sketch", required=True, metavar="FILE", help="the timing sketch (.json or .csv)")
    p.add_argument(
        "-o",
        "--output",
        metavar="PASS",
        help="the pass layer to write (required without --onto; with it, default <root name>.pass-NNN.usda beside the root)",
    )
    p.add_argument("--root", metavar="ROOT", help="the root layer to write (default: <shot name>.retimed.usda beside the pass)")
    p.add_argument(
        "--onto",
        action="store_true",
        help="SHOT is a root made by usdretime: retime its composed result (earlier passes included) and stack the new pass on it as the strongest",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar (it shows only on a terminal, for passes over 100,000 samples)")
    p.add_argument(
        "--group",
        action="append",
        metavar="PRIM",
        help="retime everything under this prim (repeatable; default: the subtree of the target's highest animated ancestor)",
    )
    p.add_argument(
        "--instances",
        choices=INSTANCE_CHOICES,
        default="skip",
        help="prims inside instances cannot take an over: skip them (listed as warnings; the default), or retime "
        "their prototype's source when it is in this file's own layer stack (every instance of it changes; named)",
    )
    add_match_options(p)
    p.add_argument("--fit", action="store_true", help="keep the first and last key times; only redistribute between them")
    add_timing_options(p)
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument(
        "--accept-doubtful",
        action="store_true",
        help="write a result the self-check doubts (keys nudged together, a squeezed range, much of the sketch "
        "unmatched, a large shape residual, dp trimming a small overrun where peaks disagrees), with the doubt as a warning",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="match and print the self-check's figures and doubts, writing nothing (exit 1 when doubtful)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(handler=cmd_retime)

    p = sub.add_parser(
        "peaks",
        help="print the features of the motion path (and of a sketch) in a view",
        description="Print the features (peaks) found on the target's motion path and, with --sketch, "
        "on the sketch, and whether they match.",
    )
    p.add_argument("shot", metavar="SHOT")
    p.add_argument("--target", required=True, metavar="PRIM", help=TARGET_HELP)
    p.add_argument("--sketch", metavar="FILE")
    add_match_options(p)
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    p.set_defaults(handler=cmd_peaks)

    p = sub.add_parser(
        "demo",
        help="run the whole pipeline on the built-in bouncing ball",
        description="Build the bouncing-ball shot and its performed sketch in DIR, retime it, and "
        "print old vs new key times and where the files are.",
    )
    p.add_argument("directory", nargs="?", default="usdretime-demo", metavar="DIR", help="folder to write into (default %(default)s)")
    p.add_argument("--shot", default="ball", help="which built-in shot (default %(default)s)")
    p.add_argument("--force", action="store_true", help="reuse a folder that already holds demo files")
    p.set_defaults(handler=cmd_demo)


def _default_root(shot: Path, pass_path: Path) -> Path:
    return pass_path.parent / f"{shot.stem}.retimed.usda"


def cmd_retime(args: argparse.Namespace) -> int:
    from usdretime.sketch import read_sketch  # deferred: loads numpy, which --help must not
    from usdretime.usd.stage import open_stage  # deferred: loads pxr, which --help must not

    if args.check:
        return check_only(args)
    if args.onto:
        return retime_onto(args)
    if args.output is None:
        raise UsageError("retime needs -o PASS (or --onto to stack a pass on an existing root)")
    from usdretime.cli.shots import resolve_shot_arg  # a built-in shot's name is built into the current folder

    shot = resolve_shot_arg(args.shot)
    out = Path(args.output)
    root = Path(args.root) if args.root else _default_root(shot, out)
    for p in (out, root):
        if p.suffix.lower() not in (".usda", ".usdc", ".usd"):
            raise UsageError(f"{p}: output layers must end in .usda, .usdc or .usd")
    if out.resolve() == root.resolve():
        raise UsageError("the pass (-o) and the root (--root) must be different files")
    sketch = read_sketch(args.sketch)
    stage = open_stage(shot)
    tp = _retime_from_args(stage, sketch, args)
    tp.save(out, root=root, shot=shot, force=args.force, inputs=[Path(args.sketch)])
    report(tp, out, root, as_json=args.json)
    return 0


def _retime_from_args(stage: Any, sketch: Any, args: argparse.Namespace) -> Any:
    """``retime`` with the options both ``retime`` forms share, built once, one value per concern."""
    from usdretime.cli.progress import progress_bar
    from usdretime.passes.options import Acting, Writing  # deferred: loads numpy, which --help must not
    from usdretime.passes.retime import retime  # deferred: loads pxr, which --help must not

    if args.taps and (args.path_peaks or args.sketch_peaks):
        raise UsageError("--taps times the path's own features; leave out --path-peaks/--sketch-peaks (or change --threshold)")
    shaping = timing_options(args)
    if shaping.key_range is not None and (args.path_peaks or args.sketch_peaks):
        from usdretime.timing import RANGE_WITH_EDITS

        raise UsageError(RANGE_WITH_EDITS)
    return retime(
        stage,
        args.target,
        sketch,
        match=match_options(args),
        shaping=shaping,
        acting=Acting(view=args.view, point=args.point, joint=args.joint, start=args.start, end=args.end),
        writing=Writing(
            group=args.group,
            instances=getattr(args, "instances", "skip"),
            progress=progress_bar("retime", quiet=args.quiet),
            accept_doubtful=args.accept_doubtful or args.check,
        ),
    )


def check_only(args: argparse.Namespace) -> int:
    """``retime --check``: the match and its self-check's figures, nothing written; 1 when doubtful."""
    from usdretime.passes.retime import written_anyway  # deferred: loads pxr, which --help must not
    from usdretime.sketch import read_sketch  # deferred: loads numpy, which --help must not
    from usdretime.usd.stage import open_stage  # deferred: loads pxr, which --help must not

    stage = open_stage(args.shot)
    sketch = read_sketch(args.sketch)
    tp = _retime_from_args(stage, sketch, args)
    check = tp.check
    # what a retime would warn of too (an uncertain start, a hold not kept), but not the doubt, which is shown as such
    warnings = [w for w in tp.warnings if not (check.doubtful and w == written_anyway(check))]
    readings = _both_readings(stage, sketch, args, tp)
    if args.json:
        print(json.dumps({"figures": check.figures, "doubts": [d.line() for d in check.doubts], "warnings": warnings,
                          "readings": readings}, indent=2))
    else:
        print(f"target {tp.target}, matched by {tp.timing.method}")
        for line in check.lines():
            print(f"  {line}")
        for r in readings:
            print(f"  {r['end']}, as timed: {_shifts(r['timed_shift'])} from their old times")
            if r["other_shift"] is None:
                print(f"  {r['end']}, with {r['option']}: not timed ({r['refused']})")
            else:
                apart = [b - a for a, b in zip(r["timed_shift"], r["other_shift"])]
                print(f"  {r['end']}, with {r['option']}: {_shifts(r['other_shift'])} from their old times; "
                      f"{min(apart):+.2f} .. {max(apart):+.2f} frames from the timed reading")
        print(check.message() if check.doubtful else "check: nothing looks wrong")
        for w in warnings:
            print(f"warning: {w}", file=sys.stderr)
    return 1 if check.doubtful else 0


def _shifts(shift: list[float]) -> str:
    """How far keys move, in words: the range and mean of ``shift`` (frames)."""
    return f"keys move {min(shift):+.2f} .. {max(shift):+.2f} frames (mean {sum(shift) / len(shift):+.2f})"


def _both_readings(stage: Any, sketch: Any, args: argparse.Namespace, tp: Any) -> list[dict[str, Any]]:
    """For each uncertain end of the motion, each key's shift (new − old, frames) as timed and under the other
    reading (its ``--start``/``--end`` option retimed); a reading that cannot be timed says why."""
    out = []
    timed = (tp.new_key_times - tp.old_key_times).tolist()
    for end, value in tp.timing.other_ends:
        other = argparse.Namespace(**vars(args))
        setattr(other, end, value if value in ("first", "last") else float(value))
        row: dict[str, Any] = {"end": end, "option": f"--{end} {value}", "timed_shift": timed, "other_shift": None}
        try:
            alt = _retime_from_args(stage, sketch, other)
            row["other_shift"] = (alt.new_key_times - alt.old_key_times).tolist()
        except UsdRetimeError as e:
            row["refused"] = str(e)
        out.append(row)
    return out


def retime_onto(args: argparse.Namespace) -> int:
    """``retime ROOT --onto``: a pass computed from the composed root, stacked as its strongest."""
    from usdretime.passes import stack  # deferred: loads pxr, which --help must not
    from usdretime.passes.lock import root_lock  # deferred: loads pxr, which --help must not
    from usdretime.sketch import read_sketch  # deferred: loads numpy, which --help must not
    from usdretime.usd.stage import open_stage  # deferred: loads pxr, which --help must not
    from usdretime.usd.layers import composed_of, layer_files  # deferred: loads pxr, which --help must not

    if args.root:
        raise UsageError("--root has no meaning with --onto: the new pass is stacked on ROOT itself")
    root = Path(args.shot)
    stack.load(root)  # a clear word for a missing or foreign root before any lock file is made
    with root_lock(root):  # held across read, compute and write: a second writer is refused
        st = stack.load(root)
        out = Path(args.output) if args.output else stack.default_pass_path(st)
        sketch = read_sketch(args.sketch)
        stage = open_stage(root)
        tp = _retime_from_args(stage, sketch, args)
        # The stage is done with once it says what it is made of (protected from the write, without opening
        # the whole stack again: +0.7 s per 960,000-sample .usda pass). Held open, the root's write would
        # reload it into this stage, which then composes (reads) the new pass only to exit (+1.3 s); its
        # layers are kept, so the passes' records the root's write reads are not read from disk again (+1 s).
        layers = stage.GetUsedLayers(includeClipLayers=True)
        # open_stage loads every payload; what the root names without composing it (an unselected variant's
        # asset, a missing sublayer) and the sketch are protected too
        made_of = layer_files(layers) + composed_of(root) + [Path(args.sketch)]
        del stage
        entry = stack.add(root, tp, out, force=args.force, made_of=made_of)
        del layers
    report(tp, out, root, as_json=args.json)
    if not args.json:
        print(f"stacked as pass {entry.number} (strongest) on {root}")
    return 0


def report(tp: Any, out: Path, root: Path | None, *, as_json: bool = False) -> None:
    """Print what a retime did: the group, old → new key times, the files."""
    for w in tp.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if as_json:
        doc = {
            "target": tp.target,
            "group": list(tp.group),
            "view": tp.view.spec(),
            "method": tp.timing.method,
            "match_reason": tp.timing.reason,
            "threshold": tp.timing.threshold,
            "old_key_times": tp.old_key_times.tolist(),
            "new_key_times": tp.new_key_times.tolist(),
            "range": [tp.start, tp.end],
            "attributes": tp.attributes,
            "samples": tp.samples,
            "pass": str(out),
            "root": str(root) if root else None,
            "warnings": list(tp.warnings),
            "options": tp.timing.shaping.to_record() if tp.timing.shaping is not None else {},
            "messages": list(tp.timing.messages),
        }
        print(json.dumps(doc, indent=2))
        return
    n_feat = sum(1 for f in tp.correspondence.path[1:-1] if f.kinds != ("key",))  # dp also anchors every key
    print(f"target {tp.target}, view {tp.view.name}, matched {n_feat} feature(s) by {tp.timing.method}")
    if tp.timing.reason:
        print(f"match: {tp.timing.reason}")
    for m in tp.timing.messages:
        print(m)
    print(f"group: {', '.join(tp.group)} ({tp.attributes} attribute(s), {tp.samples} sample(s) retimed)")
    print("key   old time  ->  new time")
    for i, (a, b) in enumerate(zip(tp.old_key_times.tolist(), tp.new_key_times.tolist())):
        print(f"{i:>3}  {a:9.3f}  ->  {b:9.3f}")
    print(f"range: {tp.timing.warp.inverse()(tp.start):g}..{tp.timing.warp.inverse()(tp.end):g} -> {tp.start:g}..{tp.end:g}")
    print(f"pass: {out}")
    if root:
        print(f"root: {root}   (open this one: it stacks the pass over the shot)")


def cmd_peaks(args: argparse.Namespace) -> int:
    from usdretime.timing import features_agree  # deferred: loads numpy, which --help must not
    from usdretime.timing import check_moves  # deferred: loads numpy, which --help must not
    from usdretime.timing import read_ends  # deferred: loads numpy, which --help must not
    from usdretime.passes.retime import project_path, sketch_stroke  # deferred: loads pxr, which --help must not
    from usdretime.sketch import read_sketch  # deferred: loads numpy, which --help must not
    from usdretime.usd.stage import open_stage  # deferred: loads pxr, which --help must not
    from usdretime.usd.targets import target_motion  # deferred: loads pxr, which --help must not

    from usdretime.cli.shots import resolve_shot_arg  # a built-in shot's name is built into the current folder

    stage = open_stage(resolve_shot_arg(args.shot))
    sketch = read_sketch(args.sketch) if args.sketch else None
    if args.joint is None and args.point is None:
        from usdretime.cli.skel import print_joints  # a Skeleton without --joint: list its joints

        if print_joints(stage, args, sketch.view if sketch else None):
            return 0
    tm = target_motion(
        stage, args.target, view=args.view, sketch_view=sketch.view if sketch else None, point=args.point, joint=args.joint
    )
    view, path = tm.view, tm.path
    projected = project_path(path, view, stage.GetTimeCodesPerSecond())
    check_moves(projected)
    pf = projected.features(args.threshold)
    rows = {"path": [dict(f.to_dict(), time=float(path.times[f.index])) for f in pf]}
    sf = None
    if sketch is not None:
        # prepared once and its ends read for this path, as retime does (features are of positions: never taps)
        stroke = read_ends(projected, sketch_stroke(sketch, view, taps=False), args.start, args.end)
        sf = stroke.features(args.threshold)
        rows["sketch"] = [dict(f.to_dict(), time=float(sketch.t[f.index])) for f in sf]
        # start and end where retime puts them: where the pen leaves its rest and reaches the last one
        rows["sketch"][0]["time"], rows["sketch"][-1]["time"] = stroke.moving_times
    if args.path_peaks or args.sketch_peaks:  # the features retime would match: each curve's, with its edits applied
        from usdretime.timing import PeakEdits, apply_edits, edited_features, parse_edits  # deferred: only for edits

        if sf is not None:
            pf, sf = edited_features(projected, stroke, args.threshold, PeakEdits(args.path_peaks or "", args.sketch_peaks or ""))
            rows["sketch"] = [dict(f.to_dict(), time=float(stroke.t[f.index])) for f in sf]
            rows["sketch"][0]["time"], rows["sketch"][-1]["time"] = stroke.moving_times
        elif args.sketch_peaks:
            raise UsageError("--sketch-peaks edits the sketch's features; give the sketch with --sketch")
        else:
            pf = apply_edits(projected.positions, path.times, pf, parse_edits(args.path_peaks, "--path-peaks"), "--path-peaks on the motion path")
        rows["path"] = [dict(f.to_dict(), time=float(path.times[f.index])) for f in pf]
    agree = features_agree(pf, sf) if sf is not None else None
    if args.json:
        print(json.dumps({"target": path.prim, "view": view.spec(), "threshold": args.threshold, **rows, "match": agree}, indent=2))
        return 0
    _print_peaks(f"target {path.prim} in view {view.name}, threshold {args.threshold:g}", pf, sf, rows, agree)
    if sketch is not None and stroke.motion is not None:
        from usdretime.timing import uncertain_edges  # what retime warns of the same start and end

        for w in uncertain_edges(stroke.motion, 1.0 / projected.tcps, (float(stroke.t[0]), float(stroke.t[-1]))):
            print(f"warning: {w}", file=sys.stderr)
    return 0


def _print_peaks(title: str, pf: Sequence[Any], sf: Sequence[Any] | None, rows: dict[str, list[dict[str, Any]]], agree: bool | None) -> None:
    """``peaks``' table: the path's features ``pf`` and the sketch's ``sf`` (None without a sketch), their ``rows``
    as printed, and whether they agree (None without a sketch)."""
    print(f"{title} (to tap it: {len(pf)} taps, start and end included)")
    for name, feats, times in (("motion path", pf, "stage time"), ("sketch", sf, "seconds")):
        if feats is None:
            continue
        print(f"{name}: {len(feats) - 2} feature(s) between start and end")
        print(f"  #  kind          s      {times}")
        for i, r in enumerate(rows["path" if name == "motion path" else "sketch"]):
            print(f"{i:>3}  {r['kind']:<12} {r['s']:6.3f}  {r['time']:10.3f}")
    if agree is not None:
        print("match: features agree in count and kind" if agree else "match: features DIFFER — retime --match peaks would refuse; try --threshold")


def _build_demo(args: argparse.Namespace, d: Path, files: list[Path], out: Path, root: Path) -> tuple[Any, Any, Path, Any]:
    """Write the demo's files; on a failure (a full disk, a read-only folder) take back what this run
    made — the folder if it made it, else the files that were not there — and say it in one line."""

    from usdretime import shots  # deferred: the registry loads numpy, which --help must not
    from usdretime.passes.retime import retime  # deferred: loads pxr, which --help must not
    from usdretime.sketch import read_sketch  # deferred: loads numpy, which --help must not
    from usdretime.usd.stage import open_stage  # deferred: loads pxr, which --help must not

    made_dir = not d.exists()
    fresh = [f for f in files if not f.exists()]
    try:
        d.mkdir(parents=True, exist_ok=True)
        info, sketch_path = shots.build(args.shot, d)
        stage = open_stage(info.file)
        sketch = read_sketch(sketch_path)
        tp = retime(stage, info.target, sketch, view=info.view)
        tp.save(out, root=root, shot=info.file, force=args.force)
        return tp, info, sketch_path, sketch
    except BaseException as e:
        if made_dir:
            shutil.rmtree(d, ignore_errors=True)
        else:
            for f in fresh:
                f.unlink(missing_ok=True)
        if not isinstance(e, OSError) and not is_usd_error(e):
            raise

        raise WriteError(f"{d}: cannot write the demo ({reason(e)}); nothing was left behind") from None


def cmd_demo(args: argparse.Namespace) -> int:
    from usdretime import shots  # deferred: the registry loads numpy, which --help must not

    if args.shot not in shots.all_names():
        raise UsageError(f"unknown built-in shot {args.shot!r}; choose one of {', '.join(shots.all_names())}")
    d = Path(args.directory)
    if d.exists() and not d.is_dir():
        raise UsageError(f"{d}: exists and is not a folder")
    out = d / f"{args.shot}.pass.usda"
    root = d / f"{args.shot}.retimed.usda"
    files = [d / f"{args.shot}.usda", d / f"{args.shot}.sketch.json", out, root]

    for f in files:  # the one output rule (a link out of the folder, a FIFO at a name); "exists" is said below
        check_output(f, "sketch" if f.suffix == ".json" else "usd", force=True)
    there = [str(f) for f in files if f.exists()]
    if there and not args.force:
        raise WriteError(f"{there[0]}: already exists; pass --force to rebuild the demo in {d}, or name another folder")
    tp, info, sketch_path, sketch = _build_demo(args, d, files, out, root)
    print(f"built-in shot '{info.name}': {info.description}")
    print(f"shot:   {info.file}")
    print(f"sketch: {sketch_path}  ({len(sketch)} samples over {sketch.duration:.2f} s)")
    report(tp, out, root)
    return 0
