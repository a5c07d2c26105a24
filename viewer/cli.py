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
                       description="Open a shot (default: the built-in bouncing ball) in the viewer window. Press ? for the keys.")
    v.add_argument("shot", nargs="?", metavar="SHOT", help="a USD shot file or a built-in shot name (default: ball)")
    v.add_argument("--device", default="mouse", metavar="DEV", help="mouse | tablet[:/dev/input/eventN] | serial:PORT[,protocol=P][,baud=N]")
    v.add_argument("--out", metavar="DIR", help="where passes and the root are written (default: beside the shot)")
    v.add_argument("--pos", type=_pos, metavar="X,Y", help="window position on the screen (for tests and recordings)")
    v.add_argument("--arm", action="store_true", help="start with capture armed (the first stroke is a take)")
    v.add_argument("--save-on-pen-up", metavar="PASS", help="after the first successful take, save it as PASS and quit (for scripted use)")
    v.add_argument("--frames", type=int, metavar="N", help="quit after N frames (for tests and benchmarks)")
    v.add_argument("--chart", action="store_true", help="start with the timing chart shown (C toggles it)")
    v.add_argument("--screenshot", metavar="PNG", help="write the window's last frame as a PNG when quitting")
    v.add_argument("--log", metavar="FILE", help="write one JSON line per event (pen, match, save, frame times) to FILE")
    v.set_defaults(handler=cmd_view)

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


def cmd_render(args: argparse.Namespace) -> int:
    from usdretime.viewer.offscreen import render_command  # deferred: moderngl and pxr, not for --help

    return render_command(args)


def cmd_view(args: argparse.Namespace) -> int:
    from usdretime.viewer.app import run  # deferred: GLFW, imgui and pxr, not for --help

    return run(args)
