#!/usr/bin/env python
"""How well can any estimator find where an eased performance starts and ends, at the accuracy matrix's noise?

    python scripts/onset_bound.py                                  # ball, character, lyrics; seeds 1-6 and 101-112
    python scripts/onset_bound.py --shots ball --seeds 1 2 3
    python scripts/onset_bound.py --eases logistic                 # an ease shape the onset fit was never tuned on

For each seeded performance of the matrix (tests/core/test_accuracy_matrix.py: the accuracy suite's hand, eases
over the first and last quarter, a 0.3-0.4 s rest where the cell says so), in frames, signed (+: late):

- the tool: the start (end) of the motion the onset fit (``onset.fit_motion``, what every matcher uses) reads;
- an oracle told everything but where the motion starts (ends): the shot's timing, the hand's scale and tilt, the
  ease's shape and length. It slides a noise-free copy of the performance in time and keeps the shift that fits the
  sketch best (least squares; the hand's wobble and jitter are its noise), over a search range that covers the whole
  rest and more (from the first sample to REACH past the truth, STEP apart) and a window holding the rest and the
  whole ease, no further (from the first sample to where the performer's ease ends; for the end, mirrored): past the
  ease, the timing it is told pins the shift whatever the ease;
- the same oracle not told the ease: it also picks the shape and the length (FRACTIONS of the motion) that fit best,
  from a family that holds the truth;
- an oracle not told the timing either, as the tool is not: told only the noise-free path the pen traces, it reads
  each sample's progress along it (the nearest point) and fits a rest, then the ease (shape and length from the same
  family) up to a cruise speed it fits, over the same window and search range.
- the tool's own fit told only whether the pen eases there (``_told_reading``): where it places the start when it
  never mistakes an ease for a start at once or the other way round;

Where the second oracle cannot place the start within the matrix's bound, neither can a tool that is not told how
the performer eases: an ease's shape and length trade off against where it starts, under this noise. Not a test
(minutes of work); the numbers go in the notes and the README.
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
from test_accuracy_matrix import EASES, ENDS, STARTS, _end_hold  # noqa: E402

from usdretime.shots import build_shot  # noqa: E402
from usdretime.synth import RAMPS, Ease  # noqa: E402
from usdretime.timing._curve import interp_rows  # noqa: E402
from usdretime.timing._onset import EXPONENTS, FIRST_PHASE, _fit_many, _phase_end, fit_motion, noise_deviation  # noqa: E402
from usdretime.timing._rests import rounding_noise  # noqa: E402
from usdretime.usd.motion import motion_path  # noqa: E402
from usdretime.usd.stage import open_stage  # noqa: E402

FRACTIONS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4)
"""Ease lengths (fractions of the motion) the untold oracle tries; the performer's is 0.25."""

STEP = 0.002
"""Seconds between the onsets (ends) the oracles try: a twentieth of a frame at 24 fps."""

REACH = 0.3
"""Seconds past the true start (before the true end) the oracles' search reaches; before it, to the first (last) sample."""

DENSE_RATE = 2400.0
"""Samples a second of the noise-free copies, interpolated at the sketch's own times."""

READINGS = {True: (2.0, 4.0), False: (0.75, 1.5)}
"""The powers of the tool's fit the reading-told oracle weighs, by whether the pen eases: a cosine or smoothstep ease
of position leaves rest as t², a minimum-jerk one as t³, a pen ramping its speed up by one of them one power higher;
a start at once as t¹, a flick below it, a start reaching speed within a frame or two up to 1.5."""

CELLS = (
    ("start", "eases in", "stops at once"),
    ("start", "rest then eases in", "stops at once"),
    ("end", "moves at once", "eases out"),
    ("end", "moves at once", "eases out then rests"),
)


def _clean(stage, info, new: np.ndarray, ease: Ease) -> tuple[np.ndarray, np.ndarray]:
    """A noise-free performance with no rest, sampled densely: its times (from 0, the motion's start) and points."""
    quiet = dict(HAND, wobble=0.0, jitter=0.0, rate=DENSE_RATE)
    c = perform_on(stage, info.target, info.view, new, seed=0, ease=ease, **quiet)
    return np.asarray(c.t, dtype=np.float64), np.column_stack([c.x, c.y])


def _best(t: np.ndarray, xy: np.ndarray, window: np.ndarray, copies: list[tuple[np.ndarray, np.ndarray]], shifts: np.ndarray) -> float:
    """The shift (seconds: where the copy's motion starts in the sketch) whose copy, over ``copies``, fits the sketch
    best over the samples ``window``."""
    best = (np.inf, 0.0)
    tw, pw = t[window], xy[window]
    for tc, pc in copies:
        for s in shifts:
            pred = interp_rows(np.clip(tw - s, tc[0], tc[-1]), tc, pc)
            sse = float(np.sum((pred - pw) ** 2))
            best = min(best, (sse, float(s)))
    return best[1]


def _ramp_progress(shape: str, length: float, tau: np.ndarray) -> np.ndarray:
    """Progress at ``tau`` seconds after the onset of a pen easing in by ``shape`` over ``length`` seconds to unit speed."""
    x = np.linspace(0.0, 1.0, 2001)
    v = RAMPS[shape](x)
    r = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(x))])
    u = np.clip(tau, 0.0, None)
    return np.where(u <= length, length * np.interp(u / length, x, r), length * r[-1] + (u - length))


def _untimed(t: np.ndarray, xy: np.ndarray, window: np.ndarray, clean: tuple[np.ndarray, np.ndarray], shifts: np.ndarray,
             family: list[tuple[str, float]], which: str) -> float:
    """The onset (end) that fits the samples' progress along the noise-free path best: a rest, then an ease from
    ``family`` (shape, seconds) up to a fitted cruise speed (closed form), over the samples ``window``."""
    tc, pc = clean
    seg = np.linalg.norm(np.diff(pc, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    half = tc <= tc[0] + 0.5 * (tc[-1] - tc[0]) if which == "start" else tc >= tc[0] + 0.5 * (tc[-1] - tc[0])
    near_pc, near_arc = pc[half], arc[half]
    pts = xy[window]
    d = ((pts[:, None, :] - near_pc[None, :, :]) ** 2).sum(axis=2)
    prog = near_arc[np.argmin(d, axis=1)]
    tw = t[window]
    if which == "end":
        prog = arc[-1] - prog
    best = (np.inf, 0.0)
    for shape, length in family:
        for s in shifts:
            g = _ramp_progress(shape, length, (tw - s) if which == "start" else (s - tw))
            gg = float(g @ g)
            if gg <= 0:
                continue
            sse = float(prog @ prog) - float(g @ prog) ** 2 / gg
            best = min(best, (sse, float(s)))
    return best[1]


def _told_reading(t: np.ndarray, xy: np.ndarray, which: str, eased: bool) -> float:
    """The onset (end) the tool's own fit makes most likely when told only whether the pen eases there: the fit of
    ``onset.fit_onset`` (a rest, then a power of time, over its first phase of FIRST_PHASE noise deviations), its
    likelihood at each candidate summed over the powers of that reading (READINGS, uniform), not the best power's
    alone, under the jitter the tool estimates. What the fit could do if it never mistook one reading for the other."""
    if which == "end":
        t, xy = -t[::-1], xy[::-1]
    noise = max(noise_deviation(xy), rounding_noise(xy))
    size = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0)))
    m = _phase_end(xy, max(FIRST_PHASE * noise, 1e-3 * size)) + 1
    tt, pts = t[:m], xy[:m]
    dt = float(np.median(np.diff(tt)))
    cands = np.concatenate([[tt[0] - 0.5 * dt], np.linspace(tt[0], tt[m - 4], 16 * (m - 4) + 1)[1:]])
    cum = np.cumsum(pts, axis=0)
    blocks = []
    for c in np.array_split(cands, max(1, len(cands) // 32)):  # 32 candidates at a time: (C, powers, samples) arrays
        ks = np.searchsorted(tt, c, side="right")
        rest = np.where((ks > 0)[:, None], cum[np.maximum(ks - 1, 0)] / np.maximum(ks, 1)[:, None], pts[0])
        u = (pts[-1] - rest) / np.linalg.norm(pts[-1] - rest, axis=1)[:, None]
        prog = np.einsum("cmk,ck->cm", pts[None, :, :] - rest[:, None, :], u)
        moving = np.arange(m)[None, :] >= ks[:, None]
        still = np.where(moving, 0.0, prog)
        tau = np.where(moving, tt[None, :] - c[:, None], 0.0)
        blocks.append(_fit_many(tau, np.where(moving, prog, 0.0), ks.astype(np.float64), np.einsum("cm,cm->c", still, still)))
    resid = np.concatenate(blocks)
    lo, hi = READINGS[eased]
    r = resid[:, (EXPONENTS >= lo - 1e-9) & (EXPONENTS <= hi + 1e-9)] / (noise**2 / xy.shape[1])
    with np.errstate(divide="ignore"):  # a candidate no power of the reading leaves its rest with: log 0
        ll = np.log(np.exp(-0.5 * (r - r.min())).sum(axis=1))
    onset = max(float(cands[int(np.argmax(ll))]), float(t[0]))
    return onset if which == "start" else -onset


def _take(stage, info, new: np.ndarray, fps: float, which: str, start: str, end: str, seed: int, shapes) -> tuple[float, ...]:
    (lead_in, ease_in), (lead_out, ease_out) = STARTS[start], ENDS[end]
    shape = shapes[seed % len(shapes)]
    ease = Ease(shape if ease_in else "at once", shape if ease_out else "at once")
    sk = perform_on(stage, info.target, info.view, new, seed=seed, lead_in=lead_in, lead_out=lead_out, ease=ease, **HAND)
    t, xy = np.asarray(sk.t, dtype=np.float64), np.column_stack([sk.x, sk.y])
    duration = (new[-1] - new[0]) / fps
    motion = fit_motion(t, xy)
    eased = ease.fraction * duration  # the performer's ease, whole
    # where the pen starts and stops moving: a hold at the shot's start (end) keeps it still past the timing's start
    # (before its end), and the tool reads the motion; the copies are placed by the timing's own start (end)
    keys = ease.key_times(new)
    path = motion_path(stage, info.target)
    go = lead_in + (keys[_end_hold(path.key_positions, first=True)] - keys[0]) / fps
    stop = lead_in + (keys[len(keys) - 1 - _end_hold(path.key_positions, first=False)] - keys[0]) / fps
    if which == "start":
        moving, timing_edge, tool = go, lead_in, motion.onset.time
        moved = np.arange(float(t[0]) - 0.5 / fps, go + REACH, STEP)  # where the pen starts moving
        window = t <= go + eased
    else:
        moving, timing_edge, tool = stop, lead_in + duration, motion.offset.time
        moved = np.arange(stop - REACH, float(t[-1]) + 0.5 / fps, STEP)  # where it stops
        window = t >= stop - eased
    shifts = moved + (timing_edge - moving)  # where each copy's timing starts (ends), so that its pen moves from (to) those

    def family(e: Ease) -> tuple[np.ndarray, np.ndarray]:
        tc, pc = _clean(stage, info, new, e)
        return (tc, pc) if which == "start" else (tc - tc[-1], pc)  # an end copy is placed by where its timing ends
    told = _best(t, xy, window, [family(ease)], shifts)
    untold_family = [Ease(s, "at once", fraction=f) if which == "start" else Ease("at once", s, fraction=f)
                     for s in shapes for f in FRACTIONS]
    untold = _best(t, xy, window, [family(e) for e in untold_family], shifts)
    held = _end_hold(path.key_positions, first=which == "start")
    # beside a hold, the performer's ease lies over the hold's stillness and the pen stops (starts) about at once:
    # the untimed oracle's family (a rest, a whole ease, a cruise) does not hold that motion
    untimed = np.nan if held else _untimed(t, xy, window, _clean(stage, info, new, Ease()), moved,
                                           [(sh, f * duration) for sh in shapes for f in FRACTIONS], which)
    told, untold, truth = told - timing_edge + moving, untold - timing_edge + moving, moving
    reading = _told_reading(t, xy, which, ease_in if which == "start" else ease_out)
    return (tool - truth) * fps, (told - truth) * fps, (untold - truth) * fps, (untimed - truth) * fps, (reading - truth) * fps


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--shots", nargs="+", default=["ball", "character", "lyrics"])
    ap.add_argument("--seeds", nargs="+", type=int, default=list(range(1, 7)) + list(range(101, 113)))
    ap.add_argument("--eases", nargs="+", default=list(EASES), choices=[r for r in RAMPS if r != "at once"],
                    help="the performer's ease shapes (one per seed), which the untold oracle's family holds")
    ap.add_argument("--verbose", action="store_true", help="a line per take")
    a = ap.parse_args()
    print(f"start/end error (frames, +: late), seeds {a.seeds}, eases {a.eases}: mean |error| (mean signed) of the "
          "tool | the oracle told the timing and the ease | not told the ease | not told the timing either (nan: beside a "
          "hold, where that oracle's family does not hold the motion) | the tool's own fit told only whether the pen eases")
    with tempfile.TemporaryDirectory() as tmp:
        for shot in a.shots:
            info = build_shot(shot, Path(tmp))
            stage = open_stage(info.file)
            new = np.asarray(info.new_times, dtype=np.float64)
            fps = stage.GetTimeCodesPerSecond()
            for which, start, end in CELLS:
                rows = np.array([_take(stage, info, new, fps, which, start, end, seed, a.eases) for seed in a.seeds])
                if a.verbose:
                    for seed, r in zip(a.seeds, rows):
                        print(f"    seed {seed}: " + " | ".join(f"{x:+6.2f}" for x in r))
                m, s = np.abs(rows).mean(axis=0), rows.mean(axis=0)  # nan: an oracle that does not apply
                cell = f"{start} / {end}"
                print(f"  {shot:10s} {which:5s} {cell:40s} " + " | ".join(f"{m[i]:5.2f} ({s[i]:+5.2f})" for i in range(len(m))),
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
