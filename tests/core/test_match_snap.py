"""Snapping: --snap [STEP] rounds the new key times, in order, reporting collisions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from support import assert_one_line_error, run_cli
from timing_cases import BALL, KEYS, ball_stage, perform_part, saved
from usdretime.errors import UsageError
from usdretime.usd.record import RECORD_KEY, from_vt
from usdretime.passes.retime import retime
from usdretime.timing._shaping import TimingOptions
from usdretime.timing._snap import check_step, snap_times, snap_warp
from usdretime.timing._warp import TimeWarp


def test_rounding_keeps_order_and_moves_collisions_to_the_next_free_frame() -> None:
    out, moved = snap_times(np.array([0.0, 0.4, 0.6, 2.2, 2.4, 7.5]), 1.0)
    assert out.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 8.0]
    assert moved == (1, 2, 3, 4)


def test_a_step_snaps_to_its_multiples() -> None:
    out, moved = snap_times(np.array([0.9, 3.2, 4.9, 5.1]), 2.0)
    assert out.tolist() == [0.0, 4.0, 6.0, 8.0] and moved == (2, 3)  # 4.9 -> 4 taken, 5.1 -> 6 taken


def test_every_other_sample_follows_the_snapped_keys() -> None:
    w = TimeWarp(np.array([0.0, 10.0, 20.0]), np.array([0.0, 7.4, 21.6]))
    s = snap_warp(w, w.old, 1.0)
    assert s.warp(w.old) == pytest.approx([0.0, 7.0, 22.0]) and s.moved == ()
    assert s.warp(5.0) == pytest.approx(3.5)  # halfway between keys stays halfway
    assert s.warp(30.0) == pytest.approx(32.0)  # after the last key: slope 1 from the snapped key


@pytest.mark.parametrize("step", [0.0, -1.0, float("nan")])
def test_a_step_of_zero_or_less_is_a_usage_error(step: float) -> None:
    with pytest.raises(UsageError, match="positive"):
        check_step(step)


def test_retime_snaps_a_partial_range_and_reports_the_collision() -> None:
    stage = ball_stage()
    known = np.array([12.0, 12.3, 12.6, 20.0, 30.0])  # keys 2 and 3 both round to 12..13
    sketch = perform_part(stage, 12, 36, known, seed=4)
    tp = retime(stage, BALL, sketch, shaping=TimingOptions(key_range=(12, 36), snap=1.0))
    new = tp.new_key_times
    assert np.all(new == np.round(new)) and np.all(np.diff(new) >= 1)
    assert new[:3].tolist() == [0.0, 6.0, 12.0] and new[3] == 13.0 and new[4] == 14.0
    assert any("key 3" in m and "moved to 13" in m for m in tp.timing.messages)
    assert new[7:] - KEYS[7:] == pytest.approx(np.full(2, new[6] - 36.0))
    rec = from_vt(tp.layer.customLayerData[RECORD_KEY])
    assert rec["options"]["snap"] == 1.0 and rec["options"]["messages"] == list(tp.timing.messages)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("snap")
    stage = ball_stage(d / "ball.usda")
    saved(perform_part(stage, 0, 48, KEYS * 0.8 + np.array([0, 0.3, -0.2, 0.4, 0, 0.1, 0.2, -0.3, 0]), seed=5), d / "take.json")
    return d


@pytest.mark.parametrize("step, grid", [([], 1.0), (["2"], 2.0)])
@pytest.mark.slow
def test_cli_snap_puts_every_key_on_the_grid(files: Path, step: list[str], grid: float) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", BALL, "--sketch", files / "take.json", "-o", files / "p.usda",
                "--force", "--json", "--snap", *step)
    assert r.code == 0, r.err
    new = np.array(json.loads(r.out)["new_key_times"])
    assert np.all(np.abs(new / grid - np.round(new / grid)) < 1e-9) and np.all(np.diff(new) > 0)


@pytest.mark.parametrize("step, needle", [("0", "positive"), ("-2", "positive"), ("two", "invalid float")])
def test_cli_bad_snap_steps_are_one_clear_line(files: Path, step: str, needle: str) -> None:
    r = run_cli("retime", files / "ball.usda", "--target", BALL, "--sketch", files / "take.json", "-o", files / "bad.usda",
                "--force", "--snap", step)
    assert_one_line_error(r, 2, needle)
