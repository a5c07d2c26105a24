"""The set of files a write makes appears whole or not at all; one writer per root; a dead one frees it."""

from __future__ import annotations

import fcntl
import json
import os
import time
from pathlib import Path

import pytest
from support import assert_one_line_error, run_cli

from reliability.common import KILLS, RACES, harness


@pytest.fixture
def shot(tmp_path: Path):
    """The ball shot with a root holding pass 1 (made through the CLI)."""
    from usdretime import shots

    info, sketch = shots.build("ball", tmp_path)
    r = run_cli("retime", info.file, "--target", info.target, "--sketch", sketch, "-o", tmp_path / "root.pass-001.usda", "--root", tmp_path / "root.usda")
    assert r.code == 0, r.err
    return tmp_path / "root.usda", sketch, info.target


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

    from usdretime.usd.layers import RECORD_KEY, from_vt, to_vt

    layer = Sdf.Layer.OpenAsAnonymous(str(orphan))
    rec = from_vt(layer.customLayerData[RECORD_KEY])
    rec["stack"]["number"] = 2
    layer.customLayerData = {RECORD_KEY: to_vt(rec)}
    layer.Export(str(orphan))
    lock.pending_path(root).write_text(json.dumps({"pid": 999999, "pass": str(orphan.resolve()), "number": 2}))
    temp = root.parent / f".root.pass-002.usda.tmp-999999.usda"
    temp.write_text("#usda 1.0\n(")  # a half-written temporary of a dead writer
    r = run_cli("retime", root, "--onto", "--target", target, "--sketch", sketch)
    assert r.code == 0, r.err
    assert "stacked as pass 2" in r.out
    assert not temp.exists() and not lock.pending_path(root).exists()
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


def test_live_writers_temporaries_are_left_alone(tmp_path: Path) -> None:
    from usdretime.io.atomic import clean_orphans

    live = tmp_path / f".x.usda.tmp-{os.getpid()}.usda"
    dead = tmp_path / ".x.usda.tmp-999999.abc123"
    unrelated = tmp_path / ".x.usda.tmp-notapid"
    for p in (live, dead, unrelated):
        p.write_text("x")
    assert clean_orphans(tmp_path) == [dead]
    assert live.exists() and unrelated.exists()


def test_refused_root_gets_no_lock_file(tmp_path: Path) -> None:
    """A foreign or missing root is named before any lock file is made beside it."""
    (tmp_path / "plain.usda").write_text("#usda 1.0\n")
    r = run_cli("retime", tmp_path / "plain.usda", "--onto", "--target", "/A", "--sketch", tmp_path / "s.json")
    assert_one_line_error(r, 1, "not a usdretime root")
    assert not (tmp_path / ".plain.usda.lock").exists()

