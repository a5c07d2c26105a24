"""Benchmark how fast ``usdretime`` starts, as whole processes (not a timed test).

    python bench/startup.py [--runs 11]

Medians of fresh processes, all measured in this run and interleaved so a change in the machine's
load hits every row alike: ``usdretime --help``, a usage error (``retime --bogus``) and ``retime`` of
the built-in ball, each against the floor a Python tool on USD cannot beat, ``python -c "import
pxr.Usd, numpy"``. Aims: --help and the usage error <= 1.0x the floor, retime <= 1.5x; and the viewer
opening the ball and showing its first frame (``view --frames 1``, under Xvfb, started here when DISPLAY
is unset) <= 2x retime.
The load average (os.getloadavg) is printed beside the figures. "paired" is the median of each round's
own ratio to the floor run just before it, which the aims are judged by: on this shared machine the floor's
median moved 0.36-0.50 s between runs minutes apart, and each round's pair moves together.

Every row runs twice: as the environment is (with PYTHONDONTWRITEBYTECODE set, an editable install
compiles usdretime's own sources on every start, which pxr and numpy, byte-compiled at install, do
not, unless scripts/setup.sh has byte-compiled them, as it does now) and "as installed", with the
bytecode written once to a temporary PYTHONPYCACHEPREFIX (nothing is left in the checkout), as pip
leaves it for a user.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from display import private_xvfb  # bench/ is on sys.path when a bench script runs

AIMS = {"--help": 1.0, "usage error": 1.0, "retime (ball)": 1.5}
VIEW_AIM = 2.0  # the viewer's first frame, against retime (ball) in the same environment


def cli(*args: str) -> list[str]:
    """The installed console script's command line, run by this interpreter."""
    return [sys.executable, "-c", "from usdretime.cli import run; run()", *args]


def wall(cmd: list[str], ok: tuple[int, ...] = (0,), env: dict[str, str] | None = None) -> float:
    """Seconds from fork to exit of one fresh process (its output discarded)."""
    t = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    s = time.perf_counter() - t
    if p.returncode not in ok:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.decode()[-400:]}")
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        from usdretime import shots  # build the ball's shot and sketch once, outside the timing

        info, sketch = shots.build("ball", d)
        out = d / "ball.pass.usda"
        xv = private_xvfb()
        rows = {
            "floor (pxr+numpy)": ([sys.executable, "-c", "import pxr.Usd, numpy"], (0,)),
            "--help": (cli("--help"), (0,)),
            "usage error": (cli("retime", "--bogus"), (2,)),
            "retime (ball)": (
                cli("retime", str(d / "ball.usda"), "--target", info.target, "--sketch", str(sketch), "-o", str(out), "--force", "--quiet"),
                (0,),
            ),
        }
        if os.environ.get("DISPLAY"):
            rows["view (ball), first frame"] = (cli("view", str(d / "ball.usda"), "--target", info.target, "--frames", "1"), (0,))
        as_is = dict(os.environ)
        installed = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        installed["PYTHONPYCACHEPREFIX"] = str(d / "pycache")
        envs = {"as is": as_is, "as installed": installed}
        load0 = os.getloadavg()
        times: dict[tuple[str, str], list[float]] = {(e, k): [] for e in envs for k in rows}
        for env in envs.values():
            for cmd, ok in rows.values():
                wall(cmd, ok, env)  # warm the file cache (and write the bytecode, as installed)
        for _ in range(a.runs):
            for e, env in envs.items():
                for name, (cmd, ok) in rows.items():
                    times[e, name].append(wall(cmd, ok, env))
        load1 = os.getloadavg()
        if xv is not None:
            xv.terminate()
    print(f"startup, whole processes, median of {a.runs} (load {load0[0]:.2f} -> {load1[0]:.2f}, {os.cpu_count()} cores)")
    print(f"{'':36s} {'median s':>9s} {'min s':>7s} {'x floor':>8s} {'aim':>6s}  {'paired':>6s}")
    for e in envs:
        if e == "as is":
            e_note = " (PYTHONDONTWRITEBYTECODE set)" if "PYTHONDONTWRITEBYTECODE" in as_is else ""
        else:
            e_note = ""
        floor = statistics.median(times[e, "floor (pxr+numpy)"])
        for name in rows:
            v = times[e, name]
            m = statistics.median(v)
            aim = AIMS.get(name)
            label = f"{e}{e_note}: {name}" if name.startswith("floor") else f"  {name}"
            if name.startswith("view"):
                r = m / statistics.median(times[e, "retime (ball)"])
                print(f"{label:36s} {m:9.3f} {min(v):7.3f} {m / floor:8.2f} {f'<={VIEW_AIM}x retime':>6s} "
                      f"{r:.2f}x retime {'ok' if r <= VIEW_AIM else 'OVER'}")
                continue
            # each round's own ratio (the row against the floor measured beside it), then their median: a change in
            # the machine's speed between rounds, which shifts both alike, does not move it as it moves the medians
            pair = statistics.median(x / f for x, f in zip(v, times[e, "floor (pxr+numpy)"]))
            mark = "" if aim is None else ("ok" if pair <= aim else "OVER")
            print(f"{label:36s} {m:9.3f} {min(v):7.3f} {m / floor:8.2f} {'' if aim is None else f'<={aim}':>6s}  "
                  f"{pair:6.2f} {mark}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
