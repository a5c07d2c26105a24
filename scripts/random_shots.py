"""How random keyed shots, acted from their own path at a known timing, come out: timed, warned, refused or off.

    python scripts/random_shots.py [--seeds 0:300] [--show off]

Not a test: a measurement over shots nobody tuned on (tests/random_shots.py draws them; tests/reliability/test_fuzz.py
holds the property that a written pass keeps every key's place). Each take is retimed with the default options and
sorted by its worst judged key: ``within`` 1 frame; ``warned`` (further, with a warning); ``refused`` (one line, no
pass); ``off`` (further than a frame with no warning: what the tool must never do). Counts are printed per kind of
take (plain, with a 0.3 s rest first, eased), then each listed row (``--show off``, ``--show all``, or ``none``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the shots' drawer

from random_shots import TARGET, RandomTake, build  # noqa: E402

from usdretime.errors import UsdRetimeError  # noqa: E402
from usdretime.passes.retime import retime  # noqa: E402


def kind(take: RandomTake) -> str:
    """The kind of take, as the counts group them."""
    return "eased" if take.eased else ("rest first" if take.lead_in else "plain")


def outcome(seed: int) -> tuple[RandomTake, str, str]:
    """Seed ``seed``'s take, its outcome and one line saying how far or why."""
    from pxr import Usd

    with tempfile.TemporaryDirectory() as d:
        take = build(seed, Path(d))
        stage = Usd.Stage.Open(str(take.file))
        try:
            tp = retime(stage, TARGET, take.sketch, view="front")
        except UsdRetimeError as e:
            return take, "refused", str(e).splitlines()[0][:140]
    err = np.abs(tp.new_key_times - take.truth)[take.judged]
    line = f"{err.mean():.2f} / {err.max():.2f} frames, {len(take.truth)} keys, {take.holds} holds, {take.tcps:g} fps"
    if err.max() <= 1.0:
        return take, "within", line
    if tp.warnings:
        return take, "warned", line + "; " + tp.warnings[0][:100]
    return take, "off", line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0:300", help="first:last (last not included)")
    ap.add_argument("--show", choices=["off", "all", "none"], default="off")
    a = ap.parse_args()
    first, last = (int(v) for v in a.seeds.split(":"))
    counts: dict[str, Counter] = {}
    for seed in range(first, last):
        take, what, line = outcome(seed)
        counts.setdefault(kind(take), Counter())[what] += 1
        if a.show == "all" or (a.show == "off" and what == "off"):
            print(f"seed {seed:4d} {kind(take):10s} {what:8s} {line}")
    print(f"\n{'take':12s} {'within':>7s} {'warned':>7s} {'refused':>8s} {'off':>5s}")
    total: Counter = Counter()
    for k in ("plain", "rest first", "eased"):
        c = counts.get(k, Counter())
        total.update(c)
        print(f"{k:12s} {c['within']:7d} {c['warned']:7d} {c['refused']:8d} {c['off']:5d}")
    print(f"{'all':12s} {total['within']:7d} {total['warned']:7d} {total['refused']:8d} {total['off']:5d}")


if __name__ == "__main__":
    main()
