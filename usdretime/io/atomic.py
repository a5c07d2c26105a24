"""Files that appear whole or not at all: temporary name, fsync, rename, and orphan clean-up.

Every file the tool writes goes to a recognisable temporary beside its destination,
``.<name>.tmp-<pid><suffix>`` (the suffix keeps USD's format choice; USD's own temporary
during an export is then ``.<name>.tmp-<pid>.XXXXXX``), is flushed to disk, and is renamed over
the destination; then the folder is flushed so the rename itself survives a crash. A process
killed part-way leaves only such temporaries, and :func:`clean_orphans` (run by the next writer)
deletes those whose process is dead.

USD's ``Export`` alone is not enough: on a full disk it renames a truncated file into place (seen
with usd-core 26.11 on a small tmpfs), so the export goes to the temporary and only a complete one
is renamed (:func:`usdretime.usd.export.write_layer` over :func:`write_whole`). Standard library only.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from pathlib import Path
from typing import Callable, Iterable

from usdretime.errors import UsageError, WriteError

TEMP_RE = re.compile(r"^\.(?P<name>.+)\.tmp-(?P<pid>\d+)(?:\..*)?$")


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


def temp_path(path: Path, pid: int | None = None) -> Path:
    """The temporary a write of ``path`` goes through: ``.<name>.tmp-<pid><suffix>`` beside it."""
    return path.with_name(f".{path.name}.tmp-{os.getpid() if pid is None else pid}{path.suffix}")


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


def orphans(folder: Path) -> list[Path]:
    """The temporaries in ``folder`` left by processes that are no longer running."""
    try:
        names = os.listdir(folder)
    except OSError:
        return []
    out = []
    for n in names:
        m = TEMP_RE.match(n)
        if m and not pid_alive(int(m.group("pid"))):
            out.append(folder / n)
    return out


def clean_orphans(folder: Path) -> list[Path]:
    """Delete the temporaries of dead writers in ``folder`` (never a live writer's); the ones removed."""
    removed = []
    for p in orphans(folder):
        try:
            if p.is_file() and not p.is_symlink():
                p.unlink()
                removed.append(p)
        except OSError:
            pass
    return removed


def _ours(folder: Path, path: Path) -> list[Path]:
    """This process's temporaries for ``path`` (ours and the ones USD made from our temporary's name)."""
    prefix = f".{path.name}.tmp-{os.getpid()}"
    try:
        return [folder / n for n in os.listdir(folder) if n == prefix + path.suffix or n.startswith(prefix + ".")]
    except OSError:
        return []


def fsync_file(path: Path) -> None:
    """Flush a file's content to disk (before the rename that makes it the destination)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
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


def _unlink_quiet(paths: list[Path]) -> None:
    for p in paths:
        try:
            p.unlink()
        except OSError:
            pass


def write_whole(path: Path, write: Callable[[Path], bool], what: str = "the file") -> None:
    """Write ``path`` whole or not at all: ``write(temporary)`` fills a temporary beside it (False when
    it could not), which is flushed to disk and renamed over ``path``; then the folder is flushed.

    ``what`` names the content in the one-line error. The temporary, and any the writer made from
    its name (USD's ``Export`` makes its own ``<temporary>.XXXXXX``), are removed on the way out.
    """
    path = real_target(Path(path))  # a link inside the folder is written at its target and stays a link
    folder = path.parent if str(path.parent) else Path(".")
    clean_orphans(folder)
    tmp = temp_path(path)
    try:
        if not write(tmp):
            raise WriteError(f"{path}: cannot write {what}; nothing was written")
        try:
            fsync_file(tmp)
            os.replace(tmp, path)
        except OSError as e:
            raise WriteError(f"{path}: cannot write {what} ({reason(e)}); nothing was written") from None
    finally:
        _unlink_quiet(_ours(folder, path))
    fsync_dir(folder)


def write_text(path: Path, text: str, *, force: bool = False, kind: str | None = None, protected: Iterable[Path] = ()) -> None:
    """Write ``text`` to ``path`` whole or not at all; refuse an existing file unless ``force``
    (with ``kind``, the whole rule of :func:`check_output`)."""
    path = Path(path)
    if kind is not None:
        path = check_output(path, kind, force=force, protected=protected)
    else:
        path = real_target(path)
        if path.exists() and not force:
            raise WriteError(f"{path}: already exists; pass --force to overwrite it")
    folder = path.parent if str(path.parent) else Path(".")
    clean_orphans(folder)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        _unlink_quiet([tmp])
        raise WriteError(f"{path}: cannot write ({reason(e)}); nothing was written") from None
    fsync_dir(folder)


def write_bytes(path: Path, data: bytes, kind: str, *, force: bool = False, protected: Iterable[Path] = ()) -> Path:
    """Write ``data`` to ``path`` whole or not at all, under :func:`check_output`'s rule; the file written."""
    real = check_output(Path(path), kind, force=force, protected=protected)

    def fill(tmp: Path) -> bool:
        try:
            with open(tmp, "wb") as f:
                f.write(data)
        except OSError as e:
            raise WriteError(f"{path}: cannot write ({reason(e)}); nothing was written") from None
        return True

    write_whole(real, fill, KIND_NAMES[kind])
    return real
