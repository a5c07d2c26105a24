"""Shared by the reliability suites: budgets (CI defaults, raised by ``scripts/reliability.py``), mounts."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def budget(name: str, default: int) -> int:
    return int(os.environ.get(name, default))


KILLS = budget("USDRETIME_KILLS", 200)
RACES = budget("USDRETIME_RACES", 50)
FUZZ = budget("USDRETIME_FUZZ_EXAMPLES", 60)


def shot_with_root(d: Path):
    """The ball built in ``d`` and a root holding pass 1, made by the real CLI (in this process: the
    command is the same ``main``; a subprocess per test cost a second of interpreter start each)."""
    from usdretime import shots
    from usdretime.cli import main as cli_main

    info, sketch = shots.build("ball", d)
    code = cli_main(["retime", str(info.file), "--target", info.target, "--sketch", str(sketch),
                     "-o", str(d / "root.pass-001.usda"), "--root", str(d / "root.usda")])
    assert code == 0
    return d / "root.usda", sketch, info


def harness(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """Run ``harness.py`` (the forking fault harness) in its own interpreter."""
    return subprocess.run([sys.executable, str(HERE / "harness.py"), *args], capture_output=True, text=True, timeout=timeout)


def files_state(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too) and its bytes: 'nothing changed' is equality."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(folder))] = p.read_bytes()
    return out


def can_mount() -> str | None:
    """None when this process can make mounts; else why not."""
    if os.geteuid() != 0:
        return "mount tests need root (they make a tmpfs and a read-only bind mount)"
    probe = Path("/tmp") / f"usdretime-mount-probe-{os.getpid()}"
    probe.mkdir(exist_ok=True)
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(probe)], capture_output=True, text=True)
        if r.returncode != 0:
            return f"cannot mount a tmpfs here ({r.stderr.strip() or r.returncode})"
        subprocess.run(["umount", str(probe)], check=True)
        return None
    except FileNotFoundError:
        return "no mount command (install util-linux)"
    finally:
        with contextlib.suppress(OSError):
            probe.rmdir()


def hashes(*folders: Path) -> dict[str, str]:
    """The sha256 of every file under ``folders`` (hidden ones too), a link as ``-> target``: 'nothing
    changed here or outside' is equality before and after."""
    import hashlib

    out = {}
    for folder in folders:
        for p in sorted(Path(folder).rglob("*")):
            if p.is_symlink():
                out[str(p)] = "-> " + os.readlink(p)
            elif p.is_file():
                out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out
