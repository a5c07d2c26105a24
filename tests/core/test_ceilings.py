"""The ceilings beside the known-short cells (tests/ceilings.py): worse than recorded by more than the margin fails, whatever the xfail."""

from __future__ import annotations

import numpy as np
import pytest
from ceilings import MEAN_MARGIN, SEED_SETS, SUITES, WORST_MARGIN, Measure, check, hold, known_short, of_errors, recorded

CELL = ("lyrics", "rest then eases in", "stops at once")


def _recorded() -> dict:
    rec = known_short("matrix", "tuning", CELL)
    assert rec is not None, "the lyrics' rest before a 2 s ease is recorded short on the tuning seeds"
    return rec


def test_a_known_short_cell_within_its_margins_only_fails_its_bound_as_an_assertion() -> None:
    rec = _recorded()
    m = Measure(rec["mean"] + 0.9 * MEAN_MARGIN, rec["worst"] + 0.9 * WORST_MARGIN, rec["refused"], False)
    assert rec["within"] is False
    hold("matrix", "tuning", CELL, m)
    with pytest.raises(AssertionError):
        check("matrix", "tuning", CELL, m)


@pytest.mark.parametrize("what", ["mean", "worst", "refused"])
def test_a_known_short_cell_worse_than_recorded_by_more_than_the_margin_fails_and_not_as_an_assertion(what: str) -> None:
    rec = _recorded()
    worse = {"mean": rec["mean"], "worst": rec["worst"], "refused": rec["refused"]}
    worse[what] += {"mean": 1.1 * MEAN_MARGIN, "worst": 1.1 * WORST_MARGIN, "refused": 1}[what]
    with pytest.raises(pytest.fail.Exception, match=f"worse than recorded: .*{what}") as e:
        check("matrix", "tuning", CELL, Measure(worse["mean"], worse["worst"], worse["refused"], False))
    assert not isinstance(e.value, AssertionError)  # so xfail(raises=AssertionError) does not take it


def test_a_refused_key_counts_against_the_bound_and_is_left_out_of_the_mean() -> None:
    m = of_errors(np.array([0.1, 0.3, np.inf]), 0.3, 1.0)
    assert (m.mean, m.worst, m.refused, m.within) == (pytest.approx(0.2), 0.3, 1, False)
    assert of_errors(np.array([0.1, 0.3]), 0.2, 1.0).within and not of_errors(np.array([0.1, 0.3]), 0.2, 1.0, strict=True).within


def test_the_recorded_cells_cover_both_seed_sets_and_the_held_out_seeds_were_not_tuned_on() -> None:
    assert set(SEED_SETS["tuning"]) <= set(range(1, 10)) and set(SEED_SETS["held-out"]) == set(range(101, 113))
    for suite, (_, _, _, sets) in SUITES.items():
        assert set(recorded()[suite]) == set(sets), suite
