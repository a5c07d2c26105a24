"""Benchmark how retime scales: time and peak memory per size, with the fitted exponent (issue 15, item 3).

    python bench/scale.py [--prims 10,100,1000,10000] [--sketch 100,10000,100000,1000000]

Two curves, each point a fresh process (so its peak RSS is its own, os.wait4): groups of N prims
(one animated double attribute x 24 samples each under a moving /World/Crowd) retimed by one
sketch, and the built-in ball retimed by sketches of N samples: its keys acted (slowed, then
hurried) at the rate that gives N samples over the shot's length, at most PEN_RATE a second; past
that the performance lasts longer instead. A sketch faster than usdretime.sketch's MAX_RATE is
averaged down when it is made, so a faster rate would not give N samples (until this stop the
"1,000,000-sample" point held ~10,000). Each row shows the samples the sketch really holds. Each
child reports the seconds of ``retime`` + ``save`` alone (``--accept-doubtful``'s way: a slow
stroke's coarse timing is still timed); the fitted exponent b of time ~ N^b (least squares in
log-log over the sizes, the largest three and the largest two) shows anything worse than linear. The load
average is printed beside the figures.

The curve found a square term (b = 2.1 between 10,000 and 100,000 samples, 95 s for 200,000): the start and
end fits (usdretime.timing.onset) cost the square of the samples in a stroke's first phase, which on a slow
stroke grows with the stroke. They now fit at most MAX_PHASE_SAMPLES run means (issue 15).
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

PEN_RATE = 1000.0
"""The fastest sketch the curve uses (samples a second): a mouse's report rate."""

CHILD = """
import sys, time
from pxr import Usd
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
shot, target, sketch, out = sys.argv[1:5]
stage = Usd.Stage.Open(shot)
sk = read_sketch(sketch)
t = time.perf_counter()
tp = retime(stage, target, sk, view="front", accept_doubtful=True)
tp.save(out)
print(time.perf_counter() - t, tp.samples, len(sk))
"""


def run(args: list[str]) -> tuple[float, int, float, int]:
    """child(), with peak RSS taken from wait4 of that child alone."""
    p = subprocess.Popen([sys.executable, "-c", CHILD, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(p.pid, 0)
    out, err = p.stdout.read(), p.stderr.read()  # small outputs: the pipes never filled
    if os.waitstatus_to_exitcode(status):
        raise SystemExit(f"retime {args[0]}: failed: {err[-400:]}")
    secs, n, held = out.split()
    return float(secs), int(n), usage.ru_maxrss / 1024, int(held)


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
    from usdretime.timing.warp import TimeWarp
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


def report(title: str, unit: str, rows: list[tuple[int, float, int, float]]) -> None:
    print(title)
    print(f"  {unit:>10s} {'written':>10s} {'seconds':>9s} {'us/unit':>9s} {'peak MiB':>9s}")
    for size, secs, n, mib in rows:
        print(f"  {size:10,d} {n:10,d} {secs:9.3f} {1e6 * secs / size:9.2f} {mib:9.0f}")
    if len(rows) < 2:
        return
    sizes, secs = [r[0] for r in rows], [r[1] for r in rows]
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
            group_rows.append((n, *run([str(shot), "/World/Crowd", str(sk), str(d / f"crowd{n}.pass.usdc")])[:3]))
        from usdretime import shots

        info, _ = shots.build("ball", d)
        sketch_rows = []
        for n in a.sketch:
            sk = d / f"ball{n}.sketch.json"
            performed(d / "ball.usda", info.target, sk, n)
            secs, written, mib, held = run([str(d / "ball.usda"), info.target, str(sk), str(d / f"ball{n}.pass.usda")])
            sketch_rows.append((held, secs, written, mib))
    load1 = os.getloadavg()
    spent = time.perf_counter() - t0
    print(f"retime scale curves, one fresh process per size (load {load0[0]:.2f} -> {load1[0]:.2f}, {os.cpu_count()} cores, {spent:.0f} s in all)")
    report("groups (prims, 24 samples each, one 2,000-sample sketch):", "prims", group_rows)
    report(f"sketches (built-in ball, 22 samples written; at most {PEN_RATE:,.0f} a second, longer past that):", "samples", sketch_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
