"""When the motion of a stroke starts and ends (its onset and offset), by fitting a model, not a speed threshold.

A performer may rest before moving and after stopping, start at once or ease in, stop at once or ease
out. A speed threshold reads a slow start as rest. Following the movement-onset literature (Botzer &
Karniel 2009: the first phase of a bell-shaped speed profile is a power of time; Staude 2001: the onset
is a change point of a model of the signal), the progress away from the rest position is fitted with a
rest-then-power-law model with a second term for the ease's bend

    progress(t) = C                                       for t <= t0
    progress(t) = C + A·(t - t0)**p + B·(t - t0)**(p+1)    for t >  t0      (p free: ~1 abrupt, 2–5 an ease)

over the stroke's first phase, progress measured from the mean of the whole rest (every sample before t0)
along the direction the pen leaves in, the rest level C fitted with the motion (a stroke that moves from its
first sample has no rest to average: taking its first sample as the rest put that sample's jitter into
every residual after it). The first phase ends where the pen is
FIRST_PHASE sensor-noise deviations from where it started: measured in noise, not in the stroke's size,
so it stays near the onset, where a power of time describes any ease, however long the ease is. The
offset is the same fit with time reversed. Pure numpy: least squares over a grid of t0 and p, A and B in
closed form (scipy.optimize alone costs a second to import).

Where a rest fits better than moving from the first sample, the start is read as the evidence says: a start at
once and an ease are the two readings of the same samples (a late onset of a low power fits as well as an early
onset of a high one), told apart by their likelihood under the pen's noise, each averaged over its powers and
candidate onsets; an ease's onset is then its most likely one. The end is read so only where its phase shows
nothing but the jitter (see ``fit_motion``); a start at once, and any other end, takes the latest onset the noise
allows.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from usdretime.frozen import frozen_dataclass
from usdretime.timing._curve import line_fit
from usdretime.timing._order import median  # np.median's value without the numpy.ma import
from usdretime.timing._rests import rounding_noise

FIRST_PHASE = 8.0
"""The first phase ends where the pen is this many sensor-noise deviations from its first sample; measured
on the built-in shots with cosine, smoothstep, minimum-jerk and linear eases (4: too few samples of motion
to fit, 12 and more: the ease bends away from a power of time and the onset lands early)."""

SLOW_FIRST_PHASE = 32.0
"""FIRST_PHASE for a slow move (``stroke.smoothing``: one its jitter nearly hides over 50 ms): 8 deviations of
0.5 px are 0.4 s of a camera move acted at its real speed, too little to tell a stop and a 0.3 s rest from a
soft ease to the last sample (the last keys 7 frames late on 2 of 12 seeds); 32 placed every end within 0.7
frame. Its eases are seconds long, so the longer phase stays inside them."""

PHASE_FIT = 2.0
"""A first phase longer than FIRST_PHASE whose best fit leaves more than this many times the noise's variance per
sample (its reduced chi-square), along the way the pen leaves or across it (``_misfit``), is halved, down to
FIRST_PHASE, and a phase that began longer and still strays across that way at FIRST_PHASE is fitted in every
coordinate: the model follows one direction's progress, and a phase over which the path turns (a swinging hand's,
acted slowly: SLOW_FIRST_PHASE spans seconds of it) is not described by it, so its rest absorbs the misfit. On the
30-60 s whole-body clips a phase the path turns in left 2-27 along and 4-205 across at 16-32 deviations, 3.5-13 across
at 8; one it does not turn in 0.6-1.6 both ways. A phase of FIRST_PHASE from the start is not refitted: there the
hand's wobble across the way it leaves looks the same as a turn (10.8 on the matching suite's wobbling attribute)."""

EXPONENT_STEP = 0.05
"""The step of EXPONENTS: a uniform grid, so tt**p for each p is one power and then one product per step."""

EXPONENTS = np.round(np.arange(0.75, 5.0001, EXPONENT_STEP), 2)
"""The powers tried, from how human movements and animators' eases leave rest. A hand's point-to-point move
follows a minimum-jerk profile (Flash & Hogan 1985): its position leaves rest as t³; a cosine or smoothstep ease
of position leaves it as t²; an ease that ramps the *speed* up by one of those (as a pen gathering speed into an
acted move does) moves as a power one higher: t³ for a cosine or smoothstep ramp of speed, t⁴ for a minimum-jerk
one, t² for a linear one; a start at once is t¹, and a flick (full speed within a sample, the pen already moving
when the sample is taken) reads below 1. So 0.75 to 4, and to 5 because an ease bends away from its leading power
within the first phase (the fit's second term, ``B·τ^(p+1)``, takes part of that bend, not all of it)."""

MIN_PHASE_SAMPLES = 6
"""Samples of motion fitted past where the first phase ends, so a fast, abrupt start still has some."""

MAX_PHASE_SAMPLES = 1024
"""A first phase of more samples is fitted on the means of equal runs of them (at most this many): the fit costs the
square of its samples, and a slow stroke's phase grows with the stroke (the ball acted over 200 s at a mouse's
1,000 samples a second: 95 s in these fits). The runs' means carry the same shape with less noise per point, so
the margin is taken in their noise; the onset found is then refined between two of them (``_refine``). No stroke
of the suites comes near (120 samples a second: an 8.5 s phase)."""

MIN_REST = 0.04
"""A rest shorter than this (seconds) is no rest: the stroke moves from its first sample and is not trimmed."""

AMBIGUOUS = 2.0
"""Onsets whose residual exceeds the best by less than this many squared noise deviations (per coordinate)
fit as well, and moving from the first sample is taken where it is one of them, else (at a start at once, at an
end) the latest; measured as
for FIRST_PHASE (0: rests read as soft eases and are timed, up to the whole rest; 4 and more: eases read as
rest, up to a frame). Their span is the edge's uncertainty (``Edge.span``)."""

MEDIAN_ABS_NORMAL = 0.6745
"""The median of |N(0, 1)|: a median absolute deviation over this is a standard deviation."""

REST_DRIFT = 4.0
"""A rest whose samples trend along the direction the pen leaves in by more than this many standard errors (of
a still pen's jitter) is not still: the motion may have begun anywhere in it (its span then reaches back to the
first sample). Over the accuracy matrix's rests (seeds 1-9) a still pen reached 2.8; the two 'rests' that were the
first 0.8 s of a slow ease under hand wobble on the lyrics (timed 19 frames late) reached 4.0 and 5.3."""


@frozen_dataclass
class Edge:
    """The fitted start (or end) of a stroke's motion: its time, the first sample at or after it (before it,
    for an end), the power of the ease (``power``: ~1 abrupt, 2–5 eased), whether a rest lies beyond it, and
    ``span``: the earliest and latest times the noise cannot tell from it (None: no fit, the stroke's own end)."""

    time: float
    index: int
    power: float
    rested: bool
    span: tuple[float, float] | None = None

    @property
    def uncertainty(self) -> float:
        """How far (seconds) the edge may lie from ``time`` for all the noise can tell: the span's width."""
        return 0.0 if self.span is None else self.span[1] - self.span[0]


@frozen_dataclass
class Motion:
    """Onset and offset of a stroke's motion (see the module docstring)."""

    onset: Edge
    offset: Edge


def noise_deviation(xy: np.ndarray) -> float:
    """The sensor noise of a stroke, one standard deviation over all its coordinates (from second differences)."""
    if len(xy) < 4:
        return 0.0
    d2 = xy[2:] - 2 * xy[1:-1] + xy[:-2]
    per_axis = median(np.abs(d2), axis=0) / (MEDIAN_ABS_NORMAL * np.sqrt(6.0))
    return float(np.linalg.norm(per_axis))


def _phase_end(xy: np.ndarray, reach: float) -> int:
    """Last index of the first phase: MIN_PHASE_SAMPLES past where the pen first gets ``reach`` from its first sample."""
    far = np.linalg.norm(xy - xy[0], axis=1) > reach
    first = int(np.argmax(far)) if far.any() else len(xy) - 1
    return min(first + MIN_PHASE_SAMPLES, len(xy) - 1)


BLOCK = 1_000_000
"""Candidate onsets are fitted in blocks of about this many (candidate, power, sample) cells (8 MB each array)."""


BLOCK_ONSETS = 24
"""At most this many candidate onsets per block (see ``_fit_candidates``)."""


Fit = tuple[float, float, float, np.ndarray]
"""One candidate onset's fit: its least residual, the onset, the power of that residual, and every power's residual."""


def _powers(tau: np.ndarray) -> np.ndarray:
    """``tau**p`` for every p in EXPONENTS, shape (C, P, m), for rows ``tau`` (C, m) >= 0.

    One ``**`` for the first power, then a product by ``tau**EXPONENT_STEP`` per step of the grid: ``**``
    for every power cost 36 ms per stroke end of the built-in lyrics, the products 3 ms (they drift from
    ``**`` by about 1e-14 relative, far below any residual compared).
    """
    out = np.empty((tau.shape[0], len(EXPONENTS), tau.shape[1]))
    out[:, 0] = tau ** EXPONENTS[0]
    step = tau**EXPONENT_STEP
    for j in range(1, len(EXPONENTS)):
        np.multiply(out[:, j - 1], step, out=out[:, j])
    return out


def _fit_many(tau: np.ndarray, y: np.ndarray, n_rest: np.ndarray, rest_ss: np.ndarray) -> np.ndarray:
    """Residual of ``y ≈ C + A·tau**p + B·tau**(p+1)``, shape (C, P), for each row of ``tau``, ``y``
    (C, m) and every p in EXPONENTS, in closed form, with ``n_rest`` rest samples at level C (their progress's
    sum 0 and sum of squares ``rest_ss``, per row) before the onset. The rest level C is fitted with the motion,
    not taken from the rest alone: a stroke that moves from its first sample has no rest to average, and its first
    sample's own jitter would shift every residual after it. A row's samples with ``tau`` = 0 and ``y`` = 0 take
    no part (they are counted in ``n_rest``), so rows of different onsets fit in one array.

    ``y`` (C, m) is progress along the way the pen leaves, and A > 0 (it leaves its rest that way); ``y`` (C, m, D)
    is the pen's offset from its rest, C, A and B vectors of D coordinates, in any direction, and the residual
    their sum (the pen's path turns within the phase, see ``fit_onset``)."""
    up = _powers(tau)
    uq = up * tau[:, None, :]
    moving = (tau > 0).sum(axis=1).astype(np.float64)
    s00 = (n_rest + moving)[:, None] * np.ones(up.shape[1])
    s01, s02 = up.sum(axis=2), uq.sum(axis=2)
    s11 = np.einsum("cpm,cpm->cp", up, up)
    s12 = np.einsum("cpm,cpm->cp", up, uq)
    s22 = np.einsum("cpm,cpm->cp", uq, uq)
    vector = y.ndim == 3
    if vector:  # one column of right-hand sides per coordinate, the sums over coordinates at the end
        s00, s01, s02, s11, s12, s22 = (v[:, :, None] for v in (s00, s01, s02, s11, s12, s22))
        b0 = np.broadcast_to(y.sum(axis=1)[:, None, :], s11.shape[:2] + y.shape[2:])
        b1, b2 = np.einsum("cpm,cmd->cpd", up, y), np.einsum("cpm,cmd->cpd", uq, y)
        yy = (np.einsum("cmd,cmd->c", y, y) + rest_ss)[:, None]
    else:
        b0 = np.broadcast_to(y.sum(axis=1)[:, None], s11.shape)
        b1, b2 = np.einsum("cpm,cm->cp", up, y), np.einsum("cpm,cm->cp", uq, y)
        yy = (np.einsum("cm,cm->c", y, y) + rest_ss)[:, None]
    # three terms by Cramer's rule (small systems, one per row and power: a batched solve would raise on the
    # singular ones instead of marking them)
    m00, m01, m02 = s11 * s22 - s12 * s12, s02 * s12 - s01 * s22, s01 * s12 - s02 * s11
    m11, m12, m22 = s00 * s22 - s02 * s02, s01 * s02 - s00 * s12, s00 * s11 - s01 * s01
    det = s00 * m00 + s01 * m01 + s02 * m02
    ok = det > 1e-12 * s00 * s11 * s22
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(ok, (m00 * b0 + m01 * b1 + m02 * b2) / det, 0.0)
        a = np.where(ok, (m01 * b0 + m11 * b1 + m12 * b2) / det, 0.0)
        b = np.where(ok, (m02 * b0 + m12 * b1 + m22 * b2) / det, 0.0)
        # the two-term fit does not leave the rest (along its way): the power alone (A >= 0 along it)
        one = ~ok if vector else ~ok | (a <= 0)
        det2 = s00 * s11 - s01 * s01
        ok2 = det2 > 1e-12 * s00 * s11
        a1 = np.where(ok2, (s00 * b1 - s01 * b0) / det2, 0.0)
        c1 = np.where(ok2, (s11 * b0 - s01 * b1) / det2, 0.0)
        flat = ~ok2 if vector else ~ok2 | (a1 <= 0)  # not even the power leaves it: the rest level alone
        a1 = np.where(flat, 0.0, a1)
        c1 = np.where(flat, b0 / s00, c1)
    a, b, c = np.where(one, a1, a), np.where(one, 0.0, b), np.where(one, c1, c)
    # at the least-squares optimum the residual is |y|² − θ·(b0, b1, b2): no (C, P, m) array of residuals is formed
    fitted = c * b0 + a * b1 + b * b2
    return np.maximum(yy - (fitted.sum(axis=2) if vector else fitted), 0.0)


def _log_mean(a: np.ndarray, axis: int | None = None) -> np.ndarray:
    """log of the mean of exp(a) along ``axis``, without overflow (a likelihood averaged over powers or candidates)."""
    top = a.max(axis=axis, keepdims=True)
    return np.squeeze(top + np.log(np.exp(a - top).mean(axis=axis, keepdims=True)), axis=axis)


EASED_FROM = 1.5
"""Powers above this read as an ease, at or below it as a start at once (t¹; a flick below 1, a pen reaching its
speed within a frame or two up to 1.5): the two readings ``_eased_fit`` weighs, between them every power fitted."""

EASE_POWERS = (2.0, 4.0)
"""The powers an ease's onset is placed by: how human eases leave rest. A cosine or smoothstep ease of position
leaves as t², a minimum-jerk one (Flash & Hogan 1985) as t³, a pen ramping its speed up by one of them a power higher
(t² for a linear ramp of speed, t³ for a cosine or smoothstep one, t⁴ for a minimum-jerk one)."""

EASE_EVIDENCE = 1.0
"""How much likelier (natural log of the ratio) an ease must be than a start at once to be read: the ease's powers bend
the curve away from its rest more freely, so it is read on positive evidence (a Bayes factor above e, Kass & Raftery
1995), else the start at once stands. Over the accuracy matrix (seeds 1-3 and 101-112), at 0 one abrupt start after a
rest (the ball's, easing out) was read as an ease and placed 1.3 frames early, and the lyrics' abrupt starts moved
from 0.26 to 0.47 frame off on average; at 1 no abrupt start moves by more than 0.05 frame on average, and an ease
after a rest lands 0.5-1.5 frames nearer than the latest onset the noise allows."""

_READ_EASED = EXPONENTS > EASED_FROM + 1e-9
_PLACE_EASED = (EXPONENTS >= EASE_POWERS[0] - 1e-9) & (EXPONENTS <= EASE_POWERS[1] + 1e-9)


def _ease_likelihood(resid: np.ndarray, scale: float) -> np.ndarray:
    """Each row's log likelihood (up to a shared constant) averaged over EASE_POWERS: where an ease most likely starts."""
    return _log_mean(-0.5 * (resid[:, _PLACE_EASED] - resid.min()) / scale, axis=1)


def _eased_fit(resid: np.ndarray, scale: float) -> int | None:
    """Which row (candidate onset) an ease makes most likely, where the two readings of the samples, a start at once
    (powers up to EASED_FROM) and an ease (above), are told apart by their likelihood, each averaged over its powers
    and candidates; None unless the ease is EASE_EVIDENCE likelier. The ease's onset is the candidate whose likelihood
    averaged over EASE_POWERS is highest. ``resid``: (rows, P) residuals; ``scale``: the noise variance (``_noise_scale``)."""
    if not scale > 0:  # a noiseless stroke: nothing to weigh the readings by, and a kink fits it exactly
        return None
    z = -0.5 * (resid - resid.min()) / scale
    quick, eased = _log_mean(z[:, ~_READ_EASED], axis=1), _log_mean(z[:, _READ_EASED], axis=1)
    if float(_log_mean(eased)) <= float(_log_mean(quick)) + EASE_EVIDENCE:
        return None
    return int(np.argmax(_ease_likelihood(resid, scale)))


@frozen_dataclass(eq=False)
class _Phase:
    """A first phase as the fits read it: its times and samples (run means past MAX_PHASE_SAMPLES), their running
    sums, the noise variance per coordinate, and whether it is fitted in every coordinate (``turning``, see
    ``_fit_many``) or along the way the pen leaves."""

    t: np.ndarray
    xy: np.ndarray
    cum: np.ndarray
    variance: float
    turning: bool = False

    def leaving(self, c: float) -> tuple[int, np.ndarray, np.ndarray | None]:
        """For onset ``c``: how many samples rest before it, their mean (the rest position; the first sample where
        none do), and the unit way from there to the phase's last sample (None where that is the rest itself)."""
        k = int(np.searchsorted(self.t, c, side="right"))
        rest = self.cum[k - 1] / k if k > 0 else self.xy[0]
        d = self.xy[-1] - rest
        norm = float(np.linalg.norm(d))
        return k, rest, (d / norm if norm > 0 else None)


def _noise_scale(ph: _Phase, c: float, p: float) -> float:
    """The variance of the fit's residuals as the hand makes them, for the likelihood: ``variance`` (the jitter's,
    per coordinate) times the reduced chi-square of the fit at onset ``c`` and power ``p`` (a wobble adds to the
    jitter) and times (1 + rho) / (1 - rho), rho the residuals' lag-one correlation (a wobble spans samples, so
    fewer of them are independent); each factor at least 1. With ``turning``, of the fit in every coordinate."""
    tt, pts, variance = ph.t, ph.xy, ph.variance
    k, rest, way = ph.leaving(c)
    m = len(tt)
    if way is None or m - k < 3 or variance <= 0:
        return variance
    y = (pts - rest) if ph.turning else ((pts - rest) @ way)[:, None]
    tau = np.clip(tt - c, 0.0, None)
    x = np.column_stack([np.ones(m), tau**p, tau ** (p + 1)])
    r = y - x @ np.linalg.lstsq(x, y, rcond=None)[0]
    rr = float(np.sum(r * r))
    if rr <= 0:
        return variance
    chi2 = rr / (y.shape[1] * max(m - 4, 1)) / variance
    rho = min(max(float(np.sum(r[1:] * r[:-1])) / rr, 0.0), 0.9)
    return variance * max(chi2, 1.0) * (1.0 + rho) / (1.0 - rho)


REFINE_STEPS = 16
"""The chosen onset is refined to this fraction of the step between its two samples (candidates are midpoints)."""


def _refine(ph: _Phase, c: float, p: float, scale: float | None = None) -> tuple[float, float]:
    """The best onset between the two samples around candidate ``c`` (the rest the same samples), and its power: the
    least residual, or with ``scale`` (an ease's noise variance, see ``_eased_fit``) the most likely ease; in every
    coordinate on a phase so fitted (``_Phase.turning``)."""
    tt, pts = ph.t, ph.xy
    k, rest, way = ph.leaving(c)
    if k == 0 or k >= len(tt) - 2 or way is None:
        return c, p
    prog = pts - rest if ph.turning else (pts - rest) @ way
    xs = np.linspace(tt[k - 1], tt[k], REFINE_STEPS + 1)[1:-1]
    rows = np.ones(len(xs))
    resid = _fit_many(
        tt[None, k:] - xs[:, None],
        np.broadcast_to(prog[k:], (len(xs),) + prog[k:].shape),
        k * rows,
        float(np.sum(prog[:k] * prog[:k])) * rows,
    )
    if scale is not None:  # the most likely onset of an ease (``_eased_fit``)
        at = int(np.argmax(_ease_likelihood(resid, scale)))
        return float(xs[at]), float(EXPONENTS[_PLACE_EASED][int(np.argmin(resid[at, _PLACE_EASED]))])
    i, j = np.unravel_index(int(np.argmin(resid)), resid.shape)  # the first of equal fits, as a loop over xs would keep
    return float(xs[i]), float(EXPONENTS[j])


def _across(ph: _Phase, c: float) -> float:
    """The reduced chi-square of the samples across the way the pen leaves (from its rest before onset ``c`` to the
    phase's last sample): about 1 where the phase's path is straight, so only the noise strays from that line."""
    pts, variance = ph.xy, ph.variance
    _, rest, way = ph.leaving(c)
    if way is None or variance <= 0 or pts.shape[1] < 2:
        return 0.0
    off = pts - rest
    along = off @ way
    return float(np.sum(off * off) - along @ along) / ((pts.shape[1] - 1) * len(ph.t) * variance)


def _alike(fits: list[Fit], margin: float) -> list[Fit]:
    """The fits the noise cannot tell from the best: residual within ``margin`` of the least, in candidate order."""
    least = min(f[0] for f in fits)
    return [f for f in fits if f[0] <= least + margin]


def _fit_candidates(ph: _Phase, cands: np.ndarray) -> list[Fit]:
    """(residual, onset, power, residuals) of the best power for each candidate onset that leaves its rest, with the
    residual of every power in EXPONENTS.

    For candidate c, samples 0..k-1 are the rest (their mean the rest position, their squared progress part of
    the residual) and progress is measured from there towards the phase's last sample (with ``turning``, the pen's
    offset from there in every coordinate, see ``_fit_many``). The candidates are fitted together in blocks (one
    array per block, not a numpy call per candidate and power).
    """
    tt, pts, cum, turning = ph.t, ph.xy, ph.cum, ph.turning
    m = len(tt)
    ks = np.searchsorted(tt, cands, side="right")
    rest = np.where((ks > 0)[:, None], cum[np.maximum(ks - 1, 0)] / np.maximum(ks, 1)[:, None], pts[0])
    d = pts[-1] - rest
    norm = np.linalg.norm(d, axis=1)
    keep = (norm > 0) & (m - ks >= 3)
    cands, ks, rest, u = cands[keep], ks[keep], rest[keep], d[keep] / norm[keep, None]
    fits: list[Fit] = []
    # small blocks of neighbouring onsets: each block's arrays start at its earliest onset's first moving
    # sample, so the rest before it is not carried as zeros (on a 2 s rest that halved the work)
    per = max(1, min(BLOCK_ONSETS, BLOCK // (len(EXPONENTS) * m)))
    for lo in range(0, len(cands), per):
        c, k = cands[lo : lo + per], ks[lo : lo + per]
        off = pts[None, :, :] - rest[lo : lo + per, None, :]
        moving = np.arange(m)[None, :] >= k[:, None]
        k0 = int(k.min())
        tau = np.where(moving, tt[None, :] - c[:, None], 0.0)[:, k0:]
        if turning:
            still = np.where(moving[:, :, None], 0.0, off)
            y = np.where(moving[:, :, None], off, 0.0)[:, k0:]
            rest_ss = np.einsum("cmd,cmd->c", still, still)
        else:
            prog = np.einsum("cmk,ck->cm", off, u[lo : lo + per])
            still = np.where(moving, 0.0, prog)
            y, rest_ss = np.where(moving, prog, 0.0)[:, k0:], np.einsum("cm,cm->c", still, still)
        resid = _fit_many(tau, y, k.astype(np.float64), rest_ss)
        j = np.argmin(resid, axis=1)
        total = resid[np.arange(len(c)), j]
        fits.extend(zip(total.tolist(), c.tolist(), EXPONENTS[j].tolist(), resid))
    return fits


STRIDE = 4
"""Candidate onsets are first fitted every STRIDE-th; then every candidate within STRIDE of a coarse fit that comes
within twice the noise margin of the best coarse fit (see ``_fit_coarse_to_fine``)."""


def _fit_coarse_to_fine(ph: _Phase, cands: np.ndarray, margin: float) -> list[Fit]:
    """``_fit_candidates`` over the candidates that can matter: every STRIDE-th, the first, the last 2·STRIDE, and
    all those near a coarse fit within 2·margin of the best coarse fit (a residual changes by about a sample's
    worth from one candidate to the next, so the best and the latest within the margin lie among them). The
    onset and offset are the same as fitting every candidate (a test checks it on seeded strokes). On the built-in
    lyrics, whose sketch rests 2 s after the motion, ``fit_motion`` took 42 ms fitting every candidate, 20 ms so."""
    k = len(cands)
    if k <= 16 * STRIDE:  # few candidates: one pass costs less than two
        return _fit_candidates(ph, cands)
    first = np.unique(np.concatenate([np.arange(0, k, STRIDE), np.arange(k - 2 * STRIDE, k)]))  # the first is 0
    got = _fit_candidates(ph, cands[first])
    if not got:
        return []

    def at(fits: list[Fit]) -> dict[int, Fit]:
        # each fit by its candidate's index (the candidates ascend, and a fit carries its candidate's own value)
        return dict(zip(np.searchsorted(cands, [f[1] for f in fits]).tolist(), fits))

    by_i = at(got)
    least = min(f[0] for f in got)
    want = np.zeros(k, dtype=bool)
    for i, f in by_i.items():
        if f[0] <= least + 2.0 * margin:
            want[max(0, i - STRIDE) : i + STRIDE + 1] = True
    want[first] = False
    if want.any():
        by_i.update(at(_fit_candidates(ph, cands[want])))
    return [by_i[i] for i in sorted(by_i)]


def fit_onset(
    t: np.ndarray,
    xy: np.ndarray,
    noise: float | None = None,
    first_phase: float = FIRST_PHASE,
    *,
    held: bool = False,
    weigh_ease: bool | None = True,
) -> Edge:
    """The onset of motion in a stroke ``(t, xy)``: rest, then progress growing as a power of time.

    ``noise`` is the stroke's sensor noise (:func:`noise_deviation` by default). Each candidate onset t0
    lies between two samples' times; the rest position is the mean of the samples up to t0, progress is
    measured along the direction from there to the end of the first phase. Where moving from the first sample
    fits as well as any rest (within AMBIGUOUS), it is taken. Else, with ``weigh_ease`` (None: only where the phase
    shows nothing but the jitter, ``_quiet``), an ease and a start at once are weighed by their likelihood
    (``_eased_fit``) and an ease takes its most likely onset; a start at once, or any onset not weighed, the latest the
    noise allows. With ``held`` the path holds at this end (``usdretime.timing._ends``):
    the stillness is the hold, and it ends at the latest onset the noise allows (the pen is at the hold's place
    until then), or, where moving from the first sample fits as well, at the best-fitting onset at least MIN_REST in.
    A phase longer than FIRST_PHASE the model does not describe is halved, and a path still turning across the way
    the pen leaves there is fitted in every coordinate (``_phase_fits``).
    """
    t = np.asarray(t, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64)
    n = len(t)
    if n < 2 * MIN_PHASE_SAMPLES:
        return Edge(float(t[0]) if n else 0.0, 0, 1.0, False)
    if noise is None:
        noise = noise_deviation(xy)
    size = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0)))
    if size <= 0:
        return Edge(float(t[0]), 0, 1.0, False)
    # a noiseless stroke still needs a phase of some length: a thousandth of its size
    ph, cands, fits = _phase_fits(t, xy, noise, first_phase, 1e-3 * size)
    if not fits:
        return Edge(float(t[0]), 0, 1.0, False)
    alike = _alike(fits, AMBIGUOUS * ph.variance)
    latest = alike[-1][1]
    t0 = float(t[0])
    if alike[0][1] != cands[0]:
        # a rest fits better than moving from the first sample: the latest onset alike, or an ease's most likely one
        c, p, scale = alike[-1][1], alike[-1][2], None
        if not held and (weigh_ease or (weigh_ease is None and _quiet(ph, fits))):
            best = min(fits, key=lambda f: f[0])
            scale = _noise_scale(ph, best[1], best[2])
            eased = _eased_fit(np.array([f[3] for f in fits]), scale)
            if eased is None:
                scale = None  # a start at once: the latest onset alike, as the pen leaves at once
            else:
                c, p = fits[eased][1], fits[eased][2]
        c, p = _refine(ph, c, p, scale)
        if c - t0 >= MIN_REST:
            index = int(np.clip(np.searchsorted(t, c, side="left"), 0, n - 1))
            drifts = _drifts(t[:index], xy[:index], xy[min(index + MIN_PHASE_SAMPLES, n - 1)], noise)
            earliest = t0 if drifts else max(alike[0][1], t0)
            return Edge(float(c), index, p, True, (min(earliest, c), max(latest, c)))
    if held:
        return _held_rest(t, ph, cands) or Edge(t0, 0, alike[0][2], False, (t0, max(latest, t0)))
    # moving from the first sample fits as well as any rest
    return Edge(t0, 0, alike[0][2], False, (t0, max(latest, t0)))


def _phase_fits(t: np.ndarray, xy: np.ndarray, noise: float, first_phase: float, least: float) -> tuple[_Phase, np.ndarray, list[Fit]]:
    """The first phase (``first_phase`` noise deviations, at least ``least`` long), its candidate onsets and their fits.
    A phase longer than FIRST_PHASE whose best fit strays beyond PHASE_FIT (``_misfit``) is halved, down to FIRST_PHASE:
    the path turns within it, where one direction's power of time cannot follow it; if the phase still strays across
    the way the pen leaves, every coordinate is fitted (a phase of FIRST_PHASE from the start is not: see PHASE_FIT)."""
    phase = first_phase
    while True:
        tt, pts, fit_noise = _first_phase(t, xy, noise, max(phase * noise, least))
        # candidate onsets: half a step before the first sample (moving from the start) to three samples before the end
        dt, last = float(median(np.diff(tt))), max(1, len(tt) - 4)
        cands = np.concatenate([[tt[0] - 0.5 * dt], 0.5 * (tt[:last] + tt[1 : last + 1])])
        ph = _Phase(tt, pts, np.cumsum(pts, axis=0), fit_noise**2 / xy.shape[1])
        fits = _fit_coarse_to_fine(ph, cands, AMBIGUOUS * ph.variance)
        if not fits:
            return ph, cands, fits
        along, across = _misfit(ph, fits)
        if phase > FIRST_PHASE and max(along, across) > PHASE_FIT:
            phase = max(FIRST_PHASE, 0.5 * phase)
            continue
        if first_phase > FIRST_PHASE and across > PHASE_FIT:
            ph = replace(ph, turning=True)
            fits = _fit_coarse_to_fine(ph, cands, AMBIGUOUS * ph.variance)
        return ph, cands, fits


def _quiet(ph: _Phase, fits: list[Fit]) -> bool:
    """Whether the phase's best fit leaves nothing but the jitter, along the way the pen leaves and across it: each
    reduced chi-square within one standard deviation of 1 for its degrees of freedom (no wobble to read as an ease)."""
    along, across = _misfit(ph, fits)
    m, dims = len(ph.t), ph.xy.shape[1]
    return along <= 1.0 + np.sqrt(2.0 / max(m - 4, 1)) and (dims < 2 or across <= 1.0 + np.sqrt(2.0 / ((dims - 1) * m)))


def _first_phase(t: np.ndarray, xy: np.ndarray, noise: float, reach: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The first phase's times, samples and noise (``_phase_end``): past MAX_PHASE_SAMPLES, the means of equal runs of
    samples (the last samples short of a whole run left out) and the noise of such a mean."""
    m = _phase_end(xy, reach) + 1
    if m <= MAX_PHASE_SAMPLES:
        return t[:m], xy[:m], noise
    run = -(-m // MAX_PHASE_SAMPLES)
    whole = m // run * run
    return t[:whole].reshape(-1, run).mean(axis=1), xy[:whole].reshape(-1, run, xy.shape[1]).mean(axis=1), noise / np.sqrt(run)


def _misfit(ph: _Phase, fits: list[Fit]) -> tuple[float, float]:
    """The best fit's reduced chi-square along the way the pen leaves, and the samples' across it (``_across``):
    about 1 each where the model describes the phase (0 along for a noiseless stroke: no misfit to weigh)."""
    best = min(fits, key=lambda f: f[0])
    along = best[0] / (max(len(ph.t) - 4, 1) * ph.variance) if ph.variance > 0 else 0.0
    return along, _across(ph, best[1])


def _held_rest(t: np.ndarray, ph: _Phase, cands: np.ndarray) -> Edge | None:
    """The best-fitting onset at least MIN_REST after the first sample, over every candidate (the best one that rests
    may lie far from the best overall), as the end of a hold's stillness; None where no candidate rests so long."""
    fits = _fit_candidates(ph, cands)
    resting = [f for f in fits if f[1] - float(t[0]) >= MIN_REST]
    if not resting:
        return None
    alike = _alike(fits, AMBIGUOUS * ph.variance)
    _, c, p, _ = min(resting, key=lambda f: f[0])
    c, p = _refine(ph, c, p)
    index = int(np.clip(np.searchsorted(t, c, side="left"), 0, len(t) - 1))
    return Edge(float(c), index, p, True, (min(max(alike[0][1], float(t[0])), c), max(alike[-1][1], c)))


def _drifts(t: np.ndarray, rest: np.ndarray, towards: np.ndarray, noise: float) -> bool:
    """Whether the samples of a rest trend towards (or away from) ``towards`` beyond REST_DRIFT standard errors
    of a least-squares slope through a still pen's jitter (``noise`` over all coordinates)."""
    if len(t) < 8 or noise <= 0:
        return False
    mid = rest.mean(axis=0)
    way = towards - mid
    norm = float(np.linalg.norm(way))
    if norm <= 0:
        return False
    progress = (rest - mid) @ (way / norm)
    dt = t - t.mean()
    slope = float(line_fit(t, progress[:, None])[0, 0])  # 0 where the times do not spread
    return abs(slope) * np.sqrt(float(dt @ dt)) / (noise / np.sqrt(rest.shape[1])) > REST_DRIFT


def stroke_noise(xy: np.ndarray, rounding: float | None = None) -> float:
    """The noise the end fits read: the sensor's (``noise_deviation``), or in whole pixels the rounding
    (``rests.rounding_noise``, or ``rounding`` where the caller has it already), whichever is larger."""
    return max(noise_deviation(xy), rounding_noise(xy) if rounding is None else rounding)


def fit_start(t: np.ndarray, xy: np.ndarray, noise: float, first_phase: float = FIRST_PHASE, *, held: bool = False) -> Edge:
    """Where the motion of ``(t, xy)`` starts (``fit_onset``, weighing an ease after a rest; see :func:`fit_motion`)."""
    return fit_onset(t, xy, noise, first_phase, held=held)


def fit_end(t: np.ndarray, xy: np.ndarray, noise: float, first_phase: float = FIRST_PHASE, *, held: bool = False) -> Edge:
    """Where the motion of ``(t, xy)`` ends: the onset of the stroke played backwards, its sample the last at or before
    it, an ease weighed only where the end's phase is quiet (see :func:`fit_motion`)."""
    back = fit_onset(-t[::-1], xy[::-1], noise, first_phase, held=held, weigh_ease=None)
    span = None if back.span is None else (-back.span[1], -back.span[0])
    return Edge(-back.time, len(t) - 1 - back.index, back.power, back.rested, span)


def ordered(onset: Edge, offset: Edge) -> bool:
    """Whether the motion ends after it starts, by time and by sample (else the stroke is too short for two fits)."""
    return offset.time > onset.time and offset.index > onset.index


def fit_motion(t: np.ndarray, xy: np.ndarray, first_phase: float = FIRST_PHASE, rounding: float | None = None) -> Motion:
    """Onset and offset of a stroke's motion (:func:`fit_start`, :func:`fit_end`). ``first_phase``: how many noise
    deviations of motion are fitted at each end (FIRST_PHASE; SLOW_FIRST_PHASE for a slow move); ``rounding``: the
    stroke's ``rests.rounding_noise``, when the caller has it already.

    At either end, where the noise cannot tell a rest from the slow edge of an ease, the ease is taken (the stroke
    moves from its first sample, to its last): a cubic or quartic ease stays within a jitter deviation of its rest
    pose for its first (last) frames, 2.4-3.2 frames of a minimum-jerk ease on the built-in ball, and the latest
    onset the noise allowed trimmed the ball's eases from the first sample by 2.5 frames on average (up to 3.8)
    and the lyrics' 2 s ease by 4.5 (up to 7.4; seeds 1-6 of the accuracy matrix's performer). A real rest
    before an abrupt start still fits far better than moving from the first sample, so it stays a rest.

    After a rest, the start weighs an ease against a start at once (``_eased_fit``); the end does so only where its
    phase's fit leaves nothing but the jitter along the way the pen arrives and across it (``_quiet``), and elsewhere
    takes the latest onset the noise allows (its earliest offset): a hand's wobble into a stop at once reads as an ease
    (the matching suite's wobbling hand, ten times its jitter, stops at once on an attribute's last key, and weighing
    the ease there put its keys 0.28-0.37 frame off on average where the latest onset leaves them 0.07 off; its phase
    strays 10.8 times the jitter's variance across). Over the accuracy matrix's ends that ease out then rest, weighing
    the quiet ones brought the last key from 1.5-1.8 frames off on average to 0.9-1.6 (ball) and 0.9-1.4 (character),
    and moved the lyrics' end from 0.13-0.19 to 0.17-0.37 frame off in 4 of its 12 cells.
    """
    t = np.asarray(t, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64)
    noise = stroke_noise(xy, rounding)
    on, off = fit_start(t, xy, noise, first_phase), fit_end(t, xy, noise, first_phase)
    if not ordered(on, off):  # a stroke too short for two fits: its own ends
        return Motion(Edge(float(t[0]), 0, 1.0, False), Edge(float(t[-1]), len(t) - 1, 1.0, False))
    return Motion(on, off)


UNCERTAIN_FRAMES = 2.0
"""An end of the motion whose span is wider than this many frames is reported (:func:`uncertain_edges`): over the
accuracy matrix's performances, seeds 1-6 (288), every start that put the keys more than a frame off, and every
end that put the last key more than a frame off, had a span over 2 frames (96 and 89 reported)."""


_READINGS = {
    ("start", True): "the pen left its rest at {time:.2f} s (as timed), but a slow ease may have begun as early as {lo:.2f} s "
    "(every key would then be up to {frames:.1f} frames later)",
    ("start", False): "the pen stayed within its noise of its first point until {hi:.2f} s: timed as easing in from the first "
    "sample; had it rested until then, every key would be {frames:.1f} frames earlier",
    ("end", True): "the pen reached its rest at {time:.2f} s (as timed), but a slow ease may have gone on until {hi:.2f} s "
    "(the last keys would then be up to {frames:.1f} frames later)",
    ("end", False): "the pen stayed within its noise of its last point from {lo:.2f} s: timed as easing out to the last "
    "sample; had it stopped then, the last keys would be {frames:.1f} frames earlier",
}
"""What :func:`uncertain_edges` says of each end, by whether a rest was timed beyond it."""


def other_readings(motion: Motion, frame: float, bounds: tuple[float, float] | None = None) -> tuple[tuple[str, str], ...]:
    """(end, value) of the reading not timed, for each end of the motion whose span is wider than UNCERTAIN_FRAMES
    frames of ``frame`` seconds: what ``--start`` (``--end``) takes to time it instead. ``bounds``: the sketch's first
    and last sample times (a reading at one of them is ``first`` / ``last``)."""
    out = []
    for end, e in (("start", motion.onset), ("end", motion.offset)):
        if e.span is None or e.uncertainty <= UNCERTAIN_FRAMES * frame:
            continue
        lo, hi = e.span
        other = lo if (end == "start") == e.rested else hi
        first, last = bounds if bounds is not None else (lo, hi)
        at_sample = other <= first + 1e-9 if end == "start" else other >= last - 1e-9
        value = ("first" if end == "start" else "last") if at_sample and e.rested else f"{other:.3f}"
        out.append((end, value))
    return tuple(out)


def uncertain_edges(motion: Motion, frame: float, bounds: tuple[float, float] | None = None) -> tuple[str, ...]:
    """A line for each end of the motion whose time the noise leaves uncertain by more than UNCERTAIN_FRAMES
    frames of ``frame`` seconds, naming the option that times the other reading (see :func:`other_readings`).

    Where the pen stays within its noise, a rest and the slow edge of an ease look the same (see :func:`fit_motion`):
    the tool times one of them, and says so with what the other would change, rather than be silently wrong."""
    out = []
    options = dict(other_readings(motion, frame, bounds))
    for end, e in (("start", motion.onset), ("end", motion.offset)):
        if end not in options:
            continue
        assert e.span is not None  # other_readings names only ends with a span
        lo, hi = e.span
        other = lo if (end == "start") == e.rested else hi  # the reading not timed
        what = _READINGS[(end, e.rested)].format(time=e.time, lo=lo, hi=hi, frames=abs(e.time - other) / frame)
        how = "leaving any rest" if end == "start" else "stopping"
        out.append(f"the sketch's {end} is uncertain: {what}; --{end} {options[end]} times that reading, or act the {end} again, {how} clearly, to be sure")
    return tuple(out)
