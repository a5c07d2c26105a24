"""The matchers: each a value that names itself, says what its result needs and stands on, and knows where its
code is. The engine, the self-check, the shaping and the CLI ask these values instead of comparing names.

The module imports no numpy (the CLI builds its parser, ``--match``'s choices among it, for ``usdretime --help``
and usage errors too), so a matcher's code is named by ``module:function`` and loaded when it runs.

Adding a matcher: one module holding ``match(path, stroke, threshold) -> usdretime.timing._matching.Choice``, and one
line in MATCHERS (docs/DESIGN.md shows one).
"""

from __future__ import annotations

import importlib
from typing import Any

from usdretime.frozen import frozen_dataclass

COMBINED = "peaks+dp"
"""The method auto's combination is recorded and printed as: dp's anchors, each matched feature timed by both matchers."""

DEFAULT_THRESHOLD = 0.04
"""Default noise threshold (fraction of each curve's bounding-box diagonal); chosen on the built-in shots."""


@frozen_dataclass
class Matcher:
    """One way a stroke is put in correspondence with a path, as the rest of the engine sees it.

    ``name``: the ``--match`` value and the method a result records. ``code``: ``module:function`` matching a path
    and a stroke (None: a kind of result nobody asks for by name). ``asked``: offered as ``--match NAME``.
    ``motion``: the result is timed by the pen's motion between features, so the motion's ends are read, its timing
    resolution counts and an ease can follow its speed (taps are timed by pen-downs alone). ``whole_sketch``: the
    match reads the whole sketch, so the self-check's whole-sketch figures apply (not to a correspondence given or
    made by edits). ``checks``: the self-check's cross-readings that apply to its result, by their doubt's name
    (usdretime.timing._check). ``uses``: the matchers its result was made by, when they are others (the refusal's
    "try" leaves out what ran). ``chooses``: it picks among other matchers, and its result is theirs."""

    name: str
    about: str
    code: str | None = None
    asked: bool = True
    motion: bool = True
    whole_sketch: bool = True
    checks: tuple[str, ...] = ()
    uses: tuple[str, ...] = ()
    chooses: bool = False

    def match(self, path: Any, stroke: Any, threshold: float) -> Any:
        """The ``Choice`` this matcher makes for ``path`` and ``stroke`` (usdretime.timing._matching.Choice)."""
        if self.code is None:
            raise ValueError(f"the {self.name} matcher is not asked for by name")
        module, function = self.code.split(":")
        return getattr(importlib.import_module(module), function)(path, stroke, threshold)

    @property
    def made_by(self) -> tuple[str, ...]:
        """The matchers that made a result of this kind: its ``uses``, or itself."""
        return self.uses or (self.name,)


MATCHERS = (
    Matcher("auto", "dp when the features disagree, the sketch overruns or a peak drifts; otherwise both combined, "
            "recorded as peaks+dp", "usdretime.timing._matching:match_auto", chooses=True),
    Matcher("peaks", "the features in order, arclength mapped between them (the paper's)", "usdretime.timing._matching:match_by_peaks",
            checks=("off shape",)),
    Matcher("dp", "the sketch's shape matched to the path's by dynamic programming", "usdretime.timing._matching:match_by_dp",
            checks=("disagree", "jitter's length")),
    Matcher(COMBINED, "auto's combination: dp's anchors, each matched feature timed by both", asked=False,
            checks=("jitter's length", "readings apart"), uses=("peaks", "dp")),
    Matcher("taps", "pen-downs tapped on the features' beats", asked=False, motion=False, whole_sketch=False),
    Matcher("edited", "features a person added and removed, matched in order", asked=False, whole_sketch=False),
)
"""Every matcher, the ``--match`` choices first (the first is the default)."""

METHODS = tuple(m.name for m in MATCHERS if m.asked)
"""The ``--match`` choices."""



def matcher(name: str) -> Matcher:
    """The matcher named ``name``; a correspondence given from elsewhere under another name reads as given."""
    for m in MATCHERS:
        if m.name == name:
            return m
    return Matcher(name, "a correspondence given outright", asked=False, whole_sketch=False)
