"""One writer per root: an ``flock`` beside the root, and a journal that makes a pass + root one change.

``root_lock(root)`` takes ``fcntl.flock`` (exclusive, non-blocking) on ``.<root name>.lock`` beside
the root and holds it across everything that reads the root, computes and writes (``retime --onto``,
``passes mute/unmute/remove``, a new root). A second writer is refused at once with one line; the
kernel drops the lock when its holder dies, however it dies, so a killed run never blocks the next.
It is re-entrant within a process (the CLI takes it, then the stack API takes it again).

Adding a pass writes two files: the pass, then the root that names it. Between the two renames a
kill would leave a complete pass that no root names. So the writer first records its intent in
``.<root name>.pending`` (the pass's path and number); the root's rename is the commit; and the next
run, on taking the lock, rolls an uncommitted pass back (deletes it — only a file that carries the
pass record with that number) and deletes the temporaries of dead writers. The set appears whole
or not at all.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
from pathlib import Path
from typing import Any, Iterator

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
    return rec is not None and rec.stack is not None and rec.stack.names(root, number)


def begin(root: Path, pass_path: Path, number: int) -> None:
    """Record that ``pass_path`` (pass ``number``) is about to be written for ``root``."""
    doc = {"pid": os.getpid(), "root": str(real(root)), "pass": os.path.realpath(pass_path), "number": int(number)}
    try:
        write_text(pending_path(root), json.dumps(doc) + "\n", force=True)
    except WriteError as e:
        why = str(e).rsplit(" (", 1)[-1].split(")")[0] if " (" in str(e) else "cannot write"
        raise WriteError(f"{root}: cannot add a pass beside it ({why}); nothing was written") from None


def commit(root: Path) -> None:
    """The root is written: the pending pass is part of it; forget the intent."""
    with contextlib.suppress(FileNotFoundError):
        pending_path(root).unlink()


def recover(root: Path) -> list[str]:
    """Under the lock: roll back a pass a killed run wrote but never committed, and delete dead
    writers' temporaries beside the root. Returns what was done (for tests and reports)."""
    root = real(root)
    done = [f"removed temporary {p.name}" for p in clean_orphans(root.parent)]
    jp = pending_path(root)
    if not jp.exists():
        return done
    try:
        doc = json.loads(jp.read_text(encoding="utf-8"))
        target = Path(str(doc["pass"]))
        number = int(doc["number"])
        if str(doc.get("root", root)) != str(root):
            raise ValueError("another root's journal")  # copied or renamed beside this root: not ours to act on
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        doc, target, number = None, None, None
    if target is not None:
        try:
            named: set[str] | None = _named_by_root(root) or set()
        except _Unknown:
            named = None  # a damaged root record: which passes it names is unknown, so none is rolled back
        if named is not None and os.path.realpath(target) not in named and target.is_file() and _is_pass_of(target, root, number):
            # a complete pass the root never named: the run that wrote it died before committing
            with contextlib.suppress(OSError):
                target.unlink()
                done.append(f"rolled back uncommitted pass {target.name}")
        clean_orphans(target.parent)
    with contextlib.suppress(OSError):
        jp.unlink()
    return done


@contextlib.contextmanager
def adding(root: Path, pass_path: Path, number: int) -> Iterator[None]:
    """Around writing a pass and then the root: journal first; on failure roll the pass back."""
    begin(root, pass_path, number)
    try:
        yield
    except BaseException:
        recover(root)  # the root write failed (or was interrupted): take the pass back out
        raise
    commit(root)
