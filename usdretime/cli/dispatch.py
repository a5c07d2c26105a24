"""The one ``usdretime`` command: a dispatcher that lets each package add its own subcommands.

Each module in ``PLUGINS`` has ``register(subparsers)`` that adds its subcommands and sets a
``handler(args) -> int`` default; heavy imports (pxr, GL, serial) happen inside handlers only, so
``usdretime --help`` is fast and the core never imports GL or serial. A command line that names a
command builds only the plugins that add to it: the whole parser (13 parsers, 111 arguments) costs
7-10 ms warm here, which every ``retime`` would pay.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import os
import re
import sys
import tempfile
from typing import Any, Iterator, NoReturn, Sequence

from usdretime import __version__
from usdretime.errors import UsdRetimeError
from usdretime.io.atomic import is_usd_error, reason

PLUGINS = (
    ("usdretime.cli.commands", ("retime", "peaks", "demo")),  # the core
    ("usdretime.cli.passes", ("passes", "bake")),
    ("usdretime.cli.shots", ("shots",)),  # and the built-in names peaks/retime take
    ("usdretime.devices.cli", ("record", "devices")),  # devices simulate
    ("usdretime.viewer.cli", ("view", "render", "record")),  # it adds the viewer's options to record
)
"""Each plugin module and the commands it adds or adds to (a test checks these against what it registers)."""


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (plus exit status 2), not a usage dump."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser; given the arguments, only what their command needs (all of it for
    ``--help``, no command or one that is not known, so the listing and the error name every command)."""
    command = argv[0] if argv else None
    wanted = [name for name, commands in PLUGINS if command in commands] or [name for name, _ in PLUGINS]
    parser = Parser(
        prog="usdretime",
        description="Act out the timing of a keyed USD shot and write it back as a timing-pass layer.",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for name in wanted:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # a package that is not built yet adds no commands
                continue
            raise
        module.register(sub)
    return parser


def _version() -> str:

    return f"usdretime {__version__}"


QUIET_USD = ("retime", "peaks", "demo", "passes", "bake")
"""Commands whose USD diagnostics (C++ warnings written straight to fd 2) are caught: on success each
distinct one is shown as a ``warning: USD: ...`` line; on failure only the error's one line is."""


@contextlib.contextmanager
def _usd_diagnostics(enabled: bool) -> Iterator[list[str]]:
    """Point fd 2 at a temporary file (Python's own ``sys.stderr`` keeps the real one) and collect
    what C++ wrote there into the yielded list when the block ends."""
    caught: list[str] = []
    if not enabled:
        yield caught
        return
    try:
        sys.stderr.flush()
        saved = os.dup(2)
        tmp = tempfile.TemporaryFile()
    except (OSError, ValueError):
        yield caught
        return
    old = sys.stderr
    try:
        swap = old.fileno() == 2  # a test's capture object is left as it is
    except (AttributeError, OSError, ValueError):
        swap = False
    if swap:
        sys.stderr = os.fdopen(os.dup(saved), "w", buffering=1, errors="backslashreplace")
    os.dup2(tmp.fileno(), 2)
    try:
        yield caught
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)
        if swap:
            sys.stderr.close()
            sys.stderr = old
        tmp.seek(0)
        text = tmp.read().decode("utf-8", "replace")
        tmp.close()
        for message in _diagnostics(text):
            if message not in caught:
                caught.append(message)


_USD_PREFIX = re.compile(r"^(Warning|Coding Error|Runtime Error|Error|Status): in \S+ at line \d+ of \S+ -- ")


def _diagnostics(text: str) -> list[str]:
    """USD's diagnostics as one line each: a message starts with USD's prefix, and the lines after it up to
    the next prefix are its continuation (a multi-line warning is one message, not fragments)."""
    out: list[str] = []
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        if _USD_PREFIX.match(line) or not out:
            out.append(_USD_PREFIX.sub("", line))
        else:
            out[-1] = f"{out[-1]} {line}"
    return [" ".join(m.split()) for m in out if m.strip()]


def _hold_std_fds() -> None:
    """Put /dev/null on a closed fd 0, 1 or 2 (``usdretime ... >&-``): otherwise the next file the command
    opens (a lock, a layer) would take that number, and what is printed would land in it."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            new = os.open(os.devnull, os.O_RDWR)
            if new != fd:
                os.dup2(new, fd)
                os.close(new)
    if sys.stdout is None:
        sys.stdout = open(1, "w", closefd=False)
    if sys.stderr is None:  # Python started with fd 2 closed: the messages (and the USD hook) need a stream
        sys.stderr = open(2, "w", closefd=False, errors="backslashreplace")


class _Stdout:
    """stdout that never makes a finished command fail: a write that fails (stdout closed, on a full device,
    or a reader that went away, as ``| head -1`` does) is noted and the rest of the output dropped, so the
    work goes on, its files are written whole, and the command ends with its own status."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self.failed: OSError | None = None

    def write(self, text: str) -> int:
        if self.failed is None:
            try:
                return self._stream.write(text)
            except OSError as e:
                self.failed = e
        return len(text)

    def flush(self) -> None:
        if self.failed is None:
            try:
                self._stream.flush()
            except OSError as e:
                self.failed = e

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _short(text: str, limit: int = 400) -> str:
    """One line of at most ``limit`` characters (a 100 KB argument echoed back is no message), as UTF-8
    that any terminal can print (undecodable bytes in a name are shown as U+FFFD)."""
    text = text.encode("utf-8", "surrogateescape").decode("utf-8", "replace").replace("\n", "\\n")
    return text if len(text) <= limit else f"{text[: limit - 40]}… ({len(text):,} characters)"


def _not_utf8(text: str) -> bool:
    """Whether a command-line argument held bytes that are not UTF-8 (Python keeps them as surrogates)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


def _cwd_exists() -> bool:
    try:
        os.getcwd()
    except OSError:
        return False
    return True


def _bad_text_file(argv: Sequence[str]) -> str:
    """The message for text in a file that is not UTF-8: the first USD file named on the command line (or a
    layer it names) whose bytes are not UTF-8, with the line and column, else the files as a whole."""
    from usdretime.usd.stage import first_bad_utf8  # pxr is loaded by now: a file was being read

    for a in argv:
        where = first_bad_utf8(a)
        if where:
            return where
    return ("a file this command reads holds text that is not valid UTF-8 (a damaged file, or one saved in "
            "another encoding); re-export it as UTF-8")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 1 cannot do it, 2 usage)."""
    _hold_std_fds()
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    out = sys.stdout = _Stdout(sys.stdout)
    try:
        with _usd_diagnostics(args.command in QUIET_USD) as usd:
            code = int(args.handler(args) or 0)
        sys.stdout.flush()  # here, not at exit, so a reader that went away is caught below
    except UsdRetimeError as e:
        print(f"usdretime {args.command}: error: {_short(str(e))}", file=sys.stderr)
        return e.exit_code
    except UnicodeError:
        return _not_utf8_error(args.command, argv)
    except RecursionError:
        print(f"usdretime {args.command}: error: an argument or file is nested too deeply to read", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader of our output went away (`usdretime demo | head`): files are whole (writes are
        # atomic); stop quietly, and point stdout at /dev/null so the flush at exit cannot raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except FileNotFoundError as e:
        if e.filename is None and not _cwd_exists():
            print(f"usdretime {args.command}: error: the current folder no longer exists (it was deleted or moved); "
                  "cd to a folder that does", file=sys.stderr)
            return 1
        return _path_error(args.command, e)
    except OSError as e:
        return _path_error(args.command, e)  # a name the OS refuses (ENAMETOOLONG, ELOOP...) met where a path is only looked at
    except KeyboardInterrupt:
        print(f"usdretime {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except Exception as e:
        if not is_usd_error(e):
            raise
        # USD failed under us: a corrupt file read lazily (found by fuzzing truncated .usdc), a full disk
        why = reason(e)
        hint = "nothing was written" if why in ("the disk is full", "read-only file system") else "if a file is corrupt, re-export it"
        print(f"usdretime {args.command}: error: USD failed ({why}); {hint}", file=sys.stderr)
        return 1
    finally:
        sys.stdout = out._stream
        if out.failed is not None:
            with contextlib.suppress(OSError):  # the same device again: nothing more is printed there
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    _report_done(args.command, out.failed, usd)
    return code


def _not_utf8_error(command: str, argv: Sequence[str]) -> int:
    """Say which text was not UTF-8 (an argument: exit 2, a file: exit 1) and return the exit status."""
    if any(_not_utf8(a) for a in argv):
        # an argument (a prim path, a name) carries bytes that are not UTF-8: USD and the files take only UTF-8
        print(f"usdretime {command}: error: an argument is not valid UTF-8 text; retype it (file names, prim paths "
              "and views must be UTF-8)", file=sys.stderr)
        return 2
    print(f"usdretime {command}: error: {_short(_bad_text_file(argv))}", file=sys.stderr)
    return 1


def _path_error(command: str, e: OSError) -> int:
    """Say which path the OS refused and why; exit status 1."""
    name = _short(os.fsdecode(e.filename), 80) if e.filename is not None else "a path"
    print(f"usdretime {command}: error: {name}: {reason(e)}; check the path", file=sys.stderr)
    return 1


def _report_done(command: str, failed: OSError | None, usd: Sequence[str]) -> None:
    """After a command that ran: say if its output could not be written, then USD's warnings."""
    if failed is not None and not isinstance(failed, BrokenPipeError):  # a reader gone is no news
        print(f"usdretime {command}: done, but its output could not be written to stdout ({reason(failed)}); "
              "any files it wrote are whole", file=sys.stderr)
    for w in usd:
        print(f"warning: USD: {w}", file=sys.stderr)


def run() -> NoReturn:
    """The ``usdretime`` command: ``main()``, then end the process without tearing the interpreter down.

    After a stage has been opened, Python's and USD's teardown (the modules, the schema and plugin
    registries' destructors) takes 25-40 ms of a 0.4 s retime of the built-in ball, against 10 for
    ``import pxr.Usd, numpy``. By then every file this tool wrote is whole and synced (writes
    are atomic), so the exit handlers run and the streams are flushed as Python's exit would, and only that
    teardown is skipped. A Python thread still running is left to Python's own exit, which waits for it."""
    code = main()
    threading = sys.modules.get("threading")  # not imported: no Python thread was started
    if threading is not None and threading.active_count() > 1:
        sys.exit(code)
    atexit._run_exitfuncs()  # what Python's exit runs first (there is no public name for it)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            code = code or 120  # Python's own exit status when its streams cannot be flushed
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
