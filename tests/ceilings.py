"""Ceilings for the cells measured short of their bound, on the tuning seeds and on the held-out seeds.

A cell short of its bound is a strict xfail with ``raises=AssertionError``: a run that meets the bound
fails it (until the cell is taken off), and any other exception fails it too. Its numbers, recorded in
tests/core/data/short_cells.json, are a ceiling beside the bound: a run worse than recorded by more than
``MEAN_MARGIN`` on the mean or ``WORST_MARGIN`` on the worst key, or with more refusals, fails through
``pytest.fail`` (no AssertionError, so the xfail does not take it).

Seeds 1-9 are the tuning seeds (thresholds were chosen looking at them; the suites run 1-3 of them);
seeds 101-112 are held out: never looked at while choosing a threshold. Both run with the same bounds.
The takes recorded by people (tests/recorded.py) have every take's numbers recorded, within the aim or not,
so each has a ceiling. The JSON is written only by ``python scripts/suite_numbers.py --write`` (refused
when CI is set).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
PATH = TESTS / "core" / "data" / "short_cells.json"
SEED_SETS: dict[str, tuple[int, ...]] = {"tuning": (1, 2, 3), "held-out": tuple(range(101, 113))}
PEOPLE: dict[str, tuple[int, ...]] = {"people": ()}
"""The recorded takes' one set: no seeds, each take is what a person did."""
MEAN_MARGIN = 0.05
"""Frames a known-short cell's mean may grow past its recorded mean."""
WORST_MARGIN = 0.1
"""Frames a known-short cell's worst figure may grow past its recorded worst."""


@dataclass(frozen=True)
class Measure:
    """A cell's numbers over a seed set: mean and worst in frames (None where not finite), refusals, and whether the bound holds."""

    mean: float | None
    worst: float | None
    refused: int
    within: bool

    def record(self) -> dict[str, Any]:
        return {"mean": self.mean, "worst": self.worst, "refused": self.refused, "within": self.within}


def finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def of_errors(err: np.ndarray, mean_bound: float, worst_bound: float, *, refused: int = 0, strict: bool = False) -> Measure:
    """Mean and worst of ``err`` (inf: a refused key); within when every key is timed and both are within (``strict``: below) the bounds."""
    err = np.asarray(err, dtype=np.float64)
    ok = err[np.isfinite(err)]
    refused += int(np.count_nonzero(~np.isfinite(err)))
    mean = finite(ok.mean()) if len(ok) else None
    worst = finite(ok.max()) if len(ok) else None
    under = (lambda v, b: v < b) if strict else (lambda v, b: v <= b)
    within = refused == 0 and mean is not None and worst is not None and under(mean, mean_bound) and under(worst, worst_bound)
    return Measure(mean, worst, refused, within)


def of_auto(err: dict[str, float]) -> Measure:
    """auto's mean error (frames) against the better of peaks and dp (a matcher that refuses, inf, is no better): within when no worse."""
    excess = err["auto"] - min(err["peaks"], err["dp"])
    refused = int(not np.isfinite(err["auto"]))
    return Measure(finite(err["auto"]), finite(excess), refused, refused == 0 and excess <= 1e-9)


def key(cell: Sequence[Any]) -> str:
    return " | ".join(map(str, cell))


def recorded() -> dict[str, Any]:
    return json.loads(PATH.read_text())["suites"] if PATH.exists() else {}


_RECORDED = recorded()


def known_short(suite: str, seed_set: str, cell: Sequence[Any]) -> dict[str, Any] | None:
    return _RECORDED.get(suite, {}).get(seed_set, {}).get(key(cell))


def params(suite: str, cells: Iterable[Sequence[Any]], sets: dict[str, tuple[int, ...]] = SEED_SETS) -> list[Any]:
    """``(seed_set, *cell)`` for every seed set and cell; a recorded short cell a strict xfail naming its numbers."""
    out = []
    for seed_set in sets:
        for cell in cells:
            rec = known_short(suite, seed_set, cell)
            short = rec is not None and not rec.get("within", False)
            marks = [pytest.mark.xfail(strict=True, raises=AssertionError, reason=f"measured short of the bound: {rec}")] if short else []
            out.append(pytest.param(seed_set, *cell, marks=marks, id=f"{seed_set}-{key(cell).replace(' | ', '-')}"))
    return out


def hold(suite: str, seed_set: str, cell: Sequence[Any], m: Measure) -> None:
    """Fail (not as an AssertionError) when a recorded short cell is worse than its ceiling."""
    rec = known_short(suite, seed_set, cell)
    if rec is None:
        return
    worse = []
    if m.refused > rec["refused"]:
        worse.append(f"{m.refused} refused (recorded {rec['refused']})")
    for name, margin in (("mean", MEAN_MARGIN), ("worst", WORST_MARGIN)):
        got, was = getattr(m, name), rec[name]
        if was is not None and (got is None or got > was + margin):
            worse.append(f"{name} {got} frames (recorded {was:.3f}, ceiling +{margin})")
    if worse:
        pytest.fail(f"{suite} [{seed_set}] {key(cell)}: worse than recorded: " + "; ".join(worse), pytrace=False)


def check(suite: str, seed_set: str, cell: Sequence[Any], m: Measure) -> None:
    """The ceiling first (a failure whatever the xfail), then the bound (the AssertionError a known-short cell expects)."""
    hold(suite, seed_set, cell, m)
    assert m.within, m


# --- the suites with ceilings, and the writer --------------------------------------------------------------

SUITES: dict[str, tuple[str, str, str, dict[str, tuple[int, ...]]]] = {
    "matrix": ("core/test_accuracy_matrix.py", "CEILING_CELLS", "measure_cell", SEED_SETS),
    "matrix auto": ("core/test_accuracy_matrix.py", "CEILING_AUTO", "measure_auto", SEED_SETS),
    "matrix unseen ease": ("core/test_accuracy_matrix.py", "CEILING_UNSEEN", "measure_unseen", SEED_SETS),
    "accuracy": ("core/test_core_accuracy.py", "CEILING_PAIRS", "measure_pair", SEED_SETS),
    "accuracy auto": ("core/test_core_accuracy.py", "CEILING_AUTO", "measure_auto", SEED_SETS),
    "onset": ("core/test_onset.py", "CEILING_SHAPES", "measure_rests", SEED_SETS),
    "recorded": ("core/test_recorded_takes.py", "CEILING_TAKES", "measure_take", PEOPLE),
}
"""Each suite: its test module, the module's list of cells, its ``measure(cell, seeds) -> Measure`` and its seed sets."""


def compute(progress: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Every cell of every suite on every seed set: the ones short of their bound (every recorded take), with their numbers."""
    from suite_numbers import suite_module

    out: dict[str, Any] = {}
    for suite, (module, cells_name, fn_name, sets) in SUITES.items():
        mod = suite_module(module)
        for seed_set, seeds in sets.items():
            kept = {}
            for cell in getattr(mod, cells_name):
                m = getattr(mod, fn_name)(cell, seeds)
                progress(f"{suite} [{seed_set}] {key(cell)}: {m}")
                if not m.within or sets is PEOPLE:
                    kept[key(cell)] = m.record()
            out.setdefault(suite, {})[seed_set] = kept
    return out


def document(suites: dict[str, Any]) -> dict[str, Any]:
    return {"margins": {"mean": MEAN_MARGIN, "worst": WORST_MARGIN}, "seed_sets": {k: list(v) for k, v in SEED_SETS.items()}, "suites": suites}
