"""Takes recorded by people on a stylus (tests/core/data/recorded/) retimed as performances of a shot keyed along them.

The shot's keys sit on the take's own path at even arclength, one every 6 frames; the truth is when the pen
passed each key (tests/recorded.py). The aim for takes by people is 0.5 frame on average and 2 frames at
worst; every take's numbers are recorded (tests/core/data/short_cells.json) and are its ceiling.
"""

from __future__ import annotations

import numpy as np
import pytest
from ceilings import PEOPLE, Measure, check, of_errors, params
from recorded import DATA, MEAN_BOUND, WORST_BOUND, keyed_along, read_take, retime_take, takes

CEILING_TAKES = [(name,) for name in takes()]


def measure_take(cell: tuple[str], seeds: tuple[int, ...] = ()) -> Measure:
    """auto's mean and worst |new − true| key time (frames) on one recorded take."""
    return of_errors(retime_take(cell[0]).errors, MEAN_BOUND, WORST_BOUND)


@pytest.mark.parametrize("seed_set, take", params("recorded", CEILING_TAKES, PEOPLE))
def test_a_take_recorded_by_a_person_lands_within_half_a_frame_on_average_and_two_at_worst(seed_set: str, take: str) -> None:
    check("recorded", seed_set, (take,), measure_take((take,)))


def test_there_are_at_least_five_recorded_takes_and_the_readme_names_the_source_of_each() -> None:
    names = takes()
    assert len(names) >= 5, names
    readme = (DATA / "README.md").read_text()
    for name in names:
        assert f"{name}.xml" in readme, name


@pytest.mark.parametrize("take", takes())
def test_the_truth_is_when_the_pen_passed_each_key_in_the_order_it_drew_them(take: str) -> None:
    t = read_take(take)
    old, positions, truth = keyed_along(t)
    assert truth[0] == 0.0 and np.all(np.diff(truth) > 0), truth  # the pen passes the keys in order, once
    assert truth[-1] == pytest.approx(t.t[-1] * 24.0, abs=24.0 * 0.2)  # the last key near where the take ends
    np.testing.assert_allclose(positions[[0, -1]], t.xy[[0, -1]])  # the shot starts and ends where the pen did
