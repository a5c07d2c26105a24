"""The whole exception tree of usdretime, in one place.

Every failure the tool reports to a user is one of these; the CLI prints ``str(error)`` as one
line and exits with ``error.exit_code`` (1: the input cannot be retimed, 2: usage).

    UsdRetimeError              base; exit 1
    ├── UsageError              a bad option or option combination; exit 2
    ├── InputError              something the user gave cannot be used; exit 1
    │   ├── ShotError           a USD file is missing, unreadable or has bad metadata
    │   ├── PrimError           a prim path is malformed, missing, not transformable or not moving
    │   ├── SketchError         a sketch file is unreadable, too short, goes back in time, has NaN
    │   └── DeviceError         an input device is missing, silent, or was unplugged
    ├── MatchError              the sketch's features cannot be matched to the path's
    └── WriteError              an output cannot be written (exists, read-only, disk full, locked)
        └── LockError           another usdretime is writing the same root right now

This module imports nothing but the standard library, so every package may use it.
"""

from __future__ import annotations


class UsdRetimeError(Exception):
    """Base of every error usdretime reports; ``str()`` is the one line a user sees."""

    exit_code: int = 1


class UsageError(UsdRetimeError):
    """A command-line option or API argument is wrong in itself (exit status 2)."""

    exit_code = 2


class InputError(UsdRetimeError):
    """Something the user handed in cannot be used as it is."""


class ShotError(InputError):
    """A USD file is missing, unreadable, or carries metadata the tool cannot honour."""


class PrimError(InputError):
    """A prim path is malformed, names nothing, is not transformable, or does not move."""


class SketchError(InputError):
    """A sketch is unreadable, too short, goes back in time, or holds non-finite numbers."""


class DeviceError(InputError):
    """An input device cannot be opened, does not answer, or went away mid-stroke."""


class MatchError(UsdRetimeError):
    """The sketch's features cannot be put in correspondence with the motion path's."""


class WriteError(UsdRetimeError):
    """An output file cannot be written; nothing of the user's was changed."""


class LockError(WriteError):
    """Another usdretime process holds the root's write lock; try again when it finishes."""
