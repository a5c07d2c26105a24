"""Roots and their passes: `remove --delete` never takes a pass another root names; a shot folder copied,
moved or renamed whole keeps working, and none of it touches the original."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli

from reliability.common import hashes

R = ("--target", "/World/Ball", "--sketch", "ball.sketch.json")


def _root(work: Path) -> Path:
    r = run_cli("retime", "ball.usda", *R, "-o", "root.pass-001.usda", "--root", "root.usda", cwd=work)
    assert r.code == 0, r.err
    return work / "root.usda"


def test_remove_delete_refuses_while_another_root_names_the_pass(work: Path) -> None:
    """`cp rootA.usda rootC.usda; passes rootA.usda remove 1 --delete`: refused, naming rootC; nothing changed."""
    _root(work)
    shutil.copyfile(work / "root.usda", work / "rootC.usda")
    before = hashes(work)
    r = run_cli("passes", "root.usda", "remove", "1", "--delete", cwd=work)
    assert_one_line_error(r, 1, "rootC.usda", "not deleted")
    assert hashes(work) == before
    r = run_cli("passes", "rootC.usda", cwd=work)
    assert r.code == 0 and "MISSING" not in r.out.upper(), r.out


def _every_command(folder: Path) -> None:
    """List, mute, unmute, stack a pass, delete it and the first: each must work in ``folder``."""
    for argv in (("passes", "root.usda"), ("passes", "root.usda", "mute", "1"), ("passes", "root.usda", "unmute", "1"),
                 ("retime", "root.usda", "--onto", *R), ("passes", "root.usda", "remove", "2", "--delete"),
                 ("passes", "root.usda", "remove", "1", "--delete")):
        r = run_cli(*argv, cwd=folder)
        assert r.code == 0, (argv, r.err)
    assert not (folder / "root.pass-001.usda").exists() and not (folder / "root.pass-002.usda").exists()


@pytest.mark.parametrize("how", ["copy", "move", "rename"])
def test_a_shot_folder_copied_moved_or_renamed_keeps_working(work: Path, tmp_path: Path, how: str) -> None:
    _root(work)
    if how == "copy":
        there = tmp_path / "handed-on"
        shutil.copytree(work, there, symlinks=True)
        original = hashes(work)
        _every_command(there)
        assert hashes(work) == original, "a command on the copy touched the original"
    else:
        there = (tmp_path / "elsewhere" / "shot") if how == "move" else tmp_path / "work-v2"
        there.parent.mkdir(exist_ok=True)
        os.rename(work, there)
        _every_command(there)


def test_a_pass_recording_its_root_by_absolute_path_still_reads(work: Path) -> None:
    """Records written before roots were kept relative name the root's real path: in place they work as before."""
    from pxr import Sdf

    from usdretime.usd.record import RECORD_KEY, from_vt, to_vt

    root = _root(work)
    p = work / "root.pass-001.usda"
    layer = Sdf.Layer.OpenAsAnonymous(str(p))
    rec = from_vt(layer.customLayerData[RECORD_KEY])
    assert not os.path.isabs(rec["stack"]["root"])  # written relative to the pass
    rec["stack"]["root"] = os.path.realpath(root)
    layer.customLayerData = {RECORD_KEY: to_vt(rec)}
    layer.Export(str(p))
    r = run_cli("passes", "root.usda", cwd=work)
    assert r.code == 0, r.err
    r = run_cli("passes", "root.usda", "remove", "1", "--delete", cwd=work)
    assert r.code == 0, r.err
    assert not p.exists()
