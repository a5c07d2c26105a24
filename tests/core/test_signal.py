"""usdretime.timing._signal gives scipy.signal's results: the numpy peak finder, prominences
and Savitzky–Golay filter stand in for scipy.signal, whose import costs ~2 s. scipy is a test
dependency for this comparison only."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import signal as scipy_signal

from usdretime.timing import _signal as signal

finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
# few distinct levels as well as any floats, so flat tops (plateaus) and equal peaks are common
levels = st.integers(min_value=-3, max_value=3).map(float)
signals = st.one_of(
    arrays(np.float64, st.integers(0, 300), elements=finite),
    arrays(np.float64, st.integers(0, 300), elements=levels),
)


@settings(max_examples=250, deadline=None)
@given(x=signals, prominence=st.floats(min_value=0.0, max_value=50.0))
def test_find_peaks_gives_scipys_peaks(x: np.ndarray, prominence: float) -> None:
    expected = scipy_signal.find_peaks(x, prominence=prominence)[0]
    np.testing.assert_array_equal(signal.find_peaks(x, prominence), expected)


@settings(max_examples=250, deadline=None)
@given(x=signals.filter(lambda a: len(a) > 0), data=st.data())
def test_peak_prominences_give_scipys_for_any_indices(x: np.ndarray, data: st.DataObject) -> None:
    idx = np.array(data.draw(st.lists(st.integers(0, len(x) - 1), max_size=20)), dtype=np.intp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns when an index is no peak (prominence 0)
        expected = scipy_signal.peak_prominences(x, idx)[0]
    np.testing.assert_array_equal(signal.peak_prominences(x, idx), expected)  # the same subtraction: exact


@settings(max_examples=300, deadline=None)
@given(
    xy=arrays(np.float64, st.tuples(st.integers(1, 200), st.integers(1, 3)), elements=finite),
    data=st.data(),
)
def test_savgol_gives_scipys_interp_filter(xy: np.ndarray, data: st.DataObject) -> None:
    n = len(xy)
    window = data.draw(st.integers(0, (n - 1) // 2)) * 2 + 1
    order = data.draw(st.integers(0, min(window - 1, 4)))
    expected = scipy_signal.savgol_filter(xy, window, order, axis=0, mode="interp")
    scale = max(1.0, float(np.abs(xy).max()))  # 1e-12 of the signal's size: the sums are ordered differently
    np.testing.assert_allclose(signal.savgol_filter(xy, window, order, axis=0), expected, rtol=1e-12, atol=1e-12 * scale)


def test_find_peaks_on_a_million_samples_matches_scipy() -> None:
    rng = np.random.default_rng(15)
    x = np.cumsum(rng.normal(size=1_000_000))
    np.testing.assert_array_equal(signal.find_peaks(x, 5.0), scipy_signal.find_peaks(x, prominence=5.0)[0])


def test_savgol_refuses_an_even_window() -> None:
    with pytest.raises(ValueError, match="odd"):
        signal.savgol_filter(np.zeros((10, 2)), 4, 2)


def test_median_and_percentile_give_numpys_values_to_the_bit_without_importing_numpy_ma() -> None:
    import subprocess
    import sys

    from usdretime.timing._order import median, percentile

    rng = np.random.default_rng(11)
    for n in (1, 2, 3, 4, 7, 10, 101, 1000):
        x = rng.normal(size=(n, 3)) * 10 ** rng.uniform(-6, 6)
        assert median(x[:, 0]) == np.median(x[:, 0])
        assert np.array_equal(median(x, axis=0), np.median(x, axis=0))
        assert median(x) == np.median(x)
        for q in (0.0, 10.0, 25.0, 50.0, 62.5, 90.0, 99.0, 100.0):
            assert percentile(x[:, 1], q) == np.percentile(x[:, 1], q), (n, q)
    # the point of them: a retime's timing never makes numpy import numpy.ma
    code = ("import sys, numpy as np\n"
            "from usdretime.timing._stroke import prepare_stroke\n"
            "t = np.linspace(0, 2, 240); xy = np.column_stack([np.sin(3 * t), np.cos(2 * t)])\n"
            "prepare_stroke(t, xy + 1e-3 * np.random.default_rng(1).normal(size=xy.shape))\n"
            "print('numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
