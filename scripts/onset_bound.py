#!/usr/bin/env python
"""How well can any estimator find where an eased performance starts, at the accuracy matrix's noise? (issue 13)

    python scripts/onset_bound.py                      # ball and character, rest then eases in, seeds 1-6
    python scripts/onset_bound.py --shots ball --start "eases in" --seeds 1 2 3

For each seeded performance of the matrix (tests/core/test_accuracy_matrix.py: the accuracy suite's hand, an ease
over the first quarter, a 0.3 s rest before it where the start says so), the onset error in frames of:

- the tool (``onset.fit_motion``, what every matcher uses);
- an oracle told everything but the onset: the shot's uneased timing, the hand's scale and tilt, the ease's shape
  and length. It slides a noise-free copy of the performance in time and keeps the shift that fits the first 0.6 s
  of the sketch best (least squares; the hand's wobble and jitter are its noise);
- the same oracle not told the ease: it also picks the shape (cosine, smoothstep, minimum-jerk, linear) and the
  length (15-35 % of the motion) that fit best, from a family that holds the truth.

If the second oracle cannot place the onset within the matrix's bound, neither can a tool that is not told how the
performer eases: the shapes and lengths of an ease trade off against where it starts, under this noise. Not a
test (minutes of work); the numbers go in issue 13's note.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "tests"), str(REPO / "tests" / "core")]  # the matrix's performer and hand

from support import HAND, perform_on  # noqa: E402
from test_accuracy_matrix import EASES, STARTS  # noqa: E402

from usdretime.shots import build_shot  # noqa: E402
from usdretime.synth import Ease  # noqa: E402
from usdretime.timing.onset import fit_motion  # noqa: E402
from usdretime.usd.stage import open_stage  # noqa: E402

SHAPES = ("cosine", "smoothstep", "minimum-jerk", "linear")
FRACTIONS = (0.15, 0.2, 0.25, 0.3, 0.35)
SHIFTS = np.round(np.arange(-0.08, 0.0801, 0.004), 3)  # seconds the oracles slide the onset by
FITTED = 0.6  # seconds of the sketch after the true onset the oracles fit


def _best_shift(fit: np.ndarray, clean, lead_in: float, eases: list[Ease]) -> float:
    """The onset shift (seconds) whose noise-free performance, over ``eases``, lies closest to ``fit``."""
    best = (np.inf, 0.0)
    for ease in eases:
        for dl in SHIFTS:
            if lead_in + dl < 0:
                continue
            c = clean(lead_in + float(dl), ease)
            xy = np.column_stack([c.x, c.y])[: len(fit)]
            sse = float(np.sum((xy - fit[: len(xy)]) ** 2))
            best = min(best, (sse, float(dl)))
    return best[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shots", nargs="+", default=["ball", "character"])
    ap.add_argument("--start", default="rest then eases in", choices=[s for s in STARTS if STARTS[s][1]])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4, 5, 6])
    a = ap.parse_args()
    lead_in = STARTS[a.start][0]
    quiet = dict(HAND, wobble=0.0, jitter=0.0)
    print(f"onset error (frames), {a.start}, seeds {a.seeds}: tool | told the ease | not told the ease")
    with tempfile.TemporaryDirectory() as tmp:
        for shot in a.shots:
            info = build_shot(shot, Path(tmp))
            stage = open_stage(info.file)
            new = np.asarray(info.new_times, dtype=np.float64)
            fps = stage.GetTimeCodesPerSecond()
            rows = []
            for seed in a.seeds:
                ease = Ease(EASES[seed % 3], "at once")
                sk = perform_on(stage, info.target, info.view, new, seed=seed, lead_in=lead_in, ease=ease, **HAND)
                t, xy = np.asarray(sk.t), np.column_stack([sk.x, sk.y])
                fit = xy[t < lead_in + FITTED]

                def clean(lead: float, e: Ease, seed: int = seed, stage=stage, info=info, new=new):
                    return perform_on(stage, info.target, info.view, new, seed=seed, lead_in=lead, ease=e, **quiet)

                tool = (fit_motion(t, xy).onset.time - lead_in) * fps
                told = _best_shift(fit, clean, lead_in, [ease]) * fps
                family = [Ease(s, "at once", fraction=f) for s in SHAPES for f in FRACTIONS]
                untold = _best_shift(fit, clean, lead_in, family) * fps
                rows.append((tool, told, untold))
                print(f"  {shot:10s} seed {seed} ({ease.start:12s}) {tool:+6.2f} | {told:+6.2f} | {untold:+6.2f}", flush=True)
            m = np.abs(np.array(rows)).mean(axis=0)
            print(f"  {shot:10s} mean |error|           {m[0]:6.2f} | {m[1]:6.2f} | {m[2]:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
