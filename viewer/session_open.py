"""The Session a ``view`` or ``render`` command line asks for: the shot (a file or a built-in shot's name), target, group, view, sketch.

Both the window (``app.py``) and the offscreen picture (``offscreen.py``) open their session here, and
``viewer/cli.py`` only registers the commands, so no module imports back the one that loaded it.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

from usdretime import shots
from usdretime.errors import UsageError
from usdretime.sketch import Sketch, read_sketch
from usdretime.viewer.models import Session, ShotModel


def resolve_shot(shot: str | None, workdir: Path | None = None) -> tuple[Path, Any]:
    """A shot file, or a built-in shot's name (built into ``workdir`` or a temporary folder); and its ShotInfo."""
    name = shot or "ball"
    p = Path(name)
    if p.suffix or p.exists() or name not in shots.names():
        return p, None
    d = workdir or Path(tempfile.mkdtemp(prefix=f"usdretime-{name}-"))
    info, _ = shots.build(name, d)
    return Path(info.file), info


def open_session(args: argparse.Namespace, out_dir: Path | None = None) -> tuple[Session, Sketch | None]:
    """The Session for a command line: shot (file or built-in), target, group, view; and the ``--sketch`` read, if given."""
    path, info = resolve_shot(args.shot, None)
    shot = ShotModel.open(path)
    target = args.target or (info.target if info else None)
    if target is None:
        anim = shot.animated_prims()
        if not anim:
            raise UsageError(f"{path}: nothing in the shot is keyed; give --target PRIM")
        target = anim[0]
    view = args.view or (info.view if info else "front")
    session = Session(shot, target=target, group=args.group, view=view, method=args.match, threshold=args.threshold, out_dir=out_dir)
    sketch = read_sketch(args.sketch) if args.sketch else None
    return session, sketch
