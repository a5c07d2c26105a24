"""The built-in shots: real USD files with the stated target, and honest shipped sketches."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from usdretime import shots
from usdretime.sketch import read_sketch


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Every shot built once into one folder: name -> (ShotInfo, sketch path, open stage)."""
    from pxr import Usd

    d = tmp_path_factory.mktemp("shots")
    out = {}
    for name in shots.names():
        info, sketch = shots.build(name, d)
        out[name] = (info, sketch, Usd.Stage.Open(str(info.file)))
    return out


def _path(built: dict, name: str):
    from usdretime.usd.motion import motion_path

    info, _, stage = built[name]
    return motion_path(stage, info.target)


@pytest.mark.parametrize("name", shots.names())
def test_each_shot_opens_with_its_target_keys_and_shot_metadata(built: dict, name: str) -> None:
    from pxr import UsdGeom

    info, _, stage = built[name]
    assert info.name == name and info.file.name == f"{name}.usda"
    assert stage.GetTimeCodesPerSecond() == 24.0 and stage.GetFramesPerSecond() == 24.0
    assert stage.GetRootLayer().defaultPrim
    assert stage.GetPrimAtPath(info.target).IsA(UsdGeom.Xformable)
    path = _path(built, name)
    assert len(path.key_times) >= 2
    assert stage.GetStartTimeCode() == path.key_times[0]
    assert stage.GetEndTimeCode() >= path.key_times[-1]
    assert info.view in ("front", "side", "top")
    assert info.description


@pytest.mark.parametrize("name", shots.names())
def test_intended_timing_covers_exactly_the_targets_keys(built: dict, name: str) -> None:
    info, _, _ = built[name]
    path = _path(built, name)
    np.testing.assert_array_equal(np.array(info.old_times), path.key_times)
    new = np.array(info.new_times)
    assert new[0] == info.old_times[0]  # the first key keeps its time
    assert np.all(np.diff(new) > 0)
    assert not np.allclose(np.diff(new), np.diff(new)[0])  # it is a real re-timing, not even spacing


@pytest.mark.parametrize("name", shots.names())
def test_shipped_sketch_is_what_the_generator_makes(built: dict, name: str) -> None:
    from usdretime.shots.generate import sketch_text

    shipped = shots.sketch_path(name).read_text(encoding="utf-8")
    assert sketch_text(name) == shipped
    assert built[name][1].read_text(encoding="utf-8") == shipped  # build() copies it unchanged


@pytest.mark.parametrize("name", shots.names())
def test_shipped_sketch_is_modest_and_says_how_it_was_made(name: str) -> None:
    p = shots.sketch_path(name)
    assert p.stat().st_size < 300 * 1024
    sk = read_sketch(p)
    assert sk.info["generator"] == "usdretime.synth.perform"
    assert sk.info["shot"] == name
    assert sk.info["made_by"] == "python -m usdretime.shots.generate"
    assert sk.info["parameters"]["rate"] == 120.0
    assert sk.info["parameters"]["wobble"] > 0 and sk.info["parameters"]["jitter"] > 0
    assert sk.view == shots.SHOTS[name].VIEW
    np.testing.assert_allclose(np.median(np.diff(sk.t)), 1 / 120.0, atol=1e-6)


@pytest.mark.parametrize("name", shots.names())
def test_shipped_sketch_lasts_as_long_as_the_intended_timing(built: dict, name: str) -> None:
    info = built[name][0]
    sk = read_sketch(shots.sketch_path(name))
    assert sk.duration == pytest.approx((info.new_times[-1] - info.new_times[0]) / 24.0, abs=1e-5)


def test_registry_lists_the_four_shots_and_refuses_an_unknown_one(tmp_path: Path) -> None:
    assert shots.names() == ["ball", "lyrics", "walk", "character"]
    with pytest.raises(KeyError, match="ball"):
        shots.build("nope", tmp_path)


def test_importing_the_registry_loads_no_pxr() -> None:
    code = "import sys, usdretime.shots, usdretime.synth; print('pxr' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_ball_is_timed_like_physics_slow_apexes_quick_contacts_shorter_bounces(built: dict) -> None:
    from usdretime.shots import ball

    info = built["ball"][0]
    path = _path(built, "ball")
    old, new = np.array(info.old_times), np.array(info.new_times)
    np.testing.assert_allclose(np.diff(old), ball.STEP)  # blocked: evenly spaced keys
    y = path.key_positions[:, 1]
    contacts = np.flatnonzero(np.isclose(y, ball.RADIUS))
    apexes = np.flatnonzero((np.r_[True, y[1:] > y[:-1]]) & (np.r_[y[:-1] > y[1:], True]))
    assert len(contacts) == ball.BOUNCES and len(apexes) == ball.BOUNCES
    bounce_frames = np.diff(new[contacts])
    assert np.all(np.diff(bounce_frames) < 0)  # each bounce shorter
    assert np.all(np.diff(y[apexes]) < 0)  # and lower
    # an interval next to an apex takes longer than the interval next to the contact of the same half
    d = np.diff(new)
    for a in apexes[1:]:
        assert d[a - 1] > 2 * d[a - 3] and d[a] > 2 * d[a + 2]


@pytest.mark.parametrize("name", shots.names())
def test_group_is_the_subtree_of_the_targets_highest_animated_ancestor(built: dict, name: str) -> None:
    from usdretime.usd.motion import is_animated

    info, _, stage = built[name]
    prim, highest = stage.GetPrimAtPath(info.target), info.target
    while prim and not prim.IsPseudoRoot():
        if is_animated(prim):
            highest = str(prim.GetPath())
        prim = prim.GetParent()
    assert info.group == (highest,)


def test_lyrics_cursor_lands_on_each_word_on_its_beat(built: dict) -> None:
    from usdretime.shots import lyrics

    info, _, stage = built["lyrics"]
    root = stage.GetPrimAtPath("/Lyrics")
    assert root.GetAttribute("lyrics:line").Get() == "Dashing through the snow, in a one-horse open sleigh"
    words = list(root.GetAttribute("lyrics:words").Get())
    assert words == ["Dashing", "through", "the", "snow,", "in", "a", "one-horse", "open", "sleigh"]
    markers = stage.GetPrimAtPath("/Lyrics/Words").GetChildren()
    assert [m.GetAttribute("lyrics:word").Get() for m in markers] == words
    path = _path(built, "lyrics")
    landings = path.key_positions[0:-1:2]  # landing, apex, landing, ..., landing, hold
    marker_x = [m.GetAttribute("xformOp:translate").Get()[0] for m in markers]
    np.testing.assert_allclose(landings[:, 0], marker_x, atol=1e-12)
    np.testing.assert_allclose(path.key_positions[-1], path.key_positions[-2])  # holds on "sleigh"
    np.testing.assert_allclose(np.diff(info.old_times), lyrics.STEP)
    new = np.array(info.new_times)
    np.testing.assert_allclose(new[0:-1:2], 1.0 + 12.0 * np.array(lyrics.BEATS))  # 120 BPM at 24 fps
    assert new[10] - new[8] == 6.0  # "in" -> "a": an eighth note
    assert new[-1] - new[-2] == 48.0  # "sleigh": a whole note


def test_walk_foot_holds_in_world_space_and_limps_on_the_second_step(built: dict) -> None:
    from usdretime.shots import walk

    info, _, stage = built["walk"]
    path = _path(built, "walk")
    np.testing.assert_allclose(np.diff(info.old_times), walk.STEP)
    holds = [(0, 1), (5, 6), (10, 11), (15, 16)]
    for i, j in holds:
        a, b = path.key_index[i], path.key_index[j]
        np.testing.assert_allclose(path.positions[a : b + 1], np.broadcast_to(path.positions[a], (b - a + 1, 3)), atol=1e-12)
    moving = np.linalg.norm(np.diff(path.key_positions, axis=0), axis=1)
    assert np.count_nonzero(moving < 1e-12) == len(holds)
    from usdretime.usd.views import resolve_view

    x = resolve_view(stage, "side").project(path.positions)[:, 0]
    assert np.all(np.diff(x) >= -1e-12) and x[-1] - x[0] == pytest.approx(3.0)  # walks to the right
    new = np.array(info.new_times)
    swing = [new[5] - new[1], new[10] - new[6], new[15] - new[11]]
    plant = [new[6] - new[5], new[11] - new[10], new[16] - new[15]]
    assert swing[1] > 1.5 * swing[0] and swing[1] > 1.5 * swing[2]
    assert plant[1] > 1.5 * plant[0] and plant[1] > 1.5 * plant[2]
    other = stage.GetPrimAtPath(walk.OTHER).GetAttribute("xformOp:translate").GetTimeSamples()
    assert set(other) - set(info.old_times)  # the other foot has keys at other times


def test_character_has_splines_visibility_points_and_keys_at_other_times(built: dict) -> None:
    from pxr import Ts

    info, _, stage = built["character"]
    hand_times = set(info.old_times)
    assert stage.GetPrimAtPath("/Character").GetAttribute("xformOp:translate").GetNumTimeSamples() >= 2
    antenna = stage.GetAttributeAtPath("/Character/Head/Antenna.xformOp:rotateZ")
    assert antenna.HasSpline() and antenna.GetNumTimeSamples() == 0
    spline = antenna.GetSpline()
    assert spline.GetCurveType() == Ts.CurveTypeBezier
    knots = list(spline.GetKnots().values())
    assert len(knots) >= 3
    assert all(k.GetPostTanSlope() != 0 and k.GetPostTanWidth() > 0 and k.GetPreTanWidth() > 0 for k in knots)
    assert antenna.Get(10.0) != pytest.approx(np.interp(10.0, [2.5, 18.0], [0.0, 25.0]), abs=1e-3)  # curved
    others = (
        "/Character/Head.xformOp:rotateY",
        "/Character/Head.xformOp:rotateX",
        "/Character/Head.character:blink",
        "/Character/Tail.visibility",
        "/Character/Body/Belly.points",
    )
    for p in others:
        attr = stage.GetAttributeAtPath(p)
        times = attr.GetTimeSamples()
        assert len(times) >= 2, p
        assert not set(times) & hand_times, p  # keyed at other times than the hand
    assert [k.GetTime() for k in knots] and not {k.GetTime() for k in knots} & hand_times
    vis = stage.GetAttributeAtPath("/Character/Tail.visibility")
    assert {vis.Get(t) for t in vis.GetTimeSamples()} == {"invisible", "inherited"}
    assert stage.GetAttributeAtPath("/Character/Head.character:blink").IsCustom()
    pts = stage.GetAttributeAtPath("/Character/Body/Belly.points")
    a, b = (np.array(pts.Get(t)) for t in pts.GetTimeSamples()[:2])
    assert a.shape == b.shape and not np.allclose(a, b)
    path = _path(built, "character")
    hold = path.key_positions[2], path.key_positions[3]
    np.testing.assert_allclose(hold[0], hold[1], atol=1e-12)  # the pause at the top is a world hold


@pytest.mark.parametrize("name", shots.names())
def test_shipped_sketch_has_the_paths_features_at_the_default_threshold(built: dict, name: str) -> None:
    from usdretime.timing._features import find_features
    from usdretime.usd.views import resolve_view

    info, sketch, stage = built[name]
    path_xy = resolve_view(stage, info.view).project(_path(built, name).positions)
    kinds = [f.kinds for f in find_features(path_xy)]
    assert [f.kinds for f in find_features(read_sketch(sketch).xy)] == kinds
