"""Regenerate docs/viewer.png from the code: the real viewer window on the built-in ball with its shipped take.

    python scripts/viewer_png.py [--out docs/viewer.png] [--size 1280x720]

Opens ``usdretime view ball --sketch ball.sketch.json --chart`` (built into a temporary folder), lets it draw a
few frames at the new timing's middle and writes the window's last frame, panels included (``--screenshot``).
Without a DISPLAY it starts its own Xvfb for the run (and stops only that one).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _own_display() -> tuple[str, subprocess.Popen | None]:
    """The DISPLAY to use: the caller's, else a fresh Xvfb on a free display number."""
    if os.environ.get("DISPLAY"):
        return os.environ["DISPLAY"], None
    if shutil.which("Xvfb") is None:
        sys.exit("viewer_png: no DISPLAY and no Xvfb to start (apt-get install xvfb)")
    for n in range(90, 130):
        if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            proc = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp", "-noreset"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(200):  # the server's socket appears when it accepts clients
                if Path(f"/tmp/.X11-unix/X{n}").exists():
                    return f":{n}", proc
                time.sleep(0.05)
            proc.kill()
            sys.exit(f"viewer_png: Xvfb :{n} did not start")
    sys.exit("viewer_png: no free X display number in :90-:129")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "viewer.png"), help="the PNG to write (default docs/viewer.png)")
    ap.add_argument("--size", default="1280x720", help="the window's size (default 1280x720)")
    args = ap.parse_args(argv)
    display, xvfb = _own_display()
    try:
        with tempfile.TemporaryDirectory(prefix="usdretime-viewer-png-") as d:
            from usdretime import shots

            info, sketch = shots.build("ball", d)
            shot = tempfile.mktemp(suffix=".png", dir=d)
            # run in the folder, named relatively: the panel shows "ball.usda", not a temporary path
            cmd = [sys.executable, "-m", "usdretime.cli", "view", info.file.name, "--sketch", sketch.name, "--chart",
                   "--size", args.size, "--pos", "0,0", "--frames", "40", "--screenshot", shot]
            r = subprocess.run(cmd, env=dict(os.environ, DISPLAY=display), capture_output=True, text=True, timeout=300, cwd=d)
            if r.returncode != 0 or not Path(shot).exists():
                sys.stderr.write(r.stderr)
                return 1
            out = Path(args.out)
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(shot, out)
            print(f"wrote {out}")
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(10)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
