"""A matcher added the way docs/DESIGN.md shows: this module and one line in usdretime.timing._matchers.MATCHERS."""

from __future__ import annotations

from usdretime.timing import Choice, Correspondence, ProjectedPath, Stroke


def match_by_ends(path: ProjectedPath, stroke: Stroke, threshold: float) -> Choice:
    """Only the curves' ends in correspondence: every key spaced by arclength between where the pen starts and stops."""
    pf, sf = path.features(threshold), stroke.features(threshold)
    corr = Correspondence((pf[0], pf[-1]), (sf[0], sf[-1]), "ends")
    return Choice(corr, "ends", "asked for --match ends: the keys spaced by arclength between the ends")
