"""Random keyed shots acted from their own path at a known timing: what a user could bring, not what was tuned on.

Each seed draws a translate-keyed prim with 3-10 keys a random 0.5-3 units apart in random directions (about one
segment in seven a hold), keyed 2-13 frames apart at 24, 25, 30 or 48 frames a second, and a new timing that
stretches each segment by 0.5-2x (a run of holds by one factor: the pen is still there, so only the run's whole
length can be acted). The performer acts it at 120 Hz with 0.05-0.2 % jitter, a third of the takes resting
0.3 s before the motion and a third easing in and out (cosine). The truth follows the rule for held ends: a
shot that starts on a hold takes the pen's stillness from the press as that hold. Keys strictly inside a run
of held keys are left out of the error, as nothing in a still pen says where they fall.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

TARGET = "/World/Ball"


@dataclass(frozen=True)
class RandomTake:
    """One drawn shot (saved at ``file``), its take and the key times it means."""

    seed: int
    file: Path
    sketch: object
    truth: np.ndarray
    judged: np.ndarray
    tcps: float
    eased: bool
    lead_in: float
    holds: int


def build(seed: int, folder: Path) -> RandomTake:
    """Draw seed ``seed``'s shot into ``folder/shot.usda`` and act it (see the module docstring)."""
    from pxr import Gf, Usd, UsdGeom

    from usdretime.synth import Ease, perform, timing_from_keys
    from usdretime.usd.targets import target_motion

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 11))
    tcps = float(rng.choice([24, 25, 30, 48]))
    times = np.concatenate([[float(rng.integers(0, 20))], rng.integers(2, 14, size=n - 1).astype(float)]).cumsum()
    turn = rng.uniform(0, 2 * np.pi, size=n - 1)
    step = np.where(rng.random(n - 1) < 0.15, 0.0, rng.uniform(0.5, 3.0, size=n - 1))
    at = np.zeros((n, 3))
    at[1:, 0] = np.cumsum(step * np.cos(turn))
    at[1:, 1] = np.cumsum(step * np.sin(turn))
    file = folder / "shot.usda"
    stage = Usd.Stage.CreateNew(str(file))
    stage.SetTimeCodesPerSecond(tcps)
    stage.SetFramesPerSecond(tcps)
    stage.SetStartTimeCode(float(times[0]))
    stage.SetEndTimeCode(float(times[-1]))
    op = UsdGeom.Xform.Define(stage, TARGET).AddTranslateOp()
    for t, p in zip(times, at):
        op.Set(Gf.Vec3d(*map(float, p)), float(t))
    stage.GetRootLayer().Save()

    tm = target_motion(stage, TARGET, view="front")
    old = tm.path.key_times
    still = step == 0.0
    factor = rng.uniform(0.5, 2.0, size=n - 1)
    for i in range(1, n - 1):
        if still[i] and still[i - 1]:
            factor[i] = factor[i - 1]
    new = np.concatenate([[old[0]], old[0] + np.cumsum(np.diff(old) * factor)])
    ease = Ease("cosine", "cosine") if rng.random() < 0.3 else None
    lead = 0.3 if rng.random() < 0.3 else 0.0
    jitter = float(rng.choice([0.0005, 0.001, 0.002]))
    sketch = perform(tm.path.times, tm.view.project(tm.path.positions), timing_from_keys(old, new), tcps=tcps, seed=seed,
                     jitter=jitter, lead_in=lead, ease=ease)
    truth = np.array(ease.key_times(new) if ease else new, dtype=np.float64)
    if lead and still[0]:
        truth[1:] += lead * tcps
    judged = np.ones(n, dtype=bool)
    judged[1:-1] = ~(still[1:] & still[:-1])
    return RandomTake(seed, file, sketch, truth, judged, tcps, ease is not None, lead, int(still.sum()))
