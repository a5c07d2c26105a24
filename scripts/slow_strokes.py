"""How far the built-in ball's keys land when it is acted out slower than the shot, at mouse and pen rates.

    python scripts/slow_strokes.py [--seeds 1,2,3] [--max-seconds 20] [--rows 0,3] [--why]

Not a test: a measurement of slow takes (tests/core/test_slow_takes.py holds a few of its rows).
Each row acts the ball's keys (old spacing stretched 0.6x to 1.5x along the shot, as bench/scale.py does)
over D seconds at R samples a second with white jitter J (a fraction of the path's diagonal, no wobble,
no ease), retimes it with the default matcher and prints the mean and worst key error in frames, how many
rests the stroke was found to have (the performance has none), the share of the stroke's length its still
arclength drops, and whether the result carried a warning or was refused; the last column says whether every
seed holds the row's bound (BOUNDS). The shot lasts ~5 s, so D = 20 is the ball acted four times slower than it is keyed.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from pxr import Usd

from usdretime import shots
from usdretime.passes.retime import retime, sketch_stroke
from usdretime.synth import perform
from usdretime.timing._warp import TimeWarp
from usdretime.usd.motion import motion_path
from usdretime.usd.views import resolve_view

CASES = [(5.0, 0.0005, 120.0), (5.0, 0.001, 120.0), (5.0, 0.0005, 1000.0),
         (10.0, 0.0005, 120.0), (10.0, 0.001, 120.0), (10.0, 0.0005, 1000.0),
         (20.0, 0.0005, 120.0), (20.0, 0.0005, 1000.0), (20.0, 0.001, 1000.0),
         (60.0, 0.0002, 120.0), (60.0, 0.0005, 120.0), (60.0, 0.0002, 1000.0), (60.0, 0.0005, 1000.0),
         (100.0, 0.0002, 120.0), (100.0, 0.0002, 1000.0)]
"""(seconds acted over, jitter as a fraction of the path's diagonal, samples a second): slow takes at mouse and pen rates."""

BOUNDS = {100.0: (0.5, 1.5)}
"""Mean / worst key error (frames) a row is held to: 0.3 / 1, and the 100 s rows' own (their resolution is ~0.33 frame)."""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--max-seconds", type=float, default=float("inf"), help="only the rows acted over at most this long")
    ap.add_argument("--rows", default="", help="only these rows of CASES (0-based, comma-separated)")
    ap.add_argument("--why", action="store_true", help="under each refused or warned run, its doubts (and the key error "
                    "of the result written anyway, as --accept-doubtful would) or its warnings")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        info, _ = shots.build("ball", Path(tmp))
        stage = Usd.Stage.Open(str(info.file))
        path = motion_path(stage, info.target)
        view = resolve_view(stage, "front")
        xy = view.project(path.positions)
        k, tcps = path.key_times, stage.GetTimeCodesPerSecond()
        rel = np.r_[0, np.cumsum(np.diff(k) * np.linspace(0.6, 1.5, len(k) - 1))]
        print(f"{'seconds':>8} {'jitter':>7} {'rate':>6}  per seed: mean / worst key error (frames) "
              "(rests found, % of length dropped), w = warned; then whether every seed holds the bound")
        rows = {int(r) for r in args.rows.split(",")} if args.rows else set(range(len(CASES)))
        for row, (seconds, jitter, rate) in enumerate(CASES):
            if seconds > args.max_seconds or row not in rows:
                continue
            new = k[0] + rel / rel[-1] * seconds * tcps
            mean_bound, worst_bound = BOUNDS.get(seconds, (0.3, 1.0))
            cells, held, notes = [], True, []
            for seed in seeds:
                sk = perform(path.times, xy, TimeWarp(k, new), tcps=tcps, rate=rate, view="front", jitter=jitter, seed=seed)
                stroke = sketch_stroke(sk, view)
                dropped = 100 * (1 - stroke.still[-1] / stroke.arclength[-1])
                rests = f"{len(stroke.rests)} rests, {dropped:.1f} %"
                tp = retime(stage, info.target, sk, view="front", accept_doubtful=True)  # refused unless accepted
                e = np.abs(tp.timing.new_key_times - new)
                if tp.check.doubtful:
                    cells.append(f"refused ({rests})")
                    held = False
                    if args.why:
                        notes.append(f"    seed {seed}: written anyway {e.mean():.2f}/{e.max():.2f}; {tp.check.message()}")
                    continue
                if args.why and tp.warnings:
                    notes.append(f"    seed {seed}: " + "; ".join(tp.warnings))
                held = held and e.mean() <= mean_bound and e.max() <= worst_bound
                cells.append(f"{e.mean():.2f}/{e.max():.2f} ({rests}){' w' if tp.warnings else ''}")
            print(f"{seconds:8.0f} {jitter:7.4f} {rate:6.0f}  " + "   ".join(cells) + ("  ok" if held else "  MISS"), flush=True)
            for note in notes:
                print(note, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
