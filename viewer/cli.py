"""The viewer's subcommands: ``view`` (the window) and ``render`` (the same picture offscreen through EGL).

GL, GLFW, imgui and pxr are imported only inside the handlers, so ``usdretime --help`` stays light; the
session both commands open is made in ``session_open.py``.
"""

from __future__ import annotations

import argparse


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT (like 1280x720)") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must lie between 16 and 8192")
    return w, h


def _pos(text: str) -> tuple[int, int]:
    try:
        x, y = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not X,Y (like 0,0)") from None
    return x, y


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``view`` and ``render``."""
    from usdretime.cli.commands import threshold_arg, view_arg

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--target", metavar="PRIM", help="the prim whose motion is acted out (default: a built-in shot's own target)")
    common.add_argument("--joint", metavar="JOINT",
                        help="act out joint JOINT of a Skeleton target (as in its joints, or the last element where unique; "
                        "default: the joint that travels farthest); a click near a drawn joint picks another")
    common.add_argument("--group", action="append", metavar="PRIM", help="retime everything under this prim (repeatable; default as in retime)")
    common.add_argument("--view", type=view_arg, metavar="V",
                        help="front, side, top, a camera prim path or {\"matrix\": [...]} (default: the shot's view, else front)")
    common.add_argument("--sketch", metavar="FILE", help="a recorded sketch to match (.json or .csv)")
    common.add_argument("--match", metavar="METHOD", help="matching method (default: the core's default)")
    common.add_argument("--threshold", type=threshold_arg, help="peak noise threshold (fraction of each curve's size)")
    common.add_argument("--size", type=_size, default=(1280, 720), metavar="WxH", help="window or image size (default 1280x720)")

    v = sub.add_parser("view", parents=[common], help="open the viewer: act out the timing, inspect the match, save passes",
                       description="Open a shot in the viewer window (with no SHOT: a list of the built-in shots to pick from). "
                       "Press ? for the keys.")
    v.add_argument("shot", nargs="?", metavar="SHOT", help="a USD shot file or a built-in shot name (none: pick one from a list)")
    v.add_argument("--device", default="mouse", metavar="DEV", help="mouse | tablet[:/dev/input/eventN] | serial:PORT[,protocol=P][,baud=N]")
    v.add_argument("--out", metavar="DIR", help="where passes and the root are written (default: beside the shot)")
    v.add_argument("--pos", type=_pos, metavar="X,Y", help="window position on the screen (for tests and recordings)")
    v.add_argument("--arm", action="store_true", help="start with capture armed (the first stroke is a take)")
    v.add_argument("--save-on-pen-up", metavar="PASS", help="after the first successful take, save it as PASS and quit (for scripted use)")
    v.add_argument("--frames", type=int, metavar="N", help="quit after N frames (for tests and benchmarks)")
    v.add_argument("--chart", action="store_true", help="start with the timing chart shown (C toggles it)")
    v.add_argument("--screenshot", metavar="PNG", help="write the window's last frame as a PNG when quitting")
    v.add_argument("--log", metavar="FILE", help="write one JSON line per event (pen, match, save, frame times) to FILE")
    v.set_defaults(handler=cmd_view, record_to=None)  # record --shot sets the sketch file the take goes to

    _record_with_a_window(sub, v)

    r = sub.add_parser("render", parents=[common], help="draw the viewer's picture offscreen (EGL) into a PNG",
                       description="Draw the shot, the target's motion path and key dots, and with --sketch the matched "
                       "features and the new timing, into a PNG without a window.")
    r.add_argument("shot", metavar="SHOT", help="a USD shot file or a built-in shot name")
    r.add_argument("--time", type=float, metavar="T", help="show new time T (the stage is read at the warp's inverse; the original is ghosted)")
    r.add_argument("--chart", action="store_true", help="add the timing chart below the picture")
    r.add_argument("--timeline", action="store_true", help="add the timeline strip below the picture")
    r.add_argument("-o", "--output", required=True, metavar="PNG", help="the image to write")
    r.add_argument("--force", action="store_true", help="overwrite an existing image")
    r.set_defaults(handler=cmd_render)


def _record_with_a_window(sub: argparse._SubParsersAction, view_parser: argparse.ArgumentParser) -> None:
    """``record`` (the devices' command) gets a window that shows the ink, and ``--shot`` to trace a path."""
    rec = sub.choices.get("record")
    if rec is None:
        return
    rec.add_argument("--shot", metavar="SHOT",
                     help="record in the viewer with SHOT's target path drawn to trace (a USD file or a built-in name); "
                     "the first stroke is written; --wait and --longest do not apply")
    rec.add_argument("--target", metavar="PRIM", help="with --shot: the prim whose path is drawn (default: the shot's)")
    rec.add_argument("--joint", metavar="JOINT", help="with --shot: the joint of a Skeleton target")
    devices_record = rec.get_default("handler")

    def cmd_record(args: argparse.Namespace) -> int:
        from usdretime.errors import UsageError

        if args.shot is None and (args.target or args.joint):
            raise UsageError("--target and --joint need --shot (the shot whose path is traced)")
        if args.shot is not None:
            return record_on_shot(args, view_parser)
        if args.device == "mouse":
            from usdretime.viewer.record_window import record_in_ink_window  # deferred: GLFW and GL

            return record_in_ink_window(args)
        return devices_record(args)

    rec.set_defaults(handler=cmd_record)


def record_on_shot(args: argparse.Namespace, view_parser: argparse.ArgumentParser) -> int:
    """``record --shot SHOT``: the viewer, armed, with the target's path to trace; the first stroke is the sketch."""
    from usdretime.errors import UsdRetimeError
    from usdretime.sketch import check_sketch_output
    from usdretime.viewer.app import run  # deferred: GLFW, GL and pxr

    out = check_sketch_output(args.output, force=args.force)
    argv = [args.shot, "--device", args.device, "--arm", "--size", f"{args.size[0]}x{args.size[1]}"]
    for flag, value in (("--target", args.target), ("--joint", args.joint), ("--view", args.view)):
        if value is not None:
            argv += [flag, value]
    if args.pos is not None:
        argv += ["--pos", f"{args.pos[0]},{args.pos[1]}"]
    ns = view_parser.parse_args(argv)
    ns.record_to, ns.force = out, args.force
    status = run(ns)
    if status == 0 and not out.exists():
        raise UsdRetimeError(f"nothing recorded: the window was closed before a stroke; {out} was not written")
    return status


def cmd_render(args: argparse.Namespace) -> int:
    from usdretime.viewer.offscreen import render_command  # deferred: moderngl and pxr, not for --help

    return render_command(args)


def cmd_view(args: argparse.Namespace) -> int:
    from usdretime.viewer.app import run  # deferred: GLFW, imgui and pxr, not for --help

    return run(args)
