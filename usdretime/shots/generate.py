"""Regenerate the built-in shots' sketches: the synthetic performer acting out each intended timing.

    python -m usdretime.shots.generate            # rewrite usdretime/shots/<name>.sketch.json
    python -m usdretime.shots.generate --check    # exit 1 if a shipped sketch differs from a fresh one

Each shot is built in a temporary folder, its target's motion path is projected into the shot's view,
and ``usdretime.synth.perform`` traces it at 120 Hz with the shot's ``PERFORMANCE`` (scale, offset,
tilt, wobble, jitter, seed). Values are rounded (time to 1 µs, position to 1e-6, pressure to 1e-3) so
the files stay small; the output is byte-for-byte reproducible.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from usdretime.shots import _module, all_names, build_shot, sketch_path
from usdretime.sketch import Sketch, dumps_sketch, make_sketch
from usdretime.synth import perform
from usdretime.usd.motion import motion_path
from usdretime.usd.stage import open_stage
from usdretime.usd.views import resolve_view

RATE = 120.0
COMMAND = "python -m usdretime.shots.generate"
DECIMALS = {"t": 6, "xy": 6, "pressure": 3}


def _rounded(sk: Sketch) -> Sketch:
    """The sketch with values rounded to DECIMALS (a recording's resolution, and a modest file)."""
    assert sk.pressure is not None and sk.down is not None
    return make_sketch(
        np.round(sk.t, DECIMALS["t"]),
        np.round(sk.x, DECIMALS["xy"]),
        np.round(sk.y, DECIMALS["xy"]),
        pressure=np.round(sk.pressure, DECIMALS["pressure"]),
        down=sk.down,
        view=sk.view,
        info=sk.info,
    )


def performance(name: str) -> Sketch:
    """A fresh performance of the built-in shot ``name``'s intended timing."""
    module = _module(name)
    with tempfile.TemporaryDirectory(prefix=f"usdretime-{name}-") as tmp:
        info = build_shot(name, tmp)
        stage = open_stage(info.file)
        if hasattr(module, "JOINT"):  # a UsdSkel character: acted out at its joint (usdretime.usd.skel)
            from usdretime.usd.skel import joint_path  # pxr at its top: loaded only for a character

            path = joint_path(stage, info.target, module.JOINT)
        else:
            path = motion_path(stage, info.target)
        view = resolve_view(stage, info.view)
        xy = view.project(path.positions)
        tcps = stage.GetTimeCodesPerSecond()
        del stage
    provenance = {
        "shot": name,
        "target": info.target,
        "made_by": COMMAND,
        "rounding_decimals": dict(DECIMALS),
    }
    sk = perform(path.times, xy, info.timing(), tcps=tcps, rate=RATE, view=view.spec(), info=provenance, **module.PERFORMANCE)
    return _rounded(sk)


def sketch_text(name: str) -> str:
    """The exact text of ``<name>.sketch.json`` as the generator writes it."""
    return dumps_sketch(performance(name))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="shots to regenerate (default: all)")
    ap.add_argument("--check", action="store_true", help="compare with the shipped files, write nothing")
    ap.add_argument("--out", type=Path, help="write into this folder instead of the package")
    args = ap.parse_args(argv)
    wanted = args.names or all_names()
    stale = []
    for name in wanted:
        text = sketch_text(name)
        dst = (args.out / f"{name}.sketch.json") if args.out else sketch_path(name)
        if args.check:
            same = dst.exists() and dst.read_text(encoding="utf-8") == text
            print(f"{name}: {'up to date' if same else 'DIFFERS'} ({dst})")
            stale += [] if same else [name]
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_text(text, encoding="utf-8")
        print(f"{name}: wrote {dst} ({len(text.encode()) // 1024} KB)")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
