"""Where a stroke's motion starts and ends (usdretime.timing._onset): fitted, not a speed threshold."""

from __future__ import annotations

import numpy as np
import pytest
from ceilings import SEED_SETS, Measure, check, of_errors, params

from usdretime.synth import RAMPS, Ease, perform, timing_from_keys
from usdretime.timing._onset import EASE_POWERS, EASED_FROM, fit_motion, fit_onset
from usdretime.timing._stroke import prepare_stroke

FPS = 24.0
KEYS = np.arange(9) * 6.0
PATH_T = np.linspace(0.0, 48.0, 481)
PATH_XY = np.column_stack([PATH_T / 12.0, np.abs(np.sin(PATH_T * np.pi / 12.0)) * 2.0])  # a bouncing ball's arcs


def _sketch(shape: str, lead: float, seed: int):
    """A seeded jittery performance easing in and out by ``shape`` with ``lead`` seconds of rest at each end."""
    timing = timing_from_keys(KEYS, KEYS * 1.1)
    return perform(PATH_T, PATH_XY, timing, tcps=FPS, seed=seed, jitter=0.0015, wobble=0.004, lead_in=lead, lead_out=lead, ease=Ease(shape, shape))


@pytest.mark.parametrize("shape", list(RAMPS))
def test_a_stroke_that_moves_from_its_first_sample_is_not_trimmed_however_slowly_it_starts(shape: str) -> None:
    for seed in (1, 2):
        sk = _sketch(shape, 0.0, seed)
        m = fit_motion(sk.t, np.column_stack([sk.x, sk.y]))
        assert not m.onset.rested and m.onset.time == sk.t[0] and m.onset.index == 0, m.onset


@pytest.mark.parametrize("shape", list(RAMPS))
def test_a_stroke_that_moves_to_its_last_sample_is_not_trimmed_however_softly_it_stops(shape: str) -> None:
    # the last frames of a soft ease-out (over the last half, twice the accuracy suite's jitter) stay within a jitter
    # deviation of the last pose: where the noise cannot tell them from a rest, the stroke moves to its last sample
    # (taking the earliest end the noise allowed trimmed 5 of these 15 strokes by 1.1-1.4 frames)
    for seed in (1, 2, 3):
        timing = timing_from_keys(KEYS, KEYS * 1.1)
        ease = Ease("at once", shape, fraction=0.5)
        sk = perform(PATH_T, PATH_XY, timing, tcps=FPS, seed=seed, jitter=0.003, wobble=0.004, ease=ease)
        m = fit_motion(sk.t, np.column_stack([sk.x, sk.y]))
        assert not m.offset.rested and m.offset.time == sk.t[-1] and m.offset.index == len(sk.t) - 1, (seed, m.offset)


# measured (frames, onset/offset over seeds 1-3), with the performer's eases ramping speed from zero at every instant:
# linear -1.2..+0.3/-0.9..+0.9, cosine -0.5..-0.1/-0.8..-0.5, smoothstep -0.5..-0.1/-0.8..-0.3, minimum-jerk
# -0.0..+0.5/-1.3..-1.0, logistic -0.8..-0.5/-0.4..+1.1. After a rest, an ease that stays under the noise for a few
# frames fits a later, harder start as well: the start weighs the two readings and the end takes the earliest offset
# the noise allows; the bound is kept and these are recorded as short of it, per seed set, with a ceiling
# (tests/core/data/short_cells.json, tests/ceilings.py).
CEILING_SHAPES = [(s,) for s in RAMPS]


def measure_rests(cell: tuple[str], seeds: tuple[int, ...]) -> Measure:
    """|found − true| onset and offset (frames) over the seeds of a shape with 0.3 s rests; a rest not found counts as refused."""
    err, missed = [], 0
    for seed in seeds:
        sk = _sketch(cell[0], 0.3, seed)
        duration = float(sk.t[-1] - sk.t[0]) - 0.6
        m = fit_motion(sk.t, np.column_stack([sk.x, sk.y]))
        missed += (not m.onset.rested) + (not m.offset.rested)
        err += [abs(m.onset.time - 0.3) * FPS, abs(m.offset.time - (0.3 + duration)) * FPS]
    return of_errors(np.array(err), np.inf, 0.5, refused=missed, strict=True)


@pytest.mark.parametrize("seed_set, shape", params("onset", CEILING_SHAPES))
def test_a_rest_before_and_after_is_found_within_half_a_frame_whatever_the_ease(seed_set: str, shape: str) -> None:
    check("onset", seed_set, (shape,), measure_rests((shape,), SEED_SETS[seed_set]))


@pytest.mark.parametrize("power", [1.0, 3.0])
def test_after_a_rest_a_start_at_once_keeps_its_onset_and_an_ease_is_read_and_placed_where_it_most_likely_starts(power: float) -> None:
    # progress as a power of time from 0.3 s, under jitter: a kink (t¹) keeps the latest onset the noise allows, to a
    # sample; an ease (t³) is read as one where the evidence says so and takes its most likely onset (the latest
    # onset alike put every one of these 0.5-2.2 frames late)
    t = np.arange(0.0, 1.5, 1.0 / 120.0)
    errors, eased = [], 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        progress = np.clip(t - 0.3, 0.0, None) ** power * 40.0 / 1.2**power
        edge = fit_onset(t, np.column_stack([progress, 0.2 * progress]) + rng.normal(0.0, 0.02, (len(t), 2)))
        assert edge.rested, (seed, edge)
        errors.append(abs(edge.time - 0.3) * FPS)
        eased += EASE_POWERS[0] <= edge.power <= EASE_POWERS[1]
        if power <= EASED_FROM:
            assert errors[-1] <= 0.1 and edge.power <= EASED_FROM, (seed, edge)
    if power > EASED_FROM:
        assert eased >= 8 and np.median(errors) <= 0.5, (eased, np.round(errors, 2))


@pytest.mark.parametrize("power", [1.0, 3.0])
def test_a_noiseless_rest_then_motion_keeps_its_onset_as_nothing_is_left_to_weigh_the_readings_by(power: float) -> None:
    t = np.arange(0.0, 1.5, 1.0 / 120.0)
    progress = np.clip(t - 0.3, 0.0, None) ** power
    edge = fit_onset(t, np.column_stack([progress, 0.5 * progress]))
    assert edge.rested and abs(edge.time - 0.3) * FPS <= 0.5, edge


@pytest.mark.parametrize("shape", ["cosine", "smoothstep", "minimum-jerk"])
def test_an_eased_start_after_a_rest_lands_within_half_a_frame_on_average_not_late_by_the_noise(shape: str) -> None:
    err = []
    for seed in range(1, 7):
        sk = _sketch(shape, 0.3, seed)
        err.append((fit_motion(sk.t, np.column_stack([sk.x, sk.y])).onset.time - 0.3) * FPS)
    assert np.mean(np.abs(err)) <= 0.5 and abs(np.mean(err)) <= 0.4, np.round(err, 2)


def test_an_eased_end_before_a_rest_is_weighed_where_the_pen_is_quiet_and_lands_nearer_than_the_earliest_end() -> None:
    # the pen eases out, then rests 0.3 s; where the end's phase leaves nothing but the jitter the two readings are
    # weighed as at the start, so the end is not as early as the noise allows (that put every shape 0.6-1.3 frames
    # early on average on these seeds); a minimum-jerk ease's last frames stay hidden in the jitter on some of them
    means = []
    for shape in ("cosine", "smoothstep", "minimum-jerk"):
        err = []
        for seed in range(1, 7):
            ease = Ease("at once", shape)
            sk = perform(PATH_T, PATH_XY, timing_from_keys(KEYS, KEYS * 1.1), tcps=FPS, seed=seed, jitter=0.0015, wobble=0.004,
                         lead_in=0.3, lead_out=0.3, ease=ease)
            err.append((fit_motion(sk.t, np.column_stack([sk.x, sk.y])).offset.time - (sk.t[-1] - 0.3)) * FPS)
        means.append(float(np.mean(np.abs(err))))
        assert means[-1] <= 0.7, (shape, np.round(err, 2))
    assert np.mean(means) <= 0.5, means


def test_the_prepared_strokes_end_rests_are_the_fitted_onset_and_offset() -> None:
    sk = _sketch("cosine", 0.3, 1)
    st = prepare_stroke(sk.t, np.column_stack([sk.x, sk.y]))
    assert st.rest_before is not None and st.rest_before.t1 == st.motion.onset.time
    assert st.rest_after is not None and st.rest_after.t0 == st.motion.offset.time
    assert st.span == (st.rest_before.end, st.rest_after.start)


def test_peaks_prints_the_start_and_end_retime_uses_after_a_rest_before_and_after(tmp_path, capsys) -> None:
    """`usdretime peaks` shows the sketch's start and end where the pen leaves its rest and reaches the last one
    (the times the path's start and end are mapped to), not the first and last samples."""
    import json

    from support import perform_on

    from usdretime import shots
    from usdretime.cli import main as cli_main
    from usdretime.sketch import write_sketch
    from usdretime.usd.stage import open_stage

    info = shots.build_shot("ball", tmp_path)
    stage = open_stage(info.file)
    sk = perform_on(
        stage,
        info.target,
        info.view,
        np.asarray(info.new_times, dtype=np.float64),
        seed=4,
        lead_in=0.4,
        lead_out=0.5,
        scale=0.6,
        offset=(3.0, -1.5),
        tilt_deg=3.0,
        wobble=0.004,
        jitter=0.0015,
        rate=120.0,
    )
    write_sketch(tmp_path / "rested.json", sk)
    capsys.readouterr()
    assert cli_main(["peaks", str(info.file), "--target", info.target, "--sketch", str(tmp_path / "rested.json"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["sketch"]
    first, last = float(sk.t[0]), float(sk.t[-1])
    frame = 1 / 24
    assert rows[0]["kind"] == "start" and abs(rows[0]["time"] - (first + 0.4)) < frame / 2
    assert rows[-1]["kind"] == "end" and abs(rows[-1]["time"] - (last - 0.5)) < frame / 2


def test_peaks_warns_of_a_start_the_noise_cannot_place_as_retime_does(tmp_path, capsys) -> None:
    from support import perform_on

    from usdretime import shots
    from usdretime.cli import main as cli_main
    from usdretime.sketch import write_sketch
    from usdretime.synth import Ease
    from usdretime.usd.stage import open_stage

    info = shots.build_shot("lyrics", tmp_path)
    stage = open_stage(info.file)
    new = np.asarray(info.new_times, dtype=np.float64)
    for name, kw in (("eased", dict(lead_in=0.3, ease=Ease("smoothstep", "at once"))), ("clear", dict(lead_in=0.3))):
        sk = perform_on(stage, info.target, info.view, new, seed=1, scale=0.6, wobble=0.004, jitter=0.0015, **kw)
        write_sketch(tmp_path / f"{name}.json", sk)
        capsys.readouterr()
        assert cli_main(["peaks", str(info.file), "--target", info.target, "--sketch", str(tmp_path / f"{name}.json")]) == 0
        err = capsys.readouterr().err
        retimed = cli_main(["retime", str(info.file), "--target", info.target, "--sketch", str(tmp_path / f"{name}.json"),
                            "-o", str(tmp_path / f"{name}.pass.usda"), "--root", str(tmp_path / f"{name}.root.usda")])
        assert retimed == 0
        said = [ln for ln in capsys.readouterr().err.splitlines() if "is uncertain" in ln]
        assert [ln for ln in err.splitlines() if "is uncertain" in ln] == said  # the same words, from the same fit
        assert any("start is uncertain" in ln for ln in said) == (name == "eased"), said
        checked = [str(info.file), "--target", info.target, "--sketch", str(tmp_path / f"{name}.json"), "--check"]
        assert cli_main(["retime", *checked, "-o", str(tmp_path / f"{name}.checked.usda")]) == 0
        out = capsys.readouterr()
        figure = float(out.out.split("start uncertain (frames): ")[1].split()[0])
        assert (figure > 2.0) == (name == "eased") and not (tmp_path / f"{name}.checked.usda").exists()
        assert [ln for ln in out.err.splitlines() if "is uncertain" in ln] == said  # --check says what retime warned


def test_a_stroke_easing_from_a_jittered_first_sample_loses_under_a_frame_on_average() -> None:
    # a t² ease from the first sample at 120 Hz with white jitter, that first sample three deviations behind: the
    # rest level is fitted with the motion, not taken from the first sample alone (whose jitter then shifted
    # every residual after it, and a rest of a frame or two fitted better: 1.35 frames trimmed over these seeds)
    t = np.arange(120) / 120.0
    sigma, way = 0.002, np.array([1.0, 0.3]) / np.hypot(1.0, 0.3)
    trimmed = []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        xy = np.outer(0.4 * t**2, np.array([1.0, 0.3])) + sigma * rng.standard_normal((120, 2))
        xy[0] -= 3.0 * sigma * way
        trimmed.append((fit_motion(t, xy).onset.time - t[0]) * FPS)
    assert np.mean(trimmed) < 1.0, np.round(trimmed, 2)


def test_fitting_the_candidate_onsets_coarse_to_fine_finds_what_fitting_every_one_finds(monkeypatch) -> None:
    # the coarse-to-fine search is a speed-up only: on strokes with rests of 0 to 2 s, every ease and two jitters,
    # the onset and offset are the same edges, to the bit, as fitting every candidate onset
    import usdretime.timing._onset as onset

    strokes = []
    for i, (shape, lead) in enumerate((s, lead) for s in RAMPS for lead in (0.0, 0.15, 0.6, 2.0)):
        sk = perform(
            PATH_T,
            PATH_XY,
            timing_from_keys(KEYS, KEYS * 1.1),
            tcps=FPS,
            seed=i,
            jitter=0.0015 * (1 + i % 2),
            wobble=0.004,
            lead_in=lead,
            lead_out=0.7 * lead,
            ease=Ease(shape, list(RAMPS)[-1 - i % len(RAMPS)]),
        )
        strokes.append((np.asarray(sk.t), np.column_stack([sk.x, sk.y])))
    coarse = [fit_motion(t, xy) for t, xy in strokes]
    monkeypatch.setattr(onset, "_fit_coarse_to_fine", lambda ph, cands, margin: onset._fit_candidates(ph, cands))
    assert [fit_motion(t, xy) for t, xy in strokes] == coarse
    assert sum(m.onset.rested for m in coarse) >= 10  # rests were found, not only strokes that move at once


def _long_slow_stroke(seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    """A 1 kHz pen: 3 s at rest, then a slow cubic start (its first phase ~9,000 samples), with jitter; and its onset."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 40.0, 0.001)
    onset = 3.0
    tau = np.clip(t - onset, 0.0, None)
    xy = np.column_stack([0.02 * tau**3, 0.01 * tau**3]) + 0.01 * rng.standard_normal((len(t), 2))
    return t, xy, onset


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_long_slow_start_at_a_mouse_rate_is_fitted_on_run_means_and_its_span_holds_the_true_onset(seed: int, monkeypatch) -> None:
    """A first phase of more than MAX_PHASE_SAMPLES samples is fitted on the means of equal runs of them: the fit
    costs the square of its samples (200,000 samples of a slow stroke took 95 s). The onset of so slow a start is
    as uncertain as its span says (the noise hides its first ~0.2 s); the span still holds the true onset."""
    from usdretime.timing import _onset as onset_module

    t, xy, truth = _long_slow_stroke(seed)
    seen: list[int] = []
    real = onset_module._fit_coarse_to_fine

    def counted(ph, cands, margin):
        seen.append(len(ph.t))
        return real(ph, cands, margin)

    monkeypatch.setattr(onset_module, "_fit_coarse_to_fine", counted)
    edge = onset_module.fit_onset(t, xy)
    assert seen and 512 < max(seen) <= 1024  # run means of the ~9,000 samples, not each
    assert edge.rested and edge.span is not None
    assert edge.span[0] <= truth <= edge.span[1] and edge.span[1] - edge.span[0] < 0.5
    assert abs(edge.time - truth) < 0.2


def test_the_fit_in_every_coordinate_leaves_the_residual_numpys_least_squares_leaves() -> None:
    from usdretime.timing._onset import EXPONENTS, _fit_many

    rng = np.random.default_rng(5)
    m, rest = 40, 6
    tau = np.r_[np.zeros(rest), np.linspace(0.01, 0.5, m - rest)]
    y = np.where(tau[:, None] > 0, 0.3 + np.column_stack([tau**2, -0.5 * tau**1.5]) + 0.01 * rng.standard_normal((m, 2)), 0.0)
    still = 0.01 * rng.standard_normal((rest, 2))
    still -= still.mean(axis=0)  # the rest's offsets from its own mean: in the residual, not in the fit's sums
    resid = _fit_many(tau[None, rest:], y[None, rest:], np.array([float(rest)]), np.array([float(np.sum(still * still))]))
    for j in (0, 25, len(EXPONENTS) - 1):
        p = EXPONENTS[j]
        x = np.column_stack([np.ones(m), tau**p, tau ** (p + 1)])
        x[:rest, 1:] = 0.0
        target = np.r_[still, y[rest:]]
        r = target - x @ np.linalg.lstsq(x, target, rcond=None)[0]
        assert resid[0, j] == pytest.approx(float(np.sum(r * r)), rel=1e-6), p


def test_a_slow_pen_on_a_path_that_turns_moves_from_its_first_sample_to_its_last() -> None:
    # a hand swinging from the shoulder (40 noise deviations long, 0.6 rad at 0.9 Hz) across a walk of 17 deviations a
    # second: over a slow move's end fits (SLOW_FIRST_PHASE, seconds of it) the path turns, and a rest is read only
    # where the noise allows moving from the first (to the last) sample too, so the warning names that reading
    from usdretime.timing._onset import SLOW_FIRST_PHASE

    t = np.arange(0.0, 20.0, 1.0 / 120.0)
    moving = 0
    for seed in range(1, 13):
        rng = np.random.default_rng(seed)
        angle = 0.6 * np.sin(2 * np.pi * 0.9 * t + rng.uniform(0, 2 * np.pi))
        xy = np.column_stack([17.0 * t + 40.0 * np.sin(angle), -40.0 * np.cos(angle)]) + rng.standard_normal((len(t), 2))
        m = fit_motion(t, xy, SLOW_FIRST_PHASE)
        for e, end in ((m.onset, t[0]), (m.offset, t[-1])):
            assert not e.rested or (e.span is not None and e.span[0] <= end <= e.span[1]), (seed, e)
        moving += not m.onset.rested and not m.offset.rested
    assert moving >= 11, moving  # one seed's start rests 0.18 s by the noise, its span back to the first sample
