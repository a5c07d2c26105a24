"""A journal is trusted only for the file its own run wrote: in its root's folder, with the size and hash
it recorded, a pass the root never numbered; any other journal is set aside with a warning, nothing deleted."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from support import run_cli

R = ("--target", "/World/Ball", "--sketch", "ball.sketch.json")


def _root_with_two_passes(work: Path) -> Path:
    r = run_cli("retime", "ball.usda", *R, "-o", "root.pass-001.usda", "--root", "root.usda", cwd=work)
    assert r.code == 0, r.err
    r = run_cli("retime", "root.usda", "--onto", *R, cwd=work)
    assert r.code == 0, r.err
    return work / "root.usda"


def _plant(work: Path, doc: dict) -> None:
    (work / ".root.usda.pending").write_text(json.dumps(doc))


def _digest(p: Path) -> dict:
    data = p.read_bytes()
    return {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def test_a_journal_naming_a_kept_pass_deletes_nothing(work: Path) -> None:
    """`passes root.usda remove 2` keeps the file; a journal naming it (as the journal's old form, by absolute
    path, or by name with its true size and hash) and an unrelated `passes root.usda mute 1`: the kept pass
    is still there, byte for byte."""
    _root_with_two_passes(work)
    r = run_cli("passes", "root.usda", "remove", "2", cwd=work)
    assert r.code == 0 and "kept" in r.out, (r.out, r.err)
    kept = work / "root.pass-002.usda"
    data = kept.read_bytes()
    for doc in ({"pid": 999999, "pass": str(kept.resolve()), "number": 2},
                {"pid": 999999, "root": "root.usda", "pass": kept.name, "number": 2, **_digest(kept)}):
        _plant(work, doc)
        r = run_cli("passes", "root.usda", "mute" if "size" not in doc else "unmute", "1", cwd=work)
        assert r.code == 0, r.err
        assert kept.read_bytes() == data, doc
        assert not (work / ".root.usda.pending").exists()
    aside = [p.name for p in work.iterdir() if p.name.startswith(".root.usda.pending.set-aside-")]
    assert aside, "the journal that does not prove its pass is set aside"
    assert "warning:" in r.err and "set aside" in r.err and "nothing was deleted" in r.err


def test_a_journal_naming_a_file_in_another_folder_deletes_nothing(work: Path, tmp_path: Path) -> None:
    """A journal naming a pass-shaped file in another folder (a copy of this root's pass 2, whose record says
    so): it stays, and the journal is set aside with one warning."""
    _root_with_two_passes(work)
    (tmp_path / "other").mkdir()
    victim = tmp_path / "other"
    outside = victim / "root.pass-002.usda"
    shutil.copyfile(work / "root.pass-002.usda", outside)
    r = run_cli("passes", "root.usda", "remove", "2", "--delete", cwd=work)
    assert r.code == 0, r.err
    import reliability.common as common

    before = common.hashes(victim)
    _plant(work, {"pid": 999999, "pass": str(outside), "number": 2, **_digest(outside)})
    r = run_cli("passes", "root.usda", "mute", "1", cwd=work)
    assert r.code == 0, r.err
    assert common.hashes(victim) == before
    assert [l for l in r.err.splitlines() if l.startswith("warning:")], r.err


def test_a_pass_whose_content_differs_from_the_journal_is_kept(work: Path) -> None:
    """The journal of a killed run names pass 3 with a size and hash; the file at that name is another
    (same record, other bytes): kept, and the journal set aside."""
    _root_with_two_passes(work)
    shutil.copyfile(work / "root.pass-002.usda", work / "root.pass-003.usda")
    with open(work / "root.pass-003.usda", "a") as f:
        f.write("\n")
    theirs = (work / "root.pass-003.usda").read_bytes()
    _plant(work, {"pid": 999999, "root": "root.usda", "pass": "root.pass-003.usda", "number": 3, "size": 1, "sha256": "0" * 64})
    r = run_cli("passes", "root.usda", "mute", "1", cwd=work)
    assert r.code == 0, r.err
    assert (work / "root.pass-003.usda").read_bytes() == theirs
    assert "set aside" in r.err
