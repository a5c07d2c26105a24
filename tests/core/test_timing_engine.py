"""The timing engine: pxr-free, a stroke prepared once per timing, small signatures,
and a prepared stroke that holds what the stroke functions compute on their own."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import subprocess
import sys
from typing import Any, Callable

import numpy as np
import pytest

import usdretime.timing
import usdretime.timing._stroke as stroke_mod
import usdretime.passes.retime as retime_mod
from usdretime.synth import perform, timing_from_keys
from usdretime.timing._curve import arclength
from usdretime.timing._shaping import TimingOptions
from usdretime.timing._onset import fit_motion
from usdretime.timing._stroke import (
    axis_jitter,
    find_rests,
    jitter,
    moving_span,
    prepare_stroke,
    smooth,
    smoothing,
    smoothing_window,
    still_arclength,
    with_motion_ends,
    track_parameter,
)

MAX_PARAMETERS = 6
TIMING_MODULES = sorted(m.name for m in pkgutil.iter_modules(usdretime.timing.__path__))


@pytest.fixture(scope="module")
def ball(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """The built-in ball shot's stage, target motion and sketch."""
    from usdretime import shots
    from usdretime.sketch import read_sketch
    from usdretime.usd.stage import open_stage
    from usdretime.usd.targets import target_motion

    info, sketch_path = shots.build("ball", tmp_path_factory.mktemp("ball"))
    stage = open_stage(info.file)
    sketch = read_sketch(sketch_path)
    tm = target_motion(stage, info.target, view=info.view, sketch_view=sketch.view)
    return stage, tm, sketch


def _counting(monkeypatch: pytest.MonkeyPatch, module: Any, name: str) -> list[int]:
    """Replace ``module.name`` by a wrapper that counts its calls (the list's length)."""
    calls: list[int] = []
    f: Callable[..., Any] = getattr(module, name)

    def counted(*a: Any, **k: Any) -> Any:
        calls.append(1)
        return f(*a, **k)

    monkeypatch.setattr(module, name, counted)
    return calls


def test_importing_every_timing_module_loads_no_pxr() -> None:
    code = (
        "import importlib, sys\n"
        f"for m in {TIMING_MODULES!r}:\n"
        "    importlib.import_module('usdretime.timing.' + m)\n"
        "print(sorted(m for m in sys.modules if m == 'pxr' or m.startswith('pxr.')))\n"
        "print(len([m for m in sys.modules if m.startswith('usdretime.timing.')]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]"
    assert int(out[1]) == len(TIMING_MODULES)


@pytest.mark.parametrize("options", [None, TimingOptions(ease=True)], ids=["default", "ease"])
def test_time_keys_prepares_the_stroke_once_and_each_stroke_quantity_once(
    ball: Any, monkeypatch: pytest.MonkeyPatch, options: TimingOptions | None
) -> None:
    stage, tm, sketch = ball
    prepared = _counting(monkeypatch, retime_mod, "prepare_stroke")
    noise = _counting(monkeypatch, stroke_mod, "jitter")
    rests = _counting(monkeypatch, stroke_mod, "find_rests")
    window = _counting(monkeypatch, stroke_mod, "_window")
    speed = _counting(monkeypatch, stroke_mod, "pen_speed")
    timing = retime_mod.time_keys(tm.path, tm.view, sketch, tcps=stage.GetTimeCodesPerSecond(), shaping=options)
    assert len(timing.new_key_times) == len(tm.path.key_times)
    # ease times the keys and then every dense sample: two engine calls, one stroke
    assert (len(prepared), len(noise), len(rests), len(window), len(speed)) == (1, 1, 1, 1, 1)


def _engine_functions() -> list[tuple[str, Any]]:
    out = []
    for name in TIMING_MODULES:
        mod = importlib.import_module(f"usdretime.timing.{name}")
        for attr, obj in vars(mod).items():
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
                out.append((f"{name}.{attr}", obj))
            elif inspect.isclass(obj) and obj.__module__ == mod.__name__:
                for meth_name, meth in vars(obj).items():
                    f = meth.__func__ if isinstance(meth, (classmethod, staticmethod)) else meth
                    if inspect.isfunction(f) and meth_name not in ("__init__",):
                        out.append((f"{name}.{attr}.{meth_name}", f))
    return out


def test_no_timing_engine_function_takes_more_than_six_parameters() -> None:
    functions = _engine_functions()
    assert len(functions) > 50  # the scan sees the engine, not an empty package
    too_many = {}
    for name, f in functions:
        params = [p for p in inspect.signature(f).parameters.values() if p.name not in ("self", "cls")]
        if len(params) > MAX_PARAMETERS:
            too_many[name] = len(params)
    assert too_many == {}


def test_the_prepared_stroke_holds_what_the_stroke_functions_compute_on_their_own(ball: Any) -> None:
    stage, tm, _ = ball
    xy = tm.view.project(tm.path.positions)
    timing = timing_from_keys(tm.path.key_times, tm.path.key_times * 1.2)
    # a seeded jittery performance that rests before moving and after stopping
    sketch = perform(tm.path.times, xy, timing, tcps=stage.GetTimeCodesPerSecond(), seed=3, jitter=0.0005, lead_in=0.3, lead_out=0.3)
    raw = np.column_stack([sketch.x, sketch.y])
    st = prepare_stroke(sketch.t, raw, sketch.down)
    window = smoothing_window(sketch.t, raw)
    assert window > 1 and st.window == window  # the ball's pen is jittery: its stroke is smoothed
    track = smooth(sketch.t, raw)
    np.testing.assert_array_equal(st.track, track)
    assert st.jitter == jitter(raw)
    np.testing.assert_array_equal(st.axis_jitter, axis_jitter(raw))
    s = arclength(track)
    np.testing.assert_array_equal(st.arclength, s)
    np.testing.assert_array_equal(st.normalized, s / s[-1])
    motion = fit_motion(sketch.t, raw)
    assert st.motion == motion and motion.onset.rested and motion.offset.rested
    smoothed = smoothing(sketch.t, raw, jitter(raw))
    assert smoothed.window == window and not smoothed.slow
    np.testing.assert_array_equal(smoothed.track, track)
    rests = with_motion_ends(find_rests(sketch.t, s, jitter(raw), smoothed), motion, sketch.t, s)
    assert len(rests) >= 2 and st.rests == tuple(rests)  # a rest before moving and one after stopping
    assert rests[0].t1 == motion.onset.time and rests[-1].t0 == motion.offset.time
    assert st.rest_before == rests[0] and st.rest_after == rests[-1]
    still = still_arclength(track, rests)
    np.testing.assert_array_equal(st.still, still)
    np.testing.assert_array_equal(st.parameter, np.maximum.accumulate(track_parameter(raw, track, still)))
    a, b = moving_span(rests, len(raw))
    assert st.span == (a, b) and 0 < a < b < len(raw) - 1
    np.testing.assert_array_equal(st.span_arclength, arclength(track[a : b + 1]))
    assert st.shift == window // 2


def test_the_stroke_of_a_quiet_pen_is_its_raw_samples() -> None:
    t = np.linspace(0.0, 1.0, 121)
    raw = np.column_stack([t, np.sin(3 * t)])  # no sensor noise: nothing to smooth away
    st = prepare_stroke(t, raw)
    assert st.window == 1 == smoothing_window(t, raw)
    np.testing.assert_array_equal(st.track, raw)
    np.testing.assert_array_equal(st.parameter, st.still)

