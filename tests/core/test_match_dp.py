"""The dp matcher and --match auto: tilted, early, overshooting performances land within a frame."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from dtaidistance import dtw_ndim

from match_cases import FRONT, PATHS, TCPS, case, error
from support import run_cli
from usdretime.timing._dp import fit_similarity, match_dp, resample
from usdretime.passes.retime import time_keys
from usdretime.synth import perform, timing_from_keys

TILTS = (-30.0, -15.0, 15.0, 30.0)


@pytest.mark.parametrize("path", list(PATHS))
@pytest.mark.parametrize("tilt", TILTS)
def test_dp_lands_within_a_frame_of_the_known_timing_on_a_tilted_sketch(path: str, tilt: float) -> None:
    errs = [error(case(path, seed=s, tilt=tilt), "dp") for s in (1, 2)]
    assert np.mean(errs) < 1.0, errs


@pytest.mark.parametrize("path", list(PATHS))
@pytest.mark.parametrize("ends", [dict(early=0.1), dict(overshoot=0.1), dict(early=0.1, overshoot=0.1, tilt=20.0)])
def test_dp_matches_an_early_start_or_an_overshoot_on_the_part_that_corresponds(path: str, ends: dict) -> None:
    c = case(path, seed=1, **ends)
    t = time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method="dp")
    err = float(np.mean(np.abs(t.new_key_times - c.truth)))
    assert err < 1.0
    assert any("left unmatched" in w for w in t.warnings), t.warnings  # the extra is reported, not forced onto keys


def test_peaks_is_thrown_off_by_an_early_start_that_dp_survives() -> None:
    c = case("bouncing", seed=2, early=0.1)
    assert error(c, "peaks") > 5.0
    assert error(c, "dp") < 1.0


def _suite() -> list:
    out = []
    for path in PATHS:
        for kw in (dict(), dict(tilt=10.0), dict(tilt=30.0), dict(early=0.1), dict(overshoot=0.1)):
            out.append(case(path, seed=3, **kw))
    return out


def test_auto_is_never_worse_than_the_better_of_peaks_and_dp_on_the_synthetic_suite() -> None:
    rows = [(error(c, "peaks"), error(c, "dp"), error(c, "auto")) for c in _suite()]
    for peaks, dp, auto in rows:
        assert auto <= min(peaks, dp) + 0.2, (peaks, dp, auto)
        assert auto < 1.0
    assert np.mean([r[2] for r in rows]) <= np.mean([min(r[0], r[1]) for r in rows]) + 0.1


@pytest.fixture(scope="module")
def shots_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from usdretime import shots

    d = tmp_path_factory.mktemp("shots")
    for name in shots.names():
        shots.build(name, d)
    return d


def test_auto_is_never_worse_than_the_better_of_peaks_and_dp_on_the_built_in_shots(shots_dir: Path) -> None:
    from usdretime import shots
    from usdretime.passes.retime import retime
    from usdretime.sketch import read_sketch
    from usdretime.usd.stage import open_stage

    for name in shots.names():
        mod = shots.SHOTS[name]
        stage = open_stage(shots_dir / f"{name}.usda")
        sk = read_sketch(shots_dir / f"{name}.sketch.json")
        _, truth = mod.intended()
        err = {m: float(np.mean(np.abs(retime(stage, mod.TARGET, sk, view=mod.VIEW, match=m).new_key_times - truth))) for m in ("peaks", "dp", "auto")}
        assert err["auto"] <= min(err["peaks"], err["dp"]) + 0.15, (name, err)
        assert err["dp"] < 1.0, (name, err)


def test_auto_says_it_combined_peaks_and_dp_when_the_features_agree_and_sit_where_the_shapes_match() -> None:
    c = case("bouncing", seed=4, wobble=0.0, jitter=0.0)
    t = time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method="auto")
    assert t.method == "peaks+dp"  # dp's anchors, with the peaks' corner times weighed in at the features
    assert t.reason.startswith("auto combined peaks and dp: both curves have")
    assert "weighted by expected error" in t.reason


@pytest.mark.parametrize("jitter", [0.0, 0.001])
def test_auto_weighs_each_feature_time_by_the_expected_errors_of_the_corner_fit_and_the_shape(jitter: float) -> None:
    from usdretime.timing._features import DEFAULT_THRESHOLD, match_peaks
    from usdretime.timing._mapping import feature_times
    from usdretime.timing._matching import combine, dp_correspondence
    from usdretime.passes.retime import project_path, sketch_stroke

    c = case("bouncing", seed=4, jitter=jitter)
    path = project_path(c.path, FRONT, TCPS)
    stroke = sketch_stroke(c.sketch, FRONT)
    dp = dp_correspondence(path, stroke, DEFAULT_THRESHOLD)
    peaks = match_peaks(path.features(DEFAULT_THRESHOLD), stroke.features(DEFAULT_THRESHOLD))
    both = combine(path, stroke, peaks, dp)
    corner = feature_times(stroke, list(peaks.sketch)).seconds[1:-1]
    at = [[f.index for f in dp.correspondence.path].index(f.index) for f in peaks.path[1:-1]]
    shape, got = dp.seconds[at], both.seconds[at]
    w = both.shape_sigma**2 / (both.corner_sigma**2 + both.shape_sigma**2)
    np.testing.assert_allclose(both.weight, w)
    np.testing.assert_allclose(got, w * corner + (1 - w) * shape, atol=1e-12)
    fitted = np.isfinite(both.corner_sigma)
    np.testing.assert_array_equal(got[~fitted], shape[~fitted])  # a turn with no corner fit keeps dp's time
    if jitter == 0.0:  # without sensor noise the corner fit is all but exact: it decides
        assert w[fitted].min() > 0.99, w
    else:
        assert fitted.sum() >= 5 and 0.0 < w[fitted].min() and w[fitted].max() < 1.0, w


def test_auto_says_it_chose_dp_and_names_both_counts_when_the_features_differ() -> None:
    c = case("looping", seed=1)  # a loop seen tilted... its sketch has one feature more or less than the path
    t = time_keys(c.path, FRONT, c.sketch, tcps=TCPS, method="auto")
    assert t.method == "dp"
    assert "auto chose dp" in t.reason and "feature" in t.reason


def test_similarity_fit_recovers_a_known_turn_scale_and_shift() -> None:
    rng = np.random.default_rng(0)
    src = rng.standard_normal((50, 2))
    a = np.radians(25.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    dst = 2.5 * src @ rot.T + [3.0, -1.0]
    sim = fit_similarity(src, dst)
    assert sim.angle_deg == pytest.approx(25.0, abs=1e-9)
    assert sim.scale == pytest.approx(2.5, abs=1e-9)
    np.testing.assert_allclose(sim(src), dst, atol=1e-9)



def test_the_planar_similarity_fit_is_umeyamas_svd_solution_on_random_pairs() -> None:
    # the 2D closed form against the SVD it stands in for (numpy's, with Umeyama's reflection sign), on noisy,
    # scaled, turned and mirrored pairs
    rng = np.random.default_rng(5)
    for i in range(300):
        src = rng.standard_normal((int(rng.integers(3, 80)), 2))
        a = rng.uniform(-np.pi, np.pi)
        dst = rng.uniform(0.1, 10.0) * src @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]]) + rng.standard_normal(2)
        dst = dst + rng.uniform(0.0, 3.0) * rng.standard_normal(dst.shape)
        if i % 5 == 0:
            dst = dst * [1.0, -1.0]
        sa, da = src - src.mean(axis=0), dst - dst.mean(axis=0)
        u, sig, vt = np.linalg.svd(da.T @ sa / len(sa))
        d = np.array([1.0, np.sign(np.linalg.det(u) * np.linalg.det(vt))])
        sim = fit_similarity(src, dst)
        np.testing.assert_allclose(sim.rotation, u @ np.diag(d) @ vt, atol=1e-12)
        assert sim.scale == pytest.approx(max(float(sig @ d) / float(np.mean(np.sum(sa * sa, axis=1))), 1e-6), rel=1e-12)

def test_a_mirrored_sketch_is_not_fitted_by_a_reflection() -> None:
    src = np.random.default_rng(1).standard_normal((40, 2))
    sim = fit_similarity(src, src * [-1.0, 1.0])
    assert np.linalg.det(sim.rotation) == pytest.approx(1.0)


def test_resampling_spaces_points_evenly_along_the_curve_and_ignores_rests() -> None:
    xy = np.array([[0, 0], [0, 0], [0, 0], [3, 0], [3, 4.0]])
    r = resample(xy, 8)
    np.testing.assert_allclose(np.linalg.norm(np.diff(r, axis=0), axis=1), 1.0, atol=1e-12)


def test_the_banded_warping_finds_the_same_correspondence_as_the_full_one() -> None:
    c = case("looping", seed=5, tilt=20.0, early=0.1)
    from usdretime.timing._stroke import smooth

    pxy = FRONT.project(c.path.positions)
    sxy = smooth(c.sketch.t, c.sketch.xy)
    m = match_dp(pxy, sxy, samples=300)
    # the full, unbanded warping of the same aligned curves (dtaidistance, psi over the whole relaxation)
    from usdretime.timing._dp import _normalize

    p, _, _ = _normalize(resample(pxy, 300))
    q, _, _ = _normalize(resample(sxy, 300))
    full = np.asarray(dtw_ndim.warping_path(p, m.align(q), use_c=True, psi=(0, 0, 90, 90)))
    counts = np.bincount(full[:, 0], minlength=300)
    mean_j = np.bincount(full[:, 0], weights=full[:, 1].astype(float), minlength=300) / counts
    gap = np.abs(m.sketch_s * 299 - mean_j)
    assert np.median(gap) < 0.5 and gap.max() < 4.0  # refinement moves a match by under a sample; ends by a few


def test_dp_matches_three_dimensional_curves() -> None:
    s = np.linspace(0, 4 * np.pi, 200)
    path = np.column_stack([np.cos(s), np.sin(s), 0.2 * s])
    rot = np.array([[1, 0, 0], [0, np.cos(0.4), -np.sin(0.4)], [0, np.sin(0.4), np.cos(0.4)]])
    sketch = 3.0 * path[::-1][::-1] @ rot.T + 5.0
    m = match_dp(path, sketch)
    np.testing.assert_allclose(m.sketch_at(np.linspace(0, 1, 11)), np.linspace(0, 1, 11), atol=0.01)


def _zup_group_shot(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A Z-up shot: /World/Rig moves up and down (z), its child /World/Rig/Hand moves along x; keys every 6."""
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    stage.SetTimeCodesPerSecond(TCPS)
    keys = 1.0 + 6.0 * np.arange(9)
    stage.SetStartTimeCode(keys[0])
    stage.SetEndTimeCode(keys[-1])
    rig = UsdGeom.Xform.Define(stage, "/World/Rig")
    hand = UsdGeom.Xform.Define(stage, "/World/Rig/Hand")
    op_r, op_h = rig.AddTranslateOp(), hand.AddTranslateOp()
    z = np.array([0, 1.5, 0, 1.0, 0, 0.6, 0, 0.3, 0])
    for i, t in enumerate(keys):
        op_r.Set(Gf.Vec3d(0, 0, float(z[i])), float(t))
        op_h.Set(Gf.Vec3d(0.5 * i, 0, 0), float(t))
    stage.GetRootLayer().Save()
    return keys, np.column_stack([0.5 * np.arange(9), z])


def test_dp_retimes_a_tilted_performance_of_a_child_in_an_animated_group_on_a_z_up_stage(tmp_path: Path) -> None:
    from usdretime.usd.motion import motion_path
    from usdretime.passes.retime import retime
    from usdretime.usd.stage import open_stage
    from usdretime.usd.views import resolve_view

    keys, _ = _zup_group_shot(tmp_path / "zup.usda")
    stage = open_stage(tmp_path / "zup.usda")
    mp = motion_path(stage, "/World/Rig/Hand")
    view = resolve_view(stage, "front")
    xy = view.project(mp.positions)
    new = keys[0] + np.concatenate([[0], np.cumsum(np.random.default_rng(2).uniform(3, 11, len(keys) - 1))])
    sk = perform(mp.times, xy, timing_from_keys(keys, new), tcps=TCPS, tilt_deg=20.0, wobble=0.003, jitter=0.001, seed=2, lead_in=0.2)
    tp = retime(stage, "/World/Rig/Hand", sk, view="front", match="dp")
    assert tp.group == ("/World/Rig",)
    assert np.mean(np.abs(tp.new_key_times - new)) < 1.0


def test_cli_retime_says_which_matcher_was_used_and_why(tmp_path: Path, shots_dir: Path) -> None:
    shot = shots_dir / "ball.usda"
    sk = shots_dir / "ball.sketch.json"
    run = run_cli("retime", shot, "--target", "/World/Ball", "--sketch", sk, "-o", tmp_path / "a.usda", "--root", tmp_path / "ra.usda", "--json")
    assert run.code == 0, run.err
    doc = json.loads(run.out)
    assert doc["method"] in ("peaks", "dp", "peaks+dp")
    assert doc["match_reason"].startswith(("auto chose " + doc["method"], "auto combined peaks and dp"))
    run = run_cli("retime", shot, "--target", "/World/Ball", "--sketch", sk, "-o", tmp_path / "b.usda", "--root", tmp_path / "rb.usda", "--match", "dp")
    assert run.code == 0, run.err
    assert "match: asked for --match dp (rotation" in run.out
    from pxr import Sdf

    rec = Sdf.Layer.FindOrOpen(str(tmp_path / "b.usda")).customLayerData
    assert "dp" in json.dumps(dict(rec), default=str)


def test_dps_match_of_a_stroke_to_a_path_is_made_once_and_the_self_check_reuses_it(monkeypatch) -> None:
    # auto's choice, the self-check and its peaks-against-dp figure each ask for dp's match of the same stroke and
    # path: it is made once (on the track's own length and on the length measured with dividers, the closer fit
    # taken), and a new stroke, or another path, matches afresh
    from usdretime.passes.retime import project_path, sketch_stroke
    from usdretime.timing import _matching as matching
    from usdretime.timing._check import check_timing
    from usdretime.timing._engine import MatchOptions, time_path
    from usdretime.timing._matching import dp_correspondence

    c = case("bouncing", seed=1, tilt=15.0)
    path = project_path(c.path, FRONT, TCPS)
    stroke = sketch_stroke(c.sketch, FRONT)
    calls: list[int] = []
    real = matching.match_dp
    monkeypatch.setattr(matching, "match_dp", lambda *a, **k: calls.append(1) or real(*a, **k))
    first = dp_correspondence(path, stroke, 0.04)
    assert len(calls) == 2  # the track's own length and the length measured with dividers
    options = MatchOptions(method="auto", threshold=0.04)
    check_timing(path, stroke, time_path(path, stroke, options), options)
    # one match more: the self-check's second reading of dp, on the length dp's match did not take
    assert len(calls) == 3
    assert dp_correspondence(path, stroke, 0.04) is first
    again = dp_correspondence(path, sketch_stroke(c.sketch, FRONT), 0.04)
    assert len(calls) == 5
    np.testing.assert_array_equal(again.seconds, first.seconds)


def test_a_pen_easing_in_over_two_seconds_from_its_first_sample_is_not_read_as_drawing_before_the_path(tmp_path) -> None:
    # the built-in lyrics eased in over its first quarter (2 s): each slow sample adds its jitter to the stroke's
    # length, 2-4 % of it before the pen is a noise deviation from its first pose; that is not drawing before the
    # path (dp reported it as an overrun and the self-check refused, dp and peaks then disagreeing by 7-14 frames)
    from support import HAND, perform_on

    from usdretime.passes.retime import project_path, retime
    from usdretime.shots import build_shot
    from usdretime.synth import Ease
    from usdretime.timing._matching import dp_correspondence
    from usdretime.timing._stroke import prepare_stroke
    from usdretime.usd.stage import open_stage
    from usdretime.usd.targets import target_motion

    info = build_shot("lyrics", tmp_path)
    stage = open_stage(info.file)
    new = np.asarray(info.new_times, dtype=np.float64)
    for seed, shape in ((1, "smoothstep"), (2, "minimum-jerk"), (3, "cosine")):
        ease = Ease(shape, "at once")
        sk = perform_on(stage, info.target, info.view, new, seed=seed, ease=ease, **HAND)
        tm = target_motion(stage, info.target, view=info.view)
        stroke = prepare_stroke(sk.t, np.column_stack([sk.x, sk.y]))
        path = project_path(tm.path, tm.view, stage.GetTimeCodesPerSecond())
        assert dp_correspondence(path, stroke, 0.04).match.extra() is None
        tp = retime(stage, info.target, sk, view=info.view)
        err = np.abs(tp.new_key_times - ease.key_times(new))
        assert err.mean() <= 0.3, (seed, err.round(2))  # a trimmed start would put every key 1.4 frames early or more
