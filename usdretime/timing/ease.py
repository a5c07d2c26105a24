"""Easing between sparse keys (``--ease``): the motion between two keys follows the sketch's speed.

Without it the shot moves at constant speed between keys. The eased warp is the key warp after a
reparameterisation ``R`` (old → old, the identity at every key) that, inside each key interval,
spends time the way the pen did reaching the same fraction of that stretch of path. An in-between
sample is the composed value at old time ``u`` written at the eased new time ``W(R(u))``: every
added value is one the shot already passed through, so the spatial path is unchanged, only the
speed along it.
"""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from usdretime.timing.warp import TimeWarp

LINEAR_MIX = 0.02  # share of constant speed mixed into a key interval where the pen stood still


def reparam(times: np.ndarray, tau: np.ndarray, key_times: np.ndarray) -> TimeWarp:
    """Old → old map fixing every key: inside each key interval, time runs like ``tau`` (the pen's, per dense time)."""
    t = np.asarray(times, dtype=np.float64)
    tau = np.asarray(tau, dtype=np.float64)
    keys = np.asarray(key_times, dtype=np.float64)
    ki = np.searchsorted(t, keys)
    out = t.copy()
    for i0, i1 in zip(ki[:-1], ki[1:]):
        seg = tau[i0 : i1 + 1]
        lin = (t[i0 : i1 + 1] - t[i0]) / (t[i1] - t[i0])
        span = seg[-1] - seg[0]
        frac = (seg - seg[0]) / span if span > 0 else lin
        frac = np.clip(np.maximum.accumulate(frac), 0.0, 1.0)
        if np.any(np.diff(frac) <= 1e-9):  # the pen stood still: keep the time moving (strictly monotone)
            frac = (1.0 - LINEAR_MIX) * frac + LINEAR_MIX * lin
        out[i0 : i1 + 1] = t[i0] + frac * (t[i1] - t[i0])
    out[ki] = keys
    return TimeWarp(t, out)


def _gap(t: np.ndarray, sorted_times: np.ndarray) -> np.ndarray:
    """Distance from each ``t`` to the nearest of ``sorted_times`` (at least two)."""
    i = np.clip(np.searchsorted(sorted_times, t), 1, len(sorted_times) - 1)
    return np.minimum(np.abs(t - sorted_times[i - 1]), np.abs(t - sorted_times[i]))


def add_inbetweens(layer: Any, sampled: Iterable[Any], warp: TimeWarp, old_times: np.ndarray) -> int:
    """Write each attribute's composed value at every in-between old time ``u`` (inside its own samples) at ``warp(u)``; how many."""
    from pxr import Sdf, Usd

    u_all = np.asarray(old_times, dtype=np.float64)
    if not len(u_all):
        return 0
    new_all = np.asarray(warp(u_all), dtype=np.float64)
    added = 0
    with Sdf.ChangeBlock():
        for attr in sampled:
            times = np.asarray(attr.GetTimeSamples(), dtype=np.float64)
            if len(times) < 2:
                continue
            inside = (u_all > times[0]) & (u_all < times[-1]) & (_gap(u_all, times) > 1e-9)
            path = attr.GetPath()
            for u, t_new in zip(u_all[inside].tolist(), new_all[inside].tolist()):
                v = attr.Get(Usd.TimeCode(u))
                if v is None:
                    continue
                layer.SetTimeSample(path, t_new, v)
                added += 1
    return added
