"""A take is what the pen did from press to lift: a shot that starts or ends on a hold (keys at one place) gets the
pen's stillness from the press, or up to the lift, as that hold. Shots built like a Maya-exported camera dolly (in
centimetres, Z-up, a key every frame, its last 20 keys held) and a UsdSkel joint whose last 10 keys hold, acted at a
known timing with the pen kept still for the hold (seeded performer, 120 Hz, jitter and hand wobble)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from support import new_stage

from usdretime.passes.retime import project_path, retime, sketch_stroke
from usdretime.synth import perform, timing_from_keys
from usdretime.timing._ends import held_ends, read_ends
from usdretime.timing._onset import MIN_REST
from usdretime.usd.targets import target_motion

TCPS = 24.0
DOLLY_KEYS = np.arange(0.0, 121.0)


def _dolly(*, held_at: str = "end", keyed_ease: float = 0.0):
    """A camera keyed every frame 0..120 in centimetres, Z-up: a 8 m truck along x with a 60 cm crane in z over 100
    frames, the other 20 keys held (at the end, or at the start); ``keyed_ease``: the share of a cosine ease in the
    keyed move (0: a steady truck)."""
    from pxr import Gf, UsdGeom

    st = new_stage(end=120.0, up="Z")
    UsdGeom.SetStageMetersPerUnit(st, 0.01)
    op = UsdGeom.Xform.Define(st, "/World/Cam").AddTranslateOp()
    for t in DOLLY_KEYS:
        a = (min(t, 100.0) if held_at == "end" else max(t - 20.0, 0.0)) / 100.0
        a = (1 - keyed_ease) * a + keyed_ease * (0.5 - 0.5 * np.cos(np.pi * a))
        op.Set(Gf.Vec3d(800.0 * a, -300.0, 150.0 + 60.0 * np.sin(np.pi * a)), float(t))
    return st


def _dolly_timing(held_at: str = "end", hold_pace: float = 1.495) -> np.ndarray:
    """The known new key times: the move 1.08x as long, the hold ``hold_pace`` times as long."""
    k = DOLLY_KEYS
    if held_at == "end":
        return np.where(k <= 100, k * 1.0795, 100 * 1.0795 + (k - 100) * hold_pace)
    return np.where(k <= 20, k * hold_pace, 20 * hold_pace + (k - 20) * 1.0795)


def _joint_stage():
    """A two-joint UsdSkel skeleton keyed every frame 0..30; the child's swing comes to rest at frame 20 and its last
    10 keys hold."""
    from pxr import Gf, UsdSkel, Vt

    st = new_stage(end=30.0)
    UsdSkel.Root.Define(st, "/Root")
    skel = UsdSkel.Skeleton.Define(st, "/Root/Skel")
    joints = ["a", "a/b"]
    skel.CreateJointsAttr(joints)
    rest = Vt.Matrix4dArray([Gf.Matrix4d(1), Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 2, 0))])
    skel.CreateBindTransformsAttr(rest)
    skel.CreateRestTransformsAttr(rest)
    anim = UsdSkel.Animation.Define(st, "/Root/Skel/Anim")
    anim.CreateJointsAttr(joints)
    tr, ro, sc = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    for t in np.arange(0.0, 31.0):
        a = min(t, 20.0) / 20.0
        q = Gf.Rotation(Gf.Vec3d(0, 0, 1), 70 * np.sin(1.5 * np.pi * a)).GetQuat()
        tr.Set(Vt.Vec3fArray([Gf.Vec3f(3 * a, 0, 0), Gf.Vec3f(0, 2, 0)]), float(t))
        ro.Set(Vt.QuatfArray([Gf.Quatf(q), Gf.Quatf(1)]), float(t))
        sc.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * 2), float(t))
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    return st


JOINT_TIMING = np.where(np.arange(31.0) <= 20, np.arange(31.0) * 1.1, 22 + (np.arange(31.0) - 20) * 1.235)


def _act(st, target: str, new: np.ndarray, seed: int, joint: str | None = None):
    """The target acted with the known timing ``new``: the pen goes down at the first key and is lifted at the last,
    kept still wherever the path holds."""
    tm = target_motion(st, target, view="front", joint=joint)
    sk = perform(tm.path.times, tm.view.project(tm.path.positions), timing_from_keys(tm.path.key_times, new), tcps=TCPS,
                 seed=seed, jitter=0.001, wobble=0.003)
    return tm, sk


def _keep(sk, keep: np.ndarray):
    """The sketch with only the samples ``keep`` (a source that sends nothing while the pen is still)."""
    n = len(sk.t)
    cols = {f.name: getattr(sk, f.name)[keep] for f in dataclasses.fields(sk)
            if isinstance(getattr(sk, f.name), np.ndarray) and getattr(sk, f.name).shape[:1] == (n,)}
    return dataclasses.replace(sk, **cols)


def _still_from(sk, new: np.ndarray, key: int) -> np.ndarray:
    """The samples after the pen reached key ``key`` (where its known timing puts it)."""
    return sk.t > sk.t[0] + (new[key] - new[0]) / TCPS + 0.02


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_dolly_in_centimetres_ending_on_20_held_keys_holds_from_arrival_to_the_lift(seed: int) -> None:
    st, new = _dolly(), _dolly_timing()
    _, sk = _act(st, "/World/Cam", new, seed)
    tp = retime(st, "/World/Cam", sk, view="front")
    err = np.abs(tp.new_key_times - new)
    assert tp.timing.holds == ((100, 120),)
    assert err.mean() < 0.5 and err.max() < 2.0, (err.mean(), err.max(), int(np.argmax(err)))
    assert abs((tp.new_key_times[120] - tp.new_key_times[100]) - (new[120] - new[100])) < 0.5  # the hold keeps its length
    assert not any("hold at keys" in w for w in tp.warnings), tp.warnings


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_dolly_starting_on_20_held_keys_holds_from_the_press_until_the_pen_leaves(seed: int) -> None:
    st, new = _dolly(held_at="start"), _dolly_timing("start")
    _, sk = _act(st, "/World/Cam", new, seed)
    tp = retime(st, "/World/Cam", sk, view="front")
    err = np.abs(tp.new_key_times - new)
    assert tp.timing.holds == ((0, 20),)
    assert err.mean() < 0.5 and err.max() < 2.0, (err.mean(), err.max(), int(np.argmax(err)))


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_skeleton_joint_ending_on_10_held_keys_holds_until_the_lift(seed: int) -> None:
    st = _joint_stage()
    _, sk = _act(st, "/Root/Skel", JOINT_TIMING, seed, joint="b")
    tp = retime(st, "/Root/Skel", sk, view="front", joint="b")
    err = np.abs(tp.new_key_times - JOINT_TIMING)
    assert tp.timing.holds == ((20, 30),)
    assert err.mean() < 0.5 and err.max() < 2.0, (err.mean(), err.max())
    assert not tp.warnings, tp.warnings


def test_a_mouse_that_sends_nothing_while_still_but_the_lift_still_times_the_end_hold() -> None:
    st, new = _dolly(), _dolly_timing()
    _, sk = _act(st, "/World/Cam", new, 2)
    still = _still_from(sk, new, 100)
    sk = _keep(sk, ~still | (np.arange(len(sk.t)) == len(sk.t) - 1))  # the stillness is one sample: the lift
    tp = retime(st, "/World/Cam", sk, view="front")
    err = np.abs(tp.new_key_times - new)
    assert err.mean() < 0.5 and err.max() < 2.0, (err.mean(), err.max())
    assert tp.new_key_times[120] == pytest.approx(new[120], abs=0.05)  # lifting the pen ends the hold


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_take_that_lost_the_stillness_before_the_lift_says_the_end_hold_is_short(seed: int) -> None:
    # the take ends as the pen arrives (a source that records nothing while the pen is still, and no lift): the
    # hold cannot be timed, and a short stillness inside the motion does not stand in for it without a word
    for st, target, new, hold, joint in (
        (_dolly(), "/World/Cam", _dolly_timing(), 100, None),
        (_joint_stage(), "/Root/Skel", JOINT_TIMING, 20, "b"),
    ):
        _, sk = _act(st, target, new, seed, joint=joint)
        sk = _keep(sk, ~_still_from(sk, new, hold))
        tp = retime(st, target, sk, view="front", joint=joint, accept_doubtful=True)
        said = [w for w in tp.warnings if w.startswith(f"hold at keys {hold}..")]
        assert said, tp.warnings
        assert "ends the shot" in said[0] or "did not stay" in said[0], said


def test_a_held_end_is_read_as_a_rest_where_the_noise_alone_reads_an_ease_to_the_last_sample() -> None:
    # a keyed cosine ease into a short (6-frame) hold: the pen slows to the hold within its noise, and the fit alone
    # times it as easing out to the last sample, which leaves the hold no stillness at all
    st = _dolly(keyed_ease=1.0)
    new = _dolly_timing(hold_pace=0.3)
    tm, sk = _act(st, "/World/Cam", new, 3)
    path = project_path(tm.path, tm.view, TCPS)
    assert held_ends(path) == (False, True)
    stroke = sketch_stroke(sk, tm.view)
    assert not stroke.motion.offset.rested  # the reading the noise allows with no rest
    held = read_ends(path, stroke)
    assert held.motion.offset.rested and held.rest_after is not None
    assert held.motion.offset.time <= float(sk.t[-1]) - MIN_REST
    assert held.motion.onset == stroke.motion.onset  # the start, where the path does not hold, is read as before
    tp = retime(st, "/World/Cam", sk, view="front", accept_doubtful=True)
    assert tp.new_key_times[120] - tp.new_key_times[100] > 1.0  # the hold keeps a length (0 before)


# --- the person picks the other reading --------------------------------------------------------


def _eased_lyrics(tmp_path):
    """The built-in lyrics acted with a 0.3 s rest, then a smoothstep ease in (a start the noise cannot place)."""
    from support import perform_on

    from usdretime import shots
    from usdretime.sketch import write_sketch
    from usdretime.synth import Ease
    from usdretime.usd.stage import open_stage

    info = shots.build_shot("lyrics", tmp_path)
    new = np.asarray(info.new_times, dtype=np.float64)
    sk = perform_on(open_stage(info.file), info.target, info.view, new, seed=1, scale=0.6, wobble=0.004, jitter=0.0015,
                    lead_in=0.3, ease=Ease("smoothstep", "at once"))
    return info, write_sketch(tmp_path / "eased.json", sk)


def _uncertain(err: str, end: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.startswith(f"warning: the sketch's {end} is uncertain: ")]


def test_an_uncertain_start_names_the_option_that_times_its_other_reading_and_the_option_times_it(tmp_path) -> None:
    from support import run_cli

    info, sketch = _eased_lyrics(tmp_path)
    base = ["retime", info.file, "--target", info.target, "--sketch", sketch, "--json", "--force"]
    timed = run_cli(*base, "-o", tmp_path / "a.pass.usda")
    assert timed.code == 0, timed.err
    said = _uncertain(timed.err, "start")
    assert len(said) == 1, timed.err
    option = said[0].split("; --start ")[1].split(" times that reading")[0]
    frames = float(said[0].split("every key would be ")[1].split(" frames earlier")[0])
    other = run_cli(*base, "-o", tmp_path / "b.pass.usda", "--start", option)
    assert other.code == 0, other.err
    assert _uncertain(other.err, "start") == []  # the person chose: nothing left to warn of
    a = np.array(json.loads(timed.out)["new_key_times"])
    b = np.array(json.loads(other.out)["new_key_times"])
    # the first key keeps its time; every other key moves by what the warning said
    assert a[0] == b[0] and np.allclose(a[1:] - b[1:], frames, atol=0.5), (a - b, frames)
    first = run_cli(*base, "-o", tmp_path / "c.pass.usda", "--start", "first")
    assert first.code == 0 and np.allclose(json.loads(first.out)["new_key_times"], a)  # what auto timed: eased from the first sample


def test_retime_check_prints_the_key_shifts_of_both_readings_of_an_uncertain_start(tmp_path) -> None:
    from support import run_cli

    info, sketch = _eased_lyrics(tmp_path)
    run = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "--check", "--json")
    assert run.code == 0, run.err
    (reading,) = json.loads(run.out)["readings"]
    assert reading["end"] == "start" and reading["option"].startswith("--start ")
    timed, other = np.array(reading["timed_shift"]), np.array(reading["other_shift"])
    assert timed[0] == other[0] == 0.0 and np.all(other[1:] < timed[1:] - 5.0)  # resting until then: every key earlier
    text = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "--check")
    lines = [ln.strip() for ln in text.out.splitlines()]
    assert any(ln.startswith("start, as timed: keys move +0.00 .. ") for ln in lines), text.out
    assert any(ln.startswith(f"start, with {reading['option']}: keys move ") and "frames from the timed reading" in ln
               for ln in lines), text.out


@pytest.mark.parametrize(("option", "needle"), [
    (("--start", "99"), "the sketch runs from"),
    (("--end", "soon"), "use auto, last, or a time in the sketch"),
    (("--start", "last"), "use auto, first, or a time in the sketch"),
    (("--start", "5", "--end", "4"), "would end"),
])
def test_a_start_or_end_outside_the_sketch_or_not_a_reading_is_one_usage_line(tmp_path, option, needle) -> None:
    from support import assert_one_line_error, run_cli

    info, sketch = _eased_lyrics(tmp_path)
    run = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", tmp_path / "x.pass.usda", *option)
    assert_one_line_error(run, 2, needle)
    assert not (tmp_path / "x.pass.usda").exists()


def test_a_start_whose_other_reading_is_the_first_sample_names_start_first_and_choosing_it_lands_on_the_timing(tmp_path) -> None:
    # the lyrics eased in from its first sample (minimum-jerk), whose first 0.8 s under the hand's wobble fit a rest
    # best: timed as resting until 0.79 s (every key ~18 frames off), said uncertain since that "rest" drifts; the
    # other reading is the first sample, and the person who takes it gets the acted timing
    from support import HAND, perform_on

    from usdretime import shots
    from usdretime.synth import Ease
    from usdretime.usd.stage import open_stage

    info = shots.build_shot("lyrics", tmp_path)
    stage = open_stage(info.file)
    new = np.asarray(info.new_times, dtype=np.float64)
    ease = Ease("minimum-jerk", "at once")
    sk = perform_on(stage, info.target, info.view, new, seed=8, ease=ease, **HAND)
    truth = ease.key_times(new)
    timed = retime(stage, info.target, sk, view=info.view)
    assert ("start", "first") in timed.timing.other_ends
    said = [w for w in timed.warnings if w.startswith("the sketch's start is uncertain: ")]
    assert len(said) == 1 and "--start first times that reading" in said[0], said
    assert np.abs(timed.new_key_times - truth).mean() > 10.0
    chosen = retime(stage, info.target, sk, view=info.view, start="first")
    err = np.abs(chosen.new_key_times - truth)
    assert err.mean() < 0.5 and not [w for w in chosen.warnings if "start is uncertain" in w], (err.mean(), chosen.warnings)
