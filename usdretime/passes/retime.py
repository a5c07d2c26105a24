"""The public retime API: an open ``Usd.Stage`` and a sketch in, a timing pass (in memory) out.

It sits with the passes, above the USD layer, because saving a pass with a root writes a stack
(:mod:`usdretime.passes.stack`: the locked, journalled root) — the one thing the usd layer below cannot do.

Runs in any Python that has ``pxr`` — usd-core, Houdini's, Maya's. The CLI is a thin layer over
:func:`retime` and :meth:`TimingPass.save`.

    stage = Usd.Stage.Open("shot.usda")
    sketch = usdretime.read_sketch("take1.json")
    tp = usdretime.retime(stage, target="/World/Ball", sketch=sketch)
    print(tp.old_key_times, tp.new_key_times)
    tp.save("ball.pass.usda", root="ball.retimed.usda")
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.passes import stack

from usdretime.errors import SketchError, UsageError
from usdretime.timing.engine import METHODS as METHODS  # the matchers' names, for the CLI and the viewer
from usdretime.timing.check import DoubtfulResult, SelfCheck, check_timing
from usdretime.timing.engine import MatchOptions, Timing, time_path
from usdretime.timing.ends import AUTO, Reading, read_ends
from usdretime.timing.features import DEFAULT_THRESHOLD, Correspondence
from usdretime.timing.path import ProjectedPath
from usdretime.timing.shaping import TimingOptions, shaped_timing
from usdretime.timing.stroke import Stroke, prepare_stroke
from usdretime.timing.taps import reads_as_taps
from usdretime.usd.inbetweens import add_inbetweens
from usdretime.usd.targets import sketch_points
from usdretime.usd.export import write_layer
from usdretime.usd.layers import check_writable
from usdretime.usd.motion import MotionPath
from usdretime.usd.record import PassRecord
from usdretime.sketch import Sketch
from usdretime.usd.views import View
from usdretime.timing.warp import TimeWarp
from usdretime.usd.group import collect, default_group, group_warnings
from usdretime.usd.layers import new_pass_layer, write_warped
from usdretime.usd.stage import check_stage, shot_metadata
from usdretime.usd.targets import target_motion

MOVED_FRAMES = 1e-9  # a key whose new time differs from its old by more than this counts as moved


def project_path(path: MotionPath, view: View, tcps: float) -> ProjectedPath:
    """The motion path as the timing engine reads it: projected into ``view``, ``tcps`` time codes per second."""
    return ProjectedPath(
        prim=path.prim,
        view=view.name,
        positions=view.project(path.positions),
        times=path.times,
        key_index=path.key_index,
        key_times=path.key_times,
        tcps=tcps,
        world=path.positions,
    )


def sketch_stroke(sketch: Sketch, view: View, *, taps: bool | None = None, correspondence: Correspondence | None = None) -> Stroke:
    """The sketch's stroke in ``view`` (its (x, y), or (x, y, z) in the 3d view), prepared once for the engine.

    Taps are timed by their pen-downs alone, so a 2D tap sketch may time a 3d view: its positions are then zeros."""
    try:
        raw = sketch_points(sketch, view)
    except SketchError:
        if correspondence is not None or not reads_as_taps(sketch, taps):
            raise
        raw = np.zeros((len(sketch), view.dims))
    return prepare_stroke(sketch.t, raw, sketch.down)


def time_keys(
    path: MotionPath,
    view: View,
    sketch: Sketch,
    *,
    tcps: float,
    method: str = "auto",
    threshold: float = DEFAULT_THRESHOLD,
    fit: bool = False,
    correspondence: Correspondence | None = None,
    taps: bool | None = None,
    options: TimingOptions | None = None,
    prepared: tuple[ProjectedPath, Stroke] | None = None,
    start: Reading = AUTO,
    end: Reading = AUTO,
) -> Timing:
    """Match the sketch to the path in ``view`` and give every key its new stage time (no USD writes).

    ``taps``: True reads the sketch as taps (usdretime.timing.taps), False never, None when it looks like taps;
    ``options``: range, snap and ease (usdretime.timing.shaping). The path is projected and the stroke
    prepared once here (or given as ``prepared``, by :func:`project_path` and :func:`sketch_stroke`, when the
    caller has used them already); ``start`` and ``end``: how the motion's ends are read (usdretime.timing.ends);
    the engine (usdretime.timing.engine) does the rest."""
    projected, stroke = prepared or (project_path(path, view, tcps), sketch_stroke(sketch, view, taps=taps, correspondence=correspondence))
    stroke = read_ends(projected, stroke, start, end)
    match = MatchOptions(method=method, threshold=threshold, fit=fit, taps=taps, correspondence=correspondence)
    return _timed(projected, stroke, match, options)


def _timed(projected: ProjectedPath, stroke: Stroke, match: MatchOptions, options: TimingOptions | None) -> Timing:
    """The engine's timing of the prepared path and stroke, shaped when ``options`` are active."""
    if options is not None and options.active():
        return shaped_timing(projected, stroke, match, options)
    return time_path(projected, stroke, match)


def checked_time_keys(
    path: MotionPath,
    view: View,
    sketch: Sketch,
    *,
    tcps: float,
    method: str = "auto",
    threshold: float = DEFAULT_THRESHOLD,
    fit: bool = False,
    correspondence: Correspondence | None = None,
    taps: bool | None = None,
    options: TimingOptions | None = None,
    start: Reading = AUTO,
    end: Reading = AUTO,
) -> tuple[Timing, SelfCheck]:
    """:func:`time_keys` and the timing's self-check (usdretime.timing.check): its figures and doubts.

    The check matches again (dp, and peaks where dp trimmed a small overrun), so it is kept out of
    :func:`time_keys`, which the viewer's live preview calls on every pen-up."""
    projected = project_path(path, view, tcps)
    stroke = read_ends(projected, sketch_stroke(sketch, view, taps=taps, correspondence=correspondence), start, end)
    match = MatchOptions(method=method, threshold=threshold, fit=fit, taps=taps, correspondence=correspondence)
    timing = _timed(projected, stroke, match, options)
    full = not (options is not None and options.active()) and correspondence is None and timing.method != "taps"
    return timing, check_timing(projected, stroke, timing, match, full=full)


@frozen_dataclass(eq=False)
class TimingPass:
    """A computed timing pass: the in-memory layer (not yet saved) and everything that made it."""

    layer: Any  # Sdf.Layer, anonymous until saved
    timing: Timing
    target: str
    group: tuple[str, ...]
    view: View
    meta: dict[str, Any]
    shot: str | None
    start: float
    end: float
    attributes: int
    samples: int
    warnings: tuple[str, ...] = ()
    skipped: tuple[Any, ...] = ()
    record: PassRecord | None = None  # what made it, as the layer records it (usdretime.usd.record)
    check: SelfCheck | None = None  # the result's self-check: figures and doubts (usdretime.timing.check)

    @property
    def warp(self) -> TimeWarp:
        return self.timing.warp

    @property
    def old_key_times(self) -> np.ndarray:
        return self.timing.old_key_times

    @property
    def new_key_times(self) -> np.ndarray:
        return self.timing.new_key_times

    @property
    def correspondence(self) -> Correspondence:
        return self.timing.correspondence

    def save(
        self,
        path: str | Path,
        *,
        root: str | Path | None = None,
        shot: str | Path | None = None,
        force: bool = False,
        inputs: Sequence[str | Path] = (),
    ) -> tuple[Path, Path | None]:
        """Write the pass to ``path`` and, if ``root`` is given, a root layer ``[pass, shot]`` beside it;
        ``inputs`` (the sketch) are never overwritten, as no file the shot names is."""
        pass_path = Path(path)
        shot_path = Path(shot or self.shot) if (shot or self.shot) else None
        protected = ([shot_path] if shot_path else []) + [Path(p) for p in inputs]
        check_writable(pass_path, force, protected)
        if root is None:
            write_layer(self.layer, pass_path)
            return pass_path, None
        if shot_path is None:
            raise UsageError("a root layer needs the shot's file: pass shot=...")
        root_path = Path(root)
        check_writable(root_path, force, protected, files=[pass_path])
        stack.start(root_path, shot_path, self, pass_path, force=force)  # the root's pass 1 is this one
        return pass_path, root_path


def shot_range(stage: Any, key_times: np.ndarray, sampled: Sequence[Any] = ()) -> tuple[float, float]:
    """The shot's own start and end time codes, or, when it authors none, the hull of the target's keys and
    the group's time samples: a root must span the retimed keys, not 0..0."""
    if stage.HasAuthoredTimeCodeRange():
        return float(stage.GetStartTimeCode()), float(stage.GetEndTimeCode())
    lo, hi = float(np.min(key_times)), float(np.max(key_times))
    for attr in sampled:
        times = attr.GetTimeSamples()
        if times:
            lo, hi = min(lo, float(times[0])), max(hi, float(times[-1]))
    return lo, hi


def _sketch_record(sketch: Sketch) -> dict[str, Any]:
    cols = {c: getattr(sketch, c) for c in sketch.columns()}
    rec: dict[str, Any] = {"columns": list(cols)}
    rec.update({c: np.asarray(v, dtype=np.float64) for c, v in cols.items()})
    if sketch.view is not None:
        rec["view"] = sketch.view if isinstance(sketch.view, str) else {"matrix": list(sketch.view["matrix"])}
    return rec


def written_anyway(check: SelfCheck) -> str:
    """The warning a doubtful timing written with ``accept_doubtful`` carries: its doubts, and that it was kept."""
    return f"{check.message()} (written anyway: --accept-doubtful)"


def retime(
    stage: Any,
    target: str,
    sketch: Sketch,
    *,
    group: Sequence[str] | None = None,
    view: Any = None,
    match: str = "auto",
    threshold: float = DEFAULT_THRESHOLD,
    fit: bool = False,
    correspondence: Correspondence | None = None,
    instances: str = "skip",
    progress: Any = None,
    point: int | None = None,
    taps: bool | None = None,
    options: Any = None,
    joint: str | None = None,
    accept_doubtful: bool = False,
    start: Reading = AUTO,
    end: Reading = AUTO,
) -> TimingPass:
    """Retime ``target``'s group on ``stage`` from ``sketch``; returns the pass, not yet saved.

    ``instances`` says what to do with prims inside instances (``skip``: they are listed in
    ``skipped``; ``prototype``: retimed at their prototype's source when it is in the stage's own
    layer stack, with a warning naming every instance that changes — usdretime.usd.instances);
    ``progress(total)`` is called with the number of samples to write and returns a ``(n) -> None`` to
    call as they are written (or None).

    ``view`` defaults to the sketch's own view, then ``front``. ``group`` defaults to the subtree
    of the target's highest animated ancestor. ``target`` may be ``PRIM.ATTR[i]`` and ``point`` a
    vertex of it (usdretime.usd.targets); ``joint`` a joint of a Skeleton target (usdretime.usd.skel; default:
    the one that travels farthest in the view); ``taps``, ``start`` and ``end`` as in :func:`time_keys`.

    The result checks itself (usdretime.timing.check): a doubtful one is refused with
    :class:`~usdretime.timing.check.DoubtfulResult` (one line: what looks wrong, what to try) unless
    ``accept_doubtful``, which keeps it with the doubt among the warnings; ``check`` on the pass holds the figures.
    """

    root_id = stage.GetRootLayer().identifier
    check_stage(stage, root_id or "stage")
    tm = target_motion(stage, target, view=view, sketch_view=sketch.view, point=point, joint=joint)
    warnings: list[str] = list(tm.warnings)
    v, path = tm.view, tm.path
    tcps = stage.GetTimeCodesPerSecond()
    timing, self_check = checked_time_keys(
        path, v, sketch, tcps=tcps, method=match, threshold=threshold, fit=fit, correspondence=correspondence, taps=taps,
        options=options, start=start, end=end,
    )
    if self_check.doubtful and not accept_doubtful:
        raise DoubtfulResult(self_check)
    warnings.extend(timing.warnings)
    if self_check.doubtful:
        warnings.append(written_anyway(self_check))
    roots = list(group) if group else ([tm.target.prim] if tm.target.attribute else default_group(stage, tm.target.prim))
    if not tm.target.attribute:  # an attribute's value does not depend on its ancestors' motion
        warnings.extend(group_warnings(stage, tm.target.prim, roots))
    attrs = collect(stage, roots, instances=instances)
    meta = shot_metadata(stage)
    old_range = shot_range(stage, timing.old_key_times, attrs.sampled)
    start, end = (float(timing.warp(x)) for x in old_range)
    record = PassRecord(
        created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        shot=root_id,
        target=path.prim,
        point=None if point is None else int(point),
        joint=tm.target.joint,
        group=tuple(attrs.roots),
        view=v.spec(),
        method=timing.method,
        match_reason=timing.reason,
        threshold=float(threshold),
        fit=bool(fit),
        features=timing.correspondence.to_dict(),
        warp=timing.warp,
        old_keys=timing.old_key_times,
        new_keys=timing.new_key_times,
        moved=int(np.sum(np.abs(timing.new_key_times - timing.old_key_times) > MOVED_FRAMES)),
        old_range=old_range,
        new_range=(start, end),
        sketch=_sketch_record(sketch),
        # written at the prototype's source, not under the group (--instances prototype)
        prototype_sources=tuple(sorted({str(r.path) for r in attrs.redirected})),
        options=dict(timing.options, messages=list(timing.messages)) if timing.options else None,
    )
    layer = new_pass_layer(meta, record.to_data())
    tick = progress(attrs.samples) if progress is not None else None
    n_attrs, n_samples = write_warped(
        layer, attrs.sampled, attrs.splined, timing.warp, progress=tick, redirects=attrs.redirected
    )
    if timing.inbetweens is not None:
        n_samples += add_inbetweens(layer, attrs.sampled, timing.warp, timing.inbetweens)
        if attrs.redirected:
            warnings.append("prototype sources are retimed without the eased in-betweens (they get the warp's samples only)")
    warnings.extend(attrs.notes)
    for s in attrs.skipped:
        warnings.append(f"{s.path}: not retimed — {s.reason}")
    return TimingPass(
        layer=layer,
        timing=timing,
        target=path.prim,
        group=attrs.roots,
        view=v,
        meta=meta,
        shot=root_id if root_id and not root_id.startswith("anon:") else None,
        start=start,
        end=end,
        attributes=n_attrs,
        samples=n_samples,
        warnings=tuple(warnings),
        skipped=attrs.skipped,
        record=record,
        check=self_check,
    )
