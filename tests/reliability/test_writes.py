"""The set of files a write makes appears whole or not at all; one writer per root; a dead one frees it."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import time
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli

from reliability.common import KILLS, RACES, harness, shot_with_root


@pytest.fixture
def shot(tmp_path: Path):
    """The ball shot with a root holding pass 1 (made through the CLI)."""
    root, sketch, info = shot_with_root(tmp_path)
    return root, sketch, info.target


@pytest.mark.slow
def test_kill_a_writer_at_random_moments(tmp_path: Path, record) -> None:
    """>= 200 SIGKILLs of a forked writer mid-retime: never a partial or missing pass, nothing left over."""
    r = harness("kill", "--kills", str(KILLS), "--seed", "7", "--max-delay", "0.45", "--dir", str(tmp_path))
    assert r.returncode in (0, 1), r.stderr
    out = json.loads(r.stdout)
    record("kill", **out)
    assert out["failures"] == []
    assert out["kills"] == KILLS
    # the kills landed inside the write: between pass and root, and inside USD's export; and writes completed
    # (the harness waits on the files for those moments, so a loaded machine reaches them too)
    assert all(n > 0 for n in out["moments"].values()), out["moments"]
    assert out["left_journal"] > 0 and out["completed_writes"] > 0


@pytest.mark.slow
def test_two_writers_one_root(tmp_path: Path, record) -> None:
    """Two `retime --onto` started together, 50 rounds: one wins, one is refused in one line, no pass lost."""
    r = harness("race", "--rounds", str(RACES), "--dir", str(tmp_path))
    assert r.returncode in (0, 1), r.stderr
    out = json.loads(r.stdout)
    record("race", **out)
    assert out["failures"] == []
    assert out["one_won"] == RACES
    assert out["passes"] == RACES + 1


def _hold(root: Path):
    fd = os.open(root.parent / f".{root.name}.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.pwrite(fd, b"4242", 0)
    return fd


@pytest.mark.parametrize(
    "argv",
    [
        ["retime", "{root}", "--onto", "--target", "{target}", "--sketch", "{sketch}"],
        ["passes", "{root}", "mute", "1"],
        ["passes", "{root}", "remove", "1"],
    ],
    ids=["retime-onto", "mute", "remove"],
)
@pytest.mark.slow
def test_a_held_lock_refuses_in_one_line_and_changes_nothing(shot, argv) -> None:
    from reliability.common import files_state

    root, sketch, target = shot
    fd = _hold(root)
    try:
        before = files_state(root.parent)
        r = run_cli(*[a.format(root=root, sketch=sketch, target=target) for a in argv])
        assert_one_line_error(r, 1, "another usdretime (pid 4242) is writing", str(root), "try again")
        assert files_state(root.parent) == before
    finally:
        os.close(fd)
    r = run_cli(*[a.format(root=root, sketch=sketch, target=target) for a in argv])
    assert r.code == 0, r.err  # the holder is gone: the next run goes ahead


def test_listing_needs_no_lock(shot) -> None:
    root, _, _ = shot
    fd = _hold(root)
    try:
        r = run_cli("passes", root)
        assert r.code == 0, r.err
    finally:
        os.close(fd)


def test_lock_is_reentrant_in_one_process(shot) -> None:
    from usdretime.passes import lock, stack

    root, _, _ = shot
    with lock.root_lock(root):
        assert lock.holds(root)
        stack.mute(root, 1)  # takes the lock again: no self-refusal
        stack.unmute(root, 1)
    assert not lock.holds(root)


def test_uncommitted_pass_is_rolled_back_by_the_next_run(shot) -> None:
    """A kill after the pass's rename but before the root's: the next run takes the pass back out."""
    import shutil

    from usdretime.passes import lock, stack

    root, sketch, target = shot
    st = stack.load(root)
    orphan = stack.default_pass_path(st)
    shutil.copyfile(root.parent / "root.pass-001.usda", orphan)
    # make its record say pass 2, as the killed writer's would
    from pxr import Sdf

    from usdretime.usd.record import RECORD_KEY, from_vt, to_vt

    layer = Sdf.Layer.OpenAsAnonymous(str(orphan))
    rec = from_vt(layer.customLayerData[RECORD_KEY])
    rec["stack"]["number"] = 2
    layer.customLayerData = {RECORD_KEY: to_vt(rec)}
    layer.Export(str(orphan))
    data = orphan.read_bytes()  # the journal records the pass's size and hash just before its rename
    lock.pending_path(root).write_text(json.dumps({"pid": 999999, "root": root.name, "pass": orphan.name, "number": 2,
                                                   "size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
    r = run_cli("retime", root, "--onto", "--target", target, "--sketch", sketch)
    assert r.code == 0, r.err
    assert "stacked as pass 2" in r.out and "warning" not in r.err
    assert not lock.pending_path(root).exists()
    assert [p.number for p in stack.load(root).passes] == [1, 2]


def test_rollback_deletes_only_a_pass_with_the_journalled_number(shot, tmp_path: Path) -> None:
    """A hostile or stale journal naming another file deletes nothing."""
    from usdretime.passes import lock

    root, _, _ = shot
    victim = tmp_path / "precious.usda"
    victim.write_text("#usda 1.0\n")
    lock.pending_path(root).write_text(json.dumps({"pid": 1, "pass": str(victim), "number": 2}))
    with lock.root_lock(root):
        pass
    assert victim.exists()
    assert not lock.pending_path(root).exists()


def test_refused_root_gets_no_lock_file(tmp_path: Path) -> None:
    """A foreign or missing root is named before any lock file is made beside it."""
    (tmp_path / "plain.usda").write_text("#usda 1.0\n")
    r = run_cli("retime", tmp_path / "plain.usda", "--onto", "--target", "/A", "--sketch", tmp_path / "s.json")
    assert_one_line_error(r, 1, "not a usdretime root")
    assert not (tmp_path / ".plain.usda.lock").exists()



# ------------------------------------------------------------ one rule for every file the tool writes

SUBLAYERED = "#usda 1.0\n(\n    subLayers = [@./ball.usda@]\n)\n"
REFERENCED = '#usda 1.0\ndef Xform "World" (\n    prepend references = @./ball.usda@</World>\n)\n{\n}\n'
PAYLOADED = '#usda 1.0\ndef Xform "World" (\n    prepend payload = @./ball.usda@</World>\n)\n{\n}\n'


@pytest.fixture
def built(tmp_path: Path):
    """A work folder with the ball shot, a shot over it each way USD composes, and a folder outside it."""
    from usdretime import shots

    work, outside = tmp_path / "work", tmp_path / "outside"
    work.mkdir()
    outside.mkdir()
    info, sketch = shots.build("ball", work)
    for name, text in (("sub.usda", SUBLAYERED), ("ref.usda", REFERENCED), ("pay.usda", PAYLOADED)):
        (work / name).write_text(text)
    (outside / "precious.usda").write_text("#usda 1.0\n")
    return work, outside, info, sketch


def _same_after(built, argv, code, *needles) -> None:
    from reliability.common import hashes

    work, outside = built[0], built[1]
    before = hashes(work, outside)
    r = run_cli(*argv, cwd=work)
    assert_one_line_error(r, code, *needles)
    assert hashes(work, outside) == before


@pytest.mark.parametrize("shot", ["sub.usda", "ref.usda", "pay.usda"])
def test_force_never_overwrites_a_layer_the_shot_is_made_of(built, shot) -> None:
    """`retime SHOT -o ball.usda --force` where SHOT sublayers, references or pays ball.usda: refused."""
    work, _, info, sketch = built
    _same_after(built, ["retime", shot, "--target", info.target, "--sketch", sketch, "-o", "ball.usda", "--force"], 1, "ball.usda", "one of your own layers")
    argv = ["retime", shot, "--target", info.target, "--sketch", sketch, "-o", "p.usda", "--root", "ball.usda", "--force"]
    _same_after(built, argv, 1, "ball.usda", "one of your own layers")


def test_onto_and_bake_never_overwrite_a_layer_the_root_is_made_of(built) -> None:
    """A root over a sublayered shot: neither `--onto -o` nor `bake -o` may name the shot's sublayer."""
    work, _, info, sketch = built
    r = run_cli("retime", "sub.usda", "--target", info.target, "--sketch", sketch, "-o", "r.pass-001.usda", "--root", "r.usda", cwd=work)
    assert r.code == 0, r.err
    _same_after(built, ["retime", "r.usda", "--onto", "--target", info.target, "--sketch", sketch, "-o", "ball.usda", "--force"], 1, "one of your own layers")
    _same_after(built, ["bake", "r.usda", "-o", "ball.usda", "--force"], 1, "one of your own layers")
    _same_after(built, ["bake", "r.usda", "-o", "r.pass-001.usda", "--force"], 1, "one of your own layers")


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["retime", "ball.usda", "--target", "/World/Ball", "--sketch", "{sketch}", "-o", "ball.sketch.json", "--force"], "must end in"),
        (["render", "ball.usda", "--target", "/World/Ball", "-o", "ball.usda"], "must end in .png"),
        (["render", "ball.usda", "--target", "/World/Ball", "-o", "ball.usda", "--force"], "must end in .png"),
        (["record", "--device", "mouse", "-o", "ball.usda", "--force"], "must end in .json or .csv"),
    ],
    ids=["retime-into-sketch", "render-over-shot", "render-over-shot-force", "record-into-usd"],
)
def test_a_file_is_written_only_under_a_name_that_says_its_kind(built, argv, needle) -> None:
    sketch = built[3]
    _same_after(built, [a.format(sketch=sketch) for a in argv], 2, needle)


def test_render_and_record_refuse_an_existing_file_without_force(built) -> None:
    work = built[0]
    (work / "take.json").write_text("{}")
    (work / "pic.png").write_bytes(b"not yet a picture")
    _same_after(built, ["record", "--device", "mouse", "-o", "take.json"], 1, "already exists", "--force")
    _same_after(built, ["render", "ball.usda", "--target", "/World/Ball", "-o", "pic.png"], 1, "already exists", "--force")


@pytest.mark.parametrize("cmd", ["retime", "demo"])
def test_a_symlink_leading_out_of_the_folder_is_never_written_through(built, cmd) -> None:
    work, outside, info, sketch = built
    if cmd == "demo":
        d = work / "demo"
        d.mkdir()
        (d / "ball.usda").symlink_to(outside / "precious.usda")
        argv = ["demo", "demo", "--force"]
    else:
        (work / "out.usda").symlink_to(outside / "precious.usda")
        argv = ["retime", "ball.usda", "--target", info.target, "--sketch", sketch, "-o", "out.usda", "--force"]
    _same_after(built, argv, 1, "symlink", "outside")


def test_a_symlink_inside_the_folder_is_written_at_its_target(built) -> None:
    """The link stays a link; the file it names gets the pass, whole."""
    from pxr import Sdf

    work, _, info, sketch = built
    (work / "real.usda").write_text("#usda 1.0\n")
    (work / "link.usda").symlink_to("real.usda")
    r = run_cli("retime", "ball.usda", "--target", info.target, "--sketch", sketch, "-o", "link.usda", "--force", cwd=work)
    assert r.code == 0, r.err
    assert (work / "link.usda").is_symlink() and os.readlink(work / "link.usda") == "real.usda"
    assert Sdf.Layer.OpenAsAnonymous(str(work / "real.usda")).GetAttributeAtPath(info.target + ".xformOp:translate") is not None


@pytest.mark.parametrize("kind", ["fifo", "dir"])
def test_an_output_that_is_not_a_regular_file_is_refused(built, kind) -> None:
    work, _, info, sketch = built
    odd = work / "odd.usda"
    os.mkfifo(odd) if kind == "fifo" else odd.mkdir()
    _same_after(built, ["retime", "ball.usda", "--target", info.target, "--sketch", sketch, "-o", "odd.usda", "--force"], 1, "not a regular file")


# ------------------------------------------------------------ identity by the real file


def test_onto_through_a_symlink_takes_the_real_roots_lock(shot) -> None:
    """A writer holding the root's lock refuses one coming through a link to it; after it, the link
    stays a link and the pass lands beside the real root."""
    from reliability.common import hashes

    root, sketch, target = shot
    link = root.parent / "alias.usda"
    link.symlink_to(root.name)
    fd = _hold(root)
    try:
        before = hashes(root.parent)
        r = run_cli("retime", link, "--onto", "--target", target, "--sketch", sketch)
        assert_one_line_error(r, 1, "another usdretime (pid 4242) is writing")
        assert hashes(root.parent) == before
    finally:
        os.close(fd)
    r = run_cli("retime", link, "--onto", "--target", target, "--sketch", sketch)
    assert r.code == 0, r.err
    assert link.is_symlink() and os.readlink(link) == root.name
    from usdretime.passes import stack

    assert [p.number for p in stack.load(root).passes] == [1, 2]
    assert (root.parent / "root.pass-002.usda").is_file()


def _other_root(folder: Path, sketch: Path) -> Path:
    """Root B in ``folder`` over its own ball shot, with pass 2 written at ``theirs.usda``."""
    from usdretime import shots

    info, _ = shots.build("ball", folder)
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", folder / "B.pass-001.usda", "--root", folder / "B.usda")
    assert r.code == 0, r.err
    r = run_cli("retime", folder / "B.usda", "--onto", "--target", info.target, "--sketch", sketch, "-o", folder / "theirs.usda")
    assert r.code == 0, r.err
    return folder / "theirs.usda"


def test_a_stale_journal_never_rolls_back_another_roots_pass(shot, tmp_path: Path) -> None:
    """Root A's journal (a run killed mid-write) names pass 2 at a file later made pass 2 of root B:
    the next `passes A mute` deletes nothing, as that file's own record names root B."""
    from reliability.common import hashes
    from usdretime.passes import lock

    root, sketch, _ = shot
    theirs = _other_root(tmp_path / "b", sketch)
    lock.pending_path(root).write_text(json.dumps({"pid": 999999, "pass": str(theirs), "number": 2}))
    before = hashes(theirs.parent)
    r = run_cli("passes", root, "mute", "1")
    assert r.code == 0, r.err
    assert hashes(theirs.parent) == before


def test_a_journal_that_names_another_root_is_ignored(shot, tmp_path: Path) -> None:
    import shutil

    from usdretime.passes import lock, stack

    root, _, _ = shot
    orphan = root.parent / "root.pass-002.usda"
    shutil.copyfile(root.parent / "root.pass-001.usda", orphan)
    other = str(tmp_path / "other.usda")
    lock.pending_path(root).write_text(json.dumps({"pid": 999999, "root": other, "pass": str(orphan), "number": 1}))
    with lock.root_lock(root):
        pass
    assert orphan.exists() and not lock.pending_path(root).exists()
    assert [p.number for p in stack.load(root).passes] == [1]


def test_remove_delete_refuses_another_roots_pass_before_changing_anything(shot, tmp_path: Path) -> None:
    """The root's record says pass 2 is a file whose own record is pass 2 of another root: refused, and
    the root is unchanged (not rewritten then refused)."""
    from reliability.common import hashes

    root, sketch, target = shot
    r = run_cli("retime", root, "--onto", "--target", target, "--sketch", sketch)
    assert r.code == 0, r.err
    theirs = _other_root(tmp_path / "b", sketch)
    b = theirs.parent
    (root.parent / "root.pass-002.usda").unlink()
    (root.parent / "root.pass-002.usda").symlink_to(theirs)
    before = hashes(root.parent, b)
    r = run_cli("passes", root, "remove", "2", "--delete")
    assert_one_line_error(r, 1, "not deleted", "unchanged")
    assert hashes(root.parent, b) == before
