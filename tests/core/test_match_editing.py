"""Peak editing: the API the viewer calls, and --path-peaks / --sketch-peaks on the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from support import assert_one_line_error, run_cli
from usdretime.timing._editing import add_feature, apply_edits, edited_correspondence, parse_edits, remove_feature
from usdretime.errors import MatchError, UsageError
from usdretime.timing._features import find_features

XY = np.column_stack([np.linspace(0, 4, 81), np.abs(np.sin(np.linspace(0, 2 * np.pi, 81)))])
T = np.linspace(0.0, 2.0, 81)


def test_removing_and_adding_features_keeps_them_in_order_along_the_curve() -> None:
    f = find_features(XY, 0.04)
    assert [x.kind for x in f] == ["start", "y-max", "y-min", "y-max", "end"]
    g = remove_feature(f, 2)
    assert [x.kind for x in g] == ["start", "y-max", "y-max", "end"]
    h = add_feature(XY, g, 30)
    assert [x.index for x in h] == [0, f[1].index, 30, f[3].index, 80]
    assert h[2].s == pytest.approx(np.interp(30, np.arange(81), np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(XY, axis=0), axis=1))])) / np.sum(np.linalg.norm(np.diff(XY, axis=0), axis=1)))


def test_edits_by_time_and_position_pick_the_nearest_sample() -> None:
    f = find_features(XY, 0.04)
    out = apply_edits(XY, T, f, parse_edits("+t0.61 +3.5,0.7", "--path-peaks"))
    added = [x.index for x in out if x.kinds == ("edited",)]
    assert 24 in added and int(np.argmin(np.linalg.norm(XY - [3.5, 0.7], axis=1))) in added


@pytest.mark.parametrize("n", [0, 4, 9])
def test_removing_the_start_the_end_or_a_missing_feature_is_refused(n: int) -> None:
    with pytest.raises(MatchError, match=f"feature {n}"):
        remove_feature(find_features(XY, 0.04), n)


def test_an_unreadable_edit_is_a_usage_error_naming_the_forms() -> None:
    with pytest.raises(UsageError, match=r"\+tT"):
        parse_edits("+q", "--path-peaks")


def test_edited_features_must_pair_up() -> None:
    f = find_features(XY, 0.04)
    with pytest.raises(MatchError, match="add or remove features"):
        edited_correspondence(f, remove_feature(f, 1))


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("demo")
    assert run_cli("demo", d).code == 0
    return d


def test_cli_edits_on_both_curves_are_what_the_pass_records(demo: Path, tmp_path: Path) -> None:
    run = run_cli(
        "retime", demo / "ball.usda", "--target", "/World/Ball", "--sketch", demo / "ball.sketch.json",
        "-o", tmp_path / "p.usda", "--root", tmp_path / "r.usda", "--path-peaks=-3", "--sketch-peaks=-3",
    )
    assert run.code == 0, run.err
    assert "by edited" in run.out
    from pxr import Sdf

    rec = dict(Sdf.Layer.FindOrOpen(str(tmp_path / "p.usda")).customLayerData)
    text = json.dumps(rec, default=str)
    assert '"method": "edited"' in text or "'method': 'edited'" in text or "edited" in text


@pytest.mark.parametrize(
    "args, code, needles",
    [
        (["--path-peaks=-9"], 1, ["feature 9 does not exist"]),
        (["--sketch-peaks=-0"], 1, ["feature 0 is the start"]),
        (["--path-peaks=-3"], 1, ["add or remove features"]),
        (["--path-peaks", "+t999"], 1, ["time 999 is outside"]),
        (["--sketch-peaks", "bogus"], 2, ["--sketch-peaks", "'bogus'"]),
        (["--path-peaks=+1e308,1e308"], 2, ["--path-peaks", "1e308", "finite number"]),
        (["--sketch-peaks=+tnan"], 2, ["--sketch-peaks", "nan", "finite number"]),
    ],
)
def test_cli_bad_edits_fail_with_one_clear_line(demo: Path, tmp_path: Path, args: list, code: int, needles: list) -> None:
    run = run_cli(
        "retime", demo / "ball.usda", "--target", "/World/Ball", "--sketch", demo / "ball.sketch.json",
        "-o", tmp_path / "p.usda", "--root", tmp_path / "r.usda", *args,
    )
    assert_one_line_error(run, code, *needles)


def test_peaks_shows_the_features_the_edits_leave_as_retime_matches_them(demo: Path) -> None:
    """``peaks --path-peaks/--sketch-peaks`` lists each curve's features with its edits applied, not the unedited ones."""
    base = ("peaks", demo / "ball.usda", "--target", "/World/Ball", "--sketch", demo / "ball.sketch.json", "--json")
    plain = run_cli(*base)
    edited = run_cli(*base, "--path-peaks=-1", "--sketch-peaks=-2")
    assert plain.code == 0 and edited.code == 0, edited.err
    before, after = json.loads(plain.out), json.loads(edited.out)
    assert len(after["path"]) == len(before["path"]) - 1 and after["path"][1] == before["path"][2]
    assert len(after["sketch"]) == len(before["sketch"]) - 1 and after["sketch"][2] == before["sketch"][3]
    assert after["match"] is False  # a different feature removed on each curve: their kinds no longer pair up
