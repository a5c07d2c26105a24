"""The eased in-betweens of ``--ease`` written into a pass layer (usdretime.timing._ease computes the easing).

An in-between sample is the composed value at old time ``u`` written at the eased new time ``W(u)``:
every added value is one the shot already passed through, so the spatial path is unchanged.
"""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from pxr import Sdf, Usd

from usdretime.timing import TimeWarp

SAME_TIME = 1e-9
"""An in-between within this many frames of one of the attribute's own samples is that sample (not added)."""


def _gap(t: np.ndarray, sorted_times: np.ndarray) -> np.ndarray:
    """Distance from each ``t`` to the nearest of ``sorted_times`` (at least two)."""
    i = np.clip(np.searchsorted(sorted_times, t), 1, len(sorted_times) - 1)
    return np.minimum(np.abs(t - sorted_times[i - 1]), np.abs(t - sorted_times[i]))


def add_inbetweens(layer: Any, sampled: Iterable[Any], warp: TimeWarp, old_times: np.ndarray) -> int:
    """Write each attribute's composed value at every in-between old time ``u`` (inside its own samples) at ``warp(u)``; how many."""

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
            inside = (u_all > times[0]) & (u_all < times[-1]) & (_gap(u_all, times) > SAME_TIME)
            path = attr.GetPath()
            for u, t_new in zip(u_all[inside].tolist(), new_all[inside].tolist()):
                v = attr.Get(Usd.TimeCode(u))
                if v is None:
                    continue
                layer.SetTimeSample(path, t_new, v)
                added += 1
    return added
