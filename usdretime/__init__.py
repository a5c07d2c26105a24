"""usdretime: act out the timing of a keyed USD shot and write it back as a timing pass.

This file stays light on purpose: ``import usdretime.devices`` runs it first, and the devices must
not pull in pxr. The public API is therefore exported lazily through a module ``__getattr__``.
No public name is also the name of a submodule of this package (the function ``retime`` lives in
``usdretime.passes.retime``), so importing a submodule never replaces a public object.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# public name -> module that defines it (imported on first use); a name in _SUBMODULES is that module
_LAZY = {
    "retime": "usdretime.passes.retime",
    "time_keys": "usdretime.passes.retime",
    "TimingPass": "usdretime.passes.retime",
    "MotionPath": "usdretime.usd.motion",
    "motion_path": "usdretime.usd.motion",
    "View": "usdretime.usd.views",
    "resolve_view": "usdretime.usd.views",
    "TimeWarp": "usdretime.timing._warp",
    "Sketch": "usdretime.sketch",
    "read_sketch": "usdretime.sketch",
    "write_sketch": "usdretime.sketch",
    "errors": "usdretime.errors",
}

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
