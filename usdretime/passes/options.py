"""The retime seam's options, one typed value per concern, built once (by the CLI, the viewer or a script) and
passed through to the engine as they are:

- :class:`~usdretime.timing._engine.MatchOptions`: how the take is matched to the path (matcher, threshold, fit,
  taps, a given correspondence);
- :class:`~usdretime.timing._shaping.TimingOptions` ("shaping"): what is done with the timing after the match
  (range, ripple, blend, snap, ease);
- :class:`Acting`: what the take acts (view, vertex, joint) and how its ends are read (``start``, ``end``);
- :class:`Writing`: what is written and how (group, instances, progress, whether a doubtful result is kept).

The Python API also takes those values' fields as plain keywords (``retime(stage, target, sketch, match="dp",
threshold=0.1, fit=True)``, as the README shows): :func:`gather` lays them over the values, and a keyword given
both ways, or one no value has, is refused.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TypedDict

from usdretime.frozen import frozen_dataclass
from usdretime.timing import MatchOptions
from usdretime.timing import AUTO, Reading
from usdretime.timing import Correspondence
from usdretime.timing import TimingOptions

if TYPE_CHECKING:
    from usdretime.timing import PeakEdits  # loaded only where edits are made


@frozen_dataclass
class Acting:
    """What the take acts and how its ends are read: ``view`` (default the sketch's own, then front), a vertex
    (``point``) of a points or mesh target, a ``joint`` of a Skeleton, and the motion's ``start`` and ``end``
    (usdretime.timing._ends: ``auto``, ``first``/``last`` or sketch seconds)."""

    view: Any = None
    point: int | None = None
    joint: str | None = None
    start: Reading = AUTO
    end: Reading = AUTO


@frozen_dataclass
class Writing:
    """What the pass writes and how: the ``group`` retimed with the target (default the subtree of its highest
    animated ancestor), prims inside ``instances`` (``skip`` or ``prototype``), a ``progress(total)`` callback, and
    ``accept_doubtful`` (keep a result the self-check doubts, with the doubt among its warnings)."""

    group: Sequence[str] | None = None
    instances: str = "skip"
    progress: Any = None
    accept_doubtful: bool = False


class Keywords(TypedDict, total=False):
    """The option values' fields as plain keywords (see the module docstring)."""

    method: str
    threshold: float
    fit: bool
    taps: bool | None
    correspondence: Correspondence | None
    edits: PeakEdits | None
    view: Any
    point: int | None
    joint: str | None
    start: Reading
    end: Reading
    group: Sequence[str] | None
    instances: str
    progress: Any
    accept_doubtful: bool


@frozen_dataclass
class Options:
    """Every option of one retime, each concern's value."""

    match: MatchOptions = MatchOptions()
    shaping: TimingOptions | None = None
    acting: Acting = Acting()
    writing: Writing = Writing()


def _laid_over(value: Any, given: bool, keywords: dict[str, Any]) -> Any:
    """``value`` with the ``keywords`` that are its fields (taken out of ``keywords``); a field given both in a value
    the caller passed and as a keyword is refused."""
    names = {f.name for f in dataclasses.fields(value)} & set(keywords)
    if not names:
        return value
    if given:
        raise TypeError(f"{', '.join(sorted(names))}: given both as keyword(s) and in the {type(value).__name__} passed")
    return dataclasses.replace(value, **{n: keywords.pop(n) for n in names})


def gather(
    match: MatchOptions | str | None = None,
    shaping: TimingOptions | None = None,
    acting: Acting | None = None,
    writing: Writing | None = None,
    keywords: Keywords | None = None,
) -> Options:
    """The options of one retime: each value given, or its defaults with the ``keywords`` that are its fields laid
    over them. ``match`` may be the matcher's name (``"dp"``), as the README's API writes it."""
    rest: dict[str, Any] = dict(keywords or {})
    if isinstance(match, str):
        if "method" in rest:
            raise TypeError("method: given both as match=... and method=...")
        rest["method"] = match
        match = None
    out = Options(
        match=_laid_over(match or MatchOptions(), match is not None, rest),
        shaping=shaping if shaping is not None and shaping.active() else None,
        acting=_laid_over(acting or Acting(), acting is not None, rest),
        writing=_laid_over(writing or Writing(), writing is not None, rest),
    )
    if rest:
        raise TypeError(f"unexpected keyword argument(s): {', '.join(sorted(rest))}")
    return out
