"""Accuracy: synthetic performances with a known timing land within half a frame on average.

Each performance traces the target's projected path with a known new timing, then is scaled,
moved, tilted a few degrees, given hand wobble and sensor jitter, and sampled at 120 Hz
(``usdretime.synth.perform``, seeded). The retimed key times are compared with the known ones.
"""

from __future__ import annotations

import numpy as np
import pytest
from ceilings import SEED_SETS, Measure, check, of_auto, of_errors, params
from support import HAND, keyed_prim, new_stage, perform_on

from usdretime.errors import MatchError
from usdretime.passes.retime import retime
from usdretime.shots import build, names
from usdretime.sketch import read_sketch
from usdretime.usd.stage import open_stage

SEEDS = SEED_SETS["tuning"]  # the suite numbers' seeds (tests/suite_numbers.py)


def bouncing(up: str = "Y"):
    stage = new_stage(24.0, up, 0, 48)
    h = [0, 4, 0, 2.5, 0, 1.5, 0, 0.8, 0]
    pos = [(i * 1.0, v, 0) if up == "Y" else (i * 1.0, 0, v) for i, v in enumerate(h)]
    keyed_prim(stage, "/World/Ball", np.arange(9) * 6.0, pos)
    return stage, "/World/Ball", np.arange(9) * 6.0


def looping(step_deg: float = 45.0):
    """A loop-the-loop keyed every ``step_deg`` degrees (45: a key at each top, bottom and side)."""
    stage = new_stage(24.0, "Y", 0, 48)
    a = np.radians(np.arange(0.0, 576.0 + 1e-9, step_deg))
    pos = [(3 * np.cos(x) + 0.5 * x, 3 * np.sin(x), 0) for x in a]
    keyed_prim(stage, "/World/Loop", np.arange(len(a)) * 3.0, pos)
    return stage, "/World/Loop", np.arange(len(a)) * 3.0


def stepping():
    """Up, right, up… with a hold: keys 4 and 5 at one place."""
    stage = new_stage(24.0, "Y", 0, 48)
    pos = [(0, 0, 0), (1, 2, 0), (2, 0, 0), (3, 2, 0), (4, 0, 0), (4, 0, 0), (5, 2, 0), (6, 0, 0)]
    keyed_prim(stage, "/World/Step", np.arange(8) * 6.0, pos)
    return stage, "/World/Step", np.arange(8) * 6.0


def grouped():
    """A hand under an animated arm: the group is the arm's subtree, the path is world space."""
    stage = new_stage(24.0, "Y", 0, 48)
    keys = np.arange(7) * 6.0
    keyed_prim(stage, "/Arm", keys, [(0.3 * i, 0.2 * (i % 2), 0) for i in range(7)], kind="Xform")
    keyed_prim(stage, "/Arm/Hand", keys, [(i * 1.0, 3.0 * (i % 2), 0) for i in range(7)])
    return stage, "/Arm/Hand", keys


CASES = {
    "bouncing": bouncing,
    "looping": looping,
    # keyed every 36°, each extremum is a flat stretch between two keys at one height: where on it
    # the "peak" is, only noise decides, so only matching by shape (auto picks dp) can time it
    "looping with flat extrema": lambda: looping(36.0),
    "stepping with a hold": stepping,
    "z-up stage": lambda: bouncing("Z"),
    "group under an animated parent": grouped,
}


def known_timing(old: np.ndarray, seed: int) -> np.ndarray:
    """A plausible new timing: each key interval stretched or squeezed by up to 2.5x, seeded."""
    rng = np.random.default_rng(100 + seed)
    gaps = np.diff(old) * rng.uniform(0.4, 2.5, len(old) - 1)
    return np.concatenate([[old[0]], old[0] + np.cumsum(gaps)])


# peaks cannot place a feature on a flat extremum (see CASES): that case is auto's alone
PAIRS = [(n, m) for n in CASES for m in ("auto", "peaks") if not (m == "peaks" and "flat" in n)]


def performance(name: str, seed: int):
    """A case's stage, target, seeded sketch and the key times the performer meant."""
    stage, target, old = CASES[name]()
    new = known_timing(old, seed)
    if name == "stepping with a hold":
        new[5] = new[4] + 10.0  # the hold lasts 10 frames in the performance
        new[6:] = new[5] + np.cumsum(np.diff(old)[5:] * 1.2)
    return stage, target, perform_on(stage, target, "front", new, seed=seed, **HAND), new


def errors(name: str, match: str, seeds=SEEDS) -> list[float]:
    """Mean |new key time − known| (frames) per seed; inf where the matcher refuses."""
    out = []
    for seed in seeds:
        stage, target, sk, new = performance(name, seed)
        try:
            tp = retime(stage, target, sk, view="front", match=match)
        except MatchError:
            out.append(float("inf"))
            continue
        out.append(float(np.mean(np.abs(tp.new_key_times - new))))
    return out


CEILING_PAIRS = PAIRS


def measure_pair(cell: tuple[str, str], seeds: tuple[int, ...]) -> Measure:
    """The mean over the seeds of each seed's mean key error (frames), and the worst seed's; within: under half a frame."""
    errs = np.array(errors(*cell, seeds=seeds))
    return of_errors(errs, 0.5, np.inf, strict=True)


# Cells short of a bound are recorded per seed set in tests/core/data/short_cells.json (tests/ceilings.py), each a strict
# xfail with a ceiling beside it. On the tuning seeds: auto on the stepping case, 2e-5 frames over peaks (dp's alignment
# refitted on its fine warping placed a key between features on seed 2 a little worse, and auto takes those from dp).
@pytest.mark.parametrize("seed_set, name, match", params("accuracy", CEILING_PAIRS))
def test_retimed_keys_land_within_half_a_frame_of_the_known_timing_on_average(seed_set: str, name: str, match: str) -> None:
    check("accuracy", seed_set, (name, match), measure_pair((name, match), SEED_SETS[seed_set]))


CEILING_AUTO = [(n,) for n in CASES]


def measure_auto(cell: tuple[str], seeds: tuple[int, ...]) -> Measure:
    """auto's mean key error (frames) on a case, and how far it is over the better of peaks and dp."""
    err = {m: float(np.mean(errors(cell[0], m, seeds=seeds))) for m in ("auto", "peaks", "dp")}
    return of_auto(err)


@pytest.mark.parametrize("seed_set, name", params("accuracy auto", CEILING_AUTO))
def test_auto_is_never_worse_than_the_better_of_peaks_and_dp_on_each_case(seed_set: str, name: str) -> None:
    check("accuracy auto", seed_set, (name,), measure_auto((name,), SEED_SETS[seed_set]))


@pytest.mark.parametrize("seed", SEEDS)
def test_a_hold_feature_anywhere_in_the_pens_dwell_is_not_taken_for_drift(seed: int) -> None:
    # where in a 10-frame rest the pen's jitter puts the hold's feature is no disagreement about shape
    stage, target, sk, _ = performance("stepping with a hold", seed)
    tp = retime(stage, target, sk, view="front", match="auto")
    assert tp.timing.reason.startswith("auto combined peaks and dp"), tp.timing.reason


@pytest.mark.parametrize("shot", names())
def test_each_built_in_shot_lands_within_half_a_frame_of_its_intended_timing(shot: str, tmp_path) -> None:
    info, sketch_path = build(shot, tmp_path)
    stage = open_stage(info.file)
    tp = retime(stage, info.target, read_sketch(sketch_path), view=info.view)
    err = np.abs(tp.new_key_times - np.array(info.new_times))
    assert err.mean() < 0.5 and err.max() < 1.0, err.round(2)
    assert tp.group == tuple(info.group)
