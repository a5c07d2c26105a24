"""The devices' subcommands: ``usdretime record`` and ``usdretime devices simulate``.

Only argparse here at import time; serial, glfw and numpy load inside the handlers.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any, Callable, Sequence

from usdretime.devices import protocols
from usdretime.devices.source import spec_help
from usdretime.errors import DeviceError, UsageError

if TYPE_CHECKING:
    from pathlib import Path


def register(sub: Any) -> None:
    """Add ``record`` and ``devices simulate`` to the dispatcher's subparsers."""
    rec = sub.add_parser(
        "record",
        help="record one stroke from a mouse, pen tablet or serial digitizer into a sketch file",
        description=(
            "Record one stroke (pen-down to pen-up) and write it as a sketch: tip-down samples, times in "
            "seconds from the first, positions in the device's units scaled so its longer side is 0..1, y up. "
            "PORT is a device path or a pyserial URL (socket://, loop://, spy://); giving baud= turns the "
            "speed fallback off."
        ),
    )
    rec.add_argument("--device", required=True, metavar="SPEC", help=spec_help())
    rec.add_argument("-o", "--output", required=True, metavar="SKETCH", help="sketch file to write (.json or .csv)")
    rec.add_argument("--force", action="store_true", help="overwrite an existing sketch file")
    rec.add_argument("--wait", type=float, default=30.0, metavar="S", help="seconds to wait for pen-down (30)")
    rec.add_argument("--longest", type=float, default=120.0, metavar="S", help="longest stroke in seconds (120)")
    rec.add_argument("--view", metavar="VIEW", help="the view the stroke was drawn for (stored in the sketch)")
    rec.add_argument("--pos", type=_pair(","), metavar="X,Y", help="mouse: where the recording window opens on the screen")
    rec.add_argument("--size", type=_pair("x"), default=(800, 600), metavar="WxH", help="mouse: the recording window's size (800x600)")
    rec.set_defaults(handler=_record)

    dev = sub.add_parser("devices", help="input-device tools (a digitizer simulator)")
    dsub = dev.add_subparsers(dest="devices_command", metavar="COMMAND", parser_class=type(dev))
    dsub.required = True
    sim = dsub.add_parser(
        "simulate",
        help="simulate a serial pen digitizer on a pseudo-terminal or TCP port",
        description=(
            "Open a pseudo-terminal (or a TCP port for socket://), print the port to open as the first line, "
            "answer the protocol's handshake and play a stroke as the protocol's bytes at its baud rate."
        ),
    )
    sim.add_argument("--protocol", choices=protocols.names(), default=protocols.DEFAULT)
    sim.add_argument("--sketch", metavar="FILE", help="stroke to play (sketch units: 0..1, y up); default: a synthetic one")
    sim.add_argument("--fit", action="store_true", help="scale the sketch's bounding box into the device area")
    sim.add_argument("--rate", type=float, metavar="HZ", help="the device's sample rate (200 synthetic; a sketch's own)")
    sim.add_argument("--baud", type=int, metavar="N", help="the device's speed (default: the protocol's first, as the reader tries it)")
    sim.add_argument("--tcp", type=int, nargs="?", const=0, metavar="PORT", help="serve on a TCP port (socket://) instead of a pty")
    sim.add_argument("--log", metavar="FILE", help="write each packet's send time (JSON lines, monotonic seconds)")
    sim.add_argument("--hang-after", type=int, metavar="N", help="stop sending after N tip-down packets (test an unplug)")
    sim.add_argument("--garbage", type=int, default=0, metavar="N", help="send N garbage bytes before the stroke")
    sim.add_argument("--repeat", action="store_true", help="play the stroke again on every start command")
    sim.set_defaults(handler=_simulate)


def _pair(sep: str) -> Any:
    """An argparse type for two whole numbers joined by ``sep`` (``X,Y`` or ``WxH``)."""

    def parse(text: str) -> tuple[int, int]:
        a, _, b = text.lower().partition(sep)
        if not (a.lstrip("-").isdigit() and b.lstrip("-").isdigit()):
            raise argparse.ArgumentTypeError(f"{text!r} is not two whole numbers joined by {sep!r}")
        return int(a), int(b)

    return parse


def _record(args: argparse.Namespace) -> int:
    return record_command(args)


def record_command(args: argparse.Namespace, window: Any = None, on_tick: Callable[[Sequence[Any]], None] | None = None,
                   out: Path | None = None) -> int:
    """``usdretime record``; ``window``: a GLFW window the mouse records in (the viewer's ink window), else its own;
    ``out``: the sketch's file as the caller already checked it (``check_sketch_output``), else checked here.

    ``on_tick(samples)`` sees the stroke so far after each drain (see ``record_stroke``).
    """
    from usdretime.devices.record import record_stroke
    from usdretime.devices.samples import stroke_sketch
    from usdretime.devices.factory import open_device
    from usdretime.sketch import check_sketch_output, write_sketch

    if out is None:
        out = check_sketch_output(args.output, force=args.force)  # before the device opens: a wrong name is refused at once
    mouse = args.device == "mouse"
    where = {"window": window} if window is not None else {"pos": args.pos, "size": args.size}
    source = open_device(args.device, **(where if mouse else {}))
    source.start()
    if mouse:
        from usdretime.devices.samples import realtime_priority

        source.pump(0.1)  # let the window be mapped, so its place is known
        (x, y), (w, h) = source.position(), source.extent
        print(f"window {source.TITLE!r} at {x},{y} size {w:.0f}x{h:.0f}: press the left button in it, draw, release",
              file=sys.stderr, flush=True)
        realtime_priority()  # best effort: the loop blocks in wait_events_timeout almost always
    try:
        rec = record_stroke(source, wait=args.wait, longest=args.longest, on_tick=on_tick)
    finally:
        source.stop()
    info = {"device": args.device, **source.info, "skipped_bytes": rec.skipped}
    if rec.skipped:
        print(f"warning: skipped {rec.skipped} bytes of garbage (resynchronized on packet headers)", file=sys.stderr)
    if rec.lost is not None:
        if len(rec.stroke) < 2:
            raise DeviceError(f"{rec.lost}; nothing written ({len(rec.stroke)} tip-down samples)")
        write_sketch(out, stroke_sketch(rec.stroke, source.extent, view=args.view, info=info, source=str(out)), force=args.force)
        raise DeviceError(f"{rec.lost}; the stroke ends there and its {len(rec.stroke)} samples were written to {out}")
    sketch = stroke_sketch(rec.stroke, source.extent, view=args.view, info=info, source=args.device)
    write_sketch(out, sketch, force=args.force)
    extra = ", ".join(f"{k} {source.info[k]}" for k in ("protocol", "baud") if k in source.info)
    print(
        f"recorded {len(sketch)} samples over {sketch.duration:.3f} s ({rec.rate:.0f} Hz) from {args.device}"
        + (f" ({extra})" if extra else "")
        + f" -> {out}"
    )
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from usdretime.devices.simulate import serve, stroke_points, with_hover
    from usdretime.sketch import read_sketch

    sketch = read_sketch(args.sketch) if args.sketch else None
    if args.rate is not None and args.rate <= 0:
        raise UsageError("--rate must be positive")
    points = with_hover(stroke_points(args.protocol, sketch, fit=args.fit, rate=args.rate))
    log = open(args.log, "w", encoding="utf-8") if args.log else None
    try:
        return serve(
            args.protocol,
            points,
            tcp=args.tcp,
            out=sys.stdout,
            baud=args.baud,
            log=log,
            hang_after=args.hang_after,
            garbage=args.garbage,
            repeat=args.repeat,
        )
    finally:
        if log is not None:
            log.close()
