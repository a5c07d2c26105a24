"""A full disk (a small tmpfs) and a read-only filesystem (a read-only bind mount): one clear line,
everything as it was. Root ignores folder permissions, so these are real mounts; CI runs as root."""

from __future__ import annotations

import contextlib
import errno
import os
import subprocess
from pathlib import Path

import pytest
from support import assert_one_line_error, need, run_cli

from reliability.common import can_mount, files_state, shot_with_root


def _sh(*argv: str) -> None:
    subprocess.run(argv, check=True, capture_output=True)


@pytest.fixture(scope="module")
def mountable() -> None:
    why = can_mount()
    need(why is None, why or "")


def _fill(d: Path) -> None:
    """Fill the filesystem of ``d`` to the last byte."""
    with open(d / "filler", "wb", buffering=0) as f:
        chunk = b"\0" * 65536
        try:
            while True:
                f.write(chunk)
                f.flush()
        except OSError as e:
            assert e.errno == errno.ENOSPC
        try:
            while True:
                f.write(b"\0")
                f.flush()
        except OSError:
            pass


@pytest.fixture
def full_disk(mountable, tmp_path: Path):
    d = tmp_path / "tmpfs"
    d.mkdir()
    _sh("mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(d))
    try:
        root, sketch, info = shot_with_root(d)
        _fill(d)
        yield d, root, sketch, info
    finally:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


@pytest.fixture
def read_only(mountable, tmp_path: Path):
    src = tmp_path / "src"
    ro = tmp_path / "ro"
    src.mkdir()
    ro.mkdir()
    root, sketch, info = shot_with_root(src)
    _sh("mount", "--bind", str(src), str(ro))
    try:
        _sh("mount", "-o", "remount,ro,bind", str(ro))
        with pytest.raises(OSError):
            (ro / "probe").write_text("x")
        yield ro, ro / root.name, ro / sketch.name, info
    finally:
        subprocess.run(["umount", "-l", str(ro)], capture_output=True)


def _cases(d: Path, root: Path, sketch: Path, info) -> dict[str, list]:
    return {
        "retime --onto": ["retime", root, "--onto", "--target", info.target, "--sketch", sketch],
        "retime -o (new root)": ["retime", d / "ball.usda", "--target", info.target, "--sketch", sketch, "-o", d / "new.pass.usda", "--root", d / "new.usda"],
        "passes mute": ["passes", root, "mute", "1"],
        "passes remove --delete": ["passes", root, "remove", "1", "--delete"],
        "bake": ["bake", root, "-o", d / "baked.usda"],
        "bake --flatten": ["bake", root, "-o", d / "flat.usdc", "--flatten"],
        "demo": ["demo", d / "demo"],
    }


CASES = [
    "retime --onto", "retime -o (new root)", "passes mute", "passes remove --delete", "bake", "bake --flatten", "demo",
]


@pytest.mark.parametrize("case", CASES)
def test_full_disk_is_one_line_and_changes_nothing(full_disk, case, record) -> None:
    d, root, sketch, info = full_disk
    before = files_state(d)
    r = run_cli(*_cases(d, root, sketch, info)[case])
    assert_one_line_error(r, 1)
    line = r.err.strip()
    assert "full" in line or "no space" in line.lower(), line
    assert files_state(d) == before
    record(f"mount-full-{case.replace(' ', '_').replace('/', '')}", case=case, line=line)


@pytest.mark.parametrize("case", CASES)
def test_read_only_filesystem_is_one_line_and_changes_nothing(read_only, case, record) -> None:
    d, root, sketch, info = read_only
    before = files_state(d)
    r = run_cli(*_cases(d, root, sketch, info)[case])
    assert_one_line_error(r, 1)
    line = r.err.strip()
    assert "read-only file system" in line, line
    assert files_state(d) == before
    record(f"mount-ro-{case.replace(' ', '_').replace('/', '')}", case=case, line=line)


def test_listing_a_read_only_root_works(read_only) -> None:
    d, root, _, _ = read_only
    r = run_cli("passes", root)
    assert r.code == 0, r.err


def test_sketch_write_on_a_full_disk(full_disk) -> None:
    from usdretime.errors import WriteError
    from usdretime.sketch import make_sketch, write_sketch

    d, *_ = full_disk
    s = make_sketch([0, 0.5, 1], [0, 1, 2], [0, 1, 0])
    with pytest.raises(WriteError, match="disk is full"):
        write_sketch(d / "take.json", s)
    assert not (d / "take.json").exists()
    assert not [n for n in os.listdir(d) if ".tmp-" in n]
