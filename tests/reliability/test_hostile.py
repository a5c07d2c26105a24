"""Hostile files: sketch and USD files are data. Nothing in them is executed or chooses where to
write or what to delete; a root's and a pass's recorded metadata is validated before use."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli


@pytest.fixture
def shot(tmp_path: Path):
    from usdretime import shots

    info, sketch = shots.build("ball", tmp_path)
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", tmp_path / "root.pass-001.usda", "--root", tmp_path / "root.usda")
    assert r.code == 0, r.err
    return tmp_path / "root.usda", sketch, info


def _edit_record(path: Path, fn) -> None:
    from pxr import Sdf

    from usdretime.usd.layers import RECORD_KEY, from_vt, to_vt

    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    rec = from_vt(layer.customLayerData[RECORD_KEY])
    fn(rec)
    data = dict(layer.customLayerData)
    data[RECORD_KEY] = to_vt(rec)
    layer.customLayerData = data
    layer.Export(str(path))


def test_remove_delete_never_deletes_a_file_the_record_points_at(shot, tmp_path: Path) -> None:
    root, _, _ = shot
    victim = tmp_path / "elsewhere" / "precious.usda"
    victim.parent.mkdir()
    victim.write_text("#usda 1.0\n")
    _edit_record(root, lambda r: r["passes"].append({"number": 2, "file": str(victim), "muted": True}) or r.update(next=3))
    r = run_cli("passes", root, "remove", "2", "--delete")
    assert_one_line_error(r, 1, "was not deleted")
    assert victim.exists()


@pytest.mark.parametrize(
    "damage, needle",
    [
        (lambda r: r["passes"][0].update(muted="false"), "'muted'"),
        (lambda r: r.update(next=-5), "'next'"),
        (lambda r: r.update(next="9; rm -rf /"), "'next'"),
        (lambda r: r["passes"][0].update(number=True), "pass number"),
        (lambda r: r["passes"][0].update(file="../../etc/passwd"), "not a usd layer path"),
        (lambda r: r["passes"].append(dict(r["passes"][0])), "twice"),
        (lambda r: r.update(passes="all of them"), "'passes'"),
        (lambda r: r.update(range=["0", "inf"]), "'range'"),
    ],
    ids=["muted-string", "next-negative", "next-text", "number-bool", "file-not-usd", "duplicate", "passes-text", "range-text"],
)
@pytest.mark.slow
def test_a_damaged_root_record_is_refused_in_one_line(shot, damage, needle) -> None:
    from reliability.common import files_state

    root, sketch, info = shot
    _edit_record(root, damage)
    before = files_state(root.parent)
    for argv in (["passes", root], ["passes", root, "mute", "1"], ["retime", root, "--onto", "--target", info.target, "--sketch", sketch]):
        r = run_cli(*argv)
        assert_one_line_error(r, 1, "record is damaged", needle)
    assert files_state(root.parent) == before


@pytest.mark.slow
def test_a_pass_record_with_escapes_and_wrong_types_lists_safely(shot) -> None:
    root, _, _ = shot

    def damage(r):
        r["target"] = "/World/Ball\x1b[2J\x1b]0;pwned\x07"
        r["group"] = ["/World\x1b[31m", 3]
        r["keys"] = "many"
        r["range"] = {"old": "abc", "new": [1, 1e999]}
        r["view"] = {"matrix": "x", "exec": "rm"}
        r["created"] = 12

    _edit_record(root.parent / "root.pass-001.usda", damage)
    for argv in (["passes", root], ["passes", root, "--json"]):
        r = run_cli(*argv)
        assert r.code == 0, r.err
        assert "\x1b" not in r.out and "\x07" not in r.out
    doc = json.loads(run_cli("passes", root, "--json").out)
    assert doc["passes"][0]["group"] == ["?"]


def test_sketch_and_shot_contents_are_never_executed(shot, tmp_path: Path) -> None:
    """Strings that would run code if anything evaluated them, and paths that would write elsewhere."""
    root, sketch, info = shot
    doc = json.loads(sketch.read_text())
    doc["view"] = "__import__('os').system('touch PWNED')"
    doc["info"] = {"device": "$(touch PWNED2)", "output": "/tmp/usdretime-pwned.usda", "__class__": "os.system"}
    evil = tmp_path / "evil.json"
    evil.write_text(json.dumps(doc))
    before = set(p.name for p in tmp_path.iterdir())
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", evil, "-o", tmp_path / "o.usda", cwd=tmp_path)
    assert r.code in (0, 1, 2)
    assert "Traceback" not in r.err
    after = set(p.name for p in tmp_path.iterdir())
    assert not (after - before - {"o.usda", "ball.retimed.usda", ".ball.retimed.usda.lock"}), after - before
    assert not Path("/tmp/usdretime-pwned.usda").exists()
    assert not list(tmp_path.glob("PWNED*"))


def test_a_shot_that_pretends_to_be_a_root_writes_only_beside_itself(tmp_path: Path, shot) -> None:
    """A user file carrying a fake stack record aimed at another folder: the new pass goes beside the
    root named on the command line, never where the record points."""
    root, sketch, info = shot
    other = tmp_path / "other"
    other.mkdir()
    _edit_record(root, lambda r: r["passes"][0].update(file="./other/../root.pass-001.usda") or r.update(next=7))
    r = run_cli("retime", root, "--onto", "--target", info.target, "--sketch", sketch)
    assert r.code == 0, r.err
    assert (root.parent / "root.pass-007.usda").exists()
    assert list(other.iterdir()) == []
