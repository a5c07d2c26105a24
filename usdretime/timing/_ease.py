"""Easing between sparse keys (``--ease``): the motion between two keys follows the sketch's speed.

Without it the shot moves at constant speed between keys. The eased warp is the key warp after a
reparameterisation ``R`` (old → old, the identity at every key) that, inside each key interval,
spends time the way the pen did reaching the same fraction of that stretch of path. An in-between
sample is the composed value at old time ``u`` written at the eased new time ``W(R(u))``: every
added value is one the shot already passed through, so the spatial path is unchanged, only the
speed along it. The in-betweens are written by ``usdretime.usd.inbetweens``.
"""

from __future__ import annotations

import numpy as np

from usdretime.timing._warp import TimeWarp

LINEAR_MIX = 0.02
"""Share of constant speed mixed into a key interval where the pen stood still (keeps the time strictly rising)."""

STILL_STEP = 1e-9
"""A step of the eased fraction at most this small means the pen stood still there."""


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
        if np.any(np.diff(frac) <= STILL_STEP):  # the pen stood still: keep the time moving (strictly monotone)
            frac = (1.0 - LINEAR_MIX) * frac + LINEAR_MIX * lin
        out[i0 : i1 + 1] = t[i0] + frac * (t[i1] - t[i0])
    out[ki] = keys
    return TimeWarp(t, out)
