"""The Session a ``view`` or ``render`` command line asks for: the shot (a file or a built-in shot's name), target, group, view, sketch.

Both the window (``app.py``) and the offscreen picture (``offscreen.py``) open their session here, and
``viewer/cli.py`` only registers the commands, so no module imports back the one that loaded it.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path
from typing import Any

from usdretime import shots
from usdretime.errors import ShotError, UsageError
from usdretime.sketch import Sketch, read_sketch
from usdretime.viewer.models import Session, ShotModel


def is_builtin(shot: str | None) -> bool:
    """Whether the SHOT argument names a built-in shot (no suffix, no such file, a known name; none means the ball)."""
    name = shot or "ball"
    p = Path(name)
    return not (p.suffix or p.exists()) and name in shots.all_names()


def not_a_shot(name: str) -> str:
    """The one line for a SHOT that is neither a file nor a built-in name: the closest built-in names, and the rest."""
    import difflib

    names = shots.all_names()
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    guess = f"did you mean {' or '.join(close)}? " if close else ""
    return f"{name}: no such USD file, nor a built-in shot; {guess}(the built-in shots: {', '.join(names)})"


def resolve_shot(shot: str | None, workdir: Path | None = None) -> tuple[Path, Any]:
    """A shot file, or a built-in shot's name (built into ``workdir`` or a temporary folder); and its ShotInfo.

    In ``workdir`` a shot already built there is opened again, not rebuilt: passes made over it stay valid.
    """
    name = shot or "ball"
    p = Path(name)
    if not is_builtin(shot):
        if not (p.suffix or p.exists()):
            raise ShotError(not_a_shot(name))
        return p, None
    d = workdir or Path(tempfile.mkdtemp(prefix=f"usdretime-{name}-"))
    built = d / f"{name}.usda"
    if workdir is not None and built.exists():
        # the facts (target, view) from a throwaway build; the file is the one already in workdir
        info = shots.build_shot(name, Path(tempfile.mkdtemp(prefix=f"usdretime-{name}-")))
        return built, dataclasses.replace(info, file=built)
    info, _ = shots.build(name, d)
    return Path(info.file), info


def open_session(args: argparse.Namespace, out_dir: Path | None = None,
                 build_dir: Path | None = None) -> tuple[Session, Sketch | None]:
    """The Session for a command line: shot (file or built-in, built into ``build_dir`` or a temporary folder),
    target, group, view; and the ``--sketch`` read, if given."""
    path, info = resolve_shot(args.shot, build_dir)
    shot = ShotModel.open(path)
    target = args.target or (info.target if info else None)
    joint = getattr(args, "joint", None)
    if joint is None and info is not None and not args.target:
        joint = getattr(shots.CHARACTERS.get(info.name), "JOINT", None)  # a built-in character's own joint
    if target is None:
        anim = shot.animated_prims()
        if not anim:
            raise UsageError(f"{path}: nothing in the shot is keyed; give --target PRIM")
        target = anim[0]
    view = args.view or (info.view if info else "front")
    session = Session(shot, target=target, group=args.group, view=view, method=args.match, threshold=args.threshold, out_dir=out_dir,
                      joint=joint)
    sketch = read_sketch(args.sketch) if args.sketch else None
    return session, sketch
