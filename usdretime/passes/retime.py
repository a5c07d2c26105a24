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

import dataclasses
import datetime as _dt
from pathlib import Path
from typing import Any, Sequence, Unpack

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.passes import stack
from usdretime.passes.options import Acting, Keywords, Options, Writing, gather

from usdretime.errors import SketchError, UsageError
from usdretime.timing import METHODS as METHODS  # the matchers' names, for the CLI and the viewer
from usdretime.timing import DoubtfulResult, SelfCheck, check_timing
from usdretime.timing import MatchOptions, Timing, time_path
from usdretime.timing import matcher
from usdretime.timing import read_ends
from usdretime.timing import Correspondence
from usdretime.timing import ProjectedPath
from usdretime.timing import TimingOptions, shaped_timing
from usdretime.timing import Stroke, prepare_stroke
from usdretime.timing import reads_as_taps
from usdretime.usd.inbetweens import add_inbetweens
from usdretime.usd.targets import sketch_points
from usdretime.usd.export import write_layer
from usdretime.usd.layers import check_writable
from usdretime.usd.motion import MotionPath
from usdretime.usd.record import PassRecord
from usdretime.sketch import Sketch
from usdretime.usd.views import View
from usdretime.timing import TimeWarp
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


def prepare(path: MotionPath, view: View, sketch: Sketch, tcps: float, options: Options) -> tuple[ProjectedPath, Stroke, Options]:
    """The path projected into ``view`` and the sketch's stroke prepared once, and :func:`read_on` of that pair: what
    :func:`time_prepared` and the self-check read."""
    match = options.match
    projected = project_path(path, view, tcps)
    # an edited match is of the pen's positions: a sketch without them is not read as taps (positions zeros) but refused
    stroke = sketch_stroke(sketch, view, taps=False if match.edits is not None else match.taps, correspondence=match.correspondence)
    return read_on(projected, stroke, options)


def read_on(projected: ProjectedPath, stroke: Stroke, options: Options) -> tuple[ProjectedPath, Stroke, Options]:
    """The prepared pair with the stroke's motion ends read as ``options.acting`` says (usdretime.timing._ends), and
    the options with any feature edits made into the correspondence they give on that pair, as the viewer's are."""
    match = options.match
    if match.edits is not None:
        from usdretime.timing import edited_correspondence, edited_features  # deferred: only for edits

        corr = edited_correspondence(*edited_features(projected, stroke, match.threshold, match.edits))
        options = dataclasses.replace(options, match=dataclasses.replace(match, correspondence=corr, edits=None))
    return projected, read_ends(projected, stroke, options.acting.start, options.acting.end), options


def time_prepared(projected: ProjectedPath, stroke: Stroke, options: Options) -> Timing:
    """The engine's timing of a prepared path and stroke (usdretime.timing._engine), shaped when ``options.shaping``
    is given (usdretime.timing._shaping); no USD writes."""
    if options.shaping is not None:
        return shaped_timing(projected, stroke, options.match, options.shaping)
    return time_path(projected, stroke, options.match)


def check_prepared(projected: ProjectedPath, stroke: Stroke, timing: Timing, options: Options) -> SelfCheck:
    """The self-check of ``timing`` (usdretime.timing._check): its figures and doubts. It matches again (dp, and peaks
    where dp trimmed a small overrun), so it is kept apart from :func:`time_prepared`, which the viewer's live preview
    calls on every pen-up; a shaped, edited or tapped timing gets the checks that apply to it."""
    full = options.shaping is None and options.match.correspondence is None and matcher(timing.method).whole_sketch
    return check_timing(projected, stroke, timing, options.match, full=full)


def time_keys(
    path: MotionPath,
    view: View,
    sketch: Sketch,
    *,
    tcps: float,
    match: MatchOptions | str | None = None,
    shaping: TimingOptions | None = None,
    prepared: tuple[ProjectedPath, Stroke] | None = None,
    **keywords: Unpack[Keywords],
) -> Timing:
    """Match the sketch to the path in ``view`` and give every key its new stage time (no USD writes).

    ``match`` and ``shaping`` as :func:`retime` takes them, or their fields as keywords: ``method``, ``threshold``,
    ``fit``, ``taps`` (True reads the sketch as taps, usdretime.timing._taps; False never; None when it looks like
    taps), ``correspondence``, ``edits``, and ``start`` and ``end`` (how the motion's ends are read). ``prepared``: the
    pair :func:`project_path` and :func:`sketch_stroke` gave, when the caller has them already (:func:`read_on` reads it)."""
    opts = gather(match, shaping, keywords=keywords)
    projected, stroke, opts = prepare(path, view, sketch, tcps, opts) if prepared is None else read_on(*prepared, opts)
    return time_prepared(projected, stroke, opts)


def checked_time_keys(
    path: MotionPath, view: View, sketch: Sketch, *, tcps: float, options: Options | None = None, **keywords: Unpack[Keywords]
) -> tuple[Timing, SelfCheck]:
    """:func:`time_keys` under ``options`` (or their fields as keywords) and the timing's self-check
    (:func:`check_prepared`), over one prepared path and stroke."""
    projected, stroke, opts = prepare(path, view, sketch, tcps, options if options is not None else gather(keywords=keywords))
    timing = time_prepared(projected, stroke, opts)
    return timing, check_prepared(projected, stroke, timing, opts)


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
    check: SelfCheck | None = None  # the result's self-check: figures and doubts (usdretime.timing._check)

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
    match: MatchOptions | str | None = None,
    shaping: TimingOptions | None = None,
    acting: Acting | None = None,
    writing: Writing | None = None,
    **keywords: Unpack[Keywords],
) -> TimingPass:
    """Retime ``target``'s group on ``stage`` from ``sketch``; returns the pass, not yet saved.

    The options are one value per concern (usdretime.passes.options): ``match`` (a ``MatchOptions``, or just the
    matcher's name), ``shaping`` (range, snap, ease), ``acting`` (view, point, joint, start, end) and ``writing``
    (group, instances, progress, accept_doubtful); or their fields as keywords, as
    ``retime(stage, target, sketch, match="dp", threshold=0.1, fit=True)``.

    ``instances`` says what to do with prims inside instances (``skip``: they are listed in
    ``skipped``; ``prototype``: retimed at their prototype's source when it is in the stage's own
    layer stack, with a warning naming every instance that changes — usdretime.usd.instances);
    ``progress(total)`` is called with the number of samples to write and returns a ``(n) -> None`` to
    call as they are written (or None).

    ``view`` defaults to the sketch's own view, then ``front``. ``group`` defaults to the subtree
    of the target's highest animated ancestor. ``target`` may be ``PRIM.ATTR[i]`` and ``point`` a
    vertex of it (usdretime.usd.targets); ``joint`` a joint of a Skeleton target (usdretime.usd.skel; default:
    the one that travels farthest in the view); ``taps``, ``start`` and ``end`` as in :func:`time_keys`.

    The result checks itself (usdretime.timing._check): a doubtful one is refused with
    :class:`~usdretime.timing._check.DoubtfulResult` (one line: what looks wrong, what to try) unless
    ``accept_doubtful``, which keeps it with the doubt among the warnings; ``check`` on the pass holds the figures.
    """

    opts = gather(match, shaping, acting, writing, keywords)
    act, out = opts.acting, opts.writing
    root_id = stage.GetRootLayer().identifier
    check_stage(stage, root_id or "stage")
    tm = target_motion(stage, target, view=act.view, sketch_view=sketch.view, point=act.point, joint=act.joint)
    warnings: list[str] = list(tm.warnings)
    v, path = tm.view, tm.path
    timing, self_check = checked_time_keys(path, v, sketch, tcps=stage.GetTimeCodesPerSecond(), options=opts)
    if self_check.doubtful and not out.accept_doubtful:
        raise DoubtfulResult(self_check)
    warnings.extend(timing.warnings)
    if self_check.doubtful:
        warnings.append(written_anyway(self_check))
    roots = list(out.group) if out.group else ([tm.target.prim] if tm.target.attribute else default_group(stage, tm.target.prim))
    if not tm.target.attribute:  # an attribute's value does not depend on its ancestors' motion
        warnings.extend(group_warnings(stage, tm.target.prim, roots))
    attrs = collect(stage, roots, instances=out.instances)
    meta = shot_metadata(stage)
    old_range = shot_range(stage, timing.old_key_times, attrs.sampled)
    start, end = (float(timing.warp(x)) for x in old_range)
    record = PassRecord(
        created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        shot=root_id,
        target=path.prim,
        point=None if act.point is None else int(act.point),
        joint=tm.target.joint,
        group=tuple(attrs.roots),
        view=v.spec(),
        method=timing.method,
        match_reason=timing.reason,
        threshold=float(opts.match.threshold),
        fit=bool(opts.match.fit),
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
        options=dict(timing.shaping.to_record(), messages=list(timing.messages)) if timing.shaping else None,
    )
    layer = new_pass_layer(meta, record.to_data())
    tick = out.progress(attrs.samples) if out.progress is not None else None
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
