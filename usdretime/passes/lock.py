"""One writer per root: an ``flock`` beside the root, and a journal that makes a pass + root one change.

``root_lock(root)`` takes ``fcntl.flock`` (exclusive, non-blocking) on ``.<root name>.lock`` beside
the root and holds it across everything that reads the root, computes and writes (``retime --onto``,
``passes mute/unmute/remove``, a new root). A second writer is refused at once with one line; the
kernel drops the lock when its holder dies, however it dies, so a killed run never blocks the next.
It is re-entrant within a process (the CLI takes it, then the stack API takes it again).

Adding a pass writes two files: the pass, then the root that names it. Between the two renames a
kill would leave a complete pass that no root names. So the writer first records its intent in
``.<root name>.pending`` (the root's and the pass's file names and the pass's number), and just before
the pass's rename its size and sha256; the root's rename is the commit; and the next run, on taking the
lock, deletes the temporaries of dead writers and rolls an uncommitted pass back: it deletes only a file
in the root's folder with exactly the recorded size and hash, whose own record is that pass of this
root, and which the root on disk neither names nor ever numbered. A journal that proves less is set
aside (``.<root name>.pending.set-aside-…``) with a warning and nothing is deleted. The set appears
whole or not at all.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import stat
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

from pxr import Sdf, Tf

from usdretime.errors import LockError, WriteError
from usdretime.io.atomic import clean_orphans, write_text
from usdretime.usd.record import PassRecord, RecordError, StackRecord, layer_record

PID_BYTES = 32  # the most of the lock file read back as the holder's pid

_held: dict[str, list[Any]] = {}  # lock file (real path) -> [fd, depth]


def real(root: str | os.PathLike[str]) -> Path:
    """The root's real file: a symlink to it and the file itself are one root, with one lock and journal."""
    return Path(os.path.realpath(root))


def lock_path(root: Path) -> Path:
    """The lock file beside the real ``root``: ``.<root name>.lock``."""
    r = real(root)
    return r.parent / f".{r.name}.lock"


def pending_path(root: Path) -> Path:
    """The journal beside the real ``root`` naming a pass being added: ``.<root name>.pending``."""
    r = real(root)
    return r.parent / f".{r.name}.pending"


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, PID_BYTES, 0).decode("ascii", "replace").strip()
    except OSError:
        return ""
    return f" (pid {int(text)})" if text.isdigit() else ""


@contextlib.contextmanager
def root_lock(root: str | os.PathLike[str]) -> Iterator[None]:
    """Hold the root's write lock (refusing at once if another process holds it), then recover."""
    r = Path(root)
    lp = lock_path(r)
    key = os.path.realpath(lp)
    if key in _held:
        _held[key][1] += 1
        try:
            yield
        finally:
            _held[key][1] -= 1
        return
    if not lp.parent.is_dir():
        raise WriteError(f"{lp.parent}: no such folder for the root")
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(lp, flags, 0o644)
    except OSError as e:
        if e.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
            raise WriteError(f"{r}: cannot take the write lock in {lp.parent} ({_why(e)}); nothing was written") from None
        if e.errno == errno.ENOSPC:
            raise WriteError(f"{r}: cannot create the lock file (the disk is full); nothing was written") from None
        raise WriteError(f"{r}: cannot take the write lock {lp} ({e.strerror}); nothing was written") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise LockError(f"another usdretime{_holder(fd)} is writing {r}; try again when it finishes") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        except OSError:
            pass  # the pid is only shown to a refused writer; a full disk must not stop recovery
        _held[key] = [fd, 1]
        try:
            recover(r)
            yield
        finally:
            del _held[key]
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
                if not r.exists():  # a new root that was never written: leave no lock file behind
                    lp.unlink()
    finally:
        os.close(fd)  # closing the last descriptor drops the flock


def _why(e: OSError) -> str:
    return "read-only file system" if e.errno == errno.EROFS else (e.strerror or str(e))


def holds(root: str | os.PathLike[str]) -> bool:
    """Whether this process holds the root's lock."""
    return os.path.realpath(lock_path(Path(root))) in _held


# ----------------------------------------------------------------------------------- the journal


class _Unknown(Exception):
    """The root on disk has a record that cannot be read: which passes it names is unknown."""


def _named_by_root(root: Path) -> set[str] | None:
    """Real paths of every pass the root on disk records (live or muted); None if there is no root.
    Raises :class:`_Unknown` when its record is damaged (then nothing may be rolled back)."""
    if not root.exists():
        return None
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(root))
    except Tf.ErrorException:
        layer = None
    if layer is None:
        return set()
    names = set(layer.subLayerPaths)
    data = layer_record(layer)
    if data is not None:
        try:
            names.update(p.file for p in StackRecord.from_data(data, root).passes)
        except RecordError:
            raise _Unknown() from None
    return {os.path.realpath(root.parent / n) for n in names if n}


def _is_pass_of(path: Path, root: Path, number: int) -> bool:
    """Whether the file's own record says it is pass ``number`` of ``root`` (False when it is not a
    usdretime pass, not a stacked one, or another root's)."""
    try:
        rec = PassRecord.read(path, fresh=True)
    except RecordError:
        return False
    return rec is not None and rec.stack is not None and rec.stack.names(root, number, at=path)


JOURNAL_MAX = 4096  # bytes of a journal read back: more is not a journal this tool wrote


def _digest(path: Path) -> tuple[int, str]:
    """A file's size and sha256, read without following a link."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0))
    h, size = hashlib.sha256(), 0
    with open(fd, "rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
            size += len(chunk)
    return size, h.hexdigest()


def _write_journal(root: Path, doc: dict[str, Any]) -> None:
    try:  # the journal's own name is replaced, never written through a link planted there
        write_text(pending_path(root), json.dumps(doc) + "\n", force=True, follow_link=False)
    except WriteError as e:
        why = str(e).rsplit(" (", 1)[-1].split(")")[0] if " (" in str(e) else "cannot write"
        raise WriteError(f"{root}: cannot add a pass beside it ({why}); nothing was written") from None


def _journal_name(root: Path, pass_path: Path) -> str:
    """The pass as the journal names it: its file name when it sits in the root's folder, else its real path
    (recovery trusts only the first)."""
    r, p = real(root), Path(os.path.realpath(pass_path))
    return p.name if p.parent == r.parent else str(p)


def begin(root: Path, pass_path: Path, number: int) -> None:
    """Record that ``pass_path`` (pass ``number``) is about to be written for ``root``."""
    r = real(root)
    _write_journal(root, {"pid": os.getpid(), "root": r.name, "pass": _journal_name(r, pass_path), "number": int(number)})


def written(root: Path, pass_path: Path, number: int, tmp: Path) -> None:
    """Record the size and hash of the complete pass about to be renamed into place: only a file with
    exactly that content is ever rolled back."""
    r = real(root)
    size, sha = _digest(tmp)
    _write_journal(root, {"pid": os.getpid(), "root": r.name, "pass": _journal_name(r, pass_path), "number": int(number),
                          "size": size, "sha256": sha})


def commit(root: Path) -> None:
    """The root is written: the pending pass is part of it; forget the intent."""
    with contextlib.suppress(FileNotFoundError):
        pending_path(root).unlink()


def _read_journal(jp: Path) -> Any:
    """The journal's JSON (None when there is none); never follows a link, never opens a FIFO or reads more
    than a journal holds. Raises ValueError for anything that is not one."""
    try:
        st = os.lstat(jp)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode) or st.st_size > JOURNAL_MAX:
        raise ValueError("not a journal this tool wrote (a link, a FIFO, or too large)")
    fd = os.open(jp, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with open(fd, "rb") as f:
        return json.loads(f.read(JOURNAL_MAX).decode("utf-8"))


def _set_aside(jp: Path, why: str) -> str:
    """Move a journal that cannot be trusted out of the way (kept for a person to read) and warn once."""
    aside = jp.with_name(f"{jp.name}.set-aside-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}")
    try:
        os.rename(jp, aside)
        where = f"set aside as {aside.name}"
    except OSError:
        where = "left where it is"
    msg = f"{jp}: {why}; nothing was deleted, the journal is {where}"
    with contextlib.suppress(OSError, ValueError, AttributeError):
        print(f"warning: {msg}", file=sys.stderr)
    return msg


def _rollback_target(root: Path, doc: Any) -> tuple[Path | None, str]:
    """The pass a journal may roll back, or None and why not ('' when the journal is simply done with: the
    pass never reached its name, or the root names it)."""
    if not isinstance(doc, dict):
        return None, "the journal is not one this tool wrote"
    owner, name, number = doc.get("root"), doc.get("pass"), doc.get("number")
    if not isinstance(owner, str) or not isinstance(name, str) or isinstance(number, bool) or not isinstance(number, int):
        return None, "the journal is not one this tool wrote"
    if owner not in (root.name, str(root)):
        return None, f"the journal is another root's ({owner[:200]!r}), copied or renamed beside {root.name}"
    if os.sep in name or name in ("", ".", ".."):
        return None, f"the journal names {name[:200]!r}, which is not a file in {root.parent}"
    target = root.parent / name
    if not os.path.lexists(target):
        return None, ""  # killed before the pass's rename: nothing of it is in place
    size, sha = doc.get("size"), doc.get("sha256")
    if size is None and sha is None:
        return None, ""  # the hash is recorded before the rename: without it the pass never reached its name
    try:
        named = _named_by_root(root)
    except _Unknown:
        return None, "the root's record is damaged, so which passes it names is unknown"
    if named is not None and os.path.realpath(target) in named:
        return None, ""  # committed: killed after the root's rename
    why = _unlike_recorded(root, target, name, number, size, sha)
    if why:
        return None, why
    return target, ""


def _unlike_recorded(root: Path, target: Path, name: str, number: int, size: Any, sha: Any) -> str:
    """Why the file at ``target`` (``name`` as the journal gives it) is not the uncommitted pass ``number`` the
    journal recorded ('' when it is)."""
    st = os.lstat(target)
    if not stat.S_ISREG(st.st_mode):
        return f"{name} is not a regular file"
    if st.st_size != size or _digest(target) != (size, sha):
        return f"{name} is not the file the journal recorded (its size or content differs)"
    if not _is_pass_of(target, root, number):
        return f"{name}'s own record is not pass {number} of {root.name}"
    if number < _next_number(root):
        return f"pass {number} was numbered by {root.name} before (a kept or removed pass)"
    return ""


def _next_number(root: Path) -> int:
    """The next pass number the root on disk would give (1 for a root not yet written)."""
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(root), True)
    except Tf.ErrorException:
        return 1
    data = layer_record(layer) if layer is not None else None
    if data is None:
        return 1
    try:
        return StackRecord.from_data(data, root).next_number
    except RecordError:
        return MAX_NUMBER


MAX_NUMBER = 1 << 62  # "every number was given": a root whose record cannot be read rolls nothing back


def recover(root: Path) -> list[str]:
    """Under the lock: roll back a pass a killed run wrote but never committed, and delete dead writers'
    temporaries beside the root. Returns what was done (for tests and reports).

    A journal is trusted only for a file in the root's folder whose size and sha256 are the ones it
    recorded just before that file's rename, whose own record is that pass of this root, that the root on
    disk neither names nor ever numbered; any other journal is set aside with a warning."""
    root = real(root)
    done = [f"removed temporary {p.name}" for p in clean_orphans(root.parent)]
    jp = pending_path(root)
    try:
        doc = _read_journal(jp)
    except (OSError, ValueError) as e:
        done.append(_set_aside(jp, f"cannot read the journal ({e})"))
        return done
    if doc is None:
        return done
    try:
        target, why = _rollback_target(root, doc)
    except OSError as e:
        target, why = None, f"cannot check the file it names ({e.strerror})"
    if target is not None:
        try:
            target.unlink()
            done.append(f"rolled back uncommitted pass {target.name}")
        except OSError as e:
            why = f"cannot roll back {target.name} ({e.strerror})"
    if why:
        done.append(_set_aside(jp, why))
        return done
    with contextlib.suppress(OSError):
        jp.unlink()
    return done


@contextlib.contextmanager
def adding(root: Path, pass_path: Path, number: int) -> Iterator[Callable[[Path], None]]:
    """Around writing a pass and then the root: journal first; yields the hook that records the pass's
    hash just before its rename (``write_layer(..., before_replace=hook)``); on failure roll the pass back."""
    begin(root, pass_path, number)
    try:
        yield lambda tmp: written(root, pass_path, number, tmp)
    except BaseException:
        recover(root)  # the root write failed (or was interrupted): take the pass back out
        raise
    commit(root)
