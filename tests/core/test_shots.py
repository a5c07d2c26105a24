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
    from usdretime.motion import motion_path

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
    assert shots.names()[0] == "ball"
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
