"""Seeded synthetic performances with a known timing, for the matching suites.

Paths are keyed polylines (bouncing, looping, stepping with a hold); a performance is made by
``usdretime.synth.perform`` on the path — or on the path extended before its start / past its end
by a fraction of its length, which is how a performer starts early or overshoots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from usdretime.usd.motion import MotionPath
from usdretime.passes.retime import time_keys
from usdretime.sketch import Sketch
from usdretime.synth import perform, timing_from_keys
from usdretime.usd.views import named_view

TCPS = 24.0
FRONT = named_view("front")
SUB = 8


def bouncing() -> np.ndarray:
    x = np.linspace(0.0, 8.0, 17)
    heights = np.repeat([2.0, 1.5, 1.0, 0.6], 5)[:17]
    return np.column_stack([x, np.abs(np.sin(x * np.pi / 2)) * heights])


def looping() -> np.ndarray:
    a = np.linspace(0.0, 3.0 * np.pi, 19)
    return np.column_stack([0.6 * a + np.cos(a), np.sin(a)])


def stepping() -> np.ndarray:
    """Right, up, right, hold (keys 5 and 6 at one place), up, right."""
    return np.array([[0, 0], [1, 0], [2, 0], [2, 1], [3, 1], [4, 1], [4, 1], [4, 2], [5, 2], [6, 2.0]])


PATHS = {"bouncing": bouncing, "looping": looping, "stepping": stepping}


def dense(key_times: np.ndarray, key_xy: np.ndarray, sub: int = SUB) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    frac = np.arange(sub) / sub
    t = np.concatenate([(key_times[:-1, None] + np.diff(key_times)[:, None] * frac).ravel(), key_times[-1:]])
    xy = np.column_stack([np.interp(t, key_times, key_xy[:, d]) for d in range(key_xy.shape[1])])
    return t, xy, np.arange(len(key_times)) * sub


def motion(key_times: np.ndarray, key_xy: np.ndarray) -> MotionPath:
    """A MotionPath in the front view's plane (z = 0), linear between keys."""
    t, xy, ki = dense(key_times, key_xy)
    pos = np.column_stack([xy, np.zeros(len(t))])
    return MotionPath("/Synthetic", key_times, pos[ki].copy(), t, pos, ki)


def new_timing(key_times: np.ndarray, seed: int) -> np.ndarray:
    gaps = np.diff(key_times) * np.random.default_rng(seed).uniform(0.5, 2.0, len(key_times) - 1)
    return np.concatenate([[key_times[0]], key_times[0] + np.cumsum(gaps)])


def _extend(t: np.ndarray, xy: np.ndarray, new: np.ndarray, before: float, after: float):
    """Path and timing extended along the end tangents by fractions of the path's length."""
    length = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    rate = (new[-1] - new[0]) / (t[-1] - t[0])  # new frames per old frame, on average
    times, pts = list(t), list(xy)
    old_k, new_k = [t[0], t[-1]], [new[0], new[-1]]
    if before > 0:
        d = xy[0] - xy[1]
        d = d / np.linalg.norm(d)
        span = 0.25 * (t[-1] - t[0])
        times = [t[0] - span] + times
        pts = [xy[0] + before * length * d] + pts
        old_k, new_k = [t[0] - span] + old_k, [new[0] - span * rate] + new_k
    if after > 0:
        d = xy[-1] - xy[-2]
        d = d / np.linalg.norm(d)
        span = 0.25 * (t[-1] - t[0])
        times = times + [t[-1] + span]
        pts = pts + [xy[-1] + after * length * d]
        old_k, new_k = old_k + [t[-1] + span], new_k + [new[-1] + span * rate]
    return np.array(times), np.array(pts), (np.array(old_k), np.array(new_k))


@dataclass(frozen=True, eq=False)
class Case:
    name: str
    path: MotionPath
    sketch: Sketch
    truth: np.ndarray  # the new key times the performer meant (stage frames)


def case(
    path_name: str,
    *,
    seed: int = 0,
    tilt: float = 0.0,
    early: float = 0.0,
    overshoot: float = 0.0,
    wobble: float = 0.003,
    jitter: float = 0.001,
) -> Case:
    """One seeded performance of a named path with a known new timing."""
    key_xy = PATHS[path_name]()
    key_times = 1.0 + 6.0 * np.arange(len(key_xy))
    new = new_timing(key_times, seed)
    mp = motion(key_times, key_xy)
    t, xy, _ = dense(key_times, key_xy)
    timing = timing_from_keys(key_times, new)
    if early or overshoot:
        t, xy, (ok, nk) = _extend(t, xy, new, early, overshoot)
        keys_all = np.concatenate([ok[:1] if early else [], key_times, ok[-1:] if overshoot else []])
        new_all = np.concatenate([nk[:1] if early else [], new, nk[-1:] if overshoot else []])
        timing = timing_from_keys(keys_all, new_all)
        t, xy, _ = dense(keys_all, np.column_stack([np.interp(keys_all, t, xy[:, 0]), np.interp(keys_all, t, xy[:, 1])]))
    sk = perform(
        t, xy, timing, tcps=TCPS, seed=seed, tilt_deg=tilt, wobble=wobble, jitter=jitter,
        scale=0.7, offset=(3.0, -1.0), lead_in=0.25, lead_out=0.25,
    )
    label = f"{path_name} seed={seed} tilt={tilt:g} early={early:g} over={overshoot:g}"
    return Case(label, mp, sk, new)


def error(c: Case, method: str) -> float:
    """Mean absolute error of the new key times, in frames (inf when the matcher refuses)."""
    from usdretime.errors import MatchError

    try:
        t = time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method=method)
    except MatchError:
        return float("inf")
    return float(np.mean(np.abs(t.new_key_times - c.truth)))
