"""Peaks: thresholded extrema in x and y with kinds, scale-free, matched in order by kind."""

from __future__ import annotations

import numpy as np
import pytest

from usdretime.errors import MatchError
from usdretime.timing._features import find_features, match_peaks


def bounce(n: int = 400, bounces: int = 3) -> np.ndarray:
    x = np.linspace(0, 10, n)
    y = np.abs(np.sin(np.pi * bounces * x / 10)) * 4
    return np.column_stack([x, y])


def test_bounce_has_alternating_y_max_and_y_min_between_start_and_end() -> None:
    f = find_features(bounce())
    assert [x.kind for x in f] == ["start", "y-max", "y-min", "y-max", "y-min", "y-max", "end"]
    assert f[1].index == pytest.approx(400 / 6, abs=2)


def test_loop_reports_x_and_y_extrema_in_order_along_the_curve() -> None:
    a = np.linspace(0, 2 * np.pi * 0.9, 500)
    xy = np.column_stack([np.cos(a), np.sin(a)])
    kinds = [x.kind for x in find_features(xy)]
    assert kinds == ["start", "y-max", "x-min", "y-min", "end"]


def test_features_do_not_depend_on_the_curve_scale_or_offset() -> None:
    xy = bounce()
    a = find_features(xy)
    b = find_features(xy * 0.013 + np.array([500.0, -20.0]))
    assert [(f.index, f.kinds) for f in a] == [(f.index, f.kinds) for f in b]


def test_wiggles_below_the_threshold_are_not_peaks() -> None:
    xy = bounce(bounces=1)
    rng = np.random.default_rng(0)
    noisy = xy + rng.normal(scale=0.005, size=xy.shape)
    assert [f.kind for f in find_features(noisy, 0.04)] == ["start", "y-max", "end"]


def test_a_corner_that_is_both_an_x_and_a_y_extremum_is_one_feature() -> None:
    xy = np.array([[0, 0], [1, 1], [2, 2], [3, 3], [2, 2.0], [1, 1], [0, 0]])
    xy = np.repeat(xy, 1, axis=0).astype(float)
    f = find_features(np.vstack([xy, [[-1, -1]]]))
    assert [x.kinds for x in f] == [("start",), ("x-max", "y-max"), ("end",)]


def test_matching_refuses_different_counts_naming_both_counts_and_the_threshold() -> None:
    with pytest.raises(MatchError) as e:
        match_peaks(find_features(bounce(bounces=3)), find_features(bounce(bounces=2)), threshold=0.04)
    msg = str(e.value)
    assert "--match peaks" in msg and "has 5 feature(s)" in msg and "has 3" in msg and "--threshold" in msg


def test_matching_refuses_equal_counts_whose_kinds_disagree() -> None:
    xy = bounce(bounces=1)
    flipped = xy * np.array([1, -1])
    with pytest.raises(MatchError, match="feature 1 is a y-max on the motion path but a y-min"):
        match_peaks(find_features(xy), find_features(flipped))


def test_equal_extrema_inside_one_dwell_are_one_feature() -> None:
    # a hop whose landing rests at exactly one height with a hair of a bump in the middle: one y-min
    x = np.concatenate([np.linspace(0, 1, 50), np.full(60, 1.0), np.linspace(1, 2, 50)])
    y = np.concatenate([np.linspace(1, 0, 50), np.zeros(60), np.linspace(0, 1, 50)])
    y[50 + 30] = 1e-4  # the curve dips back up by almost nothing between two equal minima
    f = find_features(np.column_stack([x, y]))
    assert [k.kind for k in f] == ["start", "y-min", "end"]
    assert 50 <= f[1].index <= 110
