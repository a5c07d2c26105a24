"""The ``usdretime`` command as a user runs it: results, and one clear line for every failure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from support import assert_one_line_error, keyed_prim, new_stage, perform_on, run_cli

from usdretime.sketch import make_sketch, write_sketch


@pytest.fixture(scope="module")
def shot(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """A bouncing ball shot on disk, a good sketch for it, and a few bad inputs beside them."""
    from pxr import UsdGeom

    d = tmp_path_factory.mktemp("cli")
    stage = new_stage(24.0, "Y", 0, 24)
    keyed_prim(stage, "/World/Ball", [0, 6, 12, 18, 24], [(0, 0, 0), (1, 3, 0), (2, 0, 0), (3, 2, 0), (4, 0, 0)])
    keyed_prim(stage, "/World/Depth", [0, 12, 24], [(0, 0, 0), (0, 0, 5), (0, 0, 0)])
    UsdGeom.Scope.Define(stage, "/World/Scope")
    stage.GetRootLayer().Export(str(d / "shot.usda"))
    good = perform_on(stage, "/World/Ball", "front", [0, 4, 13, 19, 30], seed=1, wobble=0.003, jitter=0.001)
    write_sketch(d / "good.json", good)
    one_hop = perform_on(stage, "/World/Ball", "front", [0, 4, 13, 19, 30], seed=1)
    keep = one_hop.t <= one_hop.t[0] + 13 / 24  # only the first hop: fewer features than the path
    write_sketch(d / "short.json", make_sketch(one_hop.t[keep], one_hop.x[keep], one_hop.y[keep]))
    (d / "one.json").write_text(json.dumps({"samples": [[0, 0, 0]]}))
    (d / "back.json").write_text(json.dumps({"samples": [[0, 0, 0], [1, 1, 1], [0.5, 2, 2]]}))
    (d / "nan.csv").write_text("t,x,y\n0,0,0\n1,nan,1\n2,2,2\n")
    (d / "text.usda").write_text("this is not USD at all\n")
    return {"dir": d, "shot": d / "shot.usda"}


def test_retime_writes_a_pass_and_a_root_and_prints_old_and_new_key_times(shot: dict, tmp_path: Path) -> None:
    r = run_cli("retime", shot["shot"], "--target", "/World/Ball", "--sketch", shot["dir"] / "good.json",
                "-o", tmp_path / "p.usda", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["old_key_times"] == [0, 6, 12, 18, 24]
    assert np.abs(np.array(doc["new_key_times"]) - [0, 4, 13, 19, 30]).max() < 0.5
    assert doc["group"] == ["/World/Ball"] and Path(doc["root"]).name == "shot.retimed.usda"
    assert (tmp_path / "p.usda").exists() and (tmp_path / "shot.retimed.usda").exists()


def test_retime_table_names_the_group_and_the_files(shot: dict, tmp_path: Path) -> None:
    r = run_cli("retime", shot["shot"], "--target", "/World/Ball", "--sketch", shot["dir"] / "good.json",
                "-o", tmp_path / "p.usda", "--root", tmp_path / "r.usda")
    assert r.code == 0, r.err
    assert "group: /World/Ball" in r.out and "pass: " in r.out and "root: " in r.out
    assert len([l for l in r.out.splitlines() if "->" in l and l.strip()[0].isdigit()]) == 5


@pytest.mark.slow
def test_retime_refuses_to_overwrite_without_force(shot: dict, tmp_path: Path) -> None:
    args = ("retime", shot["shot"], "--target", "/World/Ball", "--sketch", shot["dir"] / "good.json", "-o", tmp_path / "p.usda")
    assert run_cli(*args).code == 0
    assert_one_line_error(run_cli(*args), 1, "already exists", "--force")
    assert run_cli(*args, "--force").code == 0


@pytest.mark.parametrize(
    "change, code, needles",
    [
        ({"shot": "missing.usda"}, 1, ["missing.usda", "no such USD file"]),
        ({"shot": "text.usda"}, 1, ["text.usda", "not a readable USD file"]),
        ({"target": "/World/Nope"}, 1, ["/World/Nope", "no such prim"]),
        ({"target": "World/Ball"}, 2, ["World/Ball", "absolute prim path"]),
        ({"target": "/World/Scope"}, 1, ["/World/Scope", "not transformable"]),
        ({"target": "/World/Depth"}, 1, ["/World/Depth", "does not move in the front view", "--view"]),
        ({"sketch": "one.json"}, 1, ["one.json", "at least 2"]),
        ({"sketch": "back.json"}, 1, ["back.json", "sample 2 goes back in time"]),
        ({"sketch": "nan.csv"}, 1, ["nan.csv", "sample 1", "non-finite"]),
        ({"sketch": "absent.json"}, 1, ["absent.json", "no such sketch file"]),
        ({"view": "frnt"}, 2, ["frnt", "unknown view"]),
        ({"threshold": "2"}, 2, ["--threshold", "between 0 and 1"]),
    ],
)
@pytest.mark.slow
def test_each_bad_input_gets_one_line_and_an_exit_status(shot: dict, tmp_path: Path, change: dict, code: int, needles: list) -> None:
    d = shot["dir"]
    args = {"shot": "shot.usda", "target": "/World/Ball", "sketch": "good.json", "view": None, "threshold": None}
    args.update(change)
    argv = ["retime", d / args["shot"], "--target", args["target"], "--sketch", d / args["sketch"], "-o", tmp_path / "p.usda"]
    if args["view"]:
        argv += ["--view", args["view"]]
    if args["threshold"]:
        argv += ["--threshold", args["threshold"]]
    r = run_cli(*argv)
    assert_one_line_error(r, code, *needles)
    assert not (tmp_path / "p.usda").exists() and not (tmp_path / "shot.retimed.usda").exists()


@pytest.mark.slow
def test_feature_counts_that_differ_under_match_peaks_give_both_counts_and_suggest_threshold(shot: dict, tmp_path: Path) -> None:
    r = run_cli("retime", shot["shot"], "--target", "/World/Ball", "--sketch", shot["dir"] / "short.json",
                "-o", tmp_path / "p.usda", "--match", "peaks")
    assert_one_line_error(r, 1, "--match peaks", "motion path has 3 feature(s)", "sketch has 1", "--threshold")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_missing_required_option_is_a_one_line_usage_error(shot: dict) -> None:
    r = run_cli("retime", shot["shot"], "--sketch", "x.json", "-o", "p.usda")
    assert_one_line_error(r, 2, "--target")


@pytest.mark.slow
def test_peaks_prints_both_curves_features_and_whether_they_match(shot: dict) -> None:
    r = run_cli("peaks", shot["shot"], "--target", "/World/Ball", "--sketch", shot["dir"] / "good.json", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    kinds = [f["kind"] for f in doc["path"]]
    assert kinds == ["start", "y-max", "y-min", "y-max", "end"]
    assert [f["kind"] for f in doc["sketch"]] == kinds and doc["match"] is True
    assert [f["time"] for f in doc["path"]] == [0, 6, 12, 18, 24]
    table = run_cli("peaks", shot["shot"], "--target", "/World/Ball")
    assert table.code == 0 and "motion path: 3 feature(s)" in table.out


@pytest.mark.slow
def test_demo_runs_the_whole_pipeline_on_the_bouncing_ball(tmp_path: Path) -> None:
    r = run_cli("demo", tmp_path / "demo")
    assert r.code == 0, r.err
    for name in ("ball.usda", "ball.sketch.json", "ball.pass.usda", "ball.retimed.usda"):
        assert (tmp_path / "demo" / name).exists(), name
    assert "old time" in r.out and "root:" in r.out
    again = run_cli("demo", tmp_path / "demo")
    assert_one_line_error(again, 1, "already exists", "--force")


def test_threshold_default_is_stated_in_help() -> None:
    from usdretime.timing._features import DEFAULT_THRESHOLD

    r = run_cli("retime", "--help")
    assert r.code == 0 and f"default {DEFAULT_THRESHOLD}" in " ".join(r.out.split())


@pytest.mark.parametrize("buffered", [False, True])
@pytest.mark.slow
def test_output_cut_short_by_its_reader_ends_quietly_with_whole_files(tmp_path: Path, buffered: bool) -> None:
    import os
    import subprocess
    import sys

    # `usdretime demo | head -0`: the reader is gone before the demo prints (it is still importing
    # USD); no traceback, status 0 (the work is done and its files whole), nothing said. Unbuffered, the
    # first print finds the pipe closed; buffered, the final flush does.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if not buffered:
        env["PYTHONUNBUFFERED"] = "1"
    r, w = os.pipe()
    proc = subprocess.Popen([sys.executable, "-m", "usdretime.cli", "demo", str(tmp_path / "demo")],
                            stdout=w, stderr=subprocess.PIPE, env=env)
    os.close(w)
    os.close(r)
    err = proc.stderr.read().decode()
    assert proc.wait(60) == 0, err
    assert err.strip() == "", err
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err, err
    assert (tmp_path / "demo" / "ball.retimed.usda").exists() and (tmp_path / "demo" / "ball.pass.usda").exists()
