"""The time warp: monotone, invertible, slope 1 outside the keys."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usdretime.errors import UsageError
from usdretime.timing._warp import TimeWarp

knots = st.lists(st.floats(0.01, 50), min_size=2, max_size=30)


def warp_from(gaps_old: list[float], gaps_new: list[float], start: float) -> TimeWarp:
    n = min(len(gaps_old), len(gaps_new))
    return TimeWarp(start + np.cumsum(gaps_old[:n]), start + np.cumsum(gaps_new[:n]))


@settings(max_examples=200, derandomize=True)
@given(knots, knots, st.floats(-100, 100))
def test_warp_is_strictly_monotone_and_inverse_undoes_it(go: list[float], gn: list[float], start: float) -> None:
    w = warp_from(go, gn, start)
    t = np.linspace(w.old[0] - 20, w.old[-1] + 20, 500)
    out = w(t)
    assert np.all(np.diff(out) > 0)
    assert np.allclose(w.inverse()(out), t, atol=1e-9)


@settings(max_examples=100, derandomize=True)
@given(knots, knots)
def test_warp_passes_through_knots_and_shifts_with_slope_one_outside(go: list[float], gn: list[float]) -> None:
    w = warp_from(go, gn, 0.0)
    assert np.allclose(w(w.old), w.new)
    assert w(w.old[0] - 5) == pytest.approx(w.new[0] - 5)
    assert w(w.old[-1] + 7) == pytest.approx(w.new[-1] + 7)


def test_compose_applies_first_then_second() -> None:
    a = TimeWarp([0, 10, 20], [0, 5, 20])
    b = TimeWarp([0, 5, 20], [0, 15, 25])
    c = b.compose(a)
    t = np.linspace(-5, 30, 71)
    assert np.allclose(c(t), b(a(t)))


def test_slopes_include_the_outer_unit_pieces() -> None:
    w = TimeWarp([0, 10, 20], [0, 5, 25])
    assert w.slopes().tolist() == [1.0, 0.5, 2.0, 1.0]
    assert w.slope_at(10, "left") == 0.5 and w.slope_at(10, "right") == 2.0


@pytest.mark.parametrize("old, new", [([0, 0], [0, 1]), ([0, 1], [1, 1]), ([0, 1, 2], [0, 2, 1]), ([0, float("nan")], [0, 1])])
def test_non_monotone_or_non_finite_knots_are_refused(old: list, new: list) -> None:
    with pytest.raises(UsageError):
        TimeWarp(old, new)
