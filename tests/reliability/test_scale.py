"""Scale: 10,000 animated prims retimed from a 100,000-sample sketch, with peak memory measured;
the viewer's stroke drawing decimated for display (never the sketch that is matched)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

PRIMS = 10_000
SAMPLES = 100_000
RSS_LIMIT_MB = 1500  # measured ~ a few hundred MB; the bound says memory does not grow with the sketch

RUN = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from usdretime import cli
code = cli.main(sys.argv[1:])
# VmHWM: this address space's peak (ru_maxrss would carry over the forking parent's peak across exec)
hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")][0].split()[1]
print(json.dumps({"code": code, "seconds": time.perf_counter() - t0, "peak_rss_mb": int(hwm) / 1024}))
"""


def big_shot(d: Path) -> tuple[Path, Path]:
    """The ball's keys on /World/Ball, with 10,000 animated children under it (same key times)."""
    from pxr import Gf, Sdf, Usd, UsdGeom

    from usdretime import shots
    from usdretime.sketch import make_sketch, read_sketch, write_sketch

    info, sk = shots.build("ball", d)
    stage = Usd.Stage.Open(str(info.file))
    ball = stage.GetPrimAtPath(info.target)
    times = UsdGeom.Xformable(ball).GetOrderedXformOps()[0].GetAttr().GetTimeSamples()
    layer = stage.GetRootLayer()
    with Sdf.ChangeBlock():
        for i in range(PRIMS):
            p = Sdf.CreatePrimInLayer(layer, f"{info.target}/c{i:05d}")
            p.specifier = Sdf.SpecifierDef
            p.typeName = "Xform"
            a = Sdf.AttributeSpec(p, "xformOp:translate", Sdf.ValueTypeNames.Double3)
            for t in times:
                layer.SetTimeSample(a.path, t, Gf.Vec3d(0.01 * i, 0.001 * t, 0))
            o = Sdf.AttributeSpec(p, "xformOpOrder", Sdf.ValueTypeNames.TokenArray, variability=Sdf.VariabilityUniform)
            o.default = ["xformOp:translate"]
    shot = d / "big.usdc"
    layer.Export(str(shot))
    s = read_sketch(sk)
    t = np.linspace(s.t[0], s.t[-1], SAMPLES)
    big = make_sketch(t, np.interp(t, s.t, s.x), np.interp(t, s.t, s.y), view=s.view)
    sketch = d / "big.sketch.json"
    write_sketch(sketch, big)
    return shot, sketch


@pytest.mark.slow
def test_ten_thousand_prims_and_a_hundred_thousand_samples(tmp_path: Path, record) -> None:
    shot, sketch = big_shot(tmp_path)
    out = tmp_path / "big.pass.usdc"
    p = subprocess.run(
        [sys.executable, "-c", RUN, "retime", str(shot), "--target", "/World/Ball", "--sketch", str(sketch), "-o", str(out), "--quiet", "--json"],
        capture_output=True, text=True, timeout=900,
    )
    lines = p.stdout.strip().splitlines()
    m = json.loads(lines[-1])
    doc = json.loads("\n".join(lines[:-1]))
    assert m["code"] == 0, p.stderr
    assert doc["attributes"] >= PRIMS
    record("scale", prims=PRIMS, sketch_samples=SAMPLES, attributes=doc["attributes"], samples=doc["samples"],
           seconds=round(m["seconds"], 1), peak_rss_mb=round(m["peak_rss_mb"]), limit_mb=RSS_LIMIT_MB)
    assert m["peak_rss_mb"] < RSS_LIMIT_MB, m


def test_viewer_stroke_is_decimated_for_display_only(record) -> None:
    """A 100,000-sample stroke draws as at most a few vertices per pixel; the sketch itself keeps every sample."""
    from usdretime.viewer import picture as pic

    t = np.linspace(0, 10, SAMPLES)
    px = np.column_stack([100 + 800 * t / 10, 300 + 200 * np.abs(np.sin(3 * t))])
    given = px.copy()
    t0 = time.perf_counter()
    rows = pic.stroke_rows(px)
    build_ms = (time.perf_counter() - t0) * 1e3
    full = pic.g.varying_polyline(px, np.full(len(px), 6.5), pic.STROKE)
    record("viewer-stroke", samples=SAMPLES, rows=len(rows), undecimated_rows=len(full), build_ms=round(build_ms, 1))
    assert len(rows) < len(full) / 10
    np.testing.assert_array_equal(px, given)  # the caller's array (what is matched) is untouched
