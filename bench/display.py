"""A private Xvfb for the bench scripts that open windows, when DISPLAY is unset.

The tests start theirs in the repository's conftest.py; a bench script cannot import a conftest, so the
benches share this one (``from display import private_xvfb``: the scripts run with bench/ on sys.path).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time


def private_xvfb() -> subprocess.Popen | None:
    """Start Xvfb on a free display and point DISPLAY at it; None when DISPLAY is set or Xvfb is missing."""
    if os.environ.get("DISPLAY") or not shutil.which("Xvfb"):
        return None
    for n in range(150, 200):
        if os.path.exists(f"/tmp/.X11-unix/X{n}") or os.path.exists(f"/tmp/.X{n}-lock"):
            continue
        # -noreset, as in conftest.py: a server resetting after its last client cannot be connected to meanwhile
        p = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1600x1000x24", "-nolisten", "tcp", "+extension", "GLX", "-noreset"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(100):
            if os.path.exists(f"/tmp/.X11-unix/X{n}"):
                os.environ["DISPLAY"] = f":{n}"
                return p
            time.sleep(0.05)
        p.kill()
    return None
