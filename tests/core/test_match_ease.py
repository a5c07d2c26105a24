"""Easing between sparse keys: --ease follows the sketch's speed and keeps the path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from support import keyed_prim, new_stage, run_cli
from timing_cases import BALL, KEYS, ball_stage, perform_part, saved
from usdretime.timing._ease import reparam
from usdretime.passes.retime import retime
from usdretime.timing._shaping import TimingOptions

EASE = 0.6  # within each key interval new time runs as x + EASE·sin(2πx)/2π: slow at the keys, fast between


def eased(key_old: np.ndarray, key_new: np.ndarray):
    """The known performed timing old → new: the key pairs, eased in and out inside every interval."""

    def timing(u):
        u = np.asarray(u, dtype=np.float64)
        i = np.clip(np.searchsorted(key_old, u, side="right") - 1, 0, len(key_old) - 2)
        x = (u - key_old[i]) / (key_old[i + 1] - key_old[i])
        f = x + EASE * np.sin(2 * np.pi * x) / (2 * np.pi)
        return key_new[i] + f * (key_new[i + 1] - key_new[i])

    return timing


def test_the_reparameterisation_fixes_the_keys_and_follows_the_pen_between() -> None:
    t = np.linspace(0.0, 12.0, 13)
    tau = np.concatenate([np.linspace(0, 2, 7) ** 2 / 2, 2 + np.sqrt(np.linspace(0, 1, 7)[1:]) * 10])  # any pen times
    r = reparam(t, tau, np.array([0.0, 6.0, 12.0]))
    assert r(np.array([0.0, 6.0, 12.0])) == pytest.approx([0.0, 6.0, 12.0])
    assert r(3.0) == pytest.approx(6 * (0.5 / 2))  # the pen was a quarter of the way through at x = 0.5
    assert np.all(np.diff(r.new) > 0)


def test_a_pen_that_stands_still_between_keys_still_gives_a_monotone_warp() -> None:
    t = np.linspace(0.0, 6.0, 7)
    r = reparam(t, np.array([0, 1, 1, 1, 1, 2, 3.0]), np.array([0.0, 6.0]))
    assert np.all(np.diff(r.new) > 0) and r(6.0) == 6.0


def composed(stage, layer):
    from pxr import Sdf, Usd

    root = Sdf.Layer.CreateAnonymous("root.usda")
    root.subLayerPaths = [layer.identifier, stage.GetRootLayer().identifier]
    return Usd.Stage.Open(root)


def world(stage, prim: str, t: float) -> np.ndarray:
    from pxr import Usd, UsdGeom

    m = UsdGeom.Xformable(stage.GetPrimAtPath(prim)).ComputeLocalToWorldTransform(Usd.TimeCode(t))
    return np.array(m.ExtractTranslation())


def on_path_error(pts: np.ndarray, path: np.ndarray) -> float:
    """Largest distance from any of ``pts`` to the polyline ``path``."""
    a, b = path[:-1], path[1:]
    d = b - a
    worst = 0.0
    for p in pts:
        s = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        worst = max(worst, float(np.min(np.linalg.norm(a + s[:, None] * d - p, axis=1))))
    return worst


def test_ease_follows_the_performed_speed_and_every_added_sample_lies_on_the_path() -> None:
    stage = ball_stage()
    known_keys = KEYS * 0.9
    timing = eased(KEYS, known_keys)
    sketch = perform_part(stage, 0, 48, timing, seed=6)
    plain = retime(stage, BALL, sketch)
    tp = retime(stage, BALL, sketch, shaping=TimingOptions(ease=True))
    assert tp.new_key_times == pytest.approx(plain.new_key_times, abs=1e-9)  # keys are where they were
    u = np.setdiff1d(np.linspace(0, 48, 97), KEYS)  # between the keys
    err_plain = np.mean(np.abs(plain.warp(u) - timing(u)))
    err_eased = np.mean(np.abs(tp.warp(u) - timing(u)))
    assert err_plain > 0.3 and err_eased < 0.15 * err_plain  # measured: 0.35 and 0.034 frames
    st = composed(stage, tp.layer)
    attr = st.GetAttributeAtPath(f"{BALL}.xformOp:translate")
    times = np.array(attr.GetTimeSamples())
    assert len(times) == len(KEYS) + 8 * 7  # 7 in-betweens in each of the 8 intervals
    key_pts = np.array([world(stage, BALL, k) for k in KEYS])
    added = [T for T in times if np.min(np.abs(T - tp.new_key_times)) > 1e-9]
    pts = np.array([world(st, BALL, T) for T in added])
    assert on_path_error(pts, key_pts) < 1e-9
    back = np.array([world(stage, BALL, float(tp.warp.inverse()(T))) for T in added])
    assert np.max(np.abs(pts - back)) < 1e-9  # the value of old time u, at new time W(u)


def test_ease_keeps_a_group_with_an_animated_parent_in_sync() -> None:
    from pxr import Gf, UsdGeom

    stage = new_stage(end=48)
    rig = UsdGeom.Xform.Define(stage, "/World/Rig")
    op = rig.AddTranslateOp()
    for t, x in ((0.0, 0.0), (20.0, 2.0), (48.0, -1.0)):  # the parent keyed at other times than the child
        op.Set(Gf.Vec3d(x, 0.5 * x, 0.0), t)
    keyed_prim(stage, "/World/Rig/Ball", KEYS, [(t / 6, 3 * abs(np.sin(t / 12 * np.pi)), 0.0) for t in KEYS])
    from usdretime.usd.motion import motion_path
    from usdretime.synth import perform
    from usdretime.usd.views import resolve_view

    path = motion_path(stage, "/World/Rig/Ball")
    v = resolve_view(stage, "front")
    sketch = perform(path.times, v.project(path.positions), eased(path.key_times, path.key_times * 0.8), tcps=24.0, seed=7, jitter=0.0005)
    tp = retime(stage, "/World/Rig/Ball", sketch, shaping=TimingOptions(ease=True))
    st = composed(stage, tp.layer)
    rig_times = st.GetAttributeAtPath("/World/Rig.xformOp:translate").GetTimeSamples()
    assert len(rig_times) > 3  # the parent got in-betweens too
    all_times = sorted(set(rig_times) | set(st.GetAttributeAtPath("/World/Rig/Ball.xformOp:translate").GetTimeSamples()))
    for T in all_times:
        u = float(tp.warp.inverse()(T))
        assert np.max(np.abs(world(st, "/World/Rig/Ball", T) - world(stage, "/World/Rig/Ball", u))) < 1e-9


def test_cli_ease_with_a_range_and_snap_adds_samples_only_inside_the_range(tmp_path: Path) -> None:
    stage = ball_stage(tmp_path / "ball.usda")
    saved(perform_part(stage, 12, 36, eased(np.arange(12.0, 37.0, 6.0), np.array([12.0, 16, 22, 27, 33])), seed=8), tmp_path / "part.json")
    r = run_cli("retime", tmp_path / "ball.usda", "--target", BALL, "--sketch", tmp_path / "part.json", "-o", tmp_path / "p.usda",
                "--range", "12:36", "--snap", "--ease", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["options"] == {"ripple": True, "ease": True, "key_range": [12.0, 36.0], "snap": 1.0}
    assert doc["samples"] == len(KEYS) + 4 * 7
    new = np.array(doc["new_key_times"])
    assert np.all(new == np.round(new)) and new[:3].tolist() == [0.0, 6.0, 12.0]
