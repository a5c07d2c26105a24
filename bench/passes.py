"""Benchmark the pass write path on a production-size group (not a timed test).

    python bench/passes.py [--prims 1000] [--attrs 4] [--samples 240]

A group of 1,000 prims x 4 animated attributes x 240 samples (960,000 samples). Measured in this
run, on the same data: the real write path (``usdretime.usd.layers.write_warped``: resolve info, one
``GetInfo`` read per attribute with its layer offset applied, the warp, a ``SetTimeSample`` loop in
one ChangeBlock) against (a) the plain Usd-API loop (``attr.Get`` then ``attr.Set`` under
``Usd.EditContext``) and (b) the bare loop with no retime logic: one ``GetInfo`` read per attribute
of the shot's own spec, then ``SetTimeSample`` per sample (the issue's "~1 M/s after one read"). Peak memory of a whole ``retime`` in a fresh process is
compared with a fresh process that only opens the stage and reads every sample once.
Targets: >= 4x faster than (a), within 1.3x of (b), peak below 2x the read-only peak.

Whole processes, in the same run: ``usdretime retime`` on the group (imports,
open, match, write, export of the pass and root) against (a') a plain Usd-API script as a user would
write it (open the stage, an EditContext on a new layer, ``Get`` each sample and ``Set`` it at the
warped time, save) and (b') a bare script (open, one ``GetInfo('timeSamples')`` per attribute,
``SetTimeSample`` at the warped time, export): wall time and peak RSS of each child (os.wait4).
Aims: >= 4x (a'), or within 1.3x of (b') where SetTimeSample's own cost makes 4x impossible; peak
<= 1.2x (a')'s.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ATTRS = (("xformOp:translate", "Double3"), ("xformOp:rotateY", "Float"), ("xformOp:scale", "Float3"), ("rig:weight", "Double"))


def build(path: Path, prims: int, attrs: int, samples: int) -> None:
    """The shot: /World/Crowd/P#### each with ``attrs`` animated attributes; /World/Crowd moves (the target)."""
    from pxr import Gf, Sdf, Usd, UsdGeom

    layer = Sdf.Layer.CreateNew(str(path))
    stage = Usd.Stage.Open(layer)
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(samples)
    UsdGeom.Xform.Define(stage, "/World")
    crowd = UsdGeom.Xform.Define(stage, "/World/Crowd")
    op = crowd.AddTranslateOp()
    for i, t in enumerate(range(1, samples + 1, 12)):
        op.Set(Gf.Vec3d(i, 2.0 * (i % 2), 0.0), float(t))
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    times = [float(t) for t in range(1, samples + 1)]
    rng = np.random.default_rng(0)
    with Sdf.ChangeBlock():
        for p in range(prims):
            prim = Sdf.CreatePrimInLayer(layer, f"/World/Crowd/P{p:04d}")
            prim.specifier = Sdf.SpecifierDef
            prim.typeName = "Xform"
            for name, tname in ATTRS[:attrs]:
                spec = Sdf.AttributeSpec(prim, name, getattr(Sdf.ValueTypeNames, tname))
                v = rng.standard_normal(3)
                for t in times:
                    val = Gf.Vec3d(*(v * t)) if tname == "Double3" else Gf.Vec3f(*(v * t)) if tname == "Float3" else float(v[0] * t)
                    layer.SetTimeSample(spec.path, t, val)
    layer.Save()


def _attrs(stage):
    from usdretime.usd.group import collect

    g = collect(stage, ["/World/Crowd"])
    return g.sampled


def time_write_path(shot: Path, warp) -> tuple[float, int]:
    from pxr import Usd

    from usdretime.usd.layers import new_pass_layer, write_warped

    stage = Usd.Stage.Open(str(shot))
    attrs = _attrs(stage)
    layer = new_pass_layer({"timeCodesPerSecond": 24, "framesPerSecond": 24, "upAxis": "Y", "metersPerUnit": 1}, {})
    t0 = time.perf_counter()
    _, n = write_warped(layer, attrs, (), warp)
    return time.perf_counter() - t0, n


def time_usd_loop(shot: Path, warp) -> tuple[float, int]:
    """(a) The plain Usd-API loop: ``attr.Get`` per sample, then ``attr.Set`` under an EditContext."""
    from pxr import Sdf, Usd

    stage = Usd.Stage.Open(str(shot))
    pass_layer = Sdf.Layer.CreateAnonymous("pass.usda")
    stage.GetRootLayer().subLayerPaths.insert(0, pass_layer.identifier)  # in memory only; never saved
    attrs = _attrs(stage)
    n = 0
    t0 = time.perf_counter()
    with Usd.EditContext(stage, pass_layer):
        for a in attrs:
            times = a.GetTimeSamples()
            vals = [a.Get(t) for t in times]
            a.Clear()  # only the pass layer is the edit target
            for t, v in zip(times, vals):
                a.Set(v, float(warp(t)))
            n += len(times)
    return time.perf_counter() - t0, n


def time_bare_loop(shot: Path, warp) -> tuple[float, int]:
    """(b) The bare loop the issue quotes (~1 M/s): one ``GetInfo('timeSamples')`` per attribute
    on the shot's own spec, then ``SetTimeSample`` per sample in one ChangeBlock — no resolve
    info, no offsets, no warp (times shifted by one frame), nothing else."""
    from pxr import Sdf, Usd

    stage = Usd.Stage.Open(str(shot))
    attrs = _attrs(stage)
    src = stage.GetRootLayer()
    layer = Sdf.Layer.CreateAnonymous("bare.usdc")  # the kind of layer the write path fills (usd.layers.new_pass_layer)
    n = 0
    t0 = time.perf_counter()
    with Sdf.ChangeBlock():
        for a in attrs:
            path = a.GetPath()
            samples = src.GetAttributeAtPath(path).GetInfo("timeSamples")
            prim = Sdf.CreatePrimInLayer(layer, path.GetPrimPath())
            Sdf.AttributeSpec(prim, a.GetName(), a.GetTypeName())
            for t, v in samples.items():
                layer.SetTimeSample(path, t + 1.0, v)
            n += len(samples)
    return time.perf_counter() - t0, n


CHILD_READ = """
import resource, sys
from pxr import Usd
stage = Usd.Stage.Open(sys.argv[1])
n = 0
for prim in stage.Traverse():
    for a in prim.GetAttributes():
        for t in a.GetTimeSamples():
            a.Get(t); n += 1
print(n, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""

CHILD_RETIME = """
import resource, sys
from pxr import Usd
from usdretime.passes.retime import retime
from usdretime.sketch import read_sketch
stage = Usd.Stage.Open(sys.argv[1])
tp = retime(stage, "/World/Crowd", read_sketch(sys.argv[2]), view="front")
tp.save(sys.argv[3])
print(tp.samples, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


PROC_PLAIN = """
import json, sys
import numpy as np
from pxr import Sdf, Usd
shot, out, old, new = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), json.loads(sys.argv[4])
stage = Usd.Stage.Open(shot)
layer = Sdf.Layer.CreateNew(out)
stage.GetRootLayer().subLayerPaths.insert(0, layer.identifier)
with Usd.EditContext(stage, layer):
    for prim in Usd.PrimRange(stage.GetPrimAtPath("/World/Crowd")):
        for a in prim.GetAttributes():
            times = a.GetTimeSamples()
            if not times:
                continue
            values = [a.Get(t) for t in times]
            for t, v in zip(times, values):
                a.Set(v, float(np.interp(t, old, new)))
layer.Save()
"""

PROC_BARE = """
import json, sys
import numpy as np
from pxr import Sdf, Usd
shot, out, old, new = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), json.loads(sys.argv[4])
stage = Usd.Stage.Open(shot)
src = stage.GetRootLayer()
layer = Sdf.Layer.CreateAnonymous("bare.usdc")
with Sdf.ChangeBlock():
    for prim in Usd.PrimRange(stage.GetPrimAtPath("/World/Crowd")):
        for a in prim.GetAttributes():
            spec = src.GetAttributeAtPath(a.GetPath())
            if not spec or not spec.HasInfo("timeSamples"):
                continue
            samples = spec.GetInfo("timeSamples")
            ps = Sdf.CreatePrimInLayer(layer, a.GetPath().GetPrimPath())
            Sdf.AttributeSpec(ps, a.GetName(), a.GetTypeName())
            new_t = np.interp(list(samples), old, new).tolist()
            for t, v in zip(new_t, samples.values()):
                layer.SetTimeSample(a.GetPath(), t, v)
layer.Export(out)
"""

PROC_OURS = "from usdretime.cli import run; run()"


def process(argv: list[str]) -> tuple[float, float]:
    """Wall seconds and peak RSS (MiB) of one fresh child process, which must succeed."""
    t = time.perf_counter()
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read().decode() if p.stderr else ""
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode:
        raise SystemExit(f"{argv[:3]}: exit {p.returncode}: {err[-400:]}")
    return wall, usage.ru_maxrss / 1024


def whole_processes(shot: Path, sketch: Path, warp, tmp: Path, runs: int) -> dict[str, tuple[float, float]]:
    """Median wall time and peak RSS of ours, the plain script and the bare script, interleaved."""
    old, new = json.dumps(list(map(float, warp.old))), json.dumps(list(map(float, warp.new)))
    ours = ["--sketch", str(sketch), "-o", str(tmp / "ours.usdc"), "--force", "--quiet"]
    cmds = {
        "usdretime retime": [sys.executable, "-c", PROC_OURS, "retime", str(shot), "--target", "/World/Crowd", *ours],
        "(a') plain Usd-API script": [sys.executable, "-c", PROC_PLAIN, str(shot), str(tmp / "plain.usdc"), old, new],
        "(b') bare SetTimeSample script": [sys.executable, "-c", PROC_BARE, str(shot), str(tmp / "bare.usdc"), old, new],
    }
    got: dict[str, list[tuple[float, float]]] = {k: [] for k in cmds}
    for _ in range(runs):
        for k, argv in cmds.items():
            (tmp / "plain.usdc").unlink(missing_ok=True)  # Sdf.Layer.CreateNew refuses an existing file
            got[k].append(process(argv))
    return {k: (statistics.median(w for w, _ in v), max(m for _, m in v)) for k, v in got.items()}


def child(code: str, *args: str) -> tuple[int, int]:
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True).stdout.split()
    return int(out[0]), int(out[1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prims", type=int, default=1000)
    ap.add_argument("--attrs", type=int, default=4, choices=range(1, 5))
    ap.add_argument("--samples", type=int, default=240)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--runs", type=int, default=3, help="whole-process runs of each script (medians)")
    args = ap.parse_args(argv)

    from pxr import Usd

    from usdretime.usd.motion import motion_path
    from usdretime.sketch import write_sketch
    from usdretime.synth import perform
    from usdretime.usd.views import resolve_view
    from usdretime.timing._warp import TimeWarp

    with tempfile.TemporaryDirectory(prefix="usdretime-bench-") as tmp:
        shot = Path(tmp) / "crowd.usdc"
        build(shot, args.prims, args.attrs, args.samples)
        stage = Usd.Stage.Open(str(shot))
        path = motion_path(stage, "/World/Crowd")
        new = path.key_times[0] + np.cumsum(np.r_[0, np.diff(path.key_times) * np.linspace(0.6, 1.5, len(path.key_times) - 1)])
        sketch = Path(tmp) / "crowd.sketch.json"
        write_sketch(sketch, perform(path.times, resolve_view(stage, "front").project(path.positions),
                                     TimeWarp(path.key_times, new), tcps=24.0, rate=240.0, view="front"))
        warp = TimeWarp(path.key_times, new)
        del stage
        ours, n = time_write_path(shot, warp)
        usd, n_a = time_usd_loop(shot, warp)
        bare, n_b = time_bare_loop(shot, warp)
        assert n == n_a == n_b, (n, n_a, n_b)
        n_read, peak_read = child(CHILD_READ, str(shot))
        n_ret, peak_retime = child(CHILD_RETIME, str(shot), str(sketch), str(Path(tmp) / "pass.usdc"))
        load0 = os.getloadavg()
        procs = whole_processes(shot, sketch, warp, Path(tmp), args.runs)
        load1 = os.getloadavg()
    res = {
        "samples": n,
        "write_path_samples_per_s": n / ours,
        "usd_loop_samples_per_s": n / usd,
        "bare_loop_samples_per_s": n / bare,
        "speedup_vs_usd_loop": usd / ours,
        "ratio_vs_bare_loop": ours / bare,
        "peak_rss_mb_retime": peak_retime / 1024,
        "peak_rss_mb_read_only": peak_read / 1024,
        "peak_ratio": peak_retime / peak_read,
        "retime_samples": n_ret,
        "read_only_samples": n_read,
        "whole_process": {k: {"seconds": w, "peak_rss_mb": m} for k, (w, m) in procs.items()},
        "load": [load0[0], load1[0]],
    }
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"group: {args.prims} prims x {args.attrs} attributes x {args.samples} samples = {n:,} samples")
    print(f"retime write path : {res['write_path_samples_per_s'] / 1e6:6.2f} M samples/s  ({ours:.2f} s)")
    print(f"(a) Usd-API loop  : {res['usd_loop_samples_per_s'] / 1e6:6.2f} M samples/s  ({usd:.2f} s)  -> write path is {res['speedup_vs_usd_loop']:.1f}x faster (target >= 4x)")
    print(f"(b) bare loop     : {res['bare_loop_samples_per_s'] / 1e6:6.2f} M samples/s  ({bare:.2f} s)  -> write path takes {res['ratio_vs_bare_loop']:.2f}x its time (target <= 1.3x)")
    print(f"peak RSS: whole retime {res['peak_rss_mb_retime']:.0f} MB, open+read-only {res['peak_rss_mb_read_only']:.0f} MB -> {res['peak_ratio']:.2f}x (target < 2x)")
    ours_w, ours_m = procs["usdretime retime"]
    plain_w, plain_m = procs["(a') plain Usd-API script"]
    bare_w, _ = procs["(b') bare SetTimeSample script"]
    print(f"whole processes, median of {args.runs} (load {load0[0]:.2f} -> {load1[0]:.2f}, {os.cpu_count()} cores):")
    for k, (w, m) in procs.items():
        print(f"  {k:32s} {w:7.2f} s  peak {m:6.0f} MiB")
    print(
        f"  -> retime is {plain_w / ours_w:.2f}x faster than (a') (aim >= 4x), {ours_w / bare_w:.2f}x (b')'s time "
        f"(aim <= 1.3x), peak {ours_m / plain_m:.2f}x (a')'s (aim <= 1.2x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
