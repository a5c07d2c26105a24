"""The public retime API: an open ``Usd.Stage`` and a sketch in, a timing pass (in memory) out.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from usdretime.errors import MatchError, PrimError, UsageError
from usdretime.timing.features import (
    DEFAULT_THRESHOLD,
    Correspondence,
    diagonal,
    find_features,
    match_peaks,
)
from usdretime.timing.mapping import feature_times, map_keys, smooth, smoothing_shift, smoothing_window, to_stage_times
from usdretime.usd.motion import MotionPath, motion_path
from usdretime.sketch import Sketch
from usdretime.usd.views import View, resolve_view
from usdretime.timing.warp import TimeWarp

METHODS = ("auto", "peaks", "dp")
"""Matchers: ``auto`` (dp when the features disagree, the sketch overruns or a peak drifts; otherwise both combined,
recorded as ``peaks+dp``), ``peaks``, ``dp``."""


@dataclass(frozen=True, eq=False)
class Timing:
    """The new timing of a target's keys, before anything is written: match, key times, warp."""

    correspondence: Correspondence
    old_key_times: np.ndarray
    new_key_times: np.ndarray
    key_seconds: np.ndarray
    warp: TimeWarp
    method: str
    threshold: float
    warnings: tuple[str, ...] = ()
    holds: tuple[tuple[int, int], ...] = ()
    reason: str = ""  # which matcher made the correspondence and why (auto's choice)
    options: dict[str, Any] = field(default_factory=dict)  # range/ripple/blend/snap/ease (usdretime.timing.shaping)
    messages: tuple[str, ...] = ()  # what the options did, for stdout (e.g. keys snap moved past a collision)
    inbetweens: np.ndarray | None = None  # --ease: old times whose values are added at their eased new times


def correspond(
    path_xy: np.ndarray,
    sketch_xy: np.ndarray,
    *,
    method: str = "peaks",
    threshold: float = DEFAULT_THRESHOLD,
    anchors: Sequence[int] = (),
) -> Correspondence:
    """Features of both curves put in correspondence by ``method`` (``anchors``: extra dense-path indices for dp)."""
    return choose_match(path_xy, sketch_xy, method=method, threshold=threshold, anchors=anchors).correspondence


def choose_match(
    path_xy: np.ndarray,
    sketch_xy: np.ndarray,
    *,
    method: str = "auto",
    threshold: float = DEFAULT_THRESHOLD,
    anchors: Sequence[int] = (),
    sketch_t: np.ndarray | None = None,
    sketch_raw: np.ndarray | None = None,
) -> Any:
    """:func:`correspond` with the matcher's reason, notes and sub-sample feature times (a ``usdretime.timing.matching.Choice``)."""
    from usdretime.timing.matching import choose

    if method not in METHODS:
        raise UsageError(f"unknown --match {method!r}; use one of {', '.join(METHODS)}")
    return choose(
        path_xy, sketch_xy, method=method, threshold=threshold, anchors=anchors, sketch_t=sketch_t, sketch_raw=sketch_raw
    )


def check_moves(path: MotionPath, path_xy: np.ndarray, view: View) -> None:
    """Refuse a target whose path has no extent in the view (nothing to trace)."""
    extent3 = path.extent
    extent2 = diagonal(path_xy)
    if extent2 <= 1e-9 * max(extent3, 1.0):
        others = [v for v in ("front", "side", "top") if v != view.name]
        hint = f"; try --view {others[0]} or {others[1]}" if len(others) == 2 else ""
        what = "does not move at all" if extent3 <= 1e-12 else f"does not move in the {view.name} view"
        raise PrimError(f"target {path.prim}: {what}{hint}")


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
    options: Any = None,
) -> Timing:
    """Match the sketch to the path in ``view`` and give every key its new stage time (no USD writes).

    ``taps``: True reads the sketch as taps (usdretime.timing.taps), False never, None when it looks like taps."""
    if options is not None and options.active():  # a usdretime.timing.shaping.TimingOptions: range, snap, ease
        from usdretime.timing.shaping import shaped_timing

        return shaped_timing(
            path, view, sketch, tcps=tcps, method=method, threshold=threshold, fit=fit,
            correspondence=correspondence, options=options, taps=taps,
        )
    if not (0 < threshold < 1):
        raise UsageError(f"--threshold {threshold:g} must lie between 0 and 1 (a fraction of each curve's size)")
    from usdretime.timing.taps import tap_timing
    from usdretime.usd.targets import sketch_points

    path_xy = view.project(path.positions)
    check_moves(path, path_xy, view)
    notes: tuple[str, ...] = ()
    tapped = None
    if correspondence is None:
        tapped = tap_timing(path_xy, path.times, path.key_index, sketch, threshold=threshold, taps=taps, view_name=view.name)
    if tapped is not None:
        corr, reason, timing = tapped.correspondence, tapped.reason, tapped.timing
    else:
        raw = sketch_points(sketch, view)  # (x, y), or (x, y, z) in the 3d view
        window = smoothing_window(sketch.t, raw)  # decided once: it costs a median over the sketch
        sk_xy = smooth(sketch.t, raw, window=window)
        if diagonal(raw) <= 0:  # the raw samples: smoothing a still pen leaves rounding noise
            raise MatchError("the sketch does not move; trace the motion, not a single point (or tap it, with a down column)")
        seconds = None
        if correspondence is not None:
            corr, reason = correspondence, f"the given ({correspondence.method}) correspondence"
        else:
            choice = choose_match(
                path_xy, sk_xy, method=method, threshold=threshold, anchors=path.key_index, sketch_t=sketch.t, sketch_raw=raw
            )
            corr, reason, notes, seconds = choice.correspondence, choice.reason, choice.notes, choice.seconds
        timing = map_keys(
            path_xy,
            path.key_index,
            np.array([f.index for f in corr.path]),
            sketch.t,
            sk_xy,
            np.array([f.index for f in corr.sketch]),
            key_times=path.key_times,
            feature_seconds=(
                feature_times(sketch.t, raw, list(corr.sketch), smoothing_shift(sketch.t, raw, window))
                if seconds is None
                else seconds
            ),
            raw_xy=raw,
            window=window,
            smoothed=True,
        )
    if fit and timing.seconds[-1] - timing.seconds[0] <= 0:
        raise MatchError("--fit: the sketch's keys all fall at one instant; sketch the whole motion")
    new = to_stage_times(timing.seconds, path.key_times, tcps, fit=fit)
    warp = TimeWarp(path.key_times, new)
    return Timing(
        correspondence=corr,
        old_key_times=path.key_times,
        new_key_times=new,
        key_seconds=timing.seconds,
        warp=warp,
        method=corr.method,
        threshold=threshold,
        warnings=tuple(notes) + tuple(timing.warnings),
        holds=timing.holds,
        reason=reason,
    )


@dataclass(frozen=True, eq=False)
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
    record: dict[str, Any] = field(default_factory=dict)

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
    ) -> tuple[Path, Path | None]:
        """Write the pass to ``path`` and, if ``root`` is given, a root layer ``[pass, shot]`` beside it."""
        from usdretime.usd.layers import check_writable, export_layer

        pass_path = Path(path)
        shot_path = Path(shot or self.shot) if (shot or self.shot) else None
        protected = [shot_path] if shot_path else []
        check_writable(pass_path, force, protected)
        root_path = Path(root) if root is not None else None
        if root_path is not None:
            if shot_path is None:
                raise UsageError("a root layer needs the shot's file: pass shot=...")
            check_writable(root_path, force, protected + [pass_path])
        if root_path is not None:  # the root is a stack (usdretime.passes.stack) whose pass 1 is this one
            from usdretime.passes import stack

            stack.start(root_path, shot_path, self, pass_path, force=force)
        else:
            export_layer(self.layer, pass_path)
        return pass_path, root_path


def _sketch_record(sketch: Sketch) -> dict[str, Any]:
    cols = {c: getattr(sketch, c) for c in sketch.columns()}
    rec: dict[str, Any] = {"columns": list(cols)}
    rec.update({c: np.asarray(v, dtype=np.float64) for c, v in cols.items()})
    if sketch.view is not None:
        rec["view"] = sketch.view if isinstance(sketch.view, str) else {"matrix": list(sketch.view["matrix"])}
    return rec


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
) -> TimingPass:
    """Retime ``target``'s group on ``stage`` from ``sketch``; returns the pass, not yet saved.

    ``instances`` says what to do with prims inside instances (``skip``: they are listed in
    ``skipped``; ``prototype``: retimed at their prototype's source when it is in the stage's own
    layer stack, with a warning naming every instance that changes — usdretime.usd.instances); ``progress(total)`` is called with the number of samples to write and returns
    a ``(n) -> None`` to call as they are written (or None).

    ``view`` defaults to the sketch's own view, then ``front``. ``group`` defaults to the subtree
    of the target's highest animated ancestor. ``target`` may be ``PRIM.ATTR[i]`` and ``point`` a
    vertex of it (usdretime.usd.targets); ``joint`` a joint of a Skeleton target (usdretime.usd.skel; default:
    the one that travels farthest in the view); ``taps`` as in :func:`time_keys`.
    """
    from usdretime.usd.group import collect, default_group, group_warnings
    from usdretime.usd.layers import new_pass_layer, write_warped
    from usdretime.usd.stage import check_stage, shot_metadata
    from usdretime.usd.targets import target_motion

    root_id = stage.GetRootLayer().identifier
    check_stage(stage, root_id or "stage")
    tm = target_motion(stage, target, view=view, sketch_view=sketch.view, point=point, joint=joint)
    warnings: list[str] = list(tm.warnings)
    v, path = tm.view, tm.path
    tcps = stage.GetTimeCodesPerSecond()
    timing = time_keys(
        path, v, sketch, tcps=tcps, method=match, threshold=threshold, fit=fit, correspondence=correspondence, taps=taps,
        options=options,
    )
    warnings.extend(timing.warnings)
    roots = list(group) if group else ([tm.target.prim] if tm.target.attribute else default_group(stage, tm.target.prim))
    if not tm.target.attribute:  # an attribute's value does not depend on its ancestors' motion
        warnings.extend(group_warnings(stage, tm.target.prim, roots))
    attrs = collect(stage, roots, instances=instances)
    meta = shot_metadata(stage)
    start = float(timing.warp(stage.GetStartTimeCode()))
    end = float(timing.warp(stage.GetEndTimeCode()))
    moved = int(np.sum(np.abs(timing.new_key_times - timing.old_key_times) > 1e-9))
    record = {
        "version": 1,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "shot": root_id,
        "target": path.prim,
        **({"point": int(point)} if point is not None else {}),
        **({"joint": tm.target.joint} if tm.target.joint is not None else {}),
        "group": list(attrs.roots),
        "view": v.spec(),
        "method": timing.method,
        "match_reason": timing.reason,
        "threshold": float(threshold),
        "fit": bool(fit),
        "features": timing.correspondence.to_dict(),
        "warp": timing.warp.to_dict(),
        "keys": {"old": timing.old_key_times, "new": timing.new_key_times, "moved": moved},
        "range": {"old": [stage.GetStartTimeCode(), stage.GetEndTimeCode()], "new": [start, end]},
        "sketch": _sketch_record(sketch),
    }
    if attrs.redirected:  # written at the prototype's source, not under the group (--instances prototype)
        record["prototype_sources"] = sorted({str(r.path) for r in attrs.redirected})
    if timing.options:
        record["options"] = dict(timing.options, messages=list(timing.messages))
    layer = new_pass_layer(meta, record)
    tick = progress(attrs.samples) if progress is not None else None
    n_attrs, n_samples = write_warped(
        layer, attrs.sampled, attrs.splined, timing.warp, progress=tick, redirects=attrs.redirected
    )
    if timing.inbetweens is not None:
        from usdretime.timing.ease import add_inbetweens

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
    )
