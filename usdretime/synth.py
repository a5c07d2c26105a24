"""A synthetic performer: traces a projected motion path with a known timing, like a hand with a pen.

Pure numpy, no pxr, so the tests, the built-in shots' sketches and the device simulators share one
performer. The pen at motion second ``s`` is where the path is at old stage time
``u = timing⁻¹(timing(times[0]) + s · tcps)``; sampling, shape changes and hand noise come on top::

    pen(s) = c + offset + scale · R(tilt) · (path(u(s)) − c) + wobble(s) + jitter(s)

with ``c`` the centre of the path's bounding box. Sketch time of motion second ``s`` is ``start + s``;
the pen rests ``lead_in`` seconds before moving and ``lead_out`` seconds after, so the first sample is
at ``start − lead_in`` and the last at ``start + duration + lead_out`` (both recorded exactly).
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence, TypedDict, Unpack

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.sketch import Sketch, make_sketch
from usdretime.timing import interp_rows
from usdretime.timing import TimeWarp

GENERATOR = "usdretime.synth.perform"
WOBBLE_BAND_HZ = (2.0, 4.0)  # hand wobble: slow drift of a drawing hand, not tremor
WOBBLE_PARTIALS = 5  # sinusoids per axis summed into the wobble
WOBBLE_FULL_SPEED = 0.5  # the wobble runs at full rate once the pen moves at this fraction of its mean speed
PRESSURE_RANGE = (0.3, 0.9)
EASE_GRID = 4001  # samples of an ease's speed profile per eased stretch (its progress is integrated on them)

RAMPS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "at once": lambda x: np.ones_like(x),
    "linear": lambda x: x,
    "cosine": lambda x: 0.5 - 0.5 * np.cos(np.pi * x),
    "smoothstep": lambda x: x * x * (3.0 - 2.0 * x),
    "minimum-jerk": lambda x: x**3 * (10.0 - 15.0 * x + 6.0 * x * x),
    "logistic": lambda x: _logistic(x),
}
"""How an animator's pen gathers speed from rest (x: 0 → 1 over the ramp; speed 0 → 1): the ease shapes. ``logistic``
is no power of time at its start (its speed grows exponentially from zero), a shape the onset fit's power law family
(``usdretime.timing._onset``) does not hold, to show the fit is not tuned to the other four."""

LOGISTIC_STEEPNESS = 10.0
"""The logistic ramp's steepness: its speed is a logistic of ``LOGISTIC_STEEPNESS · (x − ½)``, rescaled to run 0 → 1."""


def _logistic(x: np.ndarray) -> np.ndarray:
    """The logistic speed ramp (see LOGISTIC_STEEPNESS): 0 at x = 0, 1 at x = 1."""
    k = LOGISTIC_STEEPNESS

    def sig(u: np.ndarray | float) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-np.asarray(u, dtype=np.float64)))

    lo, hi = sig(-0.5 * k), sig(0.5 * k)
    return (sig(k * (np.asarray(x, dtype=np.float64) - 0.5)) - lo) / (hi - lo)


def timing_from_keys(old_key_times: Sequence[float] | np.ndarray, new_key_times: Sequence[float] | np.ndarray) -> TimeWarp:
    """The timing that sends each old key time to its new one: the ``TimeWarp`` through those pairs."""
    return TimeWarp(np.asarray(old_key_times, dtype=np.float64), np.asarray(new_key_times, dtype=np.float64))


@frozen_dataclass
class Ease:
    """Slow in and slow out, as animators act: the pen's speed ramps up from zero by ``start`` (a name in
    RAMPS) over the first ``fraction`` of the motion and down to zero by ``end`` over the last; with
    ``every_key`` each segment between two keys eases so (the keys keep their times, the speed between
    them changes). Applied to a performance (``perform(..., ease=)``), it moves the keys to :meth:`key_times`."""

    start: str = "at once"
    end: str = "at once"
    fraction: float = 0.25
    every_key: bool = False

    def __post_init__(self) -> None:
        for name in (self.start, self.end):
            if name not in RAMPS:
                raise ValueError(f"unknown ease {name!r}: one of {', '.join(RAMPS)}")
        if not 0.0 < self.fraction <= 0.5:
            raise ValueError("an ease's fraction must be in (0, 0.5]")

    def _progress(self) -> tuple[np.ndarray, np.ndarray]:
        """Progress (0 → 1) through one eased stretch at its fraction of time x (both on EASE_GRID samples)."""
        x = np.linspace(0.0, 1.0, EASE_GRID)
        v = np.ones_like(x)
        f = self.fraction
        a, b = x < f, x > 1.0 - f
        v[a] = RAMPS[self.start](x[a] / f)
        v[b] = RAMPS[self.end]((1.0 - x[b]) / f)
        p = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
        return x, p / p[-1]

    def _knots(self, new_keys: np.ndarray) -> np.ndarray:
        return new_keys if self.every_key else new_keys[[0, -1]]

    def key_times(self, new_keys: Sequence[float] | np.ndarray) -> np.ndarray:
        """When the eased pen really reaches each key the timing puts at ``new_keys`` (the truth to test against)."""
        new_keys = np.asarray(new_keys, dtype=np.float64)
        return self.real(new_keys, new_keys)

    def real(self, intended: np.ndarray, new_keys: np.ndarray) -> np.ndarray:
        """The real new time at which the pen is where the uneased timing puts it at ``intended`` (knots: ``new_keys``)."""
        return self._through(intended, new_keys, to_real=True)

    def intended(self, real: np.ndarray, new_keys: np.ndarray) -> np.ndarray:
        """Where the uneased timing is (its new time) when the eased pen is at real new time ``real``: the inverse
        of :meth:`real`. The pen is placed through this, per sample, so its speed ramps from zero smoothly; easing
        the timing at the path's dense samples instead left the pen moving at a constant speed across each dense
        step (on the built-in ball 0.1-0.2 s at 7 % of its cruise speed, from the first sample), an abrupt start."""
        return self._through(real, new_keys, to_real=False)

    def _through(self, times: np.ndarray, new_keys: np.ndarray, *, to_real: bool) -> np.ndarray:
        """``times`` through each eased stretch between knots: progress to real time (``to_real``) or back."""
        x, p = self._progress()
        knots = self._knots(np.asarray(new_keys, dtype=np.float64))
        times = np.asarray(times, dtype=np.float64)
        seg = np.clip(np.searchsorted(knots, times, side="right") - 1, 0, len(knots) - 2)
        lo, hi = knots[seg], knots[seg + 1]
        u = np.clip((times - lo) / (hi - lo), 0.0, 1.0)
        return lo + (hi - lo) * (np.interp(u, p, x) if to_real else np.interp(u, x, p))


def _timing_at(timing: Callable[[Any], Any], times: np.ndarray) -> np.ndarray:
    """Evaluate ``timing`` at every dense time, vectorized when the callable allows it."""
    try:
        out = np.asarray(timing(times), dtype=np.float64)
    except Exception:
        out = None
    if out is None or out.shape != times.shape:
        out = np.array([float(timing(float(t))) for t in times], dtype=np.float64)
    return out


def _describe_timing(timing: Callable[[Any], Any], times: np.ndarray, new: np.ndarray) -> dict[str, Any]:
    old_knots = getattr(timing, "old", None)
    new_knots = getattr(timing, "new", None)
    if old_knots is not None and new_knots is not None:
        return {"kind": type(timing).__name__, "old": np.asarray(old_knots).tolist(), "new": np.asarray(new_knots).tolist()}
    return {
        "kind": getattr(timing, "__qualname__", type(timing).__name__),
        "old": [float(times[0]), float(times[-1])],
        "new": [float(new[0]), float(new[-1])],
    }


@frozen_dataclass(eq=False)
class Pen:
    """The noise-free pen of a performance: where it is at motion second ``s`` (path units, view plane)."""

    times: np.ndarray  # (n,) old stage times of the dense path
    xy: np.ndarray  # (n, 2) the path in the view
    new: np.ndarray  # (n,) the timing at each dense time
    tcps: float

    @property
    def duration(self) -> float:
        """Seconds the pen takes from the path's start to its end."""
        return float((self.new[-1] - self.new[0]) / self.tcps)

    def old_time(self, s: float | np.ndarray) -> np.ndarray:
        """Old stage time the pen is tracing at motion second ``s`` (clamped to the path)."""
        return np.interp(self.new[0] + np.asarray(s, dtype=np.float64) * self.tcps, self.new, self.times)

    def __call__(self, s: float | np.ndarray) -> np.ndarray:
        """Pen position (…, 2) at motion second(s) ``s``: the path at ``old_time(s)``."""
        u = np.atleast_1d(self.old_time(s))
        return interp_rows(u, self.times, self.xy)


def pen(times: np.ndarray, xy: np.ndarray, timing: Callable[[Any], Any], *, tcps: float) -> Pen:
    """The noise-free pen that traces the path ``(times, xy)`` with ``timing`` (see the module doc)."""
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    xy = np.asarray(xy, dtype=np.float64)
    xy = xy.reshape(-1, 3 if xy.ndim == 2 and xy.shape[1] == 3 else 2)  # a 3D path (the 3d view) keeps z
    if times.shape[0] != xy.shape[0] or times.shape[0] < 2:
        raise ValueError("the path needs at least two samples, one time per (x, y) or (x, y, z)")
    if np.any(np.diff(times) <= 0):
        raise ValueError("the path's times must strictly increase")
    if not tcps > 0:
        raise ValueError("tcps must be positive")
    new = _timing_at(timing, times)
    if not np.all(np.isfinite(new)) or np.any(np.diff(new) <= 0):
        raise ValueError("the timing must be finite and strictly increasing over the path's times")
    for a in (times, xy, new):
        a.setflags(write=False)
    return Pen(times, xy, new, float(tcps))


def _smooth_noise(rng: np.random.Generator, t: np.ndarray, band: tuple[float, float], partials: int) -> np.ndarray:
    """Smooth band-limited noise at times ``t`` with unit RMS: a sum of random sinusoids in ``band`` Hz."""
    freq = rng.uniform(band[0], band[1], partials)
    phase = rng.uniform(0.0, 2.0 * np.pi, partials)
    amp = rng.uniform(0.5, 1.0, partials)
    amp = amp / np.sqrt(0.5 * np.sum(amp**2))  # RMS of the sum is 1
    return (amp[None, :] * np.sin(2.0 * np.pi * t[:, None] * freq[None, :] + phase[None, :])).sum(axis=1)


def _hand_clock(r: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """The clock the wobble runs on: real time while the pen moves, slowing with it, frozen at rest.

    A drawing hand's drift is an error of the stroke, not a tremor: where the pen rests (a hold, the
    lead-in) it stays put, so holds become true dwells.
    """
    step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    dt = np.diff(r)
    speed = np.divide(step, dt, out=np.zeros_like(step), where=dt > 0)
    moving = speed > 0
    ref = WOBBLE_FULL_SPEED * (speed[moving].mean() if moving.any() else 1.0)
    rate = np.clip(speed / ref, 0.0, 1.0)
    return np.concatenate([[0.0], np.cumsum(rate * dt)])


@frozen_dataclass(eq=False)
class Performance:
    """How the pen acts a timing (see :func:`perform`): its sample ``rate``; the drawing's ``scale``, ``offset`` and
    ``tilt_deg`` against the path; hand ``wobble`` and sensor ``jitter`` (RMS, as fractions of the drawn path's
    bounding-box diagonal); the ``seed``; the rests before and after the motion (``lead_in``, ``lead_out``); the sketch
    time the motion ``start``s at; an ``ease``; and the sketch's ``view`` and provenance ``info``."""

    rate: float = 120.0
    scale: float = 1.0
    offset: Sequence[float] = (0.0, 0.0)
    tilt_deg: float = 0.0
    wobble: float = 0.0
    jitter: float = 0.0
    seed: int = 0
    lead_in: float = 0.0
    lead_out: float = 0.0
    start: float | None = None
    ease: Ease | None = None
    view: Any = None
    info: Mapping[str, Any] | None = None


class PerformanceKeywords(TypedDict, total=False):
    """:class:`Performance`'s fields as plain keywords of :func:`perform`."""

    rate: float
    scale: float
    offset: Sequence[float]
    tilt_deg: float
    wobble: float
    jitter: float
    seed: int
    lead_in: float
    lead_out: float
    start: float | None
    ease: Ease | None
    view: Any
    info: Mapping[str, Any] | None


def perform(
    times: np.ndarray,
    xy: np.ndarray,
    timing: Callable[[Any], Any],
    *,
    tcps: float,
    performance: Performance | None = None,
    **keywords: Unpack[PerformanceKeywords],
) -> Sketch:
    """Act out ``timing`` along the projected path ``(times, xy)``: a seeded, time-stamped pen sketch, acted as
    ``performance`` says (or its fields given as keywords: ``perform(..., jitter=0.001, seed=3)``).

    Wobble is smooth 2–4 Hz drift of the stroke (it slows with the pen and stops while the pen rests, so holds
    stay dwells), jitter white sensor noise. ``start`` is the sketch time at which the pen begins to move (default
    ``lead_in``, so the recording starts at 0 s). ``ease`` slows the pen in and out (see :class:`Ease`; the keys
    are then reached at ``ease.key_times(new key times)``). ``info`` is merged into the provenance the sketch records.
    """
    if performance is not None and keywords:
        raise TypeError(f"{', '.join(sorted(keywords))}: given both as keyword(s) and in the Performance passed")
    pf = performance if performance is not None else Performance(**keywords)
    rate, scale, offset, tilt_deg, wobble, jitter = pf.rate, pf.scale, pf.offset, pf.tilt_deg, pf.wobble, pf.jitter
    seed, lead_in, lead_out, start, ease, view, info = pf.seed, pf.lead_in, pf.lead_out, pf.start, pf.ease, pf.view, pf.info
    if not rate > 0:
        raise ValueError("rate must be positive")
    if lead_in < 0 or lead_out < 0:
        raise ValueError("lead_in and lead_out must not be negative")
    p = pen(times, xy, timing, tcps=tcps)
    rng = np.random.default_rng(seed)
    dt = 1.0 / float(rate)
    total = float(lead_in) + p.duration + float(lead_out)
    phase = rng.uniform(0.05, 0.95) * dt
    ticks = phase + dt * np.arange(int(np.floor((total - phase) / dt)) + 1)
    ticks = ticks[(ticks > 0.0) & (ticks < total - 1e-9 * dt)]
    r = np.concatenate([[0.0], ticks, [total]])  # recording clock: pen down at 0, lifted at total
    s = np.clip(r - lead_in, 0.0, p.duration)
    if ease is not None:  # the eased pen is where the uneased one is at the intended time of each real instant
        knots = getattr(timing, "new", None)
        if knots is None:
            knots = _timing_at(timing, np.asarray(times, dtype=np.float64).reshape(-1)[[0, -1]])
        s = (ease.intended(p.new[0] + s * p.tcps, np.asarray(knots, dtype=np.float64)) - p.new[0]) / p.tcps
    base = p(s)

    lo, hi = p.xy.min(axis=0), p.xy.max(axis=0)
    centre = 0.5 * (lo + hi)
    diag = float(np.linalg.norm(hi - lo)) * abs(scale)
    dims = p.xy.shape[1]
    a = np.deg2rad(tilt_deg)
    rot = np.eye(dims)  # in 3D the tilt turns about z, in the x-y plane
    rot[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    shift = np.zeros(dims)
    shift[: len(offset)] = np.asarray(offset, dtype=np.float64)
    out = centre + shift + scale * (base - centre) @ rot.T
    if wobble:
        clock = _hand_clock(r, base)
        out = out + wobble * diag * np.column_stack(
            [_smooth_noise(rng, clock, WOBBLE_BAND_HZ, WOBBLE_PARTIALS) for _ in range(dims)]
        )
    if jitter:
        out = out + jitter * diag * rng.standard_normal(out.shape)
    lo_p, hi_p = PRESSURE_RANGE
    pressure = 0.5 * (lo_p + hi_p) + 0.5 * (hi_p - lo_p) * 0.6 * _smooth_noise(rng, r, (0.3, 1.2), 3) / np.sqrt(2)
    pressure = np.clip(pressure, lo_p, hi_p)

    t0 = float(lead_in) if start is None else float(start)
    stamps = (t0 - float(lead_in)) + r
    provenance: dict[str, Any] = {
        "generator": GENERATOR,
        "parameters": {
            "tcps": float(tcps),
            "rate": float(rate),
            "scale": float(scale),
            "offset": [float(v) for v in offset],
            "tilt_deg": float(tilt_deg),
            "wobble": float(wobble),
            "jitter": float(jitter),
            "seed": int(seed),
            "lead_in": float(lead_in),
            "lead_out": float(lead_out),
            "start": t0,
            "wobble_band_hz": list(WOBBLE_BAND_HZ),
            "wobble_full_speed": WOBBLE_FULL_SPEED,
        },
        "timing": _describe_timing(timing, p.times, p.new),
        "path": {"samples": int(p.times.shape[0]), "old_start": float(p.times[0]), "old_end": float(p.times[-1])},
    }
    if ease is not None:
        provenance["parameters"]["ease"] = {"start": ease.start, "end": ease.end, "fraction": ease.fraction, "every_key": ease.every_key}
    provenance.update(dict(info or {}))
    return make_sketch(
        stamps,
        out[:, 0],
        out[:, 1],
        pressure=pressure,
        down=np.ones_like(stamps),
        z=out[:, 2] if dims == 3 else None,
        view=view,
        info=provenance,
        source=GENERATOR,
    )


@frozen_dataclass(eq=False)
class Tapping:
    """How the pen taps a timing (see :func:`tap`): its sample ``rate``; each tap's ``hold`` (s) and its RMS
    ``spread`` against the beat (s); the ``seed``; the recording before the first tap and after the last
    (``lead_in``, ``lead_out``); the point the pen hovers ``at``; and the sketch's ``view`` and provenance ``info``."""

    rate: float = 120.0
    hold: float = 0.08
    spread: float = 0.0
    seed: int = 0
    lead_in: float = 0.5
    lead_out: float = 0.5
    at: Sequence[float] = (0.5, 0.5)
    view: Any = None
    info: Mapping[str, Any] | None = None


class TappingKeywords(TypedDict, total=False):
    """:class:`Tapping`'s fields as plain keywords of :func:`tap`."""

    rate: float
    hold: float
    spread: float
    seed: int
    lead_in: float
    lead_out: float
    at: Sequence[float]
    view: Any
    info: Mapping[str, Any] | None


def tap(
    feature_times: Sequence[float] | np.ndarray,
    timing: Callable[[Any], Any],
    *,
    tcps: float,
    tapping: Tapping | None = None,
    **keywords: Unpack[TappingKeywords],
) -> Sketch:
    """Tap out ``timing``: one pen-down of ``hold`` seconds at the new time of each old ``feature_times``, tapped
    as ``tapping`` says (or its fields given as keywords).

    ``spread`` is the RMS error (seconds) of a human tap against the beat; the pen hovers at ``at``
    between taps (``down`` 0) and the recording runs ``lead_in`` before the first tap and ``lead_out``
    after the last. Sketch time of the first feature is ``lead_in``.
    """
    if tapping is not None and keywords:
        raise TypeError(f"{', '.join(sorted(keywords))}: given both as keyword(s) and in the Tapping passed")
    tp = tapping if tapping is not None else Tapping(**keywords)
    rate, hold, spread, seed, lead_in, lead_out, at, view, info = (
        tp.rate, tp.hold, tp.spread, tp.seed, tp.lead_in, tp.lead_out, tp.at, tp.view, tp.info
    )
    if not rate > 0 or not hold > 0:
        raise ValueError("rate and hold must be positive")
    ft = np.asarray(feature_times, dtype=np.float64)
    new = _timing_at(timing, ft)
    if np.any(np.diff(new) <= 0):
        raise ValueError("the timing must put the features in strictly increasing order")
    rng = np.random.default_rng(seed)
    beats = float(lead_in) + (new - new[0]) / float(tcps)
    beats = beats + (spread * rng.standard_normal(len(beats)) if spread else 0.0)
    if np.any(np.diff(beats) <= hold):
        raise ValueError("taps would overlap: make hold or spread smaller")
    dt = 1.0 / float(rate)
    total = float(beats[-1] + hold + lead_out)
    stamps = rng.uniform(0.05, 0.95) * dt + dt * np.arange(int(total / dt))
    down = np.zeros_like(stamps)
    for b in beats.tolist():
        down[(stamps >= b) & (stamps < b + hold)] = 1.0
    x = np.full_like(stamps, float(at[0]))
    y = np.full_like(stamps, float(at[1]))
    provenance: dict[str, Any] = {
        "generator": "usdretime.synth.tap",
        "parameters": {"tcps": float(tcps), "rate": float(rate), "hold": float(hold), "spread": float(spread), "seed": int(seed)},
        "beats": beats.tolist(),
    }
    provenance.update(dict(info or {}))
    return make_sketch(stamps, x, y, pressure=0.6 * down, down=down, view=view, info=provenance, source="usdretime.synth.tap")
