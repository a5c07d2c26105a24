"""Benchmark: ``usdretime passes ROOT`` (and ``mute``) against the number of passes (not a timed test).

    python bench/passes_scale.py [--counts 100,1000,10000]

For each count N, a root over the ball shot holding N passes, all on the ball's group (the worst
case for shadows: every pass hides every earlier one) is built once: one real pass made by
``usdretime retime``, copied N times with its record's stack number set, and the root's record
written by the stack code. Then ``usdretime passes ROOT``, ``--json`` and ``mute 1`` run as child
processes, timed by wall clock; the fitted exponent of time against N (log-log least squares over the
counts) is printed beside the machine's load. The aim is an exponent <= 1.1 (linear), where the
shadow computation over pairs of passes was quadratic (1,000 passes took 20 s, 10,000 over 150 s).
The baseline is the same command on the smallest root, measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np


def build_root(folder: Path, n: int) -> Path:
    """A root in ``folder`` with ``n`` live passes over the ball shot, each a copy of one real pass."""
    from pxr import Sdf

    from usdretime import shots
    from usdretime.passes import stack
    from usdretime.usd.record import RECORD_KEY, from_vt, to_vt

    info, sketch = shots.build("ball", folder)
    root = folder / "root.usda"
    first = folder / "root.pass-001.usda"
    r = subprocess.run([sys.executable, "-m", "usdretime.cli", "retime", info.file, "--target", info.target, "--sketch", str(sketch),
                        "-o", str(first), "--root", str(root), "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    st = stack.load(root)
    template = Sdf.Layer.OpenAsAnonymous(str(first))
    rec = from_vt(template.customLayerData[RECORD_KEY])
    entries = list(st.passes)
    for k in range(2, n + 1):
        path = folder / f"root.pass-{k:05d}.usda"
        rec["stack"]["number"] = k
        rec["stack"]["onto"] = list(range(1, k))[-1:]
        data = dict(template.customLayerData)
        data[RECORD_KEY] = to_vt(rec)
        template.customLayerData = data
        template.Export(str(path))
        entries.append(stack.PassEntry(k, f"./{path.name}", path.resolve()))
    stack._save(replace(st, passes=tuple(entries), next_number=n + 1))
    return root


REPEAT = 3


def timed1(*argv: str) -> float:
    """One wall-clock run of ``usdretime ARGV``."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "usdretime.cli", *argv], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {r.returncode}: {r.stderr.strip()}")
    return time.perf_counter() - t0


def timed(*argv: str) -> float:
    """The fastest of ``REPEAT`` wall-clock runs of ``usdretime ARGV`` (a shared machine's load only adds)."""
    return min(timed1(*argv) for _ in range(REPEAT))


def exponent(ns: list[int], ts: list[float]) -> float:
    """The slope of log t against log n (t ~ n^k)."""
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--counts", default="100,1000,10000", help="pass counts, comma-separated")
    ap.add_argument("--repeat", type=int, default=REPEAT, help="runs per measurement; the fastest is kept")
    args = ap.parse_args()
    globals()["REPEAT"] = max(1, args.repeat)
    counts = [int(c) for c in args.counts.split(",")]
    work = Path(tempfile.mkdtemp(prefix="usdretime-passes-scale-"))
    rows = {"list": [], "json": [], "mute": []}
    try:
        for n in counts:
            folder = work / f"n{n}"
            folder.mkdir()
            t0 = time.perf_counter()
            root = build_root(folder, n)
            built = time.perf_counter() - t0
            rows["list"].append(timed("passes", str(root)))
            rows["json"].append(timed("passes", str(root), "--json"))
            rows["mute"].append(min(min(timed1("passes", str(root), "mute", "1"), timed1("passes", str(root), "unmute", "1"))
                                    for _ in range(REPEAT)))  # alternated: each run changes the root
            print(f"{n:>6} passes (built in {built:.1f} s): list {rows['list'][-1]:.2f} s, --json {rows['json'][-1]:.2f} s, "
                  f"mute {rows['mute'][-1]:.2f} s   load {os.getloadavg()[0]:.2f}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for what, ts in rows.items():
        k = exponent(counts, ts)
        ratio = ts[-1] / ts[0]
        print(f"{what:>5}: fitted exponent {k:.2f} (aim <= 1.1); {counts[-1]:,} passes take {ratio:.1f}x the {counts[0]:,}-pass baseline "
              f"for {counts[-1] / counts[0]:.0f}x the passes")
    print(f"load average {', '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
