"""Benchmark how retime scales: time and peak memory per size, with the fitted exponent and the memory per unit.

    python bench/scale.py [--prims 10,100,1000,10000] [--sketch 100,10000,100000,1000000]

Two curves, each point a fresh process (so its peak RSS is its own: /proc/self/status VmHWM): groups of N prims
(one animated double attribute x 24 samples each under a moving /World/Crowd) retimed by one
sketch, and the built-in ball retimed by sketches of N samples: its keys acted (slowed, then
hurried) at the rate that gives N samples over the shot's length, at most PEN_RATE a second; past
that the performance lasts longer instead. A sketch faster than usdretime.sketch's MAX_RATE is
averaged down when it is made, so a faster rate would not give N samples (until this stop the
"1,000,000-sample" point held ~10,000). Each row shows the samples the sketch really holds. Each
child reports the seconds of ``retime`` + ``save`` alone (``--accept-doubtful``'s way: a slow
stroke's coarse timing is still timed); the fitted exponent b of time ~ N^b (least squares in
log-log over the sizes, the largest three and the largest two) shows anything worse than linear. The load
average is printed beside the figures. The sketch curve's passes are .usdc (the largest is run once more
with a .usda pass, whose text export is USD's own cost). Memory is shown per unit above the child's floor (its RSS with the
stage open, before the sketch is read), against the aim of AIM_KB_PER_SAMPLE a sketch sample; time against the aim
of an exponent of at most AIM_EXPONENT between the largest two sizes.

The start and end fits (usdretime.timing._onset) fit at most MAX_PHASE_SAMPLES run means of a first phase: its
samples grow with a slow stroke, and their square showed here as b = 2.1 between 10,000 and 100,000 samples.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

AIM_EXPONENT = 1.15
"""Time may grow no worse than this power of the sketch's samples between the largest two sizes."""

AIM_KB_PER_SAMPLE = 0.2
"""Memory above the process's floor may grow by at most this a sketch sample."""

PEN_RATE = 1000.0
"""The fastest sketch the curve uses (samples a second): a mouse's report rate."""

CHILD = """
import sys, time
def kib(field):  # this process's own: /proc's high-water mark starts afresh at exec, unlike wait4's ru_maxrss
    return next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith(field + ":"))
from pxr import Usd
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
shot, target, sketch, out = sys.argv[1:5]
stage = Usd.Stage.Open(shot)
floor = kib("VmRSS")
sk = read_sketch(sketch)
t = time.perf_counter()
tp = retime(stage, target, sk, view="front", accept_doubtful=True)
tp.save(out)
print(time.perf_counter() - t, tp.samples, len(sk), floor, kib("VmHWM"))
"""


def run(args: list[str]) -> tuple[float, int, float, int, float]:
    """child(): its seconds, samples written, peak RSS (MiB), sketch samples held and RSS floor (MiB) before the sketch.

    The peak is the child's own high-water mark (/proc/self/status VmHWM): wait4's ru_maxrss also counts the parent's
    pages at the fork, and the parent has just made a million-sample sketch."""
    p = subprocess.run([sys.executable, "-c", CHILD, *args], capture_output=True, text=True)
    if p.returncode:
        raise SystemExit(f"retime {args[0]}: failed: {p.stderr[-400:]}")
    secs, n, held, floor, peak = p.stdout.split()
    return float(secs), int(n), int(peak) / 1024, int(held), int(floor) / 1024


def crowd(path: Path, prims: int) -> None:
    """/World/Crowd (translated, 11 keys over 120 frames) with ``prims`` children, one double attribute x 24 samples each."""
    from pxr import Gf, Sdf, Usd, UsdGeom

    layer = Sdf.Layer.CreateNew(str(path))
    stage = Usd.Stage.Open(layer)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(121)
    UsdGeom.Xform.Define(stage, "/World")
    op = UsdGeom.Xform.Define(stage, "/World/Crowd").AddTranslateOp()
    for i, t in enumerate(range(1, 122, 12)):
        op.Set(Gf.Vec3d(i, 2.0 * (i % 2), 0.0), float(t))
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    with Sdf.ChangeBlock():
        for p in range(prims):
            prim = Sdf.CreatePrimInLayer(layer, f"/World/Crowd/P{p:05d}")
            prim.specifier = Sdf.SpecifierDef
            prim.typeName = "Xform"
            spec = Sdf.AttributeSpec(prim, "rig:weight", Sdf.ValueTypeNames.Double)
            for t in range(1, 122, 5):
                layer.SetTimeSample(spec.path, float(t), float(p + t))
    layer.Save()


def performed(shot: Path, target: str, out: Path, samples: int) -> None:
    """A sketch of about ``samples`` samples acting out a slowed-then-hurried timing of the shot."""
    from pxr import Usd

    from usdretime.sketch import write_sketch
    from usdretime.synth import perform
    from usdretime.timing._warp import TimeWarp
    from usdretime.usd.motion import motion_path
    from usdretime.usd.views import resolve_view

    stage = Usd.Stage.Open(str(shot))
    path = motion_path(stage, target)
    k = path.key_times
    tcps = stage.GetTimeCodesPerSecond()
    new = k[0] + np.cumsum(np.r_[0, np.diff(k) * np.linspace(0.6, 1.5, len(k) - 1)])
    seconds = (new[-1] - new[0]) / tcps
    rate = min(samples / seconds, PEN_RATE)
    new = k[0] + (new - k[0]) * (samples / rate) / seconds  # longer, past the pen's rate
    xy = resolve_view(stage, "front").project(path.positions)
    write_sketch(out, perform(path.times, xy, TimeWarp(k, new), tcps=tcps, rate=rate, view="front", jitter=0.002))


def exponent(sizes: list[float], secs: list[float]) -> float:
    """b in secs ~ sizes^b, least squares in log-log."""
    return float(np.polyfit(np.log(sizes), np.log(secs), 1)[0])


def report(title: str, unit: str, rows: list[tuple[int, float, int, float, float]]) -> None:
    """Each size's seconds, peak memory and memory per unit above the process's floor (its RSS before the sketch is
    read: imports and the open stage), then the fitted exponents."""
    print(title)
    print(f"  {unit:>10s} {'written':>10s} {'seconds':>9s} {'us/unit':>9s} {'peak MiB':>9s} {'floor MiB':>9s} {'KB/unit':>8s}")
    for size, secs, n, mib, floor in rows:
        print(f"  {size:10,d} {n:10,d} {secs:9.3f} {1e6 * secs / size:9.2f} {mib:9.0f} {floor:9.0f} {1024 * (mib - floor) / size:8.3f}")
    if len(rows) < 2:
        return
    sizes, secs = [r[0] for r in rows], [r[1] for r in rows]  # time against size
    top = f", largest three {exponent(sizes[-3:], secs[-3:]):.2f}" if len(rows) > 3 else ""
    top += f", largest two {exponent(sizes[-2:], secs[-2:]):.2f}" if len(rows) > 2 else ""  # where a square term shows first
    print(f"  fitted exponent (time ~ {unit}^b): b = {exponent(sizes, secs):.2f} over all sizes{top}")


def sizes(text: str) -> list[int]:
    return [int(x) for x in text.split(",")]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prims", type=sizes, default=[10, 100, 1000, 10000])
    ap.add_argument("--sketch", type=sizes, default=[100, 10000, 100000, 1000000])
    a = ap.parse_args()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="usdretime-scale-") as tmp:
        d = Path(tmp)
        group_rows = []
        for n in a.prims:
            shot = d / f"crowd{n}.usdc"
            crowd(shot, n)
            sk = d / f"crowd{n}.sketch.json"
            performed(shot, "/World/Crowd", sk, 2000)
            secs, written, mib, _, floor = run([str(shot), "/World/Crowd", str(sk), str(d / f"crowd{n}.pass.usdc")])
            group_rows.append((n, secs, written, mib, floor))
        from usdretime import shots

        info, _ = shots.build("ball", d)
        sketch_rows = []
        for n in a.sketch:
            sk = d / f"ball{n}.sketch.json"
            performed(d / "ball.usda", info.target, sk, n)
            secs, written, mib, held, floor = run([str(d / "ball.usda"), info.target, str(sk), str(d / f"ball{n}.pass.usdc")])
            sketch_rows.append((held, secs, written, mib, floor))
        # the largest again, its pass as text: USD's .usda writer holds the recorded sketch's numbers as text
        text_row = run([str(d / "ball.usda"), info.target, str(sk), str(d / f"ball{n}.pass.usda")])
    load1 = os.getloadavg()
    spent = time.perf_counter() - t0
    print(f"retime scale curves, one fresh process per size (load {load0[0]:.2f} -> {load1[0]:.2f}, {os.cpu_count()} cores, {spent:.0f} s in all)")
    report("groups (prims, 24 samples each, one 2,000-sample sketch):", "prims", group_rows)
    report(f"sketches (built-in ball, 22 samples written; at most {PEN_RATE:,.0f} a second, longer past that):", "samples", sketch_rows)
    if len(sketch_rows) > 1:
        (n0, s0, *_), (n1, s1, _, mib, floor) = sketch_rows[-2:]
        b, kb = exponent([n0, n1], [s0, s1]), 1024 * (mib - floor) / n1
        print(f"  aims: exponent between the largest two {b:.2f} (aim <= {AIM_EXPONENT}), {kb:.3f} KB a sample above the "
              f"floor at {n1:,d} (aim < {AIM_KB_PER_SAMPLE})")
        secs, _, mib, held, floor = text_row
        print(f"  the same {held:,d} samples with a .usda pass: {secs:.3f} s, peak {mib:.0f} MiB, "
              f"{1024 * (mib - floor) / held:.3f} KB a sample above the floor (USD writing the recorded sketch as text)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
