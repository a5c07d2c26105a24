"""The timing engine: a projected motion path and a pen's stroke in, each key's new time out. Pure numpy, no pxr.

This is its public surface: what the usd, passes, cli and viewer layers use, grouped below. The modules behind it
are private (``usdretime/timing/_*.py``, one concern each) and an import-linter contract keeps the other packages
off them; the tests read them directly. Names load on first use, so importing this package (for ``METHODS`` in
the CLI's parser, say) loads no numpy until something numeric is asked for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_GROUPS: dict[str, dict[str, tuple[str, ...]]] = {
    # the values the engine takes and gives
    "types": {
        "_path": ("ProjectedPath",),
        "_stroke": ("Stroke", "Dwell"),
        "_onset": ("Edge", "Motion"),
        "_features": ("Correspondence", "Feature"),
        "_engine": ("MatchOptions", "Timing"),
        "_shapes": ("TimingOptions",),
        "_editing": ("PeakEdits",),
        "_ends": ("Reading", "AUTO"),
        "_warp": ("TimeWarp",),
        "_check": ("SelfCheck", "Doubt", "DoubtfulResult"),
        "_matching": ("Choice",),
    },
    # a sketch's samples made into the stroke the matchers read, and its motion's ends read
    "stroke preparation": {
        "_stroke": ("prepare_stroke", "smooth"),
        "_onset": ("fit_motion", "uncertain_edges"),
        "_ends": ("read_ends",),
        "_taps": ("reads_as_taps",),
    },
    # the matchers (their registry, and the features a person edits)
    "matchers": {
        "_matchers": ("MATCHERS", "Matcher", "matcher", "METHODS", "DEFAULT_THRESHOLD", "COMBINED"),
        "_features": ("features_agree",),
        "_editing": ("edited_features", "edited_correspondence", "apply_edits", "parse_edits", "add_feature", "remove_feature"),
    },
    # matching mapped onto the keys' times, shaped and checked
    "timing and mapping": {
        "_engine": ("time_path",),
        "_path": ("check_moves",),
        "_shaping": ("shaped_timing", "RANGE_WITH_EDITS"),
        "_partial": ("parse_range",),
        "_check": ("check_timing",),
        "_warp": ("apply_knots",),
        "_curve": ("interp_rows",),
    },
}

_HOME = {name: module for group in _GROUPS.values() for module, names in group.items() for name in names}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module 'usdretime.timing' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"usdretime.timing.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:  # the same names, for type checkers (re-exported: `X as X`)
    from usdretime.timing._check import (
        Doubt as Doubt,
        DoubtfulResult as DoubtfulResult,
        SelfCheck as SelfCheck,
        check_timing as check_timing,
    )
    from usdretime.timing._curve import (
        interp_rows as interp_rows,
    )
    from usdretime.timing._editing import (
        PeakEdits as PeakEdits,
        add_feature as add_feature,
        apply_edits as apply_edits,
        edited_correspondence as edited_correspondence,
        edited_features as edited_features,
        parse_edits as parse_edits,
        remove_feature as remove_feature,
    )
    from usdretime.timing._ends import (
        AUTO as AUTO,
        Reading as Reading,
        read_ends as read_ends,
    )
    from usdretime.timing._engine import (
        MatchOptions as MatchOptions,
        Timing as Timing,
        time_path as time_path,
    )
    from usdretime.timing._features import (
        Correspondence as Correspondence,
        Feature as Feature,
        features_agree as features_agree,
    )
    from usdretime.timing._matchers import (
        COMBINED as COMBINED,
        DEFAULT_THRESHOLD as DEFAULT_THRESHOLD,
        MATCHERS as MATCHERS,
        METHODS as METHODS,
        Matcher as Matcher,
        matcher as matcher,
    )
    from usdretime.timing._matching import (
        Choice as Choice,
    )
    from usdretime.timing._onset import (
        Edge as Edge,
        Motion as Motion,
        fit_motion as fit_motion,
        uncertain_edges as uncertain_edges,
    )
    from usdretime.timing._partial import (
        parse_range as parse_range,
    )
    from usdretime.timing._path import (
        ProjectedPath as ProjectedPath,
        check_moves as check_moves,
    )
    from usdretime.timing._shapes import (
        TimingOptions as TimingOptions,
    )
    from usdretime.timing._shaping import (
        RANGE_WITH_EDITS as RANGE_WITH_EDITS,
        shaped_timing as shaped_timing,
    )
    from usdretime.timing._stroke import (
        Dwell as Dwell,
        Stroke as Stroke,
        prepare_stroke as prepare_stroke,
        smooth as smooth,
    )
    from usdretime.timing._taps import (
        reads_as_taps as reads_as_taps,
    )
    from usdretime.timing._warp import (
        TimeWarp as TimeWarp,
        apply_knots as apply_knots,
    )
