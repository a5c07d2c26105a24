"""dp without dtaidistance: the pure-numpy warping gives dtaidistance's paths, and a Python
where dtaidistance cannot be imported retimes the accuracy cases to the same key times.

A DCC's Python may hold only pxr, numpy and scipy (``pip install --no-deps``); ``usdretime.timing._dp`` then
warps with ``usdretime.timing._dtw`` instead of dtaidistance's C code. Same decisions, same arithmetic: the
key times agree within 1e-9 (in practice they are identical).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import usdretime.timing._dp as dp
from match_cases import FRONT, PATHS, TCPS, case
from usdretime.timing import _dtw as dtw
from usdretime.passes.retime import retime, time_keys

TESTS = Path(__file__).resolve().parents[1]
TOL = 1e-9


def _curves(rng: np.random.Generator, kind: str, n: int, m: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    if kind == "walk":
        return np.cumsum(rng.standard_normal((n, d)), 0), np.cumsum(rng.standard_normal((m, d)), 0)
    if kind == "grid":  # integer points: many exactly tied cumulative costs, so the tie rules decide
        return rng.integers(0, 3, (n, d)).astype(float), rng.integers(0, 3, (m, d)).astype(float)
    # near ties: costs a few ulps apart
    return tuple(rng.integers(0, 3, (k, d)) + rng.integers(-3, 4, (k, d)) * 2.0**-50 for k in (n, m))


@pytest.mark.parametrize("kind", ["walk", "grid", "near-tie"])
def test_the_numpy_warping_gives_dtaidistances_path_banded_or_not_with_or_without_free_ends(kind: str) -> None:
    from dtaidistance import dtw_ndim  # here, not at the top: the subprocess below imports this file without it

    rng = np.random.default_rng({"walk": 1, "grid": 2, "near-tie": 3}[kind])
    differ = []
    for _ in range(150):
        n, m = (int(x) for x in rng.integers(2, 40, 2))
        d = int(rng.integers(2, 4))
        p, q = _curves(rng, kind, n, m, d)
        psi = tuple(int(rng.integers(0, max(1, x // 2))) if rng.random() < 0.7 else 0 for x in (n, n, m, m))
        # dp bands only wider than the free ends (dtaidistance reads outside its rows otherwise)
        window = int(rng.integers(max(psi) + 2, max(n, m) + 2)) if rng.random() < 0.5 else None
        kw = {"psi": psi} | ({"window": window} if window else {})
        want = np.asarray(dtw_ndim.warping_path(p, q, use_c=True, **kw)).reshape(-1, 2)
        got = dtw.warping_path(p, q, window=window, psi=psi)
        if got.shape != want.shape or (got != want).any():
            differ.append((n, m, psi, window))
    assert differ == []


def test_the_numpy_warping_is_the_one_dp_reports_when_asked_for(monkeypatch: pytest.MonkeyPatch) -> None:
    c = case("bouncing", seed=1, tilt=15.0)
    xy = FRONT.project(c.path.positions)
    before = dict(dp.WARPINGS_RUN)
    monkeypatch.setattr(dp, "WARPING", "numpy")
    dp.match_dp(xy, c.sketch.xy, samples=120)
    ran = {k: dp.WARPINGS_RUN[k] - before.get(k, 0) for k in ("numpy", "dtaidistance")}
    assert ran["numpy"] > 0 and ran["dtaidistance"] == 0


def _match_cases() -> list:
    """The cases of tests/core/test_match_dp.py: tilted, early, overshooting and the auto suite."""
    out = [case(p, seed=s, tilt=t) for p in PATHS for t in (-30.0, -15.0, 15.0, 30.0) for s in (1, 2)]
    out += [case(p, seed=1, **e) for p in PATHS for e in (dict(early=0.1), dict(overshoot=0.1), dict(early=0.1, overshoot=0.1, tilt=20.0))]
    out += [case(p, seed=3, **kw) for p in PATHS for kw in (dict(tilt=10.0), dict(early=0.1))]
    out += [case("looping", seed=5, tilt=20.0, early=0.1), case("looping", seed=1)]
    return out


def _with(monkeypatch: pytest.MonkeyPatch, warping: str, fn):
    monkeypatch.setattr(dp, "WARPING", warping)
    try:
        return fn()
    finally:
        monkeypatch.setattr(dp, "WARPING", "dtaidistance")


def test_the_fallback_aligns_the_dp_matching_cases_as_dtaidistance_does(monkeypatch: pytest.MonkeyPatch) -> None:
    from usdretime.timing._stroke import smooth

    for c in _match_cases():
        pxy, sxy = FRONT.project(c.path.positions), smooth(c.sketch.t, c.sketch.xy)
        lib = dp.match_dp(pxy, sxy)
        ours = _with(monkeypatch, "numpy", lambda: dp.match_dp(pxy, sxy))
        np.testing.assert_allclose(ours.sketch_s, lib.sketch_s, atol=TOL, rtol=0, err_msg=c.name)
        np.testing.assert_allclose(ours.align.rotation, lib.align.rotation, atol=TOL, rtol=0, err_msg=c.name)
        np.testing.assert_allclose(ours.align.shift, lib.align.shift, atol=TOL, rtol=0, err_msg=c.name)
        assert abs(ours.align.scale - lib.align.scale) <= TOL and abs(ours.residual - lib.residual) <= TOL, c.name


@pytest.mark.slow
@pytest.mark.parametrize("method", ["dp", "auto"])
def test_the_fallback_times_the_dp_matching_cases_as_dtaidistance_does(monkeypatch: pytest.MonkeyPatch, method: str) -> None:
    for c in _match_cases():
        want = time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method=method).new_key_times
        got = _with(monkeypatch, "numpy", lambda: time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method=method).new_key_times)
        np.testing.assert_allclose(got, want, atol=TOL, rtol=0, err_msg=c.name)


def _accuracy_key_times() -> dict[str, list[float]]:
    """Every accuracy case's retimed key times (tests/core/test_core_accuracy.py), with whichever warping dp uses."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_accuracy_cases", TESTS / "core" / "test_core_accuracy.py")
    acc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(acc)
    out = {}
    for name in acc.CASES:
        for seed in acc.SEEDS:
            stage, target, sk, _ = acc.performance(name, seed)
            for match in ("auto", "dp"):
                out[f"{name} seed={seed} {match}"] = retime(stage, target, sk, view="front", match=match).new_key_times.tolist()
    return out


@pytest.fixture(scope="module")
def accuracy_with_dtaidistance() -> dict[str, list[float]]:
    assert dp.WARPING == "dtaidistance"
    return _accuracy_key_times()


@pytest.mark.slow
def test_the_fallback_retimes_the_accuracy_cases_to_dtaidistances_key_times(
    monkeypatch: pytest.MonkeyPatch, accuracy_with_dtaidistance: dict[str, list[float]]
) -> None:
    got = _with(monkeypatch, "numpy", _accuracy_key_times)
    assert got.keys() == accuracy_with_dtaidistance.keys()
    for k, want in accuracy_with_dtaidistance.items():
        np.testing.assert_allclose(got[k], want, atol=TOL, rtol=0, err_msg=k)


BLOCKED = f"""
import importlib.abc, json, sys

class NoDtaidistance(importlib.abc.MetaPathFinder):
    # a DCC's Python: dtaidistance is not installed
    def find_spec(self, name, path=None, target=None):
        if name == "dtaidistance" or name.startswith("dtaidistance."):
            raise ImportError("No module named " + repr(name))
        return None

sys.meta_path.insert(0, NoDtaidistance())
sys.path[:0] = [{str(TESTS)!r}]
import usdretime.timing._dp as dp
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_dp_fallback import _accuracy_key_times
keys = _accuracy_key_times()
print(json.dumps({{"warping": dp.WARPING, "runs": dict(dp.WARPINGS_RUN),
                  "loaded": sorted(m for m in sys.modules if m.split(".")[0] == "dtaidistance"), "keys": keys}}))
"""


@pytest.mark.slow
def test_a_python_without_dtaidistance_retimes_the_accuracy_cases_with_the_fallback_to_the_same_key_times(
    accuracy_with_dtaidistance: dict[str, list[float]],
) -> None:
    run = subprocess.run([sys.executable, "-c", BLOCKED], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    doc = json.loads(run.stdout.splitlines()[-1])
    assert doc["warping"] == "numpy" and doc["loaded"] == []
    assert doc["runs"].get("numpy", 0) > 0 and "dtaidistance" not in doc["runs"], doc["runs"]
    assert doc["keys"].keys() == accuracy_with_dtaidistance.keys()
    for k, want in accuracy_with_dtaidistance.items():
        np.testing.assert_allclose(doc["keys"][k], want, atol=TOL, rtol=0, err_msg=k)
