"""How far the built-in ball's keys land when it is acted out slower than the shot, at mouse and pen rates.

    python scripts/slow_strokes.py [--seeds 1,2,3]

Not a test: a measurement found while checking the scale bench (issue 15), and left for the accuracy work.
Each row acts the ball's keys (old spacing stretched 0.6x to 1.5x along the shot, as bench/scale.py does)
over D seconds at R samples a second with white jitter J (a fraction of the path's diagonal, no wobble,
no ease), retimes it with the default matcher and prints the mean and worst key error in frames, how many
rests the stroke was found to have (the performance has none) and whether the result carried a warning
or was refused. The shot lasts ~5 s, so D = 20 is the ball acted four times slower than it is keyed.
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
from usdretime.timing.check import DoubtfulResult
from usdretime.timing.warp import TimeWarp
from usdretime.usd.motion import motion_path
from usdretime.usd.views import resolve_view

CASES = [(5.0, 0.0005, 120.0), (5.0, 0.001, 120.0), (10.0, 0.0005, 120.0), (10.0, 0.0005, 1000.0),
         (20.0, 0.0005, 1000.0), (100.0, 0.0002, 120.0), (100.0, 0.0002, 1000.0)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3")
    seeds = [int(s) for s in ap.parse_args().seeds.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        info, _ = shots.build("ball", Path(tmp))
        stage = Usd.Stage.Open(str(info.file))
        path = motion_path(stage, info.target)
        view = resolve_view(stage, "front")
        xy = view.project(path.positions)
        k, tcps = path.key_times, stage.GetTimeCodesPerSecond()
        rel = np.r_[0, np.cumsum(np.diff(k) * np.linspace(0.6, 1.5, len(k) - 1))]
        print(f"{'seconds':>8} {'jitter':>7} {'rate':>6}  per seed: mean / worst key error (frames), rests found, w = warned")
        for seconds, jitter, rate in CASES:
            new = k[0] + rel / rel[-1] * seconds * tcps
            cells = []
            for seed in seeds:
                sk = perform(path.times, xy, TimeWarp(k, new), tcps=tcps, rate=rate, view="front", jitter=jitter, seed=seed)
                rests = len(sketch_stroke(sk, view).rests)
                try:
                    tp = retime(stage, info.target, sk, view="front")
                except DoubtfulResult:
                    cells.append(f"refused ({rests} rests)")
                    continue
                e = np.abs(tp.timing.new_key_times - new)
                cells.append(f"{e.mean():.2f}/{e.max():.2f} ({rests} rests){' w' if tp.warnings else ''}")
            print(f"{seconds:8.0f} {jitter:7.4f} {rate:6.0f}  " + "   ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
