"""usdretime: act out the timing of a keyed USD shot and write it back as a timing pass.

This file stays light on purpose: ``import usdretime.devices`` runs it first, and the devices must
not pull in pxr. The public API is therefore exported lazily through a module ``__getattr__``.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# public name -> module that defines it (imported on first use)
_LAZY = {
    "retime": "usdretime.retime",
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

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'usdretime' has no attribute {name!r}")
    value = importlib.import_module(module)
    return value if module.endswith("." + name) else getattr(value, name)


def __dir__() -> list[str]:
    return __all__
