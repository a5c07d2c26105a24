"""usdretime: act out the timing of a keyed USD shot and write it back as a timing pass.

This file stays light on purpose: ``import usdretime.devices`` runs it first, and the devices must
not pull in pxr. The public API is therefore exported lazily through a module ``__getattr__``.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__version__ = "0.1.0"

# public name -> module that defines it (imported on first use); a name in _SUBMODULES is that module
_LAZY = {
    "retime": "usdretime.retime",
    "time_keys": "usdretime.retime",
    "TimingPass": "usdretime.retime",
    "MotionPath": "usdretime.motion",
    "motion_path": "usdretime.motion",
    "View": "usdretime.views",
    "resolve_view": "usdretime.views",
    "TimeWarp": "usdretime.warp",
    "Sketch": "usdretime.sketch",
    "read_sketch": "usdretime.sketch",
    "write_sketch": "usdretime.sketch",
    "errors": "usdretime.errors",
}

# Said, not inferred from the names: ``retime`` is the function in the module ``usdretime.retime``.
_SUBMODULES = frozenset({"errors"})

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'usdretime' has no attribute {name!r}")
    value = importlib.import_module(module)
    if name not in _SUBMODULES:
        value = getattr(value, name)
    globals()[name] = value  # cached: later lookups do not come back here
    return value


def __dir__() -> list[str]:
    return __all__


class _Package(types.ModuleType):
    """The package's module type: a submodule never replaces the public object of the same name.

    Importing a submodule (``import usdretime.retime``, ``from usdretime.retime import x``) makes
    Python's import system ``setattr`` the submodule onto its package, which would turn the public
    function ``usdretime.retime`` into the module ``usdretime.retime`` for everyone from then on.
    A module ``__getattr__`` cannot undo that (it only runs for missing names), so the assignment is
    dropped here; the submodule stays importable through ``sys.modules`` as usual.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if (
            name in _LAZY
            and name not in _SUBMODULES
            and isinstance(value, types.ModuleType)
            and value.__name__ == f"{__name__}.{name}"
        ):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
