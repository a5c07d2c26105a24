"""Files that appear whole or not at all: unpredictable temporaries, fsync, rename, and orphan clean-up.

Every file the tool writes goes to a temporary beside its destination, made by this process with
``O_CREAT|O_EXCL|O_NOFOLLOW`` under a random name: ``.<name>.tmp-<token>`` is the *owner* (held with
``flock`` while the write runs, and holding the line ``usdretime temporary, pid N``) and
``.<name>.tmp-<token><suffix>`` the file written (the suffix keeps USD's format choice; USD's own
temporary during an export starts with the same ``.<name>.tmp-<token>.``). The temporary is flushed to
disk, given the mode (and, where allowed, the owner) of the file it replaces, and renamed over the
destination; then the folder is flushed so the rename itself survives a crash.

A process killed part-way leaves such a set; :func:`clean_orphans` (run by the next writer) deletes a set
only when its owner is a regular file holding that line (or, made by name and killed before writing it,
empty) and its ``flock`` is free (its writer is dead): a user's own ``.x.tmp-2019.xlsx`` has no such owner
and is never touched, nor is anything through a link.

USD's ``Export`` alone is not enough: on a full disk it renames a truncated file into place (seen
with usd-core 26.11 on a small tmpfs), and it writes through a symlink at its destination, so the
export goes to the temporary made here and only a complete one is renamed
(:func:`usdretime.usd.export.write_layer` over :func:`write_whole`). Standard library only.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
import stat
from pathlib import Path
from typing import Callable, Iterable, Iterator

from usdretime.errors import UsageError, WriteError

TOKEN_HEX = 16  # hex digits of a temporary's random token (64 bits from os.urandom, as secrets.token_hex draws them: not guessable, never reused)
TEMP_RE = re.compile(r"^\.(?P<name>.+)\.tmp-(?P<token>[0-9a-f]{%d})(?:\..*)?$" % TOKEN_HEX)
"""Every name of a temporary set: the owner, the file written, USD's own temporary."""
OWNER_TEXT = b"usdretime temporary, pid "  # the owner's content starts with this, then the pid and a newline
OWNER_MAX = 64  # bytes of an owner file read back

_O_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_O_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_O_NONBLOCK = getattr(os, "O_NONBLOCK", 0)


KINDS: dict[str, tuple[str, ...]] = {
    "usd": (".usda", ".usdc", ".usd"),
    "sketch": (".json", ".csv"),
    "image": (".png",),
}
"""What each kind of output may be named: a file's extension says what is in it."""

KIND_NAMES = {"usd": "a USD layer", "sketch": "a sketch", "image": "a PNG image"}


def check_name(path: Path) -> None:
    """Refuse a file name no filesystem or USD takes whole: a control character, undecodable bytes, too long."""
    text = str(path)
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise UsageError(f"{text!r}: a file name with a newline or control character is refused; pick another name")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        shown = text.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
        raise UsageError(f"{shown}: the file name is not valid UTF-8; rename it (USD reads only UTF-8 names)") from None
    limit = 255
    try:
        limit = os.pathconf(path.parent if str(path.parent) else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        pass
    if len(path.name.encode("utf-8")) > limit:
        raise UsageError(f"{path.name[:40]}...: the file name is longer than {limit} bytes; pick a shorter name")


def real_target(path: Path) -> Path:
    """The file a write of ``path`` lands in: a symlink inside the named folder is followed to its
    target (so the link stays a link); one leading outside that folder is refused."""
    path = Path(path)
    if not os.path.islink(path):
        return path
    folder = Path(os.path.realpath(path.parent if str(path.parent) else "."))
    real = Path(os.path.realpath(path))
    if real.parent != folder and folder not in real.parents:
        raise WriteError(f"{path}: is a symlink to {real}, outside {folder}; usdretime writes only inside the folder you name")
    return real


def check_output(path: Path, kind: str, *, force: bool = False, protected: Iterable[Path] = ()) -> Path:
    """The one rule for every file the tool writes; returns the real file to write.

    The name must be one a filesystem takes and its extension must say ``kind`` (a sketch is never
    written to ``x.usda``, an image never to a layer); a symlink may lead only inside the named folder;
    an existing file must be a regular file, none of ``protected`` (the layers being read, by real
    path), and is overwritten only with ``force``.
    """
    path = Path(path)
    check_name(path)
    if path.suffix.lower() not in KINDS[kind]:
        raise UsageError(f"{path}: {KIND_NAMES[kind]} must end in {' or '.join(KINDS[kind])}; pick a name that says what it holds")
    real = real_target(path)
    reals = {os.path.realpath(p) for p in protected}
    if os.path.realpath(real) in reals:
        raise WriteError(f"{path}: that is one of your own layers (the stage being read is made of it); usdretime never writes them — pick another name")
    try:
        st = os.stat(real)
    except FileNotFoundError:
        return real
    except OSError as e:
        raise WriteError(f"{path}: cannot check the output ({reason(e)}); nothing was written") from None
    if not stat.S_ISREG(st.st_mode):
        raise WriteError(f"{path}: exists and is not a regular file; usdretime writes only regular files")
    if not force:
        raise WriteError(f"{path}: already exists; pass --force to overwrite it, or pick another name")
    return real


def is_regular(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a regular file (following links), found by ``stat`` alone: a FIFO, a device
    or a folder is never opened for reading, as opening a FIFO blocks until a writer comes."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False



def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists (a zombie counts until it is reaped)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OverflowError:
        return False
    return True


def _lstat_regular(path: Path) -> os.stat_result | None:
    """The entry's own stat when it is a regular file (a link, FIFO, device or folder: None)."""
    try:
        st = os.lstat(path)
    except OSError:
        return None
    return st if stat.S_ISREG(st.st_mode) else None


def _dead_owner(owner: Path) -> bool:
    """Whether ``owner`` is a temporary set's owner made by usdretime whose writer is gone: a regular file
    (never followed through a link, never a FIFO), holding the owner line, its ``flock`` free."""
    if _lstat_regular(owner) is None:
        return False
    try:
        fd = os.open(owner, os.O_RDONLY | _O_NOFOLLOW | _O_NONBLOCK | _O_CLOEXEC)
    except OSError:
        return False
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False  # held: its writer is alive
        text = os.pread(fd, OWNER_MAX, 0)
        if not text:  # made by name and killed before its record was written (see _new_owner): its lock is free
            return True
        return text.startswith(OWNER_TEXT) and text.endswith(b"\n") and text[len(OWNER_TEXT):-1].isdigit()
    finally:
        os.close(fd)


def orphans(folder: Path) -> list[Path]:
    """The temporaries in ``folder`` that usdretime made and whose writer is dead (see the module's note)."""
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return []
    sets: dict[str, list[str]] = {}
    for n in names:
        m = TEMP_RE.match(n)
        if m:
            sets.setdefault(f".{m.group('name')}.tmp-{m.group('token')}", []).append(n)
    out: list[Path] = []
    for owner, members in sets.items():
        if owner not in members or not _dead_owner(folder / owner):
            continue
        ours = [n for n in members if n != owner and n.startswith(owner + ".") and _lstat_regular(folder / n) is not None]
        out += [folder / n for n in ours] + [folder / owner]  # the owner last: it proves the others are ours
    return out


def clean_orphans(folder: Path) -> list[Path]:
    """Delete the temporaries of dead usdretime writers in ``folder`` (never a live writer's, never a file
    it cannot prove it made, never through a link); the ones removed."""
    removed = []
    for p in orphans(folder):
        try:
            p.unlink()
            removed.append(p)
        except OSError:
            pass
    return removed


def fsync_file(path: Path) -> None:
    """Flush a file's content to disk (before the rename that makes it the destination)."""
    fd = os.open(path, os.O_RDONLY | _O_CLOEXEC | _O_NOFOLLOW)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(folder: Path) -> None:
    """Flush a folder's entries (a rename is durable only once its folder is)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some filesystems do not sync folders; the rename is still atomic
    finally:
        os.close(fd)


def is_usd_error(err: BaseException) -> bool:
    """Whether ``err`` is USD's own error (``pxr.Tf.ErrorException``), recognised without importing pxr."""
    return type(err).__name__ == "ErrorException" and type(err).__module__.startswith("pxr")


def reason(err: BaseException) -> str:
    """A short reason for an OS or USD error: 'No space left on device', 'Read-only file system'..."""
    if isinstance(err, OSError):
        if err.errno == errno.ENOSPC:
            return "the disk is full"
        if err.errno == errno.EROFS:
            return "read-only file system"
        return err.strerror or str(err)
    text = str(err)
    low = text.lower()
    if "no space left" in low:
        return "the disk is full"
    if "read-only file system" in low:
        return "read-only file system"
    for line in text.strip().splitlines():
        line = line.strip()
        if " : " in line:
            line = line.rsplit(" : ", 1)[1]
        line = line.strip("'\" ")
        if line:
            return line[:200]
    return "unknown error"


def _unlink_quiet(paths: Iterable[Path]) -> None:
    for p in paths:
        try:
            p.unlink()
        except OSError:
            pass


def _umask() -> int:
    """This process's umask, read without changing it where Linux says it (``/proc/self/status``)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _kept_mode(path: Path) -> tuple[int, tuple[int, int] | None]:
    """The mode (and owner) a rewrite of ``path`` keeps: the existing file's, else a new file's default."""
    try:
        st = os.stat(path)
    except OSError:
        return 0o666 & ~_umask(), None
    return stat.S_IMODE(st.st_mode), (st.st_uid, st.st_gid)


def _new_owner(folder: Path, path: Path, what: str) -> tuple[int, Path]:
    """A new owner for a temporary set of ``path``: its descriptor (flocked, its record written) and name.

    On Linux it is made nameless (``O_TMPFILE``), locked and written, and only then linked to its random
    name, so no one ever sees an owner without its record. Where that cannot be linked (an overlay
    filesystem, no ``/proc``) it is made by name (``O_EXCL``), locked and written at once; a kill in between
    leaves an empty owner with a free lock, which clean-up takes as a dead writer's (a live writer that lost
    its owner that way sees it and makes another)."""
    record = OWNER_TEXT + b"%d\n" % os.getpid()
    tmpfile = getattr(os, "O_TMPFILE", 0)
    for _ in range(100):
        owner = folder / f".{path.name}.tmp-{os.urandom(TOKEN_HEX // 2).hex()}"
        try:
            if tmpfile:
                try:
                    fd = os.open(folder, tmpfile | os.O_RDWR | _O_CLOEXEC, 0o600)
                except OSError as e:
                    if e.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                        raise
                    tmpfile = 0  # this filesystem has no nameless files
                    continue
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX)
                    os.write(fd, record)
                    os.link(f"/proc/self/fd/{fd}", owner, follow_symlinks=True)
                except OSError as e:
                    os.close(fd)
                    if e.errno in (errno.EXDEV, errno.EPERM, errno.ENOENT, errno.EOPNOTSUPP):
                        tmpfile = 0  # no linking a nameless file here (an overlay, no /proc): make it by name
                        continue
                    raise
                return fd, owner
            fd = os.open(owner, os.O_RDWR | os.O_CREAT | os.O_EXCL | _O_NOFOLLOW | _O_CLOEXEC, 0o600)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)  # waits only for a cleaner reading this owner as it is made
                os.write(fd, record)
                try:  # a cleaner may have taken it for a dead writer's while it was still empty: start again
                    same = os.lstat(owner).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
            except BaseException:
                os.close(fd)
                _unlink_quiet([owner])
                raise
            if not same:
                os.close(fd)
                continue
            return fd, owner
        except FileExistsError:
            continue
        except OSError as e:
            raise WriteError(f"{path}: cannot write {what} ({reason(e)}); nothing was written") from None
    raise WriteError(f"{folder}: cannot make a temporary there (every name tried exists); nothing was written")


@contextlib.contextmanager
def _temporary(path: Path, what: str = "the file") -> Iterator[Path]:
    """A fresh temporary beside ``path``, made here (``O_EXCL``, no link followed) under a random name, with
    its owner held until the block ends; every file of the set is removed then (the renamed one is gone)."""
    folder = path.parent if str(path.parent) else Path(".")
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | _O_NOFOLLOW | _O_CLOEXEC
    fd, owner = _new_owner(folder, path, what)
    try:
        tmp = owner.with_name(owner.name + path.suffix)
        try:
            os.close(os.open(tmp, flags, 0o600))
        except OSError as e:
            raise WriteError(f"{path}: cannot write {what} ({reason(e)}); nothing was written") from None
        try:
            yield tmp
        finally:
            try:
                names = os.listdir(folder)
            except OSError:
                names = []
            _unlink_quiet(folder / n for n in names if n.startswith(owner.name + "."))
    finally:
        _unlink_quiet([owner])
        os.close(fd)


def _finish(tmp: Path, mode: int, owner: tuple[int, int] | None) -> None:
    """Give the written temporary the kept mode and owner and flush it to disk (opened without following a
    link: the file checked is the file renamed)."""
    fd = os.open(tmp, os.O_RDONLY | _O_CLOEXEC | _O_NOFOLLOW)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.EINVAL, "the temporary is not a regular file")
        if owner is not None:
            with contextlib.suppress(OSError):  # only root may give a file away; the mode is kept anyway
                os.fchown(fd, *owner)
        os.fchmod(fd, mode)
        os.fsync(fd)
    finally:
        os.close(fd)


def write_whole(
    path: Path,
    write: Callable[[Path], bool],
    what: str = "the file",
    *,
    before_replace: Callable[[Path], None] | None = None,
    follow_link: bool = True,
) -> None:
    """Write ``path`` whole or not at all: ``write(temporary)`` fills a fresh temporary beside it (False when
    it could not), which gets the mode (and owner) of the file it replaces, is flushed to disk and renamed
    over ``path``; then the folder is flushed.

    ``what`` names the content in the one-line error; ``before_replace(temporary)`` runs on the complete
    temporary just before the rename (a journal records what is about to appear). With ``follow_link``
    a symlink inside the folder is written at its target and stays a link; without, the name itself is
    replaced (the tool's own journal). Every temporary is removed on the way out.
    """
    path = real_target(Path(path)) if follow_link else Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    clean_orphans(folder)
    mode, owner = _kept_mode(path) if not os.path.islink(path) else (0o666 & ~_umask(), None)
    with _temporary(path, what) as tmp:
        if not write(tmp):
            raise WriteError(f"{path}: cannot write {what}; nothing was written")
        try:
            _finish(tmp, mode, owner)
            if before_replace is not None:
                before_replace(tmp)
            os.replace(tmp, path)
        except OSError as e:
            raise WriteError(f"{path}: cannot write {what} ({reason(e)}); nothing was written") from None
    fsync_dir(folder)


def _fill(data: bytes, path: Path) -> Callable[[Path], bool]:
    """A ``write`` for :func:`write_whole` putting ``data`` in the temporary (never through a link)."""

    def fill(tmp: Path) -> bool:
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_TRUNC | _O_NOFOLLOW | _O_CLOEXEC)
            with open(fd, "wb") as f:
                f.write(data)
        except OSError as e:
            raise WriteError(f"{path}: cannot write ({reason(e)}); nothing was written") from None
        return True

    return fill


def write_text(
    path: Path,
    text: str,
    *,
    force: bool = False,
    kind: str | None = None,
    protected: Iterable[Path] = (),
    follow_link: bool = True,
) -> None:
    """Write ``text`` to ``path`` whole or not at all; refuse an existing file unless ``force``
    (with ``kind``, the whole rule of :func:`check_output`; ``follow_link``: as in :func:`write_whole`)."""
    path = Path(path)
    if kind is not None:
        path = check_output(path, kind, force=force, protected=protected)
    elif follow_link:
        path = real_target(path)
        if path.exists() and not force:
            raise WriteError(f"{path}: already exists; pass --force to overwrite it")
    write_whole(path, _fill(text.encode("utf-8"), path), follow_link=follow_link)


def write_bytes(path: Path, data: bytes, kind: str, *, force: bool = False, protected: Iterable[Path] = ()) -> Path:
    """Write ``data`` to ``path`` whole or not at all, under :func:`check_output`'s rule; the file written."""
    real = check_output(Path(path), kind, force=force, protected=protected)
    write_whole(real, _fill(data, Path(path)), KIND_NAMES[kind])
    return real
