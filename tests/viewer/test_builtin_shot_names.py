"""``usdretime shots`` lists the built-in shots, and their names work as the SHOT of peaks and retime,
built into the current folder as ``view`` builds them; a real file of that name stays the file."""

from __future__ import annotations

import json

import pytest
from pxr import Usd

from usdretime import shots
from usdretime.cli import main as cli_main


def test_shots_lists_every_built_in_with_its_target_and_view(capsys):
    assert cli_main(["shots", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == shots.all_names()
    ball = next(r for r in rows if r["name"] == "ball")
    assert ball["target"] == "/World/Ball" and ball["view"] == "front"
    assert next(r for r in rows if r["name"] == "skinned")["joint"] == "LeftFoot"
    assert cli_main(["shots"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(rows) and out[0].startswith("ball ")


def test_peaks_and_retime_take_a_built_in_name_and_build_it_into_the_current_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli_main(["peaks", "ball", "--target", "/World/Ball", "--json"]) == 0
    cap = capsys.readouterr()
    by_name = json.loads(cap.out)
    assert f"built {tmp_path / 'ball.usda'}" in cap.err and (tmp_path / "ball.usda").exists()
    assert cli_main(["peaks", str(tmp_path / "ball.usda"), "--target", "/World/Ball", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == by_name  # the name means exactly that file
    assert cli_main(["retime", "ball", "--target", "/World/Ball", "--sketch", "ball.sketch.json", "-o", "ball.pass.usda"]) == 0
    assert "already built here" in capsys.readouterr().err  # the file built before is used again, not rebuilt
    root = Usd.Stage.Open(str(tmp_path / "ball.retimed.usda"))
    assert root.GetPrimAtPath("/World/Ball").GetAttribute("xformOp:translate").GetTimeSamples()


def test_a_name_that_is_neither_a_file_nor_a_built_in_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli_main(["peaks", "balll", "--target", "/World/Ball"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "balll" in err[0] and "ball, lyrics" in err[0] and "Traceback" not in err[0]
