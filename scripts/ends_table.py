#!/usr/bin/env python
"""The accuracy matrix measured against the bounds on a take's start and end: relative and absolute key timing and
how well the reported start and end spans hold the truth, per cell, over the tuning and held-out seeds.

    python scripts/ends_table.py                              # every cell, seeds 1-6 and 101-112
    python scripts/ends_table.py --shots ball --seeds 1 2 3   # a quick look
    python scripts/ends_table.py --eases logistic             # an ease shape the onset fit was never tuned on
    python scripts/ends_table.py --starts "rest then eases in" --ends "stops at once"   # some cells only

Each take is the matrix's (tests/core/test_accuracy_matrix.py: the built-in shots acted with their own timing by the
seeded performer, the accuracy suite's hand, eases over the first and last quarter, rests of 0.3-0.4 s). Per cell:

- rel: |error| of the keys strictly between the first and the last after removing their median shift (mean / worst);
- abs: |error| of every key (mean / worst); before/last: where the cell eases out then rests, the keys before the
  last (mean) and the last key (worst);
- cal: how often the reported start span and end span (the onset fit's, widened by 0.5 frame) hold the true start and
  end of the pen's motion; their mean width (frames);
- unwarned: takes more than a frame off (worst key) with no start/end warning; short: warned takes whose other reading
  lies nearer than (their error − 0.5 frame);
- start, end: how far the start (end) of the motion read lies from the pen's true one, mean |error| / mean signed
  error (frames, +: late), the error every key after the start (before the end) inherits.

A bound the issue sets is marked ``*`` where it is missed. Not a test: a measurement for the notes.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / "tests"), str(REPO / "tests" / "core")]  # the matrix's performer and hand

import test_accuracy_matrix as matrix  # noqa: E402
from support import HAND, perform_on  # noqa: E402

from usdretime.errors import MatchError  # noqa: E402
from usdretime.passes.retime import project_path, retime, sketch_stroke  # noqa: E402
from usdretime.shots import build_shot  # noqa: E402
from usdretime.synth import Ease  # noqa: E402
from usdretime.timing._ends import read_ends  # noqa: E402
from usdretime.usd.motion import motion_path  # noqa: E402
from usdretime.usd.stage import open_stage  # noqa: E402
from usdretime.usd.targets import target_motion  # noqa: E402

SEEDS = tuple(range(1, 7)) + tuple(range(101, 113))
WIDEN = 0.5  # frames a span is widened by before it must hold the truth


def _take(shot: str, start: str, end: str, seed: int, directory: Path, eases: tuple[str, ...]):
    """The stage, shot info, sketch, true key times (frames) and true start and end of the pen's motion (seconds)."""
    info = build_shot(shot, directory)
    stage = open_stage(info.file)
    (lead_in, ease_in), (lead_out, ease_out) = matrix.STARTS[start], matrix.ENDS[end]
    ease = Ease(eases[seed % len(eases)] if ease_in else "at once", eases[(seed + 1) % len(eases)] if ease_out else "at once")
    new = np.asarray(info.new_times, dtype=np.float64)
    sk = perform_on(stage, info.target, info.view, new, seed=seed, lead_in=lead_in, lead_out=lead_out, ease=ease, **HAND)
    fps = stage.GetTimeCodesPerSecond()
    path = motion_path(stage, info.target)
    eased = ease.key_times(new)
    truth = matrix._rest_into_end_holds(eased, path, lead_in * fps, lead_out * fps)
    j = matrix._end_hold(path.key_positions, first=True)  # the pen moves from the end of a starting hold
    i = len(eased) - 1 - matrix._end_hold(path.key_positions, first=False)
    moving = (lead_in + (eased[j] - eased[0]) / fps, lead_in + (eased[i] - eased[0]) / fps)
    return stage, info, sk, truth, moving, fps


def _cell(shot: str, start: str, end: str, seeds, directory: Path, eases) -> dict:
    rel, absolute, before, last, holds, widths, unwarned, short, refused = [], [], [], [], [], [], 0, 0, 0
    drift: tuple[list[float], list[float]] = ([], [])  # signed error of the start and the end read (frames, +: late)
    for seed in seeds:
        stage, info, sk, truth, moving, fps = _take(shot, start, end, seed, directory, eases)
        try:
            tp = retime(stage, info.target, sk, view=info.view)
        except MatchError:
            refused += 1
            continue
        err = tp.new_key_times - truth
        inner = err[1:-1]
        rel.append(np.abs(inner - np.median(inner)))
        absolute.append(np.abs(err))
        before.append(np.abs(err[:-1]))
        last.append(abs(err[-1]))
        tm = target_motion(stage, info.target, view=info.view, sketch_view=sk.view)  # the stroke as retime read it
        stroke = read_ends(project_path(tm.path, tm.view, fps), sketch_stroke(sk, tm.view))
        for e, true, off in ((stroke.motion.onset, moving[0], drift[0]), (stroke.motion.offset, moving[1], drift[1])):
            off.append((e.time - true) * fps)
            lo, hi = e.span if e.span is not None else (e.time, e.time)
            holds.append(lo - WIDEN / fps <= true <= hi + WIDEN / fps)
            widths.append((hi - lo) * fps)
        worst = float(np.max(np.abs(err)))
        said = [w for w in tp.warnings if "is uncertain" in w]
        if worst > 1.0 and not said:
            unwarned += 1
        for w in said:
            frames = float(w.split(" frames ")[0].rsplit(" ", 1)[1])
            if frames < worst - 0.5:
                short += 1
    cat = np.concatenate
    return {
        "rel": (float(cat(rel).mean()), float(cat(rel).max())) if rel else (np.inf, np.inf),
        "abs": (float(cat(absolute).mean()), float(cat(absolute).max())) if absolute else (np.inf, np.inf),
        "before": float(cat(before).mean()) if before else np.inf,
        "last": float(max(last)) if last else np.inf,
        "holds": float(np.mean(holds)) if holds else 0.0,
        "n_holds": len(holds),
        "held": int(np.sum(holds)),
        "width": float(np.mean(widths)) if widths else 0.0,
        "unwarned": unwarned,
        "short": short,
        "refused": refused,
        "bias": tuple(float(np.mean(d)) if d else 0.0 for d in drift),
        "off": tuple(float(np.mean(np.abs(d))) if d else 0.0 for d in drift),
    }


def _bound(shot: str, start: str, end: str, r: dict) -> tuple[str, str]:
    """'*' marks for the absolute and calibration bounds the issue sets for this cell."""
    eased_rest_in = start == "rest then eases in"
    eased_rest_out = end == "eases out then rests"
    if shot == "lyrics" and (eased_rest_in or eased_rest_out):
        ok_abs = True  # no frame bound: calibration only
    elif eased_rest_in:
        ok_abs = r["abs"][0] <= 1.25 and r["abs"][1] <= 2.5
    elif eased_rest_out:
        ok_abs = r["before"] <= 0.3 and r["last"] <= 2.0
    else:
        ok_abs = r["abs"][0] <= 0.3 and r["abs"][1] <= 1.0
    ok_cal = r["holds"] >= 0.8 and r["width"] <= 2 * r["abs"][0] + 1 and not r["unwarned"] and not r["short"]
    return ("" if ok_abs else "*"), ("" if ok_cal else "*")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--shots", nargs="+", default=list(matrix.SHOTS))
    ap.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS))
    ap.add_argument("--eases", nargs="+", default=list(matrix.EASES), help="ease shapes, one per seed (synth.RAMPS)")
    ap.add_argument("--starts", nargs="+", default=list(matrix.STARTS), choices=list(matrix.STARTS), help="the starts measured")
    ap.add_argument("--ends", nargs="+", default=list(matrix.ENDS), choices=list(matrix.ENDS), help="the ends measured")
    a = ap.parse_args()
    print(f"seeds {a.seeds}; eases {a.eases}; frames; '*' misses the bound")
    print(f"{'shot':9s} {'starts':18s} {'ends':20s} {'rel mean/worst':>15s} {'abs mean/worst':>15s} {'before/last':>12s} "
          f"{'cal start+end':>13s} {'width':>6s} {'unwarned':>8s} {'short':>5s} {'start |e|/bias':>14s} {'end |e|/bias':>13s}")
    held = total = 0
    rel_ok = True
    with tempfile.TemporaryDirectory() as tmp:
        for shot in a.shots:
            for start in a.starts:
                for end in a.ends:
                    r = _cell(shot, start, end, a.seeds, Path(tmp), tuple(a.eases))
                    held, total = held + r["held"], total + r["n_holds"]
                    m_abs, m_cal = _bound(shot, start, end, r)
                    m_rel = "" if r["rel"][0] <= 0.3 and r["rel"][1] <= 1.0 else "*"
                    rel_ok &= not m_rel
                    refused = f" refused {r['refused']}" if r["refused"] else ""
                    print(f"{shot:9s} {start:18s} {end:20s} {r['rel'][0]:6.2f}/{r['rel'][1]:5.2f}{m_rel:1s} "
                          f"{r['abs'][0]:7.2f}/{r['abs'][1]:5.2f}{m_abs:1s} {r['before']:5.2f}/{r['last']:5.2f} "
                          f"{100 * r['holds']:11.0f}%{m_cal:1s} {r['width']:6.2f} {r['unwarned']:8d} {r['short']:5d} "
                          f"{r['off'][0]:7.2f}/{r['bias'][0]:+6.2f} {r['off'][1]:6.2f}/{r['bias'][1]:+6.2f}{refused}",
                          flush=True)
    print(f"pooled: the spans (widened by {WIDEN} frame) hold the truth in {100 * held / max(total, 1):.1f} % of "
          f"{total} ends (bound 95 %); relative timing within 0.3 / 1 in every cell: {rel_ok}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
