"""Temporaries: made by this process under names no one can guess, never through a link, cleaned up only
when the tool can prove it made them; a rewrite keeps the file's mode."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from support import run_cli

R = ("--target", "/World/Ball", "--sketch", "ball.sketch.json")


def _next_pids(n: int) -> range:
    with open("/proc/sys/kernel/ns_last_pid") as f:
        last = int(f.read())
    return range(last + 1, last + 1 + n)


def test_links_planted_at_the_next_pids_temporaries_send_nothing_outside(work: Path, victim: Path) -> None:
    """Symlinks at the names a pid-named temporary would take (the pass's, the root's, the journal's), for
    the next thousand pids, all leading to one outside file: the pass and root are written whole in the
    folder, as regular files, and the outside file is unchanged (the victim fixture hashes it)."""
    target = victim / "precious.usda"
    for pid in _next_pids(1000):
        for name in (f".p10.usda.tmp-{pid}.usda", f".ball.retimed.usda.tmp-{pid}.usda", f"..ball.retimed.usda.pending.tmp-{pid}"):
            (work / name).symlink_to(target)
    r = run_cli("retime", "ball.usda", *R, "-o", "p10.usda", cwd=work)
    assert r.code == 0, r.err
    for name in ("p10.usda", "ball.retimed.usda"):
        assert not (work / name).is_symlink() and (work / name).is_file()
    assert "usdretime" in (work / "p10.usda").read_text()


def test_a_users_hidden_file_named_like_a_temporary_is_never_deleted(work: Path) -> None:
    """`.budget.tmp-2019.xlsx` (a dead 'pid' 2019) and one named like a temporary of this tool with no
    owner beside it: both survive a retime, byte for byte."""
    mine = {".budget.tmp-2019.xlsx": b"PK\x03\x04 figures", ".p.usda.tmp-0123456789abcdef.usda": b"#usda 1.0\n"}
    for n, data in mine.items():
        (work / n).write_bytes(data)
    r = run_cli("retime", "ball.usda", *R, "-o", "p.usda", cwd=work)
    assert r.code == 0, r.err
    for n, data in mine.items():
        assert (work / n).read_bytes() == data, n


def test_a_dead_writers_temporaries_are_removed_and_a_live_ones_kept(tmp_path: Path) -> None:
    """A writer killed inside its write leaves its owner and temporary; the next writer removes exactly
    those. A live writer's set (this process, inside its write) is left alone."""
    from usdretime.io import atomic

    dest = tmp_path / "x.usda"
    pid = os.fork()
    if pid == 0:  # the writer: dies (no clean-up runs) while its temporary is open
        try:
            with atomic._temporary(dest) as tmp:
                tmp.write_text("#usda 1.0\n(")
                os._exit(0)
        finally:
            os._exit(1)
    os.waitpid(pid, 0)
    left = sorted(n for n in os.listdir(tmp_path) if atomic.TEMP_RE.match(n))
    assert len(left) == 2, left  # the owner and the half-written temporary
    with atomic._temporary(tmp_path / "y.usda") as live:
        removed = sorted(p.name for p in atomic.clean_orphans(tmp_path))
        assert removed == left
        assert live.exists()
    assert not [n for n in os.listdir(tmp_path) if atomic.TEMP_RE.match(n)]


def test_a_rewrite_keeps_the_files_mode(work: Path) -> None:
    """`chmod 600 root.usda; passes root.usda mute 1`: the root stays 0600 (and a new pass gets the umask's mode)."""
    r = run_cli("retime", "ball.usda", *R, "-o", "root.pass-001.usda", "--root", "root.usda", cwd=work)
    assert r.code == 0, r.err
    assert stat.S_IMODE(os.stat(work / "root.pass-001.usda").st_mode) == 0o666 & ~_umask()
    os.chmod(work / "root.usda", 0o600)
    for argv in (("passes", "root.usda", "mute", "1"), ("passes", "root.usda", "unmute", "1"), ("retime", "root.usda", "--onto", *R)):
        r = run_cli(*argv, cwd=work)
        assert r.code == 0, r.err
        assert stat.S_IMODE(os.stat(work / "root.usda").st_mode) == 0o600, argv


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_links_planted_where_a_pid_named_png_temporary_would_go_leave_the_outside_file_alone(work: Path, victim: Path) -> None:
    """``render``'s PNG is written through the same temporaries: links at the names a pid-named one would take
    send nothing outside, and the picture lands in the folder as a regular PNG."""
    from support import need

    target = victim / "budget.xlsx"
    for pid in _next_pids(1000):
        for name in (f".pic.png.tmp-{pid}.png", f".pic.png.tmp-{pid}"):
            (work / name).symlink_to(target)
    r = run_cli("render", "ball.usda", "--target", "/World/Ball", "--size", "160x100", "-o", "pic.png", cwd=work)
    need(r.code == 0 or "EGL" not in r.err, f"no EGL OpenGL context ({r.err.strip()})")
    assert r.code == 0, r.err
    pic = work / "pic.png"
    assert not pic.is_symlink() and pic.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
