"""The accuracy and matching suites' numbers, every case and matcher, so a refactor can prove it changed none.

``compute()`` runs each seeded performance with a known timing from tests/core/test_core_accuracy.py
and the matching suites (tests/match_cases.py, tests/timing_cases.py, tests/core/test_match_*.py)
through ``auto``, ``peaks`` and ``dp`` and returns, per case and matcher: the new key times, the mean
and worst |new − known| in frames, the matcher that was used (auto's "peaks+dp" …) and the warp at
three old times inside every key interval (where --blend and --ease act); a refusal is recorded by its
error class name. The case builders are the suites' own, imported (the test modules by path, as they
are not a package); the few inputs written inline in a test are repeated here with its name.
``scripts/suite_numbers.py`` compares a fresh run with tests/core/data/suite_numbers.json (``differences``;
its default, which tests/core/test_suite_numbers_unchanged.py runs) and rewrites it only with ``--write``.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Callable

import numpy as np

TESTS = Path(__file__).resolve().parent
METHODS = ("auto", "peaks", "dp")
WARP_FRACTIONS = np.array([0.25, 0.5, 0.75])  # where inside each key interval the warp is recorded
TOL = 1e-9  # frames: how far a recorded number may move and still be the same


def suite_module(relative: str) -> ModuleType:
    """A test module of the suites (e.g. ``core/test_match_dp.py``), imported by path so its builders can be reused."""
    path = TESTS / relative
    name = "suite_numbers__" + path.stem
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None, path
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@dataclass(frozen=True, eq=False)
class Case:
    """One seeded performance: how to time it with a matcher, and the new times of the keys it knows."""

    run: Callable[[str], Any]  # method -> a usdretime Timing or TimingPass
    truth: np.ndarray  # known new key times of the keys in ``known``
    known: np.ndarray | None = None  # indices of those keys (None: every key)


def _timing(result: Any) -> Any:
    return getattr(result, "timing", result)  # a TimingPass holds its Timing; time_keys returns one


def measure(case: Case, method: str) -> dict[str, Any]:
    """The numbers of one case timed by one matcher (or the class name of its refusal)."""
    from usdretime.errors import UsdRetimeError

    try:
        t = _timing(case.run(method))
    except UsdRetimeError as e:
        return {"refused": type(e).__name__}
    new = np.asarray(t.new_key_times, dtype=np.float64)
    old = np.asarray(t.old_key_times, dtype=np.float64)
    known = np.arange(len(new)) if case.known is None else np.asarray(case.known)
    err = np.abs(new[known] - np.asarray(case.truth, dtype=np.float64))
    worst = int(np.argmax(err))
    inside = (old[:-1, None] + np.diff(old)[:, None] * WARP_FRACTIONS).ravel()
    return {
        "key_times": [float(x) for x in new],
        "mean_error": float(np.mean(err)),
        "worst_key": int(known[worst]),
        "worst_error": float(err[worst]),
        "method": str(t.method),
        "warp": [float(x) for x in np.asarray(t.warp(inside), dtype=np.float64)],
    }


# --- the accuracy suite ------------------------------------------------------------------------


def accuracy_cases(tmp: Path) -> dict[str, Case]:
    """test_core_accuracy.py: every case × seed, and the built-in shots (match_dp's shot test times the same)."""
    from usdretime.passes.retime import retime
    from usdretime.shots import build, names
    from usdretime.sketch import read_sketch
    from usdretime.usd.stage import open_stage

    acc = suite_module("core/test_core_accuracy.py")
    out: dict[str, Case] = {}
    for name in acc.CASES:
        for seed in acc.SEEDS:
            stage, target, sk, new = acc.performance(name, seed)
            out[f"{name} seed={seed}"] = Case(
                lambda m, stage=stage, target=target, sk=sk: retime(stage, target, sk, view="front", match=m), new
            )
    for shot in names():
        info, sketch_path = build(shot, tmp / "shots")
        stage, sk = open_stage(info.file), read_sketch(sketch_path)
        out[f"shot {shot}"] = Case(
            lambda m, stage=stage, info=info, sk=sk: retime(stage, info.target, sk, view=info.view, match=m),
            np.array(info.new_times),
        )
    return out


# --- the matching suites -----------------------------------------------------------------------


def _synthetic(c: Any) -> Case:
    """A match_cases.Case, timed by time_keys on its MotionPath in the front view."""
    from match_cases import FRONT, TCPS

    from usdretime.passes.retime import time_keys

    return Case(lambda m: time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method=m), c.truth)


def dp_cases(tmp: Path) -> dict[str, Case]:
    """test_match_dp.py: tilted, early and overshooting performances, auto's suite, and the z-up group shot."""
    from match_cases import PATHS, TCPS, case

    from usdretime.passes.retime import retime
    from usdretime.usd.stage import open_stage

    mod = suite_module("core/test_match_dp.py")
    built: list[tuple[Any, dict[str, float]]] = []
    for path in PATHS:
        for tilt in mod.TILTS:
            built += [(case(path, seed=s, tilt=tilt), {}) for s in (1, 2)]
        for ends in (dict(early=0.1), dict(overshoot=0.1), dict(early=0.1, overshoot=0.1, tilt=20.0)):
            built.append((case(path, seed=1, **ends), {}))
    built.append((case("bouncing", seed=2, early=0.1), {}))
    built += [(c, {}) for c in mod._suite()]
    built.append((case("bouncing", seed=4, wobble=0.0, jitter=0.0), dict(wobble=0.0, jitter=0.0)))
    built += [(case("bouncing", seed=4, jitter=j), dict(jitter=j)) for j in (0.0, 0.001)]
    built.append((case("looping", seed=1), {}))
    built.append((case("looping", seed=5, tilt=20.0, early=0.1), {}))
    out: dict[str, Case] = {}
    for c, noise in built:
        label = c.name + "".join(f" {k}={v:g}" for k, v in noise.items())
        out.setdefault(label, _synthetic(c))

    # test_dp_retimes_a_tilted_performance_of_a_child_in_an_animated_group_on_a_z_up_stage (its performance, as there)
    from usdretime.usd.motion import motion_path
    from usdretime.synth import perform, timing_from_keys
    from usdretime.usd.views import resolve_view

    keys, _ = mod._zup_group_shot(tmp / "zup.usda")
    stage = open_stage(tmp / "zup.usda")
    mp = motion_path(stage, "/World/Rig/Hand")
    xy = resolve_view(stage, "front").project(mp.positions)
    new = keys[0] + np.concatenate([[0], np.cumsum(np.random.default_rng(2).uniform(3, 11, len(keys) - 1))])
    sk = perform(mp.times, xy, timing_from_keys(keys, new), tcps=TCPS, tilt_deg=20.0, wobble=0.003, jitter=0.001, seed=2, lead_in=0.2)
    out["z-up child of an animated group, tilted 20"] = Case(
        lambda m: retime(stage, "/World/Rig/Hand", sk, view="front", match=m), new
    )
    return out


def _ball_case(stage: Any, sketch: Any, truth: np.ndarray, known: np.ndarray | None, **options: Any) -> Case:
    from timing_cases import BALL

    from usdretime.passes.retime import retime
    from usdretime.timing._shaping import TimingOptions

    opts = TimingOptions(**options)
    return Case(lambda m: retime(stage, BALL, sketch, match=m, shaping=opts), truth, known)


def range_cases() -> dict[str, Case]:
    """test_match_range.py: a partial performance of keys 12..36 with ripple, without, and blended; one blended first pass."""
    from timing_cases import ball_stage, perform_part

    mod = suite_module("core/test_match_range.py")
    stage = ball_stage()
    sketch = perform_part(stage, 12, 36, mod.KNOWN)
    inner = np.arange(2, 7)
    squeezed = 12 + (mod.KNOWN - 12) * 24 / 22  # as test_no_ripple_squeezes_the_new_timing_into_the_old_range
    first_known = np.array([0.0, 3.0, 7.0, 10.0, 14.0])  # test_two_blended_partial_passes_meet_without_a_jump_in_speed
    first = perform_part(stage, 0, 24, first_known, seed=2)
    return {
        "range 12:36 ripple": _ball_case(stage, sketch, mod.KNOWN, inner, key_range=(12, 36)),
        "range 12:36 no ripple": _ball_case(stage, sketch, squeezed, inner, key_range=(12, 36), ripple=False),
        "range 12:36 blend 3": _ball_case(stage, sketch, mod.KNOWN, inner, key_range=(12, 36), blend=3.0),
        "range 12:36 blend 4": _ball_case(stage, sketch, mod.KNOWN, inner, key_range=(12, 36), blend=4.0),
        "range 0:24 first pass": _ball_case(stage, first, first_known, np.arange(5), key_range=(0, 24)),
        "range 0:24 first pass blend 4": _ball_case(stage, first, first_known, np.arange(5), key_range=(0, 24), blend=4.0),
    }


def snap_cases() -> dict[str, Case]:
    """test_match_snap.py: a snapped partial range with a collision, and a whole take snapped to 1 and 2 frames."""
    from timing_cases import KEYS, ball_stage, perform_part

    stage = ball_stage()
    known = np.array([12.0, 12.3, 12.6, 20.0, 30.0])
    part = perform_part(stage, 12, 36, known, seed=4)
    take_known = KEYS * 0.8 + np.array([0, 0.3, -0.2, 0.4, 0, 0.1, 0.2, -0.3, 0])  # the `files` fixture's take
    take = perform_part(stage, 0, 48, take_known, seed=5)
    return {
        "range 12:36 snap 1 (collision)": _ball_case(stage, part, known, np.arange(2, 7), key_range=(12, 36), snap=1.0),
        "take snap 1": _ball_case(stage, take, take_known, None, snap=1.0),
        "take snap 2": _ball_case(stage, take, take_known, None, snap=2.0),
    }


def ease_cases() -> dict[str, Case]:
    """test_match_ease.py: an eased performance of the whole shot, plain and --ease, and --range --snap --ease."""
    from timing_cases import KEYS, ball_stage, perform_part

    mod = suite_module("core/test_match_ease.py")
    stage = ball_stage()
    sketch = perform_part(stage, 0, 48, mod.eased(KEYS, KEYS * 0.9), seed=6)
    part_known = np.array([12.0, 16, 22, 27, 33])
    part = perform_part(stage, 12, 36, mod.eased(np.arange(12.0, 37.0, 6.0), part_known), seed=8)
    return {
        "eased take, plain": _ball_case(stage, sketch, KEYS * 0.9, None),
        "eased take, ease": _ball_case(stage, sketch, KEYS * 0.9, None, ease=True),
        "range 12:36 snap ease": _ball_case(stage, part, part_known, np.arange(2, 7), key_range=(12, 36), snap=1.0, ease=True),
    }


def taps_cases() -> dict[str, Case]:
    """test_match_taps.py: tapped features (exact and spread), long presses (refused, then forced) and the CLI's take."""
    from usdretime.passes.retime import retime

    mod = suite_module("core/test_match_taps.py")
    st = mod._ball()
    new = mod._known_new()
    slow = 2.0 * new
    long_presses = mod._taps(st, slow, hold=0.4, lead_in=0.2)

    def taps(sk: Any, truth: np.ndarray, **kw: Any) -> Case:
        return Case(lambda m: retime(st, "/World/Ball", sk, view="front", match=m, **kw), truth)

    return {
        "taps spread 0": taps(mod._taps(st, new, spread=0.0, seed=4), new),
        "taps spread 0.015": taps(mod._taps(st, new, spread=0.015, seed=4), new),
        "long presses": taps(long_presses, slow),
        "long presses --taps": taps(long_presses, slow, taps=True),
        "taps spread 0.01 (cli take)": taps(mod._taps(st, new, spread=0.01, seed=2), new),
    }


def three_d_cases() -> dict[str, Case]:
    """test_match_3d.py: a wand's 3d performance, plain, tilted and scaled, depth-only, and the CLI's take."""
    from usdretime.passes.retime import retime

    mod = suite_module("core/test_match_3d.py")

    def wand(st: Any, sk: Any) -> Case:
        return Case(lambda m: retime(st, "/World/Wand", sk, view="3d", match=m), mod.NEW)

    out: dict[str, Case] = {}
    for label, kw in (("plain", {}), ("tilted", {"tilt_deg": 20.0}), ("scaled", {"scale": 0.3, "offset": (5.0, -2.0)})):
        st = mod._wand()
        out[f"wand {label}"] = wand(st, mod._act(st, seed=2, **kw))
    pos = [(0, 0, 0), (0, 0, 2), (0, 0, 0.5), (0, 0, 3), (0, 0, 1), (0, 0, 2.5)]  # test_depth_only_motion_…
    st = mod._wand([(0.1 * i, 0.0, z) for i, (_, _, z) in enumerate(pos)])
    out["wand depth only"] = wand(st, mod._act(st, seed=3))
    st = mod._wand()
    out["wand (cli take)"] = wand(st, mod._act(st, seed=4))
    return out


def targets_cases() -> dict[str, Case]:
    """test_match_targets.py: a vertex of a spinning, a scaling and a deforming mesh; scalar, colour and splined attributes."""
    from pxr import Gf, Sdf, Ts, UsdGeom, Vt
    from support import new_stage

    from usdretime.passes.retime import retime
    from usdretime.usd.targets import target_motion

    mod = suite_module("core/test_match_targets.py")

    def act(st: Any, target: str, seed: int = 3, **kw: Any) -> Case:
        sk = mod._act(target_motion(st, target, **kw), seed=seed)
        return Case(lambda m: retime(st, target, sk, match=m, **kw), mod.NEW)

    out: dict[str, Case] = {}
    for scale, view in ((False, "top"), (True, "front")):
        st = new_stage()
        mod._spinner(st, scale=scale)
        out["vertex of a " + ("scaling" if scale else "spinning") + " mesh"] = act(st, "/World/Spinner", view=view, point=0)

    st = new_stage()  # test_time_sampled_points_move_the_vertex_without_any_transform
    mesh = UsdGeom.Mesh.Define(st, "/World/Blob")
    for t, x in zip(mod.OLD, (0.0, 2.0, 0.5, 3.0, 1.0)):
        mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(x, x * x / 3, 0)]), float(t))
    out["vertex of time-sampled points"] = act(st, "/World/Blob", view="front", point=1)

    for type_name in ("Float", "Double", "Half", "Int"):
        st = new_stage()
        mod._lamp(st, (0, 5, 1, 4, 2) if type_name == "Int" else (0.0, 5.0, 1.0, 4.0, 2.0), type_name=type_name)
        out[f"{type_name} attribute"] = act(st, "/World/Lamp.inputs:intensity")

    st = new_stage()  # test_one_channel_of_a_colour_is_acted_out_and_the_whole_colour_retimed
    a = UsdGeom.Xform.Define(st, "/World/Lamp").GetPrim().CreateAttribute("inputs:color", Sdf.ValueTypeNames.Color3f)
    for t, g in zip(mod.OLD, (0.1, 0.9, 0.2, 0.8, 0.4)):
        a.Set(Gf.Vec3f(1.0, g, 0.5), float(t))
    out["colour channel"] = act(st, "/World/Lamp.inputs:color[1]", seed=5)

    st = new_stage()  # test_a_splined_attribute_takes_its_knots_as_keys
    attr = UsdGeom.Xform.Define(st, "/World/Rig").GetPrim().CreateAttribute("rig:weight", Sdf.ValueTypeNames.Double)
    spline = Ts.Spline("double")
    for t, v in zip(mod.OLD, (0.0, 1.0, 0.2, 0.9, 0.3)):
        k = Ts.Knot("double")
        k.SetTime(float(t))
        k.SetValue(float(v))
        k.SetNextInterpolation(Ts.InterpLinear)
        spline.SetKnot(k)
    attr.SetSpline(spline)
    out["splined attribute"] = act(st, "/World/Rig.rig:weight", seed=7)
    return out


def editing_cases(tmp: Path) -> dict[str, Case]:
    """test_match_editing.py: the demo ball with feature 3 removed from both curves (--path-peaks=-3 --sketch-peaks=-3)."""
    from usdretime.passes.retime import retime
    from usdretime.timing._editing import PeakEdits
    from usdretime.shots import SHOTS, build
    from usdretime.sketch import read_sketch
    from usdretime.usd.stage import open_stage

    info, sketch_path = build("ball", tmp / "demo")
    stage, sk = open_stage(info.file), read_sketch(sketch_path)
    edits = PeakEdits(path="-3", sketch="-3")
    _, truth = SHOTS["ball"].intended()
    return {"ball, feature 3 removed on both curves": Case(lambda m: retime(stage, info.target, sk, match=m, edits=edits), truth)}


def _table(cases: dict[str, Case]) -> dict[str, Any]:
    out = {}
    for name, c in cases.items():
        known = list(range(len(c.truth))) if c.known is None else [int(i) for i in c.known]
        out[name] = {
            "known": {"keys": known, "times": [float(x) for x in c.truth]},
            "methods": {m: measure(c, m) for m in METHODS},
        }
    return out


def compute() -> dict[str, Any]:
    """Every case of the accuracy and matching suites timed by auto, peaks and dp (all seeded: the same on every run)."""
    with tempfile.TemporaryDirectory(prefix="suite-numbers-") as d:
        tmp = Path(d)
        return {
            "accuracy": _table(accuracy_cases(tmp)),
            "matching": {
                "dp": _table(dp_cases(tmp)),
                "range": _table(range_cases()),
                "snap": _table(snap_cases()),
                "ease": _table(ease_cases()),
                "taps": _table(taps_cases()),
                "3d": _table(three_d_cases()),
                "targets": _table(targets_cases()),
                "editing": _table(editing_cases(tmp)),
            },
        }


def rows(data: dict[str, Any]) -> dict[str, list[tuple[str, dict[str, Any]]]]:
    """The two tables' rows: ``{"accuracy": [(case, methods)], "matching": [("suite: case", methods)]}``."""
    return {
        "accuracy": list(data["accuracy"].items()),
        "matching": [(f"{s}: {n}", c) for s, cases in data["matching"].items() for n, c in cases.items()],
    }


def format_table(title: str, table: list[tuple[str, dict[str, Any]]]) -> str:
    """case × method mean |new − known| in frames, with the method each reports (a refusal by its class)."""
    width = max(len(n) for n, _ in table)
    lines = [f"{title}: mean |new - known| key time, frames (method used)", f"{'case':<{width}}  " + "  ".join(f"{m:<22}" for m in METHODS)]
    for name, c in table:
        cells = []
        for m in METHODS:
            r = c["methods"][m]
            cells.append(f"refused: {r['refused']}" if "refused" in r else f"{r['mean_error']:.4f} ({r['method']})")
        lines.append(f"{name:<{width}}  " + "  ".join(f"{x:<22}" for x in cells))
    return "\n".join(lines)


def _cases(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    out = {f"accuracy: {n}": c for n, c in data["accuracy"].items()}
    out.update({f"{s}: {n}": c for s, cases in data["matching"].items() for n, c in cases.items()})
    return out


def differences(before: dict[str, Any], after: dict[str, Any]) -> list[tuple[str, str, str, Any, Any]]:
    """(case, method, what, before, after) for everything that is not the same (numbers: beyond TOL)."""
    out: list[tuple[str, str, str, Any, Any]] = []
    b, a = _cases(before), _cases(after)
    for name in sorted(b.keys() | a.keys()):
        if name not in a or name not in b:
            out.append((name, "-", "case", "present" if name in b else "missing", "present" if name in a else "missing"))
            continue
        for field in ("keys", "times"):
            _numbers(out, name, "known", field, b[name]["known"][field], a[name]["known"][field])
        for method in sorted(b[name]["methods"].keys() | a[name]["methods"].keys()):
            rb, ra = b[name]["methods"].get(method, {}), a[name]["methods"].get(method, {})
            if "refused" in rb or "refused" in ra:
                if rb.get("refused") != ra.get("refused"):
                    out.append((name, method, "refused", rb.get("refused"), ra.get("refused")))
                continue
            if rb.get("method") != ra.get("method"):
                out.append((name, method, "method", rb.get("method"), ra.get("method")))
            for field in ("key_times", "warp"):
                _numbers(out, name, method, field, rb.get(field, []), ra.get(field, []))
            for field in ("mean_error", "worst_error", "worst_key"):
                _numbers(out, name, method, field, [rb.get(field)], [ra.get(field)])
    return out


def _numbers(out: list, case: str, method: str, field: str, before: list, after: list) -> None:
    if len(before) != len(after):
        out.append((case, method, f"{field} count", len(before), len(after)))
        return
    for i, (x, y) in enumerate(zip(before, after)):
        if x is None or y is None or not math.isclose(x, y, rel_tol=0.0, abs_tol=TOL):
            out.append((case, method, f"{field}[{i}]" if len(before) > 1 else field, x, y))


def table(rows: list[tuple[str, str, str, Any, Any]], limit: int = 80) -> str:
    head = ("case", "method", "key", "before", "after")
    shown = [tuple(map(str, r)) for r in rows[:limit]]
    widths = [max(len(r[i]) for r in [head, *shown]) for i in range(5)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in [head, *shown]]
    if len(rows) > limit:
        lines.append(f"... and {len(rows) - limit} more")
    return "\n".join(lines)
