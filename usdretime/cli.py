"""The one ``usdretime`` command: a dispatcher that lets each package add its own subcommands.

Each module in ``PLUGINS`` has ``register(subparsers)`` that adds its subcommands and sets a
``handler(args) -> int`` default; heavy imports (pxr, GL, serial) happen inside handlers only, so
``usdretime --help`` is fast and the core never imports GL or serial.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NoReturn, Sequence

from usdretime.errors import UsdRetimeError

PLUGINS = (
    "usdretime.commands",  # retime, peaks, demo (the core)
    "usdretime.passes_cli",  # passes, bake
    "usdretime.devices.cli",  # record, devices simulate
    "usdretime.viewer.cli",  # view, render
)


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (plus exit status 2), not a usage dump."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="usdretime",
        description="Act out the timing of a keyed USD shot and write it back as a timing-pass layer.",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for name in PLUGINS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # a package that is not built yet adds no commands
                continue
            raise
        module.register(sub)
    return parser


def _version() -> str:
    from usdretime import __version__

    return f"usdretime {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 1 cannot do it, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except UsdRetimeError as e:
        print(f"usdretime {args.command}: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print(f"usdretime {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
